"""Figures, filmstrip and animation of a simulated jump (``pamleg simulate --out``).

Drawing only: every number comes from a :class:`pamleg.sim.jump.JumpResult`
(the trajectory MuJoCo produced, the plan it followed); nothing here computes
physics.  Figures are ``matplotlib.figure.Figure`` objects made without
pyplot, after :func:`pamleg.report.style.apply`, coloured from
:data:`pamleg.report.style.COLORS`.
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING

import numpy as np

from ..io.artifacts import FigureArtifact
from . import style

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.jump import JumpResult

__all__ = ["FILMSTRIP_FRAMES", "GIF_FPS", "animation_gif", "filmstrip_png", "hop_events",
           "sim_figures"]

#: Frames of the filmstrip.
FILMSTRIP_FRAMES = 8
#: Frames per second of the animated GIF (simulated time is shown at 1/4 speed).
GIF_FPS = 20
_SLOW = 4.0            # GIF: wall seconds per simulated second
_MAX_GIF_FRAMES = 160


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


#: Font size of the legends and event labels, pt (12 CSS px at the figure's natural size).
_SMALL_PT = 9.0
#: Head room above the data for the event labels, as a fraction of the data's span.
_HEADROOM = 0.16


def _legend_below(fig, ax, ncols: int) -> None:  # noqa: ANN001
    """The axes' legend under the figure, where it covers no data."""
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=ncols,
               fontsize=_SMALL_PT, frameon=False)


def _events(ax, r: JumpResult) -> None:  # noqa: ANN001
    """Every hop's lift-off and touchdown: dotted lines, labelled in a band above the data.

    The first hop's lift-off label ends at its line and its touchdown label
    starts at its own, so the two never print over each other however short
    the flight; a lift-off too close to the axes' left edge for its label puts
    the touchdown label one line lower instead.  A later hop's lift-off is
    labelled with its number (``hop 2``).  A leg that never left the ground
    has no events.
    """
    events = hop_events(r)
    if not events:
        return
    y0, y1 = ax.get_ylim()
    ax.set_ylim(y0, y1 + _HEADROOM * (y1 - y0))
    x0, x1 = ax.get_xlim()
    for t_off, t_down, number in events:
        if number == 1:
            room = (t_off - x0) / (x1 - x0) > 0.12
            rows = ((("lift-off ", "right", 0.99), (" touchdown", "left", 0.99)) if room else
                    ((" lift-off", "left", 0.99), (" touchdown", "left", 0.92)))
        else:
            rows = ((f" hop {number}", "left", 0.99), ("", "left", 0.99))
        for t, (label, ha, y) in zip((t_off, t_down), rows, strict=True):
            ax.axvline(t, color=style.COLORS["limit"], ls=":", lw=1.0)
            if label:
                ax.text(t, y, label, transform=ax.get_xaxis_transform(), fontsize=_SMALL_PT,
                        va="top", ha=ha, color=style.COLORS["limit"])


def hop_events(r: JumpResult) -> list[tuple[float, float, int]]:
    """``(lift-off time, touchdown time, hop number)`` of every hop that flew, s.

    Parameters
    ----------
    r : JumpResult

    Returns
    -------
    list of tuple
        In hop order; empty for a leg that never left the ground.
    """
    if not r.left_ground:
        return []
    hops = r.hops or ({"hop": 1, "achieved": r.achieved, "landing": r.landing},)
    return [(float(h["achieved"]["liftoff_time"]), float(h["landing"]["touchdown_time"]),
             int(h["hop"])) for h in hops
            if h["achieved"]["liftoff_time"] is not None
            and h["landing"]["touchdown_time"] is not None]


def _fig_joint_angles(r: JumpResult) -> FigureArtifact:
    tr, mo = r.trajectory, r.motion
    fig = _figure(6.8, 3.8)
    ax = fig.subplots()
    for j, joint in enumerate(("knee", "hip")):
        c = style.COLORS[joint]
        ax.plot(mo.t, np.degrees(mo.q[:, j]), color=c, ls="--", lw=1.4,
                label=f"{joint}, planned")
        ax.plot(tr.t, np.degrees(tr.q[:, j]), color=c, lw=1.8, label=f"{joint}, simulated")
    ax.set(xlabel="time t (s)", ylabel="joint angle (deg)",
           title=f"Joint angles, planned take-off vs simulated jump ({r.controller} "
                 "controller)")
    _legend_below(fig, ax, 4)
    _events(ax, r)
    planned = np.full((tr.t.size, 2), np.nan)
    n = min(mo.t.size, tr.t.size)
    planned[:n] = mo.q[:n]
    return FigureArtifact(
        "sim_joint_angles", "Joint angles: planned vs simulated",
        "Knee and hip angles of the planned take-off (Eq. 1 and inverse kinematics, dashed) "
        f"and of the MuJoCo simulation under the {r.controller} controller (solid), through "
        "flight and landing.  Dotted: each hop's lift-off and touchdown.",
        fig, ("t (s)", "knee planned (rad)", "hip planned (rad)", "knee simulated (rad)",
              "hip simulated (rad)"),
        np.column_stack([tr.t, planned, tr.q]))


def _fig_centroid(r: JumpResult) -> FigureArtifact:
    tr = r.trajectory
    path = r.planned_path
    point, _ = tr.point(r.centroid)  # the planned centroid: the hip, or the whole-body COM
    name = "hip" if r.centroid == "hip" else "COM"
    fig = _figure(6.8, 3.8)
    ax = fig.subplots()
    ax.axhline(0.0, color=style.COLORS["limit"], lw=1.0)
    ax.plot(path[:, 0], path[:, 1], color=style.COLORS["requested"], ls="--", lw=1.4,
            label="planned (take-off, then ballistic)")
    ax.plot(point[:, 0], point[:, 1], color=style.COLORS["simulated"], lw=1.8,
            label=f"simulated {name}")
    ax.plot(tr.foot[:, 0], tr.foot[:, 1], color=style.COLORS["leg"], lw=1.0,
            label="simulated foot point")
    ax.set(xlabel="x (m)", ylabel="height z (m)", aspect="equal",
           title=f"Centroid ({name}) path, planned vs simulated ({r.controller} controller)")
    _legend_below(fig, ax, 3)
    rows = max(path.shape[0], tr.t.size)
    data = np.full((rows, 6), np.nan)
    data[:path.shape[0], 0:2] = path
    data[:tr.t.size, 2:4] = point
    data[:tr.t.size, 4:6] = tr.foot
    return FigureArtifact(
        "sim_centroid_path", "Centroid path: planned vs simulated",
        ("The hip (the centroid of Eq. 1, ERRATA 2)" if name == "hip" else
         "The whole body's centre of mass (the centroid of Eq. 1, [takeoff] centroid = com)")
        + " in the world: planned take-off with the foot point at the origin and the "
        "ballistic flight of the planned lift-off velocity (dashed), and the simulated "
        f"{name} and foot point.",
        fig, ("planned x (m)", "planned z (m)", f"{name} x (m)", f"{name} z (m)",
              "foot x (m)", "foot z (m)"), data)


def _fig_grf(r: JumpResult) -> FigureArtifact:
    tr = r.trajectory
    weight = np.nan if r.weight is None else r.weight
    fig = _figure(6.8, 3.6)
    ax = fig.subplots()
    ax.plot(tr.t, tr.ground_force[:, 1], color=style.COLORS["ground_reaction"], lw=1.6,
            label="vertical")
    ax.plot(tr.t, tr.ground_force[:, 0], color=style.COLORS["ground_reaction"], lw=1.0,
            ls="--", label="horizontal")
    if np.isfinite(weight):
        ax.axhline(weight, color=style.COLORS["limit"], lw=0.8, ls="-.",
                   label=f"body weight {weight:.3g} N")
    peak = ("the leg never left the ground" if not r.left_ground else
            f"peak {r.landing['peak_force']:.3g} N, {r.landing['peak_force_bw']:.2f} body weights")
    ax.set(xlabel="time t (s)", ylabel="ground reaction on the foot (N)",
           title=f"Ground reaction, {r.controller} controller: {peak}")
    _legend_below(fig, ax, 3)
    _events(ax, r)
    return FigureArtifact(
        "sim_ground_reaction", "Ground reaction force",
        "Force of the floor on the foot (MuJoCo's contact force, world frame) over the "
        "whole jump.",
        fig, ("t (s)", "grf x (N)", "grf z (N)"),
        np.column_stack([tr.t, tr.ground_force]))


def sim_figures(r: JumpResult) -> list[FigureArtifact]:
    """The figures of a simulated jump: joint angles, centroid path, ground reaction.

    Parameters
    ----------
    r : JumpResult

    Returns
    -------
    list of FigureArtifact
        ``sim_joint_angles``, ``sim_centroid_path``, ``sim_ground_reaction``.
    """
    style.apply()
    return [_fig_joint_angles(r), _fig_centroid(r), _fig_grf(r)]


# --------------------------------------------------------------------------- the leg drawn


class _LegArtist:
    """The leg, its muscles and the ground reaction at one row of the trajectory."""

    def __init__(self, ax, r: JumpResult):  # noqa: ANN001
        tr = r.trajectory
        self.tr = tr
        self.fmax = max(float(np.max(tr.tension)) if tr.tension.size else 0.0, 1e-9)
        weight = r.weight if r.weight is not None else float(np.max(np.hypot(
            tr.ground_force[:, 0], tr.ground_force[:, 1]), initial=0.0))
        self.scale = 0.15 / max(weight, 1e-9)                  # 1 body weight = 15 cm
        ax.axhline(0.0, color=style.COLORS["limit"], lw=1.5)
        (self.leg,) = ax.plot([], [], color=style.COLORS["leg"], lw=3, solid_capstyle="round")
        (self.joints,) = ax.plot([], [], "o", color=style.COLORS["leg"], ms=4)
        self.muscles = [ax.plot([], [], color=style.COLORS["muscle"], lw=1.5)[0]
                        for _ in tr.names]
        self.grf = ax.annotate("", xy=(0, 0), xytext=(0, 0),
                               arrowprops={"arrowstyle": "->", "lw": 1.8,
                                           "color": style.COLORS["ground_reaction"]})
        self.label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=8, va="top")

    def draw(self, k: int, offset: float = 0.0) -> None:
        tr = self.tr
        p = tr.points[k] + (offset, 0.0)
        self.leg.set_data(p[:, 0], p[:, 1])
        self.joints.set_data(p[:3, 0], p[:3, 1])
        for i, line in enumerate(self.muscles):
            ends = tr.muscle_points[k, i] + (offset, 0.0)
            line.set_data(ends[:, 0], ends[:, 1])
            line.set_alpha(0.25 + 0.75 * float(tr.tension[k, i]) / self.fmax)
        f = tr.ground_force[k]
        foot = p[3]
        self.grf.xy = tuple(foot + self.scale * f)
        self.grf.set_position(tuple(foot))
        self.grf.set_visible(bool(np.hypot(*f) > 0.0))


def _extent(r: JumpResult) -> tuple[float, float, float]:
    pts = r.trajectory.points
    return (float(np.min(pts[..., 0])) - 0.1, float(np.max(pts[..., 0])) + 0.1,
            float(np.max(pts[..., 1])) + 0.1)


def filmstrip_png(r: JumpResult) -> bytes:
    """A filmstrip of the jump: the leg with its muscles and the ground reaction.

    Frames at :data:`FILMSTRIP_FRAMES` evenly spaced times, side by side.
    Muscles are drawn darker the higher their tension; the arrow is the ground
    reaction (one body weight = 15 cm).

    Parameters
    ----------
    r : JumpResult

    Returns
    -------
    bytes
        PNG.
    """
    style.apply()
    tr = r.trajectory
    idx = np.unique(np.linspace(0, tr.t.size - 1, FILMSTRIP_FRAMES).round().astype(int))
    x0, x1, top = _extent(r)
    fig = _figure(1.7 * idx.size, 2.6)
    axes = np.atleast_1d(fig.subplots(1, idx.size, sharey=True))
    for ax, k in zip(axes, idx, strict=True):
        art = _LegArtist(ax, r)
        art.draw(int(k))
        phase = ("take-off", "flight", "landing", "back to the start")[int(tr.phase[k])]
        ax.set_title(f"t = {tr.t[k]:.3f} s\n{phase}", fontsize=8)
        ax.set(xlim=(x0, x1), ylim=(-0.05, top), aspect="equal", xticks=[])
    axes[0].set_ylabel("height (m)")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def animation_gif(r: JumpResult) -> bytes:
    """The jump as an animated GIF (Pillow), slowed :data:`_SLOW` times.

    Parameters
    ----------
    r : JumpResult

    Returns
    -------
    bytes
        GIF.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    style.apply()
    tr = r.trajectory
    n = int(min(_MAX_GIF_FRAMES, max(2, round((tr.t[-1] - tr.t[0]) * _SLOW * GIF_FPS))))
    idx = np.unique(np.linspace(0, tr.t.size - 1, n).round().astype(int))
    x0, x1, top = _extent(r)
    fig = _figure(4.0, 3.2)
    fig.set_dpi(80)
    canvas = FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.set(xlim=(x0, x1), ylim=(-0.05, top), aspect="equal", xlabel="x (m)",
           ylabel="height (m)", title=f"{r.controller} controller")
    art = _LegArtist(ax, r)
    moving = [art.leg, art.joints, *art.muscles, art.grf, art.label]
    for a in moving:
        a.set_animated(True)
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    canvas.draw()                                  # the still parts, once
    background = canvas.copy_from_bbox(fig.bbox)
    frames: list = []
    palette = None
    for k in idx:
        art.draw(int(k))
        phase = ("take-off", "flight", "landing", "back to the start")[int(tr.phase[k])]
        art.label.set_text(f"t = {tr.t[k]:.3f} s  {phase}")
        canvas.restore_region(background)
        for a in moving:
            ax.draw_artist(a)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        if palette is None:  # one palette for the whole film (the first frame's)
            palette = rgb.quantize(colors=64)
        frames.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:],
                   duration=int(round(1000 / GIF_FPS)), loop=0)
    return buf.getvalue()
