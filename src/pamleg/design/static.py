"""Static objectives of a design search: each candidate's take-off pressure plans, batched.

For every candidate of a :class:`pamleg.design.batch.LegBatch`,
:func:`static_metrics` gives the figures that
:func:`pamleg.planning.plan_takeoff_pressures` gives for that leg and a
constant requested foot stiffness ``K_F`` (Eq. 20, e.g. ``ellipse_from_axes(a,
b, theta_e).K_F``):

* the stiffness-only plan (``K_q = J^T K_F J``, ERRATA 6, plus the load term
  ``(dJ^T/dq) f`` with `loaded`, ERRATA 7): the fraction of samples realised
  exactly (``plan.feasible_fraction``), the mean relative foot-stiffness error
  (``plan.error.mean()``) and the peak pressure (``plan.pressures.max()``);
* the plan with torque (``with_torque=True``, the torque the take-off needs,
  the inverse dynamics of the candidate's masses): its ``feasible_fraction``;
* whether every muscle is ``ok`` at every sample (``plan.state == 0``);
* the range of each diagonal entry of ``K_q`` the muscles can give over the
  whole take-off: ``[max_i min_p K_jj, min_i max_p K_jj]`` over samples ``i``
  and pressures ``p`` in ``[0, p_max]^M``; for the affine law
  ``K_q(p) = K0 + sum_m p_m C_m`` the extremes per sample are
  ``K0_jj + sum_m min/max(0, p_max C_m,jj)``, over the muscles that are ``ok``
  there (the planner holds the others at 0 Pa, as the realisable set of
  :mod:`pamleg.studies.realisable` leaves them out).  A requested range
  ``[lo, hi]`` can be held over the whole take-off when it lies inside.

Two paths compute the same numbers: the compiled kernel
(:mod:`pamleg.design._plan_kernel`, numba: a candidate at a time, the bounded
least squares :func:`pamleg.core.bvls_kernel.solve_lanes`, the compiled twin of
:func:`pamleg.planning.bvls.bounded_lstsq`) and its NumPy twin, vectorised over
every sample of every candidate at once (:func:`pamleg.planning.bvls.bounded_lstsq`
on the stacked systems).  Both
build each sample's system ``A p = b`` to the bit as the per-leg planner
does (the same operations in the same order): with two one-joint muscles
about the same joint (the ``antagonistic`` leg) two columns of ``A`` are
parallel, the minimisers form a segment where the plan stops on the pair,
and which end the bounded least squares returns, hence the peak pressure,
is decided by the last bits of ``A``.  The
compiled path is used when numba is usable (``PAMLEG_NO_NUMBA`` unset) and
the batch has at most 8 muscles.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.chou_eq2 import chou_unit, geometric_state
from ..core.linalg2 import inv2
from ..geometry.kinematics import SINGULAR_TOL, geometric_stiffness, jacobian
from ..geometry.paths import MuscleGeometry, paths_from_geometry
from ..model import JOINTS
from ..model.leg import Segments
from ..planning.bvls import bounded_lstsq
from ..planning.pressures import EXACT_RTOL, system, torque_met
from ..stiffness import AffineTerms
from ..stiffness.ellipse import foot_stiffness_from_joint, joint_stiffness_from_foot
from . import _plan_kernel
from .batch import LegBatch

__all__ = ["StaticMetrics", "static_metrics"]


@dataclass(frozen=True)
class StaticMetrics:
    """Static objectives of ``C`` candidates (the take-off pressure plans' figures).

    Axes: candidates ``C``, joints (knee, hip) (labels :attr:`joints`), range
    ends (low, high).  A candidate with a singular take-off posture
    (:data:`pamleg.geometry.kinematics.SINGULAR_TOL`), which the per-leg planner
    refuses, has ``regular`` false and NaN figures (``muscles_ok`` false).

    Attributes
    ----------
    names : tuple of str
        Muscle names of the batch.
    realised_fraction : ndarray, ``(C,)``
        Fraction of take-off samples whose stiffness (and load term) is
        realised exactly (``PlanReason.OK``) by the stiffness-only plan.
    torque_fraction : ndarray, ``(C,)``
        The same for the plan with torque; NaN where torque was not asked
        for or the batch has no ground reaction.
    error_mean : ndarray, ``(C,)``
        Mean over the samples of the stiffness-only plan's relative
        Frobenius foot-stiffness error (Eq. 16).
    peak_pressure : ndarray, Pa, ``(C,)``
        Highest pressure of the stiffness-only plan.
    muscles_ok : ndarray of bool, ``(C,)``
        Every muscle ``ok`` at every take-off sample.
    reach : ndarray, N m/rad, ``(C, 2, 2)``
        ``reach[c, j] = [max over samples of the lowest K_q[j, j], min over
        samples of the highest]`` the muscles can give in ``[0, p_max]^M``;
        empty (low > high) where no single value is reachable throughout.
    regular : ndarray of bool, ``(C,)``
        Every take-off posture regular (``|sin knee| > 1e-6``).
    iterations : ndarray of int, ``(C,)``
        Bounded least-squares iterations summed over the candidate's samples
        and plans (a cost figure; 0 where every exact solve lies in the box).
    options : dict
        ``loaded``, ``torque``, ``torque_weight``, ``compiled``.
    """

    names: tuple[str, ...]
    realised_fraction: NDArray
    torque_fraction: NDArray
    error_mean: NDArray
    peak_pressure: NDArray
    muscles_ok: NDArray
    reach: NDArray
    regular: NDArray
    iterations: NDArray
    options: dict[str, Any] = field(default_factory=dict)

    #: Labels of the joint axis of :attr:`reach`.
    joints = JOINTS

    @property
    def size(self) -> int:
        """Number of candidates ``C``."""
        return int(self.realised_fraction.shape[0])

    @property
    def knee_reach(self) -> NDArray:
        """:attr:`reach` of the knee, N m/rad, ``(C, 2)`` (low, high)."""
        return self.reach[:, 0]

    @property
    def hip_reach(self) -> NDArray:
        """:attr:`reach` of the hip, N m/rad, ``(C, 2)`` (low, high)."""
        return self.reach[:, 1]

    def joint_reach(self, joint: str) -> NDArray:
        """:attr:`reach` of `joint` (``'knee'`` or ``'hip'``), N m/rad, ``(C, 2)``.

        Parameters
        ----------
        joint : str

        Returns
        -------
        ndarray
        """
        return self.reach[:, self.joints.index(joint)]


def _check(batch: LegBatch, K_F: ArrayLike, loaded: bool, torque_weight: float) -> NDArray:
    K_F = np.asarray(K_F, dtype=float)
    n = batch.t.shape[-1]
    if K_F.shape != (n, 2, 2):
        raise ValueError(f"K_F must have shape (n, 2, 2) = {(n, 2, 2)} (one per take-off "
                         f"sample), got {K_F.shape}")
    if not np.all(np.isfinite(K_F)):
        raise ValueError("K_F must be finite")
    if not (np.isfinite(torque_weight) and torque_weight > 0.0):
        raise ValueError(f"torque_weight must be positive and finite, got {torque_weight}")
    if loaded and batch.force is None:
        raise ValueError("loaded needs the batch's ground reaction (the legs' [body])")
    return K_F


def static_metrics(batch: LegBatch, K_F: ArrayLike, *, loaded: bool = False,
                   torque: bool = True, torque_weight: float = 1.0) -> StaticMetrics:
    """Every candidate's take-off plan figures, as the per-leg planner gives them.

    Parameters
    ----------
    batch : LegBatch
        The candidates, their take-off postures and (with ``[body]``) the
        ground reaction.
    K_F : array_like, N/m, ``(n, 2, 2)``
        The requested foot stiffness at each take-off sample (shared by the
        candidates), e.g. ``ellipse_from_axes(a, b, theta_e).K_F`` broadcast
        over the samples.
    loaded : bool
        Include the load term ``(dJ^T/dq) f`` (ERRATA 7) in the requested
        ``K_q``, as ``plan_takeoff_pressures(..., loaded=True)``.
    torque : bool
        Also plan with torque (``torque_fraction``); ignored (NaN) without a
        ground reaction.
    torque_weight : float, 1/m
        Weight of foot-force against foot-stiffness error in the plan with torque.

    Returns
    -------
    StaticMetrics

    Raises
    ------
    ValueError
        If `K_F` has the wrong shape or is not finite, `torque_weight` is not
        positive and finite, or `loaded` is asked for without a ground reaction.

    Examples
    --------
    >>> import numpy as np
    >>> from pamleg.design.batch import leg_batch_from_legs
    >>> from pamleg.stiffness.ellipse import ellipse_from_axes
    >>> from pamleg.model.leg import shipped_leg
    >>> from pamleg.motion.takeoff import plan_takeoff
    >>> leg = shipped_leg("biarticular")
    >>> batch = leg_batch_from_legs([leg], [plan_takeoff(leg)])
    >>> K_F = np.broadcast_to(ellipse_from_axes(0.15, 0.09, np.pi / 2).K_F, (201, 2, 2))
    >>> float(static_metrics(batch, K_F).realised_fraction[0])
    1.0
    """
    K_F = _check(batch, K_F, loaded, torque_weight)
    with_torque = bool(torque) and batch.force is not None and batch.torque_needed is not None
    force = np.zeros((batch.t.shape[-1], 2)) if batch.force is None else batch.force
    fast = _plan_kernel.static_plan(batch, K_F, force, loaded, with_torque, torque_weight)
    if fast is None:
        return _numpy_metrics(batch, K_F, loaded=loaded, torque=torque,
                              torque_weight=torque_weight)
    n = batch.t.shape[-1]
    regular = fast["regular"]
    nan = np.where(regular, 1.0, np.nan)
    return StaticMetrics(
        names=batch.names, realised_fraction=fast["n_exact"] / n * nan,
        torque_fraction=(fast["n_exact_torque"] / n * nan if with_torque
                         else np.full(batch.size, np.nan)),
        error_mean=fast["error_sum"] / n, peak_pressure=fast["peak"],
        muscles_ok=fast["all_ok"] & regular, reach=fast["reach"].reshape(-1, 2, 2),
        regular=regular, iterations=fast["iterations"],
        options={"loaded": bool(loaded), "torque": with_torque,
                 "torque_weight": float(torque_weight), "compiled": True})


def _affine(batch: LegBatch, knee: NDArray, hip: NDArray) -> tuple[AffineTerms, NDArray]:
    """Affine terms and muscle states of every candidate at its postures ``(C, n)``.

    The batched twin of :func:`pamleg.stiffness.affine_terms` for Chou's law
    (``F = p f(l)``, Eq. 2, so ``K0`` and ``tau0`` are the springs') and of the
    geometric muscle states of :func:`pamleg.core.chou_eq2.muscle_state` (ERRATA 4).
    """
    geometry = MuscleGeometry(batch.names, batch.body, batch.local[:, None],
                              batch.l2[:, None, None])  # per candidate: broadcast
    paths = paths_from_geometry(geometry, knee, hip)                  # (C, n, M, ...)
    l = paths.length
    l0, area = batch.l0[:, None], batch.area[:, None]                 # (C, 1, M)
    beta1, beta2 = batch.beta1[:, None], batch.beta2[:, None]
    f, df = chou_unit(l, l0, area, beta1, beta2)                      # Eq. (2) per Pa
    g, H = paths.moment_arm, paths.hessian
    C = df[..., None, None] * (g[..., :, None] * g[..., None, :]) + f[..., None, None] * H
    T = -f[..., None] * g
    K0 = np.zeros(knee.shape + (2, 2))
    K0[..., 0, 0] = batch.spring_k[:, None, 0]
    K0[..., 1, 1] = batch.spring_k[:, None, 1]
    tau0 = np.stack([-batch.spring_k[:, None, 0] * knee + batch.spring_rest_torque[:, None, 0],
                     -batch.spring_k[:, None, 1] * hip + batch.spring_rest_torque[:, None, 1]],
                    -1)
    state = geometric_state(l, l0, beta1, beta2, batch.max_contraction[:, None])
    p_max = np.broadcast_to(batch.p_max[:, None], l.shape)
    return AffineTerms(batch.names, K0, C, tau0, T, p_max, l), state


def _numpy_metrics(batch: LegBatch, K_F: ArrayLike, *, loaded: bool = False,
                   torque: bool = True, torque_weight: float = 1.0) -> StaticMetrics:
    """:func:`static_metrics` in NumPy: every sample of every candidate at once (the twin)."""
    K_F = _check(batch, K_F, loaded, torque_weight)
    with_torque = bool(torque) and batch.force is not None and batch.torque_needed is not None
    knee, hip = np.asarray(batch.knee, float), np.asarray(batch.hip, float)
    Cn, n = knee.shape
    regular = np.all(np.abs(np.sin(knee)) > SINGULAR_TOL, axis=-1)
    seg = Segments(batch.l1[:, None], batch.l2[:, None], batch.l3[:, None])
    J = jacobian(seg, knee, hip)                                      # Eq. (11), (C, n, 2, 2)
    J = np.where(regular[:, None, None, None], J, np.eye(2))  # refused below, kept finite
    Jinv = inv2(J)
    K_t = joint_stiffness_from_foot(J, K_F)                           # ERRATA 6
    G = None
    if loaded:
        G = geometric_stiffness(seg, knee, hip, batch.force)          # ERRATA 7
        K_t = K_t + G
        K_F_t = foot_stiffness_from_joint(J, K_t - G)
    else:
        K_F_t = np.broadcast_to(K_F, K_t.shape)
    norm_t = np.sqrt(np.sum(K_F_t * K_F_t, axis=(-1, -2)))
    terms, state = _affine(batch, knee, hip)
    held = state != 0
    upper = np.where(held, 0.0, terms.p_max)
    M = len(batch.names)

    def plan(tau_t: NDArray | None) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        A, b = system(terms, Jinv, K_t, tau_t, torque_weight)
        A = np.where(held[..., None, :], 0.0, A)
        sol = bounded_lstsq(A.reshape(Cn * n, -1, M), b.reshape(Cn * n, -1), 0.0,
                            upper.reshape(Cn * n, M))
        p = sol.x.reshape(Cn, n, M)
        K_real = terms.K0 + (p[..., None, None] * terms.C).sum(axis=-3)
        K_F_real = foot_stiffness_from_joint(J, K_real if G is None else K_real - G)
        err = np.sqrt(np.sum((K_F_real - K_F_t) ** 2, axis=(-1, -2)))
        exact = err <= EXACT_RTOL * norm_t
        if tau_t is not None:
            exact &= torque_met(tau_t, terms.tau0 + (p[..., None] * terms.T).sum(axis=-2))
        return p, err / np.maximum(norm_t, 1e-300), exact, sol.iterations.reshape(Cn, n)

    p, error, exact, its = plan(None)
    nan = np.where(regular, 1.0, np.nan)
    torque_fraction = np.full(Cn, np.nan)
    if with_torque:
        tau_t = batch.torque_needed       # the inverse dynamics of each candidate's masses
        _, _, exact_t, its_t = plan(tau_t)
        torque_fraction = np.mean(exact_t, axis=-1) * nan
        its = its + its_t
    # the diagonal of K_q over [0, p_max]^M of the muscles that are ok (Eq. ERRATA 23)
    gen = np.where(held, 0.0, terms.p_max)[..., None] * np.stack(
        [terms.C[..., 0, 0], terms.C[..., 1, 1]], -1)                  # (C, n, M, 2)
    K0 = np.stack([terms.K0[..., 0, 0], terms.K0[..., 1, 1]], -1)     # (C, n, 2)
    low = (K0 + np.minimum(gen, 0.0).sum(axis=-2)).max(axis=1)
    high = (K0 + np.maximum(gen, 0.0).sum(axis=-2)).min(axis=1)
    reach = np.stack([low, high], -1)
    reach[~regular] = np.nan
    return StaticMetrics(
        names=batch.names, realised_fraction=np.mean(exact, axis=-1) * nan,
        torque_fraction=torque_fraction, error_mean=np.mean(error, axis=-1) * nan,
        peak_pressure=p.max(axis=(-1, -2)) * nan,
        muscles_ok=np.all(~held, axis=(-1, -2)) & regular, reach=reach, regular=regular,
        iterations=its.sum(axis=-1),
        options={"loaded": bool(loaded), "torque": with_torque,
                 "torque_weight": float(torque_weight), "compiled": False})
