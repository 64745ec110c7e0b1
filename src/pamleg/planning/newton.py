"""Bounded Gauss-Newton for muscle pressures under a force law not affine in pressure.

For a law such as Sárosi's (a pressure threshold) or a measured map, the
stiffness and torque of a muscle set are not affine in the pressures, and
:func:`pamleg.planning.solve_pressures` solves ``r(p) = 0`` (the weighted rows
of :mod:`pamleg.planning.pressures`: foot-stiffness error, and with torque the
foot-force error) in the least-squares sense over the box
``lower <= p <= upper`` by a bounded Gauss-Newton iteration, vectorised over
samples:

1. *Start* at the centre of ``[threshold, p_max]`` for every usable muscle,
   where every ``ok`` muscle is taut; where that does not lead to the exact
   solution, again from ``p_max`` and a fixed grid of points
   (:func:`start_points`), keeping the best.
2. *Linearise* at ``p_k`` (:func:`pamleg.stiffness.linearised_terms`):
   ``r(p) ~ r(p_k) + A_k (p - p_k)``, with ``A_k = dr/dp`` from
   ``dF/dp`` and ``d2F/(dl dp)`` of each law.
3. *Solve* the bounded linear least squares ``min |A_k p - b_k|``,
   ``b_k = A_k p_k - r(p_k)``, on the box (:func:`pamleg.planning.bvls.bounded_lstsq`)
   for ``x``; the step is ``d = x - p_k`` (inside the box, which is convex).
4. *Step control*, a box trust region of radius ``Delta`` (initially the
   whole box), which is just more bounds for the same solve: the step is
   taken only if the *true* residual does not grow (so it never does); with
   ``rho`` the actual over the predicted decrease of ``|r|^2``, ``Delta``
   becomes ``|d|_inf / 4`` after a refused step or ``rho < 1/4``, and doubles
   after ``rho > 3/4`` with the step on its boundary (Moré's rules).  A plain
   line search along ``d`` was tried first: near a kink of a measured map's
   slope it zig-zagged between the bounds for all of :data:`MAX_ITER`.
5. *Stop* a sample when its true residual is below ``atol`` (the system is met
   to rounding), or its step or ``Delta`` is below :data:`STEP_RTOL` times
   the largest bound (a stationary point of the bounded problem, to that
   precision), or after :data:`MAX_ITER` iterations.

Below its pressure threshold a muscle gives no tension and ``dF/dp = 0``:
there it cannot move under Newton steps, and any pressure from 0 up to the
threshold gives the same (no) tension.  The caller therefore passes the
threshold as the lower bound (:func:`pressure_thresholds`), so the iteration
works on the part of the law that pulls; and where a muscle sits within
:data:`LIFT` of the span ``upper - lower`` above that bound, its column of
``A_k`` is taken at ``lower + LIFT (upper - lower)`` (a law whose slope
vanishes at the threshold, as a measured map's does, would otherwise pin it
there).  The residual is always the true one, so this changes the path of
the iteration, not what it converges to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .bvls import bounded_lstsq

__all__ = ["LIFT", "MAX_ITER", "RESTART_ITER", "STEP_RTOL", "GaussNewtonResult",
           "bounded_gauss_newton", "pressure_thresholds", "start_points"]

#: Most Gauss-Newton iterations per sample (from the first start; a restart has
#: :data:`RESTART_ITER`: from a good start the iteration converges in a few).
MAX_ITER = 40
RESTART_ITER = 15
#: A sample has converged when its accepted step moves no variable by more
#: than this fraction of its upper bound.
STEP_RTOL = 1e-12
#: Within this fraction of ``upper - lower`` above its lower bound a variable's
#: Jacobian column is taken at that height (see the module docstring).
LIFT = 1e-2


@dataclass(frozen=True)
class GaussNewtonResult:
    """The solution of :func:`bounded_gauss_newton`, per sample.

    Attributes
    ----------
    x : ndarray, ``(n, M)``
        The last accepted iterate, inside the bounds.
    residual : ndarray, ``(n,)``
        Norm of the true residual there.
    iterations : ndarray of int64, ``(n,)``
        Accepted iterations.
    converged : ndarray of bool, ``(n,)``
        Stopped by the residual or step tolerance (not by :data:`MAX_ITER`
        nor by a failed step control).
    A, b : ndarray, ``(n, m, M)``, ``(n, m)``
        The linearisation at `x` (``A x - b`` is the true residual).
    """

    x: NDArray
    residual: NDArray
    iterations: NDArray
    converged: NDArray
    A: NDArray
    b: NDArray


def bounded_gauss_newton(linearise: Callable[[NDArray, NDArray, NDArray], tuple[NDArray,
                                                                                NDArray]],
                         x0: NDArray, lower: NDArray, upper: NDArray, atol: NDArray,
                         max_iter: int = MAX_ITER) -> GaussNewtonResult:
    """Minimise ``|r(x)|`` over ``lower <= x <= upper`` by bounded Gauss-Newton steps.

    Parameters
    ----------
    linearise : callable
        ``linearise(x, x_jac, idx) -> (r, A)`` for the samples `idx` (int
        array): the true residual rows ``r (k, m)`` at ``x (k, M)`` and the
        Jacobian ``A (k, m, M)`` at ``x_jac`` (equal to `x` except where a
        variable is lifted off its lower bound, see the module docstring).
    x0 : ndarray, ``(n, M)``
        Start, inside the bounds.
    lower, upper : ndarray, ``(n, M)``
        Bounds, ``lower <= upper``.
    atol : ndarray, ``(n,)``
        A sample whose residual norm falls below this is done.
    max_iter : int
        Most iterations.

    Returns
    -------
    GaussNewtonResult
    """
    n, M = x0.shape
    x = np.clip(x0, lower, upper)
    span = upper - lower
    lift = lower + LIFT * span
    scale = np.max(np.maximum(np.abs(lower), np.abs(upper)), axis=-1)     # (n,)

    def lin(xs: NDArray, idx: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        r, A = linearise(xs, np.maximum(xs, lift[idx]), idx)
        return r, A, np.sqrt(np.einsum("...i,...i->...", r, r))

    r, A, res = lin(x, np.arange(n))
    iterations = np.zeros(n, np.int64)
    converged = res <= atol
    radius = np.max(span, axis=-1)                                         # the trust region
    todo = np.flatnonzero(~converged)
    for _ in range(max_iter):
        if todo.size == 0:
            break
        At, rt, xt, rad = A[todo], r[todo], x[todo], radius[todo]
        bt = np.einsum("...ij,...j->...i", At, xt) - rt
        lo = np.maximum(lower[todo], xt - rad[:, None])
        hi = np.minimum(upper[todo], xt + rad[:, None])
        d = bounded_lstsq(At, bt, lo, hi).x - xt
        step = np.max(np.abs(d), axis=-1)
        model = rt + np.einsum("...ij,...j->...i", At, d)
        predicted = res[todo] ** 2 - np.einsum("...i,...i->...", model, model)
        rs, As, ress = lin(np.clip(xt + d, lower[todo], upper[todo]), todo)
        actual = res[todo] ** 2 - ress ** 2
        ok = (actual >= 0.0) & (ress <= res[todo])        # the residual never grows
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = np.where(predicted > 0.0, actual / predicted, 0.0)
        good = todo[ok]
        x[good] = np.clip(xt[ok] + d[ok], lower[good], upper[good])
        r[good], A[good], res[good] = rs[ok], As[ok], ress[ok]
        iterations[good] += 1
        # the radius: shrink on a poor prediction, grow when a good step reached it
        shrink = ~ok | (rho < 0.25)
        grow = ok & (rho > 0.75) & (step >= 0.99 * rad)
        radius[todo] = np.where(shrink, 0.25 * step, np.where(grow, 2.0 * rad, rad))
        tiny = STEP_RTOL * scale[todo]
        done = (res[todo] <= atol[todo]) | (step <= tiny) | (radius[todo] <= tiny)
        converged[todo[done]] = True
        todo = todo[~done]
    # the linearisation at the solution (the caller's diagnosis uses it)
    b = np.einsum("...ij,...j->...i", A, x) - r
    return GaussNewtonResult(x, res, iterations, converged, A, b)


def pressure_thresholds(leg, length: NDArray, held: NDArray,  # noqa: ANN001 - Leg
                        iterations: int = 50) -> NDArray:
    """Lowest pressure at which each muscle pulls, Pa, ``(n, M)`` (bisection).

    Zero for a pressure-affine law and for held muscles; for a law with a
    threshold (Sárosi's, a measured map) the smallest pressure in
    ``[0, p_max]`` with tension, to ``p_max 2^-iterations`` (on the side that
    pulls).  Below it the muscle gives no tension, as at 0 Pa.

    Parameters
    ----------
    leg : Leg
    length : ndarray, m, ``(n, M)``
    held : ndarray of bool, ``(n, M)``
        Muscles not ``ok`` at the posture (threshold 0: they stay at 0 Pa).
    iterations : int
        Bisection steps.

    Returns
    -------
    ndarray, Pa, ``(n, M)``
    """
    from ..forcelaw import get_law

    muscles = leg.muscles
    out = np.zeros(length.shape)
    for name in dict.fromkeys(m.law for m in muscles):
        law = get_law(name)
        if law.pressure_affine:
            continue
        idx = [i for i, m in enumerate(muscles) if m.law == name]
        sub = [muscles[i] for i in idx]
        l = length[:, idx]
        p_max = np.array([m.p_max for m in sub])
        lo = np.zeros(l.shape)
        hi = np.broadcast_to(p_max, l.shape).copy()
        pulls0 = law.force(l, np.full(l.shape, 1e-300), sub) > 0.0
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            pulls = law.force(l, mid, sub) > 0.0
            hi, lo = np.where(pulls, mid, hi), np.where(pulls, lo, mid)
        out[:, idx] = np.where(pulls0 | held[:, idx], 0.0, hi)
    return out


def start_points(M: int) -> NDArray:
    """The starts of the iteration, as fractions of ``upper - lower`` per variable.

    First the centre of the box (for a measured map, whose ``dF/dl`` may
    flatten or fall again near ``p_max``, it led to the exact solution about
    twice as often as ``p_max`` did: 96 % against 54 % of random targets on the
    bi-articular leg), then ``p_max``, the points at 1/4 and 3/4 of every span,
    and the ``2^M`` corners of ``{0.2, 0.8}^M`` (for ``M <= 4``).  Each start
    after the first runs at most :data:`RESTART_ITER` iterations, and only
    where the earlier ones did not solve the sample.

    Parameters
    ----------
    M : int
        Number of variables.

    Returns
    -------
    ndarray, ``(S, M)``
    """
    out = [np.full(M, 0.5), np.ones(M), np.full(M, 0.25), np.full(M, 0.75)]
    if M <= 4:
        grid = np.array(np.meshgrid(*([[0.2, 0.8]] * M), indexing="ij")).reshape(M, -1).T
        out += list(grid)
    return np.array(out)
