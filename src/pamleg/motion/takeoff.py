"""Jump take-off: the centroid trajectory of Eq. (1) and its joint angles.

Section 2 of the paper.  Per axis, Eq. (1) is a quintic whose six
coefficients are fixed by position, velocity and acceleration at both ends of
the take-off phase, plus a shaping term ``u (t - t_s)^lambda_a (t - t_f)^lambda_b``
that, with ``lambda >= 3``, vanishes with its first two derivatives at both
ends (ERRATA 1): ``t_s = 0`` and ``t_f = T`` are the start and end of the
take-off, not of the flight phase.  The centroid is the point ``[takeoff]
centroid`` names, seen from the foot: the hip (``"hip"``, the body lumped there,
ERRATA 2) or the whole body's centre of mass (``"com"``,
:mod:`pamleg.geometry.mass_kinematics`); either is the centroid of a chain
(:func:`~pamleg.geometry.mass_kinematics.centroid_segments`) whose closed-form
inverse kinematics gives the posture.  Velocity and acceleration are computed
analytically, and so are the joint rates and accelerations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.chou_eq2 import state_names
from ..errors import LegError, PamlegError
from ..geometry.kinematics import foot_position, inverse_kinematics, knee_branch, singular
from ..geometry.mass_kinematics import centroid_segments, joint_motion
from ..model.leg import Leg, Takeoff
from ..stiffness.paper_joint import evaluate_joint

__all__ = [
    "LimitViolation",
    "StiffnessRange",
    "TakeoffError",
    "TakeoffPlan",
    "plan_takeoff",
    "quintic_coefficients",
    "shaping_coefficients",
    "stiffness_range",
    "trajectories",
    "trajectory",
]


class TakeoffError(PamlegError):
    """A take-off that the leg cannot perform (reach, motion space, limits)."""


def quintic_coefficients(p0: ArrayLike, v0: ArrayLike, a0: ArrayLike, p1: ArrayLike,
                         v1: ArrayLike, a1: ArrayLike, T: ArrayLike) -> NDArray:
    """Coefficients ``m_0 .. m_5`` of the quintic of Eq. (1) from its boundary conditions.

    Parameters
    ----------
    p0, v0, a0 : array_like, m, m/s, m/s^2
        Position, velocity and acceleration at ``t = 0``.
    p1, v1, a1 : array_like, m, m/s, m/s^2
        The same at ``t = T``.
    T : float or array_like, s
        Duration, positive; an array broadcasts against the boundary values
        (one duration per row of several take-offs).

    Returns
    -------
    ndarray, shape ``broadcast(...).shape + (6,)``
        ``m_i`` in SI units (m/s^i), lowest order first.
    """
    T = np.asarray(T, float)
    p0, v0, a0, p1, v1, a1, _ = np.broadcast_arrays(*(np.asarray(v, float) for v in
                                                      (p0, v0, a0, p1, v1, a1)), T)
    # The three free coefficients m3..m5 solve the end conditions exactly.
    A = np.stack([np.stack([T**3, T**4, T**5], -1), np.stack([3 * T**2, 4 * T**3, 5 * T**4], -1),
                  np.stack([6 * T, 12 * T**2, 20 * T**3], -1)], -2)
    rhs = np.stack([p1 - p0 - v0 * T - 0.5 * a0 * T**2, v1 - v0 - a0 * T, a1 - a0], axis=-1)
    m345 = np.linalg.solve(A, rhs[..., None])[..., 0]
    return np.concatenate([np.stack([p0, v0, 0.5 * a0], -1), m345], axis=-1)


def shaping_coefficients(u: float, lam_s: int, lam_f: int, T: float) -> NDArray:
    """Polynomial coefficients of the shaping term ``u (t - t_s)^lam_s (t - t_f)^lam_f`` of Eq. (1).

    With ``t_s = 0``, ``t_f = T`` (ERRATA 1) and whole exponents the term is the
    polynomial ``u t^lam_s sum_j C(lam_f, j) t^j (-T)^(lam_f - j)``; with
    exponents >= 3 it vanishes with its first two derivatives at both ends.

    Parameters
    ----------
    u : float
        Amplitude, m/s^(lam_s + lam_f).
    lam_s, lam_f : int
        Exponents, whole numbers >= 3.
    T : float, s
        Duration of the take-off.

    Returns
    -------
    ndarray, shape ``(lam_s + lam_f + 1,)``
        Coefficients, lowest order first (SI units).
    """
    p, q = int(lam_s), int(lam_f)
    coef = np.zeros(p + q + 1)
    j = np.arange(q + 1)
    coef[p:] = u * np.array([math.comb(q, k) for k in j], float) * (-T) ** (q - j)
    return coef


def trajectory(spec: Takeoff, gravity: float, t: ArrayLike | None = None
               ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Centroid position, velocity and acceleration of Eq. (1).

    Parameters
    ----------
    spec : Takeoff
    gravity : float, m/s^2
        Used for the default lift-off acceleration and the ballistic velocity.
    t : array_like, s, optional
        Times; default ``spec.samples`` points from 0 to ``spec.duration``.

    Returns
    -------
    t : ndarray, s, shape ``(n,)``
    position, velocity, acceleration : ndarray, shape ``(n, 2)``
        m, m/s, m/s^2 in the foot frame.
    """
    t, pos, vel, acc = trajectories([spec], gravity, t)
    return t[0], pos[0], vel[0], acc[0]


def trajectories(specs: Sequence[Takeoff], gravity: float, t: ArrayLike | None = None
                 ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """:func:`trajectory` of several take-offs at once (Eq. 1, each its own numbers).

    Parameters
    ----------
    specs : sequence of Takeoff
        At least one; the same ``samples`` where `t` is not given.
    gravity : float, m/s^2
    t : array_like, s, optional
        Times shared by every take-off; default each one's ``samples`` points
        from 0 to its ``duration``.

    Returns
    -------
    t : ndarray, s, shape ``(C, n)``
    position, velocity, acceleration : ndarray, shape ``(C, n, 2)``
        m, m/s, m/s^2 in the foot frame, take-off ``c`` in row ``c``.

    Raises
    ------
    ValueError
        If there is no take-off, or their sample counts differ without `t`.
    """
    if not specs or (t is None and len({s.samples for s in specs}) > 1):
        raise ValueError("at least one take-off, all with the same samples")
    T = np.array([s.duration for s in specs], float)
    t = (np.linspace(0.0, T, specs[0].samples, axis=-1) if t is None
         else np.broadcast_to(np.asarray(t, dtype=float), (T.size, np.size(t))))
    ends = np.array([(s.start, (0.0, 0.0), s.start_acceleration, s.liftoff,
                      s.liftoff_velocity(gravity), s.liftoff_acceleration(gravity))
                     for s in specs], float)                            # (C, 6, 2)
    quintic = quintic_coefficients(*np.moveaxis(ends, 1, 0), T[:, None])  # (C, 2, 6)
    shaping = [[shaping_coefficients(u, la, lb, s.duration) if u != 0.0 else np.zeros(1)
                for u, la, lb in ((s.u1, *s.lambdas[:2]), (s.u2, *s.lambdas[2:]))]
               for s in specs]
    size = max(6, *(c.size for row in shaping for c in row))
    coef = np.zeros((size, len(specs), 2))  # lowest order first; zeros above a degree
    coef[:6] = np.moveaxis(quintic, -1, 0)
    for c, row in enumerate(shaping):
        for axis, term in enumerate(row):
            coef[:term.size, c, axis] += term  # Eq. (1): the quintic plus the shaping term
    P = np.polynomial.polynomial
    x = t[:, None, :]                                                   # (C, 1, n)

    def at(c: NDArray) -> NDArray:
        """Horner's rule in place, the operations of ``P.polyval(x, c, tensor=False)``."""
        out = np.empty((x.shape[0], 2, x.shape[2]))
        out[...] = c[-1][..., None]
        for k in range(c.shape[0] - 2, -1, -1):
            np.multiply(out, x, out=out)
            np.add(out, c[k][..., None], out=out)
        return np.moveaxis(out, 1, 2)                                   # (C, n, 2)

    return (np.array(t), at(coef), at(P.polyder(coef, axis=0)),
            at(P.polyder(coef, 2, axis=0)))


@dataclass(frozen=True)
class LimitViolation:
    """A take-off sample outside a joint limit.

    Attributes
    ----------
    joint : str
    t : float, s
    angle : float, rad
    limits : tuple of float, rad
    """

    joint: str
    t: float
    angle: float
    limits: tuple[float, float]

    def __str__(self) -> str:
        lo, hi = (math.degrees(v) for v in self.limits)
        return (f"{self.joint} angle {math.degrees(self.angle):.2f} deg at t = {self.t:.4g} s "
                f"is outside its limits [{lo:g}, {hi:g}] deg (the centroid leaves the motion "
                "space)")


@dataclass(frozen=True)
class TakeoffPlan:
    """A planned take-off: Eq. (1) and its inverse kinematics.

    Attributes
    ----------
    t : ndarray, s, ``(n,)``
    centroid, velocity, acceleration : ndarray, ``(n, 2)``
        The planned point (:attr:`centroid_kind`: the hip or the whole-body
        centre of mass), m, m/s, m/s^2, foot frame.
    knee, hip : ndarray, rad, ``(n,)``
    qd, qdd : ndarray, ``(n, 2)``
        (knee, hip) rates (rad/s) and accelerations (rad/s^2) of the motion,
        the foot still (:func:`pamleg.geometry.mass_kinematics.joint_motion`).
    violations : tuple of LimitViolation
        Empty unless the plan was made with ``allow_violations=True``.
    leg : Leg
    """

    t: NDArray
    centroid: NDArray
    velocity: NDArray
    acceleration: NDArray
    knee: NDArray
    hip: NDArray
    qd: NDArray
    qdd: NDArray
    violations: tuple[LimitViolation, ...]
    leg: Leg

    @property
    def centroid_kind(self) -> str:
        """The point Eq. (1) plans: ``'hip'`` or ``'com'`` (``[takeoff] centroid``)."""
        return self.leg.takeoff.centroid

    @property
    def q(self) -> NDArray:
        """The posture, rad, ``(n, 2)`` (knee, hip)."""
        return np.stack([self.knee, self.hip], -1)

    @property
    def hip_position(self) -> NDArray:
        """The hip seen from the foot (minus Eq. 10), m, ``(n, 2)``; the centroid for ``'hip'``."""
        return -foot_position(self.leg.segments, self.knee, self.hip)

    @property
    def within_limits(self) -> NDArray[np.bool_]:
        """True at samples whose joint angles are inside the limits."""
        (k0, k1), (h0, h1) = self.leg.limits.knee, self.leg.limits.hip
        return (self.knee >= k0) & (self.knee <= k1) & (self.hip >= h0) & (self.hip <= h1)

    def to_dict(self) -> dict[str, Any]:
        """The ``pamleg takeoff --json`` object (SI, radians).

        Returns
        -------
        dict
            Keys ``t``, ``centroid``, ``velocity``, ``acceleration`` (each with
            ``x``, ``y``), ``knee``, ``hip``.
        """
        return {
            "t": self.t,
            "centroid": {"x": self.centroid[:, 0], "y": self.centroid[:, 1]},
            "velocity": {"x": self.velocity[:, 0], "y": self.velocity[:, 1]},
            "acceleration": {"x": self.acceleration[:, 0], "y": self.acceleration[:, 1]},
            "knee": self.knee,
            "hip": self.hip,
        }

    def resampled(self, t: ArrayLike) -> TakeoffPlan:
        """The same take-off at the times `t`: Eq. (1) and its inverse kinematics there.

        The start and lift-off postures were checked when the plan was made
        and are not checked again; the path at `t` is checked as
        :func:`plan_takeoff` checks it (reach, joint limits).

        Parameters
        ----------
        t : array_like, s, ``(n,)``
            Sample times (e.g. a simulation's steps).

        Returns
        -------
        TakeoffPlan

        Raises
        ------
        TakeoffError
            If the path at `t` leaves the leg's reach or a sample breaks a
            joint limit.
        """
        return _checked_path(self.leg, t, allow_violations=False)


def _posture(leg: Leg, point: NDArray, key: str) -> tuple[float, float]:
    ik = inverse_kinematics(centroid_segments(leg), point, knee_branch(leg))
    if not ik.reachable:
        raise TakeoffError(f"{leg.source}: [takeoff] {key}: the centroid ({point[0]:.4g}, "
                           f"{point[1]:.4g}) m is beyond the leg's reach")
    for name, angle, (lo, hi) in (("knee", ik.knee, leg.limits.knee),
                                  ("hip", ik.hip, leg.limits.hip)):
        if not lo <= angle <= hi:
            raise TakeoffError(
                f"{leg.source}: [takeoff] {key}: the centroid ({point[0]:.4g}, {point[1]:.4g}) m "
                f"is outside the motion space: {name} would be {math.degrees(angle):.2f} deg, "
                f"limits [{math.degrees(lo):g}, {math.degrees(hi):g}] deg")
    return float(ik.knee), float(ik.hip)


def plan_takeoff(leg: Leg, *, allow_violations: bool = False, t: ArrayLike | None = None
                 ) -> TakeoffPlan:
    """Plan the take-off of ``leg.takeoff``: Eq. (1) then inverse kinematics.

    Parameters
    ----------
    leg : Leg
        Must have a ``[takeoff]`` table.
    allow_violations : bool
        Return a plan whose samples break the joint limits (listed in
        ``.violations``) instead of raising.
    t : array_like, s, optional
        Sample times (default: ``samples`` evenly spaced, both ends included).

    Returns
    -------
    TakeoffPlan

    Raises
    ------
    TakeoffError
        If the start or lift-off point is out of reach or outside the motion
        space, if the path leaves the leg's reach, or (unless
        `allow_violations`) if a sample breaks a joint limit.
    """
    spec: Takeoff = leg.require("takeoff")
    _posture(leg, np.asarray(spec.start, float), "start")
    _posture(leg, np.asarray(spec.liftoff, float), "liftoff")
    return _checked_path(leg, t, allow_violations=allow_violations)


def _checked_path(leg: Leg, t: ArrayLike | None, *, allow_violations: bool) -> TakeoffPlan:
    """Eq. (1) at `t` and its inverse kinematics, the path checked (reach, limits)."""
    t, pos, vel, acc = trajectory(leg.takeoff, leg.gravity, t)
    seg = centroid_segments(leg)
    ik = inverse_kinematics(seg, pos, knee_branch(leg))
    if not np.all(ik.reachable):
        i = int(np.argmin(ik.reachable))
        raise TakeoffError(f"{leg.source}: [takeoff]: the centroid path leaves the leg's reach "
                           f"at t = {t[i]:.4g} s ({pos[i, 0]:.4g}, {pos[i, 1]:.4g}) m")
    violations = []
    for name, angle, lim in (("knee", ik.knee, leg.limits.knee), ("hip", ik.hip, leg.limits.hip)):
        bad = np.flatnonzero((angle < lim[0]) | (angle > lim[1]))
        if bad.size:
            i = bad[np.argmax(np.maximum(lim[0] - angle[bad], angle[bad] - lim[1]))]
            violations.append(LimitViolation(name, float(t[i]), float(angle[i]), lim))
    if violations and not allow_violations:
        raise TakeoffError(f"{leg.source}: [takeoff]: {violations[0]}")
    qd, qdd = np.full(pos.shape, np.nan), np.full(pos.shape, np.nan)
    ok = ~singular(seg, ik.knee)  # a straight knee has no joint rates (NaN there)
    if np.any(ok):
        qd[ok], qdd[ok] = joint_motion(seg, ik.knee[ok], ik.hip[ok], vel[ok], acc[ok])
    return TakeoffPlan(t=t, centroid=pos, velocity=vel, acceleration=acc, knee=ik.knee,
                       hip=ik.hip, qd=qd, qdd=qdd, violations=tuple(violations), leg=leg)


@dataclass(frozen=True)
class StiffnessRange:
    """Joint stiffness reached over a take-off and a pressure range (Fig. 6).

    Attributes
    ----------
    pressure : ndarray, Pa, ``(m,)``
        Pressure grid, from 0 to ``p_max``.
    knee, hip : dict
        For each joint: ``'exact'`` and ``'paper'`` ``(n, m)`` stiffness
        arrays (N m/rad) over take-off samples x pressures, and ``'state'``.
    plan : TakeoffPlan
    """

    pressure: NDArray
    knee: dict[str, NDArray]
    hip: dict[str, NDArray]
    plan: TakeoffPlan

    def bounds(self, joint: str, form: str) -> tuple[float, float]:
        """``(min, max)`` of `joint`'s stiffness over take-off and pressures.

        Only points whose muscle state is ``ok`` count.

        Parameters
        ----------
        joint : {'knee', 'hip'}
        form : {'exact', 'paper'}
            Exact stiffness (ERRATA 4) or the paper's constant-arm form.

        Returns
        -------
        tuple of float, N m/rad
        """
        K = np.where(getattr(self, joint)["state"] == 0, getattr(self, joint)[form], np.nan)
        return float(np.nanmin(K)), float(np.nanmax(K))

    def where(self, joint: str, form: str) -> list[dict[str, float]]:
        """Where each bound of :meth:`bounds` occurs.

        Parameters
        ----------
        joint : {'knee', 'hip'}
        form : {'exact', 'paper'}

        Returns
        -------
        list of dict
            For the minimum then the maximum: ``t`` (s), ``knee``, ``hip``
            (rad), ``pressure`` (Pa) and ``stiffness`` (N m/rad).
        """
        K = np.where(getattr(self, joint)["state"] == 0, getattr(self, joint)[form], np.nan)
        out = []
        for idx in (np.nanargmin(K), np.nanargmax(K)):
            i, j = np.unravel_index(idx, K.shape)
            out.append({"t": float(self.plan.t[i]), "knee": float(self.plan.knee[i]),
                        "hip": float(self.plan.hip[i]), "pressure": float(self.pressure[j]),
                        "stiffness": float(K[i, j])})
        return out

    def not_ok(self, joint: str) -> int:
        """Number of (sample, pressure) points where `joint`'s muscle is not ``ok``.

        Parameters
        ----------
        joint : {'knee', 'hip'}

        Returns
        -------
        int
        """
        return int(np.count_nonzero(getattr(self, joint)["state"] != 0))

    def to_dict(self) -> dict[str, Any]:
        """The ``pamleg stiffness-range --json`` object.

        Returns
        -------
        dict
            Per joint ``exact`` and ``paper`` ``[min, max]`` (N m/rad), where
            each bound occurs (``exact_at``, ``paper_at``) and the count of
            points with a muscle not ``ok``; ``pressure`` ``[min, max]`` (Pa).
        """
        out: dict[str, Any] = {}
        for joint in ("knee", "hip"):
            out[joint] = {form: list(self.bounds(joint, form)) for form in ("exact", "paper")}
            out[joint].update({f"{form}_at": self.where(joint, form)
                               for form in ("exact", "paper")})
            out[joint]["not_ok"] = self.not_ok(joint)
        out["pressure"] = [float(self.pressure[0]), float(self.pressure[-1])]
        return out


def _require_ok_somewhere(leg: Leg, joint: str, state: NDArray) -> None:
    """Refuse a take-off during which `joint`'s muscle is never ``ok`` (at 0 Pa: geometry).

    Every bound of the paper's studies is taken over the ``ok`` points; with
    none they would all be NaN.  The leg file passed its checks, so the muscle
    can pull somewhere inside the joint limits, only not along this take-off.
    """
    if np.any(state == 0):
        return
    names, counts = np.unique(state_names(state), return_counts=True)
    seen = ", ".join(f"{name} at {n}" for name, n in zip(names, counts, strict=True))
    raise LegError(leg.source, joint, "l0",
                   f"the {joint} PAM is never ok during the take-off ({seen} of "
                   f"{state.size} samples), so the paper's stiffness range is empty: change "
                   f"its geometry, rest length or PAM parameters, or the [takeoff]")


def stiffness_range(leg: Leg, plan: TakeoffPlan | None = None, n_pressures: int = 61
                    ) -> StiffnessRange:
    """Knee and hip stiffness over all take-off samples and pressures 0..p_max.

    Both forms are affine in pressure where the muscle is taut
    (:func:`pamleg.stiffness.paper_joint.stiffness_pressure_coefficients`), so the grid's end
    points carry the exact bounds; the grid serves the plot of Fig. 6.

    Parameters
    ----------
    leg : Leg
    plan : TakeoffPlan, optional
        Default: :func:`plan_takeoff` of `leg`.
    n_pressures : int
        Pressure grid size (>= 2).

    Returns
    -------
    StiffnessRange

    Raises
    ------
    LegError
        If the leg has ``[[muscle]]`` tables instead of the paper's layout, or
        if a joint's muscle is ``ok`` at no take-off sample.
    """
    leg.require_paper_layout("stiffness-range")
    plan = plan_takeoff(leg) if plan is None else plan
    p = np.linspace(0.0, leg.pam.p_max, max(int(n_pressures), 2))
    parts = {}
    for name, joint, angle in (("knee", leg.knee, plan.knee), ("hip", leg.hip, plan.hip)):
        r = evaluate_joint(joint, leg.pam, angle[:, None], p[None, :])
        _require_ok_somewhere(leg, name, r.state[:, 0])
        parts[name] = {"exact": r.stiffness, "paper": r.stiffness_paper, "state": r.state}
    return StiffnessRange(pressure=p, knee=parts["knee"], hip=parts["hip"], plan=plan)

