"""Figures of muscle-set plans: pressures per muscle, requested vs realised K_q, torque.

Draws what :mod:`pamleg.planning` returned; computes no physics.  Used by
``pamleg plan --out`` on any leg and by the report's section "Beyond one
muscle per joint".
"""

from __future__ import annotations

import numpy as np

from .. import style
from ..artifacts import FigureArtifact
from ..planning import PressurePlan

__all__ = ["muscle_plan_figures"]

_ENTRIES = (((0, 0), "K11 (knee)"), ((0, 1), "K12 (coupling)"), ((1, 1), "K22 (hip)"))
_ENTRY_COLORS = ("knee", "coupling", "hip")


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _prefix(label: str) -> str:
    return f"{label}_" if label else ""


def muscle_plan_figures(plan: PressurePlan, label: str = "") -> list[FigureArtifact]:
    """Figures of a take-off pressure plan.

    Parameters
    ----------
    plan : PressurePlan
        A take-off plan (with times).
    label : str
        Prefix of the file names and titles (e.g. the leg's name).

    Returns
    -------
    list of FigureArtifact
        ``plan_muscle_pressures``, ``plan_stiffness_entries`` and, with torque,
        ``plan_torque``.
    """
    style.apply()
    t = plan.t
    pre, title = _prefix(label), f"{label}: " if label else ""
    out = []
    fig = _figure(6.4, 3.8)
    ax = fig.subplots()
    for p_max in np.unique(plan.p_max):
        ax.axhline(p_max / 1e6, color=style.COLORS["limit"], ls="--", lw=1.2,
                   label=f"p_max = {p_max / 1e6:g} MPa")
    for i, name in enumerate(plan.names):
        ax.plot(t, plan.pressures[:, i] / 1e6, lw=1.8, label=name)
    bad = ~plan.feasible
    if np.any(bad):
        ax.plot(t[bad], np.zeros(int(bad.sum())), "x", color=style.COLORS["limit"], ms=4,
                label="not realised exactly")
    ax.set(xlabel="time t (s)", ylabel="planned pressure p (MPa)",
           title=f"{title}pressures for the full K_q" + (" and torque" if plan.with_torque
                                                        else ""))
    ax.legend(loc="best", fontsize=8)
    out.append(FigureArtifact(
        f"{pre}plan_muscle_pressures", f"{title}planned muscle pressures over take-off",
        f"Pressures in 0..p_max that realise K_q = Jᵀ K_F J in all three entries "
        f"{'and the needed torque ' if plan.with_torque else ''}(one bounded solve per "
        f"sample); realised exactly at {plan.feasible_fraction:.0%} of the samples.",
        fig, ("t (s)", *[f"p_{n} (Pa)" for n in plan.names], "exact"),
        np.column_stack([t, plan.pressures, plan.feasible])))

    fig = _figure(6.4, 3.8)
    ax = fig.subplots()
    cols, data = ["t (s)"], [t]
    for ((i, j), name), c in zip(_ENTRIES, _ENTRY_COLORS, strict=True):
        color = style.COLORS[c]
        ax.plot(t, plan.K_q_target[:, i, j], color=color, lw=2.2, alpha=0.45,
                label=f"{name} requested")
        ax.plot(t, plan.K_q_realised[:, i, j], color=color, lw=1.2, ls="--",
                label=f"{name} realised")
        cols += [f"{name.split()[0]} requested (N m/rad)", f"{name.split()[0]} realised (N m/rad)"]
        data += [plan.K_q_target[:, i, j], plan.K_q_realised[:, i, j]]
    ax.set(xlabel="time t (s)", ylabel="joint stiffness (N m/rad)",
           title=f"{title}requested and realised K_q")
    ax.legend(loc="best", fontsize=7, ncol=2)
    out.append(FigureArtifact(
        f"{pre}plan_stiffness_entries", f"{title}requested and realised joint stiffness",
        "The three entries of the requested K_q = Jᵀ K_F J (thick) and of the K_q the "
        f"planned pressures produce (dashed); foot-stiffness error mean "
        f"{float(np.mean(plan.error)):.3g}, max {float(np.max(plan.error)):.3g} (relative).",
        fig, tuple(cols), np.column_stack(data)))

    if plan.torque_needed is not None:
        fig = _figure(6.4, 3.6)
        ax = fig.subplots()
        for i, joint in enumerate(("knee", "hip")):
            color = style.COLORS[joint]
            ax.plot(t, plan.torque_needed[:, i], color=color, lw=2.2, alpha=0.45,
                    label=f"{joint} needed")
            ax.plot(t, plan.torque_realised[:, i], color=color, lw=1.2, ls="--",
                    label=f"{joint} realised")
        ax.set(xlabel="time t (s)", ylabel="joint torque (N m)",
               title=f"{title}torque needed and realised")
        ax.legend(loc="best", fontsize=8)
        out.append(FigureArtifact(
            f"{pre}plan_torque", f"{title}torque needed and realised",
            "The torque the take-off needs, Jᵀ(−f) with the ground reaction f = m (a + g ŷ), "
            "and the torque of the muscles and springs at the planned pressures.",
            fig, ("t (s)", "needed knee (N m)", "realised knee (N m)", "needed hip (N m)",
                  "realised hip (N m)"),
            np.column_stack([t, plan.torque_needed[:, 0], plan.torque_realised[:, 0],
                             plan.torque_needed[:, 1], plan.torque_realised[:, 1]])))
    return out
