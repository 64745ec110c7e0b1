"""Scoring design candidates: the figures every constraint and objective is read from.

Every candidate is scored by the take-off pressure plan of ``pamleg plan``
(:func:`pamleg.planning.plan_takeoff_pressures`) for the spec's ellipse
(:class:`pamleg.model.design_space.PlanSettings`), and, where the spec asks for it,
by MuJoCo landing trials (:func:`pamleg.sim.landing_trials.landing_trials`, as the
landing study lands).  The
figures (:data:`METRICS`), per candidate:

* ``realised_fraction``: fraction of take-off samples whose full ``K_q`` is
  realised exactly with every muscle ``ok`` (``PressurePlan.feasible``);
* ``torque_fraction``: the same for the plan that realises the needed torque
  too (``with_torque``);
* ``error_mean``: mean relative foot-stiffness error of the stiffness plan;
* ``peak_pressure``: its highest planned pressure, Pa;
* ``muscles_ok``: 1 where every muscle is ``ok`` at every sample, else 0;
* ``knee_reach_low``, ``knee_reach_high`` (and ``hip_...``): the joint
  stiffness ``K_q[j, j]`` every take-off sample can reach with the muscles
  ``ok`` there between 0 and ``p_max`` (the others held at 0 Pa, as the
  planner does): the highest of the samples' lowest values and the lowest of
  their highest values, N m/rad (at the corners of the pressure box, where a
  law affine in pressure has its extremes);
* ``landing_stable_fraction``: fraction of the spec's landing grid that lands
  stably (MuJoCo; computed only for candidates that meet every other
  constraint, NaN for the others).

A candidate the leg reader or the take-off refuses is ``refused`` with that
one line; one whose evaluation raises anything else is ``failed`` with the
exception, and the batch goes on (:func:`evaluate_batch`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import PamlegError
from ..geometry.paths import muscle_paths
from ..model.design_space import DesignSpec
from ..model.leg import Leg
from ..motion.takeoff import TakeoffPlan, plan_takeoff
from ..planning import plan_takeoff_pressures
from ..planning.schedule import takeoff_ellipse
from ..stiffness import evaluate_muscles, muscle_states
from ..stiffness.ellipse import ellipse_from_axes
from .candidates import candidate_leg
from .fastlegs import FastBase, candidate_batch, fast_base
from .result import CandidateStatus
from .static import static_metrics

__all__ = ["METRICS", "BatchOutcome", "DesignBase", "constraints_met", "design_base",
           "evaluate_batch",
           "failure_reason", "foot_stiffness_target", "leg_metrics", "needs", "plan_ellipse"]

#: The figures of a candidate, in this order (the metrics axis).
METRICS: tuple[str, ...] = (
    "realised_fraction", "torque_fraction", "error_mean", "peak_pressure", "muscles_ok",
    "knee_reach_low", "knee_reach_high", "hip_reach_low", "hip_reach_high",
    "landing_stable_fraction")

_MAX_CORNER_MUSCLES = 10


def needs(spec: DesignSpec) -> frozenset[str]:
    """The figures the spec's constraints and objectives read (the others are not computed).

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    frozenset of str
    """
    out = set(spec.objectives)
    for key in spec.constraints:
        if key in ("knee_stiffness", "hip_stiffness"):
            j = key.removesuffix("_stiffness")
            out |= {f"{j}_reach_low", f"{j}_reach_high"}
        elif key == "muscles_ok":
            out.add("muscles_ok")
        else:
            out.add(key.split("_", 1)[1])
    return frozenset(out)


def plan_ellipse(spec: DesignSpec, leg: Leg) -> dict[str, float]:
    """The foot ellipse the candidates are planned for, as keywords of the planner.

    The spec's ``[plan]`` constant ellipse; else the leg's ``[plan]`` schedule
    (no keywords: the planner's default); else its ``[study]`` ellipse held
    over the take-off.

    Parameters
    ----------
    spec : DesignSpec
    leg : Leg
        A candidate (or the base leg): its ``[plan]`` and ``[study]`` tables.

    Returns
    -------
    dict
        ``a``, ``b`` (m), ``theta_e`` (rad), or empty for the leg's schedule.
    """
    p = spec.plan
    if p.a is not None:
        return {"a": p.a, "b": p.b, "theta_e": p.theta_e}
    if leg.plan is not None:
        return {}
    s = leg.require("study")
    return {"a": s.a, "b": s.b, "theta_e": s.theta_e}


def foot_stiffness_target(spec: DesignSpec, leg: Leg, t: ArrayLike) -> NDArray:
    """The requested foot stiffness ``K_F`` at the take-off's sample times (Eq. 20), N/m.

    Parameters
    ----------
    spec : DesignSpec
    leg : Leg
    t : array_like, s, ``(n,)``

    Returns
    -------
    ndarray, ``(n, 2, 2)``
    """
    return ellipse_from_axes(*takeoff_ellipse(leg, t, **plan_ellipse(spec, leg))).K_F


def _reach(leg: Leg, tk: TakeoffPlan) -> NDArray:
    """``[[knee low, knee high], [hip low, hip high]]`` over the take-off, N m/rad.

    At each sample, ``K_q[j, j]`` at every corner of the pressure box of the
    muscles ``ok`` there (the planner holds the others at 0 Pa, as
    :func:`pamleg.planning.solve_pressures` does).
    """
    M = len(leg.muscles)
    if M > _MAX_CORNER_MUSCLES:
        raise PamlegError(f"{leg.source}: the stiffness-range constraints take at most "
                          f"{_MAX_CORNER_MUSCLES} muscles")
    p_max = np.array([m.p_max for m in leg.muscles])
    paths = muscle_paths(leg, tk.knee, tk.hip)
    usable = muscle_states(leg.muscles, paths.length, np.zeros_like(paths.length)) == 0
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=M)))            # (2^M, M)
    P = corners[None] * (p_max * usable)[:, None, :]                              # (n, 2^M, M)
    K = evaluate_muscles(leg, tk.knee[:, None], tk.hip[:, None], P).K_q
    diag = np.stack([K[..., 0, 0], K[..., 1, 1]], -1)                           # (n, 2^M, 2)
    low, high = diag.min(axis=1).max(axis=0), diag.max(axis=1).min(axis=0)
    return np.stack([low, high], -1)


def leg_metrics(spec: DesignSpec, leg: Leg, takeoff: TakeoffPlan | None = None,
                wanted: frozenset[str] | None = None) -> dict[str, float]:
    """The static figures of one candidate leg (any muscle set, any force law).

    Parameters
    ----------
    spec : DesignSpec
    leg : Leg
    takeoff : TakeoffPlan, optional
        Default :func:`pamleg.motion.takeoff.plan_takeoff` of `leg`.
    wanted : frozenset of str, optional
        Figures to compute (default :func:`needs`); the landing is not computed here.

    Returns
    -------
    dict
        Name -> value for every static figure of :data:`METRICS` in `wanted`.

    Raises
    ------
    PamlegError
        If the take-off or the plan refuses the leg.
    """
    wanted = needs(spec) if wanted is None else wanted
    tk = plan_takeoff(leg) if takeoff is None else takeoff
    ellipse = plan_ellipse(spec, leg)
    s = spec.plan
    out: dict[str, float] = {}
    stiffness = {"realised_fraction", "error_mean", "peak_pressure", "muscles_ok"}
    if wanted & stiffness:
        plan = plan_takeoff_pressures(leg, takeoff=tk, loaded=s.loaded, **ellipse)
        out["realised_fraction"] = plan.feasible_fraction
        out["error_mean"] = float(np.mean(plan.error))
        out["peak_pressure"] = float(np.max(plan.pressures))
        out["muscles_ok"] = float(np.all(plan.state == 0))
    if "torque_fraction" in wanted:
        plan = plan_takeoff_pressures(leg, takeoff=tk, loaded=s.loaded, with_torque=True,
                                      torque_weight=s.torque_weight, **ellipse)
        out["torque_fraction"] = plan.feasible_fraction
    if any(k.endswith(("_reach_low", "_reach_high")) for k in wanted):
        r = _reach(leg, tk)
        for j, name in enumerate(("knee", "hip")):
            out[f"{name}_reach_low"], out[f"{name}_reach_high"] = float(r[j, 0]), float(r[j, 1])
    return {k: v for k, v in out.items() if k in wanted}


def constraints_met(spec: DesignSpec, values: Mapping[str, ArrayLike]) -> NDArray:
    """Which candidates meet every constraint of the spec, from their figures.

    Parameters
    ----------
    spec : DesignSpec
    values : mapping
        Figure name -> ``(N,)`` values (NaN: not computed).

    Returns
    -------
    ndarray of bool, ``(N,)``
        NaN figures fail their constraint.
    """
    n = len(next(iter(values.values())))
    ok = np.ones(n, bool)
    with np.errstate(invalid="ignore"):
        for key, bound in spec.constraints.items():
            if key == "muscles_ok":
                if bound:
                    ok &= np.asarray(values["muscles_ok"]) == 1.0
            elif key in ("knee_stiffness", "hip_stiffness"):
                j = key.removesuffix("_stiffness")
                lo, hi = bound
                ok &= (np.asarray(values[f"{j}_reach_low"]) <= lo) & (
                    np.asarray(values[f"{j}_reach_high"]) >= hi)
            elif key.startswith("min_"):
                ok &= np.asarray(values[key[4:]]) >= bound
            else:
                ok &= np.asarray(values[key[4:]]) <= bound
    return ok


@dataclass(frozen=True)
class BatchOutcome:
    """What one batch of candidates scored.

    Attributes
    ----------
    start : int
        Index of the first candidate (candidate ``start + i`` is row ``i``).
    metrics : ndarray, ``(B, len(METRICS))``
        NaN where not computed.
    status : ndarray of int8, ``(B,)``
        :class:`pamleg.design.result.CandidateStatus`.
    reasons : tuple of str, ``(B,)``
    seconds : float, s
        CPU-side wall time the batch took where it ran.
    """

    start: int
    metrics: NDArray
    status: NDArray
    reasons: tuple[str, ...]
    seconds: float

    @property
    def stop(self) -> int:
        """One past the last candidate's index."""
        return self.start + int(self.status.shape[0])


@dataclass(frozen=True)
class DesignBase:
    """The spec's base leg as a run reads it: once, then passed to every batch.

    Attributes
    ----------
    fast : FastBase or None
        What the batched path shares (:func:`pamleg.design.fastlegs.fast_base`;
        ``fast.leg`` is the base leg); None when that path does not apply.
    why_not_fast : str or None
        Why the batched path does not apply (None: it does).
    """

    fast: FastBase | None
    why_not_fast: str | None


def design_base(spec: DesignSpec) -> DesignBase:
    """Read the spec's base leg once for a run (:class:`DesignBase`).

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    DesignBase
    """
    return DesignBase(*fast_base(spec))


def _landing_fraction(spec: DesignSpec, leg: Leg, takeoff: TakeoffPlan | None) -> float:
    from ..sim.landing_grid import LandingGrid
    from ..sim.landing_trials import landing_trials

    s = spec.landing
    grid = LandingGrid(theta_e=s.theta_e, ratios=s.ratios, scale_factors=s.scale_factors,
                       paper_scale=False, hip_offsets=s.hip_offsets,
                       controllers=(s.controller,))
    trials = landing_trials(leg, grid, workers=1, takeoff=takeoff).trials
    stable = [bool(t["landing"]["stable"]) for t in trials]
    return float(np.mean(stable)) if stable else math.nan


def _one(spec: DesignSpec, x: NDArray, index: int, wanted: frozenset[str]
         ) -> tuple[dict[str, float], CandidateStatus, str, tuple[Leg, TakeoffPlan] | None]:
    leg, why = candidate_leg(spec, x, f"candidate {index}")
    if leg is None:
        return {}, CandidateStatus.REFUSED, why or "", None
    try:
        tk = plan_takeoff(leg)
        return (leg_metrics(spec, leg, tk, wanted=wanted), CandidateStatus.EVALUATED, "",
                (leg, tk))
    except PamlegError as exc:
        return {}, CandidateStatus.REFUSED, str(exc), None


def _static_one_by_one(spec: DesignSpec, X: NDArray, start: int, wanted: frozenset[str],
                       rows: NDArray, metrics: NDArray, status: NDArray, reasons: list[str],
                       known: dict[int, tuple[Leg, TakeoffPlan]]) -> None:
    """The static figures of candidates `rows`, each read as a leg and planned alone.

    The legs read and their take-offs go into `known` (row -> (leg, take-off)),
    for the landing trials.
    """
    for i in rows:
        try:
            values, st, why, read = _one(spec, X[i], start + int(i), wanted)
        except Exception as exc:  # noqa: BLE001 - isolate the candidate, report it
            values, st, why, read = {}, CandidateStatus.FAILED, failure_reason(exc), None
        metrics[i] = np.nan
        for k, v in values.items():
            metrics[i, METRICS.index(k)] = v
        status[i], reasons[i] = st, why
        if read is not None:
            known[int(i)] = read


def _static_batched(spec: DesignSpec, base: DesignBase, X: NDArray, start: int,
                    wanted: frozenset[str], metrics: NDArray, status: NDArray, reasons: list[str],
                    known: dict[int, tuple[Leg, TakeoffPlan]]) -> None:
    """The static figures of every candidate at once (:mod:`pamleg.design.fastlegs`,
    :mod:`pamleg.design.static`); a singular take-off posture is redone one by one,
    for the planner's own line."""
    B = X.shape[0]
    batch, ok, why = candidate_batch(spec, X, start + np.arange(B), base=base.fast,
                                     torque="torque_fraction" in wanted)
    reasons[:] = why
    status[:] = np.where(ok, CandidateStatus.EVALUATED, CandidateStatus.REFUSED)
    if batch is None:
        return
    rows = np.flatnonzero(ok)
    # candidates' own durations (batch.t 2-D) are batched only with a constant ellipse
    K_F = foot_stiffness_target(spec, base.fast.leg, batch.t.reshape(-1, batch.t.shape[-1])[0])
    s = spec.plan
    m = static_metrics(batch, K_F, loaded=s.loaded, torque="torque_fraction" in wanted,
                       torque_weight=s.torque_weight)
    figures = {"realised_fraction": m.realised_fraction, "torque_fraction": m.torque_fraction,
               "error_mean": m.error_mean, "peak_pressure": m.peak_pressure,
               "muscles_ok": m.muscles_ok.astype(float),
               "knee_reach_low": m.reach[:, 0, 0], "knee_reach_high": m.reach[:, 0, 1],
               "hip_reach_low": m.reach[:, 1, 0], "hip_reach_high": m.reach[:, 1, 1]}
    for k, v in figures.items():
        if k in wanted:
            metrics[rows, METRICS.index(k)] = v
    singular = rows[~m.regular]
    if singular.size:
        _static_one_by_one(spec, X, start, wanted, singular, metrics, status, reasons, known)


def evaluate_batch(spec: DesignSpec, X: ArrayLike, start: int, *, fast: bool | None = None,
                   base: DesignBase | None = None) -> BatchOutcome:
    """Score candidates ``start .. start + len(X) - 1`` of a run.

    The static figures first: vectorised across the batch where the spec
    allows it (:func:`pamleg.design.fastlegs.fast_eligibility`: Chou's law and
    varied numbers whose checks the batched reader knows; the same figures and
    reasons as one by one, ``tests/design/test_evaluate.py``), else each
    candidate read as a leg and planned alone.  Then, where the spec asks for
    ``landing_stable_fraction``, the landing trials of every candidate that
    meets all other constraints.  A candidate whose evaluation raises
    (anything but a refusal) is marked ``failed`` with the exception's type,
    message and place, and the others are still scored.

    Parameters
    ----------
    spec : DesignSpec
    X : array_like, ``(B, D)``
        The candidates' varied numbers (rows of :func:`pamleg.design.sample_parameters`).
    start : int
        Index of the first row in the run.
    fast : bool, optional, keyword-only
        True: the batched path (an error if the spec does not allow it);
        False: one by one; default: batched where the spec allows it.
    base : DesignBase, optional, keyword-only
        :func:`design_base` of `spec`, read once for the run (default: read here).

    Returns
    -------
    BatchOutcome
    """
    t0 = time.perf_counter()
    X = np.asarray(X, float).reshape(-1, len(spec.variables))
    B = X.shape[0]
    wanted = needs(spec)
    metrics = np.full((B, len(METRICS)), np.nan)
    status = np.zeros(B, np.int8)
    reasons = [""] * B
    known: dict[int, tuple[Leg, TakeoffPlan]] = {}
    base = design_base(spec) if base is None else base
    batched = base.why_not_fast is None if fast is None else fast
    if batched and B:
        try:
            _static_batched(spec, base, X, start, wanted, metrics, status, reasons, known)
        except Exception:  # noqa: BLE001 - find the candidate: each alone
            metrics[:] = np.nan
            known.clear()
            for i in range(B):  # alone, the batched path gives a candidate's same numbers
                _static_alone(spec, base, X, start, wanted, i, metrics, status, reasons,
                              known)
    else:
        _static_one_by_one(spec, X, start, wanted, np.arange(B), metrics, status, reasons,
                           known)
    if "landing_stable_fraction" in wanted:
        _landings(spec, X, start, metrics, status, reasons, known)
    return BatchOutcome(int(start), metrics, status, tuple(reasons), time.perf_counter() - t0)


def _static_alone(spec: DesignSpec, base: DesignBase, X: NDArray, start: int,
                  wanted: frozenset[str], i: int, metrics: NDArray, status: NDArray,
                  reasons: list[str],
                  known: dict[int, tuple[Leg, TakeoffPlan]]) -> None:
    """Candidate `i` of a batch that failed, batched alone, else read and planned alone."""
    why = [""]
    alone: dict[int, tuple[Leg, TakeoffPlan]] = {}
    try:
        _static_batched(spec, base, X[i:i + 1], start + i, wanted, metrics[i:i + 1],
                        status[i:i + 1], why, alone)
        reasons[i] = why[0]
        if 0 in alone:
            known[i] = alone[0]
    except Exception:  # noqa: BLE001 - its own line or its failure
        _static_one_by_one(spec, X, start, wanted, np.array([i]), metrics, status, reasons,
                           known)


def _landings(spec: DesignSpec, X: NDArray, start: int, metrics: NDArray, status: NDArray,
              reasons: list[str], known: dict[int, tuple[Leg, TakeoffPlan]]) -> None:
    """The landing trials of every candidate that meets all other constraints.

    A candidate read and planned for its static figures lands with that leg and
    take-off; one scored in a batch is read here, and its take-off planned once,
    by the landing study.
    """
    rest = {k: v for k, v in spec.constraints.items() if k != "min_landing_stable_fraction"}
    static = constraints_met(dataclasses.replace(spec, constraints=rest),
                             {k: metrics[:, j] for j, k in enumerate(METRICS)})
    j = METRICS.index("landing_stable_fraction")
    for i in np.flatnonzero(static & (status == CandidateStatus.EVALUATED)):
        try:
            leg, tk = known.get(int(i), (None, None))
            if leg is None:
                leg, why = candidate_leg(spec, X[i], f"candidate {start + i}")
                if leg is None:  # pragma: no cover - it was read when its figures were
                    raise PamlegError(why or "")
            metrics[i, j] = _landing_fraction(spec, leg, tk)
        except PamlegError as exc:
            status[i], reasons[i] = CandidateStatus.REFUSED, str(exc)
            metrics[i] = np.nan
        except Exception as exc:  # noqa: BLE001
            status[i], reasons[i] = CandidateStatus.FAILED, failure_reason(exc)
            metrics[i] = np.nan


def failure_reason(exc: BaseException) -> str:
    """``Type: message (file:line)`` of the innermost frame: a failed candidate's reason.

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    str
        One line.
    """
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" ({tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno})" if tb else ""
    text = " ".join(str(exc).split()) or "(no message)"
    return f"{type(exc).__name__}: {text}{where}"
