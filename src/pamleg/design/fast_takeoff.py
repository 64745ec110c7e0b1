"""The take-off stage of the batched candidate check (:mod:`pamleg.design.fastlegs`).

What :func:`pamleg.motion.takeoff.plan_takeoff` checks and computes for one
leg, vectorised across the candidates of a design search:

* each candidate's ``[takeoff]`` table where the spec varies one of its keys
  (:data:`TAKEOFF_KEYS`), read by the leg reader's own
  :func:`pamleg.io.legfile.read_takeoff` (its line for a refused one);
* the start and lift-off postures within reach and the motion space, the
  centroid path of Eq. (1) (:func:`pamleg.motion.takeoff.trajectories`, every
  candidate's take-off at once) within reach, every sample within the joint
  limits (inverse kinematics of Eq. 10 over candidates x samples);
* the torque the take-off needs from muscles and springs (the inverse
  dynamics of the candidate's masses), as ``plan_takeoff_pressures`` plans it.

A refused candidate's reason is the line the take-off would give, with the
source ``<candidate N>``; ``tests/design/test_fast_takeoff.py`` checks the
verdicts, reasons and figures against the candidates read and planned one by one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import LegError
from ..geometry.kinematics import inverse_kinematics, knee_branch
from ..geometry.mass_kinematics import com_segments, joint_motion, mass_model_of, simulated_mass
from ..io.legfile import read_takeoff
from ..model.leg import Leg, Segments, Takeoff
from ..motion.inverse_dynamics import stance_torque
from ..motion.takeoff import LimitViolation, trajectories

__all__ = ["TAKEOFF_KEYS", "centroid_chain", "check_takeoff", "takeoff_tables",
           "torque_needed"]

#: The ``[takeoff]`` keys a spec may vary on the batched path (all but ``samples``,
#: which sets the sample axis every candidate shares, and the ``centroid`` string).
TAKEOFF_KEYS = ("duration", "start", "liftoff", "jump_height", "jump_distance",
                "liftoff_velocity", "start_acceleration", "liftoff_acceleration", "u1", "u2",
                "lambda1", "lambda2", "lambda3", "lambda4")


class _Segs:
    """Segment lengths as ``(C, 1)`` arrays: :func:`inverse_kinematics` broadcasts them."""

    def __init__(self, l1: NDArray, l2: NDArray, l3: NDArray):
        self.l1, self.l2, self.l3 = l1[:, None], l2[:, None], l3[:, None]


def centroid_chain(leg: Leg, seg: NDArray) -> Any:
    """The take-off centroid's chain of each candidate (segments ``(C, 3)``), as ``plan_takeoff``.

    The hip's is the leg's; the whole-body COM's is
    :func:`pamleg.geometry.mass_kinematics.com_segments` of the candidate's lengths.

    Parameters
    ----------
    leg : Leg
        The base leg (its ``[takeoff] centroid``, ``[body]`` and ``[mass]``).
    seg : ndarray, m, ``(C, 3)``
        Each candidate's ``l1, l2, l3``.

    Returns
    -------
    object
        ``l1``, ``l2``, ``l3`` as ``(C, 1)`` arrays, m (a chain
        :func:`pamleg.geometry.kinematics.inverse_kinematics` takes).
    """
    l1, l2, l3 = seg[:, 0], seg[:, 1], seg[:, 2]
    if leg.takeoff is not None and leg.takeoff.centroid == "com":
        cs = com_segments(mass_model_of(simulated_mass(leg), leg.require("body").mass,
                                        Segments(l1, l2, l3)))
        l1, l2, l3 = (np.broadcast_to(np.asarray(v, float), seg.shape[:1])
                      for v in (cs.l1, cs.l2, cs.l3))
    return _Segs(l1, l2, l3)


def takeoff_tables(cand: Any, table: dict[str, Any], varied: dict[tuple[str, Any], NDArray]
                   ) -> list[Takeoff | None]:
    """Each live candidate's ``[takeoff]`` table with its varied numbers, read as the reader does.

    Parameters
    ----------
    cand : the batched check's candidates
        ``sources``, ``alive`` and ``refuse`` (a refused table's line).
    table : dict
        The base leg document's ``[takeoff]`` table.
    varied : dict
        ``(key, component or None)`` -> each candidate's number, ``(C,)``.

    Returns
    -------
    list of Takeoff or None
        Per candidate; None where it is refused (here or before).
    """
    out: list[Takeoff | None] = [None] * len(cand.sources)
    vectors = {key for key, comp in varied if comp is not None}
    bad = np.zeros(len(cand.sources), bool)
    why: dict[int, str] = {}
    for c in np.flatnonzero(cand.alive):
        doc = dict(table)
        for key in vectors:
            doc[key] = list(doc[key])
        for (key, comp), values in varied.items():
            if comp is None:
                doc[key] = float(values[c])
            else:
                doc[key][comp] = float(values[c])
        try:
            out[c] = read_takeoff(cand.sources[c], doc)
        except LegError as exc:
            bad[c], why[int(c)] = True, str(exc)
    cand.refuse(bad, why.get)
    return out


def check_takeoff(cand: Any, leg: Leg, shared: bool, takeoffs: list[Takeoff | None] | None
                  ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """The take-off (plan_takeoff): start, lift-off, the path, the joint limits.

    With `shared` (no segment length and no take-off key varied) every candidate
    has the base leg's take-off: its inverse kinematics is solved once.

    Parameters
    ----------
    cand : the batched check's candidates
        ``seg`` ``(C, 3)``, ``sources``, ``alive``, ``refuse``.
    leg : Leg
        The base leg.
    shared : bool
    takeoffs : list of Takeoff or None, or None
        Each candidate's take-off (:func:`takeoff_tables`), or None: the base leg's.

    Returns
    -------
    t : ndarray, s, ``(R, T)``
        Sample times: one row (``R = 1``) for every candidate where no take-off
        key varies, else one per candidate (a refused one's are NaN).
    knee, hip : ndarray, rad, ``(C, T)``
        NaN where refused before.
    velocity, acceleration : ndarray, ``(R, T, 2)``
        The centroid's, m/s and m/s^2.
    """
    base = leg.require("takeoff")
    branch = knee_branch(leg)
    seg, src = cand.seg, cand.sources
    C = len(src)
    own = [tk if tk is not None else base for tk in takeoffs] if takeoffs is not None else None
    _end_postures(cand, leg, own)
    live = np.flatnonzero(cand.alive)
    if own is None:
        t, pos, vel, acc = trajectories([base], leg.gravity)
    else:  # each live candidate's own Eq. (1); the refused rows stay NaN
        t = np.full((C, base.samples), np.nan)
        pos, vel, acc = (np.full((C, base.samples, 2), np.nan) for _ in range(3))
        if live.size:
            t[live], pos[live], vel[live], acc[live] = trajectories(
                [own[c] for c in live], leg.gravity)
    knee = np.full((C, t.shape[1]), np.nan)
    hip = np.full((C, t.shape[1]), np.nan)
    reach = np.ones((C, t.shape[1]), bool)
    if live.size:
        rows = live[:1] if shared else live
        path = pos[0] if own is None else pos[rows]
        ik = inverse_kinematics(centroid_chain(leg, seg[rows]), path, branch)
        knee[live], hip[live], reach[live] = ik.knee, ik.hip, ik.reachable
    row = (lambda c: 0) if own is None else (lambda c: c)

    def path_message(c: int) -> str:
        i = int(np.argmin(reach[c]))
        x, y = pos[row(c), i]
        return (f"{src[c]}: [takeoff]: the centroid path leaves the leg's reach at t = "
                f"{t[row(c), i]:.4g} s ({x:.4g}, {y:.4g}) m")

    cand.refuse(~np.all(reach, axis=1), path_message)
    _check_limits(cand, leg, t, knee, hip)
    return t, knee, hip, vel, acc


def _end_postures(cand: Any, leg: Leg, own: list[Takeoff] | None) -> None:
    """The start and lift-off points within reach and the motion space (``plan_takeoff``)."""
    src = cand.sources
    chain = centroid_chain(leg, cand.seg)
    for key in ("start", "liftoff"):
        point = np.array([getattr(tk, key) for tk in own] if own is not None
                         else [getattr(leg.require("takeoff"), key)], float)[:, None]
        ik = inverse_kinematics(chain, point, knee_branch(leg))        # point (C or 1, 1, 2)
        knee, hip, reach = ik.knee[:, 0], ik.hip[:, 0], ik.reachable[:, 0]
        p = point[:, 0]

        def where(c: int, p: NDArray = p) -> str:
            x, y = p[c if p.shape[0] > 1 else 0]
            return f"the centroid ({x:.4g}, {y:.4g}) m"

        cand.refuse(~reach, lambda c, key=key, where=where: (
            f"{src[c]}: [takeoff] {key}: {where(c)} is beyond the leg's reach"))
        for name, angle, (lo, hi) in (("knee", knee, leg.limits.knee),
                                      ("hip", hip, leg.limits.hip)):
            cand.refuse(~((lo <= angle) & (angle <= hi)),
                        lambda c, key=key, where=where, name=name, angle=angle, lo=lo, hi=hi: (
                            f"{src[c]}: [takeoff] {key}: {where(c)} is outside the motion "
                            f"space: {name} would be {math.degrees(angle[c]):.2f} deg, limits "
                            f"[{math.degrees(lo):g}, {math.degrees(hi):g}] deg"))


def _check_limits(cand: Any, leg: Leg, t: NDArray, knee: NDArray, hip: NDArray) -> None:
    """Every take-off sample within the joint limits: the worst violation's line."""
    limits = (("knee", knee, leg.limits.knee), ("hip", hip, leg.limits.hip))
    outside = {name: (angle < lim[0]) | (angle > lim[1]) for name, angle, lim in limits}

    def limit_message(c: int) -> str:
        times = t[c if t.shape[0] > 1 else 0]
        for name, angle, lim in limits:
            bad = np.flatnonzero(outside[name][c])
            if bad.size:
                i = bad[np.argmax(np.maximum(lim[0] - angle[c, bad], angle[c, bad] - lim[1]))]
                v = LimitViolation(name, float(times[i]), float(angle[c, i]), lim)
                return f"{cand.sources[c]}: [takeoff]: {v}"
        raise AssertionError("unreachable")  # pragma: no cover

    cand.refuse(outside["knee"].any(axis=1) | outside["hip"].any(axis=1), limit_message)


def torque_needed(leg: Leg, seg: NDArray, knee: NDArray, hip: NDArray, vel: NDArray,
                  acc: NDArray) -> NDArray:
    """Each candidate's take-off torque from muscles and springs, ``(C, T, 2)``, N m.

    The joint motion of :func:`pamleg.geometry.mass_kinematics.joint_motion` on the
    candidate's centroid chain, then :func:`pamleg.motion.inverse_dynamics.stance_torque`
    of its masses, as ``plan_takeoff_pressures`` plans it for one leg.

    Parameters
    ----------
    leg : Leg
        The base leg (its masses, ``[body]``, gravity).
    seg : ndarray, m, ``(C, 3)``
    knee, hip : ndarray, rad, ``(C, T)``
    vel, acc : ndarray, ``(T, 2)`` or ``(C, T, 2)``
        The centroid's velocity (m/s) and acceleration (m/s^2).

    Returns
    -------
    ndarray, N m, ``(C, T, 2)``
        Zero at every sample of a candidate with a straight knee (refused later).
    """
    with np.errstate(invalid="ignore", divide="ignore"):  # a straight knee is refused later
        regular = np.abs(np.sin(knee)) > 0.0
        k = np.where(regular, knee, -1.0)
        qd, qdd = joint_motion(centroid_chain(leg, seg), k, hip, vel, acc)
    model = mass_model_of(simulated_mass(leg), leg.require("body").mass,
                          Segments(seg[:, 0, None], seg[:, 1, None], seg[:, 2, None]))
    tau = stance_torque(model, leg.gravity, np.stack([k, hip], -1), qd, qdd)
    return np.where(regular[..., None], tau, 0.0)  # a singular candidate: no torque rows
