"""The compiled bounded-variable least squares (numba), shared by every compiled planner.

One solver for ``min ||A x - b||`` subject to ``lo <= x <= hi``, one sample
at a time or many at once: the compiled twin of
:func:`pamleg.planning.bvls.bounded_lstsq` (NumPy, vectorised over samples),
the same algorithm step for step (its module documentation describes it):

* columns scaled to unit norm, the unit-column Gram matrix factored as
  ``LDL^T`` with the pivot tolerance :data:`PIVOT_TOL` (a dependent free
  column keeps its current value: the basic minimiser);
* the unconstrained solve: a Newton step from ``clip(0, lo, hi)`` and one
  refinement step with the same factors; a sample whose solution lies inside
  the box is done, with 0 iterations;
* else Stark and Parker's active-set iterations from the clipped solution,
  with their guard against a release decided by rounding, the interpolation
  step to the first bound met, and the release of the most violated
  multiplier beyond ``RTOL (||b|| + sum_j ||A_j|| |x_j|)``.

The design kernel (:mod:`pamleg.design._plan_kernel`) solves every sample of
a candidate at once with :func:`solve_lanes` (the unconstrained solve in
lanes, the sample loop innermost so that LLVM vectorises it; the iterations a
sample at a time); the bounded Gauss-Newton kernel
(:mod:`pamleg.planning._newton_kernel`) solves one trust-region step at a time
with :func:`solve_one`.  The arithmetic is that of ``bvls.py`` in the same
order, so the two agree to rounding; where the minimiser is not unique (two
parallel columns, as the antagonistic leg's one-joint pairs give) both return
the same basic minimiser on the same problems, which the design search
relies on to report the per-leg planner's peak pressure
(``tests/core/test_bvls_kernel.py`` checks both against each other and
against SciPy's ``lsq_linear(method="bvls")`` with the optimality conditions).

Scratch space is allocated once per kernel call and passed as two small named
tuples, :class:`Lanes` (per lane) and :class:`Sample` (one sample's system,
bounds, solution and work rows); :func:`new_lanes` and :func:`new_sample`
allocate them (in compiled code or in Python).  The functions are plain Python
(and run as such, slowly) until :func:`compile_kernels` replaces them by numba
dispatchers.

References
----------
.. [1] P. B. Stark and R. L. Parker, "Bounded-variable least-squares: an
   algorithm and applications", Computational Statistics 10 (1995) 129-141.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from . import jit as base

__all__ = ["MAX_M", "PIVOT_TOL", "RTOL", "Lanes", "Sample", "available", "compile_kernels",
           "new_lanes", "new_sample", "solve", "solve_lanes", "solve_one"]

#: ``pamleg.planning.bvls.PIVOT_TOL`` (the tests check that they are equal).
PIVOT_TOL = 1e-13
#: The relative tolerance of the multipliers and of ``exact``: ``bounded_lstsq``'s default.
RTOL = 1e-10
#: Most variables (columns of ``A``) a :class:`Sample` holds.
MAX_M = 8
#: Most rows of ``A`` a :class:`Sample` holds.
MAX_ROWS = 8

#: Per lane ``i`` (last axis): unit-column Gram matrix ``G`` and its factors ``L``,
#: ``E = L D`` ``(M, M, n)``; column norms ``s``, their inverses ``inv_s``, ``1/d``
#: ``inv``, work rows ``t``, ``y`` ``(M, n)``; the residual ``r`` ``(m, n)``.
Lanes = namedtuple("Lanes", ["G", "L", "E", "s", "inv_s", "inv", "t", "y", "r"])
#: One sample: ``A`` ``(MAX_ROWS, MAX_M)``, ``b`` ``(MAX_ROWS,)``, bounds ``lo``,
#: ``hi`` and solution ``x`` ``(MAX_M,)``, float work rows ``W`` (indices below)
#: and int work rows ``IW`` (state, blocked, fixed, the sample before's state).
Sample = namedtuple("Sample", ["A", "b", "lo", "hi", "x", "W", "IW"])

# Rows of Sample.W (vectors of MAX_M; the G, L, E matrices of MAX_M rows each) and
# of Sample.IW: one array each, indexed, so that no array view is made (and
# reference-counted) per sample.
_S, _INV_S, _INV, _T, _W, _Y, _Z, _STEP, _R = 0, 1, 2, 3, 4, 5, 6, 7, 8
_G, _L, _E = 9, 9 + MAX_M, 9 + 2 * MAX_M
_W_ROWS = 9 + 3 * MAX_M
_STATE, _BLOCKED, _FIXED, _PREV = 0, 1, 2, 3


def new_lanes(M, m, n):  # noqa: ANN001, ANN201
    """Lane scratch for `n` samples of `M` variables and `m` rows.

    Parameters
    ----------
    M, m, n : int
        Variables, rows, lanes.

    Returns
    -------
    Lanes
    """
    return Lanes(np.zeros((M, M, n)), np.zeros((M, M, n)), np.zeros((M, M, n)),
                 np.zeros((M, n)), np.zeros((M, n)), np.zeros((M, n)), np.zeros((M, n)),
                 np.zeros((M, n)), np.zeros((m, n)))


def new_sample():  # noqa: ANN201
    """Scratch of one sample (at most :data:`MAX_ROWS` rows and :data:`MAX_M` variables).

    Returns
    -------
    Sample
    """
    return Sample(np.zeros((MAX_ROWS, MAX_M)), np.zeros(MAX_ROWS), np.zeros(MAX_M),
                  np.zeros(MAX_M), np.zeros(MAX_M), np.zeros((_W_ROWS, MAX_M)),
                  np.zeros((4, MAX_M), np.int64))


# ------------------------------------------------------------ one sample


def _ldl(W, IW, nm, use_state):  # pragma: no cover - compiled
    """``LDL^T`` of the free block of the unit-column Gram matrix (``bvls._ldl``)."""
    for k in range(nm):
        for i in range(k, nm):
            acc = 0.0
            for j in range(k):
                acc += W[_L + i, j] * W[_E + k, j]
            W[_T, i] = W[_G + i, k] - acc if k else W[_G + i, k]
        tk = W[_T, k]
        ok = tk > PIVOT_TOL
        if use_state and IW[_STATE, k] != 0:
            ok = False
        ik = 1.0 / tk if ok else 0.0
        W[_INV, k] = ik
        for i in range(k + 1, nm):
            W[_L + i, k] = W[_T, i] * ik
            W[_E + i, k] = W[_T, i] if ok else 0.0


def _ldl_solve(W, nm):  # pragma: no cover - compiled
    """``L D L^T y = rhs`` in place on row ``_Y`` (``bvls._ldl_solve``)."""
    for k in range(1, nm):
        acc = 0.0
        for j in range(k):
            acc += W[_L + k, j] * W[_Y, j]
        W[_Y, k] -= acc
    for k in range(nm):
        W[_Y, k] *= W[_INV, k]
    for k in range(nm - 2, -1, -1):
        acc = 0.0
        for i in range(k + 1, nm):
            acc += W[_L + i, k] * W[_Y, i]
        W[_Y, k] -= acc


def _gradient(A, b, mr, nm, x, W, row):  # pragma: no cover - compiled
    """Row `row` of W: ``S^-1 A^T (b - A x)`` (``bvls._scaled_gradient``, ``_residual``)."""
    for i in range(mr):
        acc = 0.0
        for j in range(nm):
            acc += A[i, j] * x[j]
        W[_R, i] = b[i] - acc
    for j in range(nm):
        acc = 0.0
        for i in range(mr):
            acc += A[i, j] * W[_R, i]
        W[row, j] = acc * W[_INV_S, j]


def _newton_step(A, b, mr, nm, x, W, row):  # pragma: no cover - compiled
    """``x += S^-1 (L D L^T)^-1 S^-1 A^T (b - A x)`` with the factors in `W`."""
    _gradient(A, b, mr, nm, x, W, row)
    for j in range(nm):
        W[_Y, j] = W[row, j]
    _ldl_solve(W, nm)


def _bind_start(nm, lo, hi, x, IW, prev, warm):  # pragma: no cover - compiled
    """The active set of the clipped unconstrained solution (``bvls._active_set_block``),
    or with `warm` the active set `prev`, `x` at its bounds (a fixed variable bound low)."""
    for j in range(nm):
        fx = lo[j] == hi[j]
        IW[_FIXED, j] = fx
        if warm:
            IW[_STATE, j] = -1 if fx else prev[j]
        else:
            IW[_STATE, j] = 1 if x[j] > hi[j] else 0
            if x[j] < lo[j] or fx:
                IW[_STATE, j] = -1
        st = IW[_STATE, j]
        x[j] = lo[j] if warm and st == -1 else (hi[j] if warm and st == 1
                                                else min(max(x[j], lo[j]), hi[j]))
        IW[_BLOCKED, j] = 0


def _interpolate(nm, lo, hi, x, W, IW):  # pragma: no cover - compiled
    """Step from `x` to the first bound the step ``W[_STEP]`` meets, into ``W[_Z]``; bind it."""
    jmin, amin = 0, math.inf
    for j in range(nm):
        zj = W[_Z, j]
        if zj < lo[j]:
            a = (lo[j] - x[j]) / W[_STEP, j]
        elif zj > hi[j]:
            a = (hi[j] - x[j]) / W[_STEP, j]
        else:
            a = 1.0
        if a < amin:  # the first of equal minima, as argmin
            jmin, amin = j, a
    hit_low = W[_Z, jmin] < lo[jmin]
    for j in range(nm):
        W[_Z, j] = x[j] + amin * W[_STEP, j]
    IW[_STATE, jmin] = -1 if hit_low else 1
    W[_Z, jmin] = lo[jmin] if hit_low else hi[jmin]
    for j in range(nm):  # others that reach a bound to rounding
        zj = W[_Z, j]
        low, high = zj <= lo[j], zj >= hi[j]
        if high:
            IW[_STATE, j] = 1
            W[_Z, j] = hi[j]
        if low:
            IW[_STATE, j] = -1
            W[_Z, j] = lo[j]


def _most_violated(nm, bnorm, x, W, IW):  # pragma: no cover - compiled
    """The bound variable whose multiplier is wrong by most beyond the tolerance, or -1."""
    acc = 0.0
    for j in range(nm):
        acc += W[_S, j] * abs(x[j])
    tol = RTOL * (bnorm + acc)
    jb, vmax = 0, -math.inf
    for j in range(nm):
        sj = IW[_STATE, j]
        if sj == 0 or IW[_FIXED, j] or IW[_BLOCKED, j]:
            v = -math.inf
        else:
            v = W[_W, j] if sj == -1 else -W[_W, j]
        if v > vmax:  # the first of equal maxima, as argmax
            jb, vmax = j, v
    return jb if nm and vmax > tol else -1


def _active_set(A, b, mr, nm, lo, hi, max_iter, x, W, IW, prev, warm):  # pragma: no cover
    """The active-set iterations of ``bvls._active_set_block`` for one sample, in place.

    From the unconstrained solution `x` (with its Gram matrix and column norms
    in `W`), its violated bounds bound; or, with `warm` and where `prev` has a bound
    variable, from the active set `prev`.  Returns the number of iterations.
    """
    bnorm = 0.0
    bound = False
    for i in range(mr):
        bnorm += b[i] * b[i]
    for j in range(nm):
        bound = bound or (warm and prev[j] != 0)
    _bind_start(nm, lo, hi, x, IW, prev, bound)
    bnorm = math.sqrt(bnorm)
    released, side, it = -1, 0, 0
    live = max_iter > 0
    _gradient(A, b, mr, nm, x, W, _W)
    while live:
        _ldl(W, IW, nm, True)
        for j in range(nm):
            W[_Y, j] = W[_W, j]
        _ldl_solve(W, nm)
        infeasible = False
        for j in range(nm):
            st = W[_Y, j] * W[_INV_S, j]
            W[_STEP, j] = st
            W[_Z, j] = x[j] + st
        it += 1
        # Stark and Parker's guard: a just-released variable that does not move into
        # the box is bound again, not to be released until x moves
        wrong = released >= 0 and (W[_Z, released] - x[released]) * side >= 0.0
        for j in range(nm):
            if wrong:
                W[_Z, j] = x[j]
            else:
                IW[_BLOCKED, j] = 0
            if W[_Z, j] < lo[j] or W[_Z, j] > hi[j]:
                infeasible = True
        if wrong:
            IW[_STATE, released] = side
            IW[_BLOCKED, released] = 1
        if infeasible:  # the interpolation step to the first bound met
            _interpolate(nm, lo, hi, x, W, IW)
        for j in range(nm):
            x[j] = W[_Z, j]
        if infeasible or wrong:
            _gradient(A, b, mr, nm, x, W, _W)
        else:  # one refinement step with the same factors (w kept: the multipliers)
            _newton_step(A, b, mr, nm, x, W, _W)
            for j in range(nm):
                x[j] += W[_Y, j] * W[_INV_S, j]
        for j in range(nm):
            x[j] = min(max(x[j], lo[j]), hi[j])
        released = -1
        conv = False
        if not infeasible:  # the multipliers: release the most violated one, or stop
            released = _most_violated(nm, bnorm, x, W, IW)
            if released >= 0:
                side = IW[_STATE, released]
                IW[_STATE, released] = 0
            else:
                conv = True
        live = not (conv or it >= max_iter)
    return it


def _gram_one(A, mr, nm, W):  # pragma: no cover - compiled
    """Unit-column Gram matrix (lower triangle) and column norms of `A` into `W`."""
    for k in range(nm):
        for j in range(k, nm):
            acc = 0.0
            for r in range(mr):
                acc += A[r, j] * A[r, k]
            W[_G + j, k] = acc
    for k in range(nm):
        sq = math.sqrt(W[_G + k, k])
        W[_S, k] = sq
        W[_INV_S, k] = 1.0 / sq if sq > 0.0 else 1.0
    for k in range(nm):
        for j in range(k, nm):
            W[_G + j, k] *= W[_INV_S, j] * W[_INV_S, k]


def solve_one(one, mr, nm, max_iter):  # pragma: no cover - compiled
    """:func:`pamleg.planning.bvls.bounded_lstsq` of the one sample in `one`, in place.

    Parameters
    ----------
    one : Sample
        ``A[:mr, :nm]``, ``b[:mr]``, ``lo[:nm] <= hi[:nm]`` (finite); the
        solution into ``x[:nm]``.
    mr, nm : int
        Rows and variables, at most :data:`MAX_ROWS` and :data:`MAX_M`.
    max_iter : int
        Most active-set iterations (``10 nm + 10`` is ``bounded_lstsq``'s default).

    Returns
    -------
    int
        The active-set iterations (0 where the unconstrained solution lies in the box).
    """
    A, b, lo, hi, x, W, IW = one
    _gram_one(A, mr, nm, W)
    _ldl(W, IW, nm, False)
    for j in range(nm):
        x[j] = max(lo[j], min(0.0, hi[j]))  # clip(0, lower, upper)
    for _ in range(2):  # the Newton step and its refinement
        _newton_step(A, b, mr, nm, x, W, _W)
        for j in range(nm):
            x[j] += W[_Y, j] * W[_INV_S, j]
    for j in range(nm):
        if x[j] < lo[j] or x[j] > hi[j]:
            return _active_set(A, b, mr, nm, lo, hi, max_iter, x, W, IW, IW[_STATE], False)
    return 0


# ------------------------------------------------------------ lanes
#
# The unconstrained solve of many samples at once, samples along the last axis
# ("lanes"): the arithmetic of _gram_one, _ldl and _newton_step in the same order,
# one sample per lane, with the sample loop innermost so that LLVM vectorises it
# and the CPU overlaps the samples' dependency chains.


def _gram_lanes(Av, mr, nm, n, ln):  # pragma: no cover - compiled
    """Unit-column Gram matrices ``(nm, nm, n)`` (lower triangle) and column norms."""
    Gv, sv, isv = ln.G, ln.s, ln.inv_s
    for k in range(nm):
        for j in range(k, nm):
            for i in range(n):
                Gv[j, k, i] = 0.0
            for r in range(mr):
                for i in range(n):
                    Gv[j, k, i] += Av[r, j, i] * Av[r, k, i]
    for k in range(nm):
        for i in range(n):
            sq = math.sqrt(Gv[k, k, i])
            sv[k, i] = sq
            isv[k, i] = 1.0 / sq if sq > 0.0 else 1.0
    for k in range(nm):
        for j in range(k, nm):
            for i in range(n):
                Gv[j, k, i] *= isv[j, i] * isv[k, i]


def _ldl_lanes(nm, n, ln):  # pragma: no cover - compiled
    """:func:`_ldl` (no bound variables) in every lane."""
    Gv, Lv, Ev, invv, tv = ln.G, ln.L, ln.E, ln.inv, ln.t
    for k in range(nm):
        for r in range(k, nm):
            for i in range(n):
                tv[r, i] = 0.0
            for j in range(k):
                for i in range(n):
                    tv[r, i] += Lv[r, j, i] * Ev[k, j, i]
            for i in range(n):
                tv[r, i] = Gv[r, k, i] - tv[r, i] if k else Gv[r, k, i]
        for i in range(n):
            tk = tv[k, i]
            invv[k, i] = 1.0 / tk if tk > PIVOT_TOL else 0.0
        for r in range(k + 1, nm):
            for i in range(n):
                ik = invv[k, i]
                Lv[r, k, i] = tv[r, i] * ik
                Ev[r, k, i] = tv[r, i] if ik != 0.0 else 0.0


def _dot_lanes(P, p, V, j0, j1, n, tv, transposed):  # pragma: no cover - compiled
    """``tv[0, i] = sum_{j0 <= j < j1} P[p, j, i] V[j, i]`` (``P[j, p, i]``: `transposed`)."""
    for i in range(n):
        tv[0, i] = 0.0
    for j in range(j0, j1):
        if transposed:
            for i in range(n):
                tv[0, i] += P[j, p, i] * V[j, i]
        else:
            for i in range(n):
                tv[0, i] += P[p, j, i] * V[j, i]


def _newton_lanes(Av, bv, mr, nm, n, xv, ln):  # pragma: no cover - compiled
    """One Newton step ``x += S^-1 (L D L^T)^-1 S^-1 A^T (b - A x)`` in every lane."""
    isv, Lv, invv, yv, tv, rv = ln.inv_s, ln.L, ln.inv, ln.y, ln.t, ln.r
    for r in range(mr):  # the residual b - A x
        _dot_lanes(Av, r, xv, 0, nm, n, tv, False)
        for i in range(n):
            rv[r, i] = bv[r, i] - tv[0, i]
    for j in range(nm):  # S^-1 A^T r
        _dot_lanes(Av, j, rv, 0, mr, n, tv, True)
        for i in range(n):
            yv[j, i] = tv[0, i] * isv[j, i]
    for k in range(1, nm):  # L D L^T y = rhs
        _dot_lanes(Lv, k, yv, 0, k, n, tv, False)
        for i in range(n):
            yv[k, i] -= tv[0, i]
    for k in range(nm):
        for i in range(n):
            yv[k, i] *= invv[k, i]
    for k in range(nm - 2, -1, -1):
        _dot_lanes(Lv, k, yv, k + 1, nm, n, tv, True)
        for i in range(n):
            yv[k, i] -= tv[0, i]
    for j in range(nm):
        for i in range(n):
            xv[j, i] += yv[j, i] * isv[j, i]


def _lane_to_sample(Av, bv, lov, hiv, mr, nm, i, xv, ln, one):  # pragma: no cover - compiled
    """Copy lane `i`'s system, bounds, solution and factors into `one`."""
    A, b, lo, hi, x, W, _ = one
    s, inv_s, G = ln.s, ln.inv_s, ln.G  # unpacked once: a field read costs a refcount
    for k in range(nm):
        W[_S, k], W[_INV_S, k] = s[k, i], inv_s[k, i]
        x[k], lo[k], hi[k] = xv[k, i], lov[k, i], hiv[k, i]
        for j in range(k, nm):
            W[_G + j, k] = G[j, k, i]
        for r in range(mr):
            A[r, k] = Av[r, k, i]
    for r in range(mr):
        b[r] = bv[r, i]


def solve_lanes(Av, bv, lov, hiv, mr, n, xv, ln, one, warm):  # pragma: no cover - compiled
    """:func:`pamleg.planning.bvls.bounded_lstsq` of `n` samples at once, in place.

    With `warm`, a sample's active-set iterations start from the sample before's
    final active set (neighbouring postures of one motion) where it has a bound
    variable: the same minimiser where it is unique (independent columns); where
    it is not, another one of the same residual.

    Parameters
    ----------
    Av : ndarray, ``(>= mr, M, n)``
        The systems, sample ``i`` in ``Av[:mr, :, i]``; ``M <= MAX_M``.
    bv : ndarray, ``(>= mr, n)``
    lov, hiv : ndarray, ``(M, n)``
        Finite bounds, ``lov <= hiv``.
    mr : int
        Rows used, at most :data:`MAX_ROWS`.
    n : int
        Lanes used.
    xv : ndarray, ``(M, n)``
        Receives the solutions.
    ln : Lanes
        Lane scratch of at least ``(M, mr, n)`` (:func:`new_lanes`).
    one : Sample
        Scratch for the samples that need the active-set iterations.
    warm : bool
        Start each sample's iterations from the previous sample's active set.

    Returns
    -------
    int
        The active-set iterations summed over the samples.
    """
    nm = Av.shape[1]
    max_iter = 10 * nm + 10  # bounded_lstsq's default
    _gram_lanes(Av, mr, nm, n, ln)
    _ldl_lanes(nm, n, ln)
    for j in range(nm):
        for i in range(n):
            xv[j, i] = max(lov[j, i], min(0.0, hiv[j, i]))  # clip(0, lower, upper)
    for _ in range(2):  # the Newton step and its refinement
        _newton_lanes(Av, bv, mr, nm, n, xv, ln)
    its, IW = 0, one.IW
    IW[_PREV, :nm] = 0
    for i in range(n):
        start = False
        for m in range(nm):
            if xv[m, i] < lov[m, i] or xv[m, i] > hiv[m, i]:
                start = True
        if not start:
            for m in range(nm):
                IW[_PREV, m] = 0  # every variable free
            continue
        _lane_to_sample(Av, bv, lov, hiv, mr, nm, i, xv, ln, one)
        A, b, lo, hi, x, W, IW = one
        prev = IW[_PREV]
        if mr == 3 and nm == 5:  # the most frequent: sizes known, loops unrolled
            its += _active_set(A, b, 3, 5, lo, hi, max_iter, x, W, IW, prev, warm)
        else:
            its += _active_set(A, b, mr, nm, lo, hi, max_iter, x, W, IW, prev, warm)
        for k in range(nm):
            xv[k, i] = x[k]
            IW[_PREV, k] = 0 if IW[_FIXED, k] else IW[_STATE, k]
    return its


# ------------------------------------------------------------ compiling


_state: list[bool] = []  # [] before compile_kernels ran, then [numba usable]


def _exact(njit):  # noqa: ANN001, ANN202
    """`njit` without fused multiply-adds: the solver then rounds as bvls.py does, so
    that the ties of rank-deficient systems break the same way."""
    return lambda **options: njit(**{**options, "fastmath": False})


def _build(njit) -> bool:  # noqa: ANN001
    base.jit_all(_exact(njit), globals(),
                 plain=("new_lanes", "new_sample", "_gram_lanes", "_ldl_lanes", "_newton_lanes",
                        "solve_lanes"),
                 inline=("_ldl", "_ldl_solve", "_gradient", "_newton_step", "_bind_start",
                         "_interpolate", "_most_violated", "_active_set", "_gram_one",
                         "solve_one", "_dot_lanes", "_lane_to_sample"))
    return True


def compile_kernels() -> bool:
    """Replace the functions of this module by numba dispatchers (once); False without numba.

    Returns
    -------
    bool
        Whether the compiled functions are in place.
    """
    return base.compile_once(_state, _build)


def available() -> bool:
    """True when the compiled solver can be used (numba imports, not disabled).

    Returns
    -------
    bool
    """
    return compile_kernels()


def solve(A, b, lower, upper, warm=False):  # noqa: ANN001, ANN201
    """Solve a batch with :func:`solve_lanes` (compiled when numba is usable): for the tests.

    Parameters
    ----------
    A : array_like, ``(N, m, M)``
        ``m <= MAX_ROWS``, ``M <= MAX_M``; finite.
    b : array_like, ``(N, m)``
    lower, upper : array_like, broadcastable to ``(N, M)``
        Finite, ``lower <= upper``.
    warm : bool
        :func:`solve_lanes`' warm start (each sample from the one before).

    Returns
    -------
    x : ndarray, ``(N, M)``
        The solutions.
    iterations : int
        Active-set iterations summed over the samples.
    """
    compile_kernels()
    A = np.asarray(A, float)
    N, m, M = A.shape
    Av = np.ascontiguousarray(A.transpose(1, 2, 0))
    bv = np.ascontiguousarray(np.asarray(b, float).T)
    lov = np.ascontiguousarray(np.broadcast_to(lower, (N, M)).T, float)
    hiv = np.ascontiguousarray(np.broadcast_to(upper, (N, M)).T, float)
    xv = np.zeros((M, N))
    its = solve_lanes(Av, bv, lov, hiv, m, N, xv, new_lanes(M, m, N), new_sample(), bool(warm))
    return xv.T.copy(), int(its)
