"""The compiled bounded least squares, :mod:`pamleg.core.bvls_kernel`.

Three references: its NumPy twin :func:`pamleg.planning.bvls.bounded_lstsq`
(the same algorithm: the same solution to rounding, the same iteration
count), SciPy's ``lsq_linear(method="bvls")`` (the same optimal value), and
the optimality (Karush-Kuhn-Tucker) conditions checked on the returned ``x``,
with a control that the check rejects a point that is not optimal.

Tolerances are derived per problem from its conditioning.  With unit-norm
columns ``Â`` (the solvers' own scaling) and ``scale = ||b|| + sum_j ||A_j||
|x_j|`` (the size of the terms of ``b - A x``), the refined semi-normal
solve has a forward error of about ``cond(Â_F) eps`` in the scaled variables
``s_j x_j`` (Björck), with a constant of the order of the operations per
entry (at most ``m + M <= 13`` products here, so ``16``): the tolerance on
``s_j x_j`` is ``16 cond(Â) eps scale``.  A bound multiplier is accepted by
the solvers within ``RTOL scale`` on the unit-column gradient, and a free
one is zero to the same forward error, so the KKT check allows
``RTOL scale + 16 cond(Â) eps scale`` there.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from pamleg.core import bvls_kernel as bk
from pamleg.planning import bvls

EPS = np.finfo(float).eps
#: Operations per entry of the solve, bounding the constant of its forward error.
OPS = 16


def _cases(seed: int, count: int):
    """Problems as the planners make them: square, under- and over-determined;
    column scales over 1e-3..1e3 (pressures against stiffness rows); some with
    a held variable (bounds ``[0, 0]``), some not in the span of ``A``, some
    with a box around an interior point (the trust region), so that bounds bite
    often and the active-set iterations run."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        m, M = (3, 5)[k % 2], (2, 3, 4, 5)[(k // 2) % 4]
        A = rng.normal(size=(m, M)) * 10.0 ** rng.uniform(-3, 3, size=M)
        b = A @ rng.uniform(-0.5, 1.5, M)
        kind = k % 5
        if kind == 1:
            b = b + rng.normal(size=m) * np.abs(b).mean()
        lo = np.zeros(M) if kind < 3 else rng.uniform(-1.0, 0.5, M)
        hi = lo + rng.uniform(0.2, 2.0, M)
        if kind == 2:
            hi[0] = lo[0]
        yield A, b, lo, hi


def _groups(cases):
    """The cases grouped by shape, stacked: (A, b, lo, hi) of ``(N, m, M)``."""
    by = {}
    for A, b, lo, hi in cases:
        by.setdefault(A.shape, []).append((A, b, lo, hi))
    return [tuple(np.stack(c) for c in zip(*g, strict=True)) for g in by.values()]


def _unit_cond(A: np.ndarray) -> float:
    """Condition number of ``A`` with unit-norm columns (the solvers' scaling)."""
    s = np.linalg.norm(A, axis=0)
    return float(np.linalg.cond(A / np.where(s > 0.0, s, 1.0)))


def _scale(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> float:
    return float(np.linalg.norm(b) + np.linalg.norm(A, axis=0) @ np.abs(x))


def _kkt_violation(A, b, lo, hi, x) -> float:
    """Largest violation of the optimality conditions, in units of their tolerance.

    Feasibility is exact (the solvers clip); the unit-column gradient
    ``Â_jᵀ (A x - b)`` must vanish at a free variable and point out of the box
    at a bound one, each to ``RTOL scale + OPS cond eps scale``.
    """
    assert np.all((lo <= x) & (x <= hi)), "x leaves the box"
    s = np.linalg.norm(A, axis=0)
    grad = A.T @ (A @ x - b) / np.where(s > 0.0, s, 1.0)
    scale = _scale(A, b, x)
    tol = (bk.RTOL + OPS * min(_unit_cond(A), 1e12) * EPS) * max(scale, 1e-300)
    at_lo, at_hi = (x == lo) & (lo < hi), (x == hi) & (lo < hi)
    free = (lo < x) & (x < hi)
    worst = np.concatenate([np.abs(grad[free]), -grad[at_lo], grad[at_hi], [0.0]])
    return float(worst.max() / tol)


def _scipy(A, b, lo, hi) -> np.ndarray:
    """SciPy's BVLS (fixed variables substituted, as it wants ``lower < upper``)."""
    free = lo < hi
    x = lo.copy()
    if free.any():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x[free] = lsq_linear(A[:, free], b - A[:, ~free] @ lo[~free],
                                 bounds=(lo[free], hi[free]), method="bvls", tol=1e-13).x
    return x


CASES = list(_cases(5, 400))


@pytest.fixture(scope="module")
def solved():
    """Every group solved by the kernel and by its NumPy twin."""
    out = []
    for A, b, lo, hi in _groups(CASES):
        x, its = bk.solve(A, b, lo, hi)
        out.append((A, b, lo, hi, x, its, bvls.bounded_lstsq(A, b, lo, hi)))
    return out


def test_the_constants_are_the_twins():
    assert bk.PIVOT_TOL == bvls.PIVOT_TOL
    assert bk.RTOL == 1e-10  # the default rtol of bounded_lstsq, written into the kernel


def test_the_kernel_is_its_numpy_twin(solved):
    iterated = 0
    for A, b, _, _, x, its, want in solved:
        assert its == want.iterations.sum()  # the same steps
        iterated += its
        for n in range(len(A)):
            s = np.linalg.norm(A[n], axis=0)
            tol = OPS * _unit_cond(A[n]) * EPS * _scale(A[n], b[n], want.x[n])
            np.testing.assert_allclose(s * x[n], s * want.x[n], rtol=0.0, atol=tol)
    assert iterated > 100  # the active-set iterations are exercised


def test_the_kernel_meets_the_optimality_conditions(solved):
    worst = max(_kkt_violation(A[n], b[n], lo[n], hi[n], x[n])
                for A, b, lo, hi, x, _, _ in solved for n in range(len(A)))
    assert worst <= 1.0


def test_the_optimality_check_can_fail(solved):
    A, b, lo, hi, x, _, _ = solved[0]
    moved = 0
    for n in range(len(A)):
        inner = np.clip(x[n] + 0.1 * (hi[n] - lo[n]), lo[n], hi[n])  # feasible, not optimal
        if np.linalg.norm(A[n] @ inner - b[n]) > np.linalg.norm(A[n] @ x[n] - b[n]) * 1.001:
            moved += 1
            assert _kkt_violation(A[n], b[n], lo[n], hi[n], inner) > 1.0
    assert moved > 10
    with pytest.raises(AssertionError, match="box"):
        _kkt_violation(A[0], b[0], lo[0], hi[0], hi[0] + 1.0)


def test_the_kernel_reaches_scipys_optimum(solved):
    """The same optimal value as SciPy, ``||A x - b||²`` to ``2 tol scale``-sized terms.

    At a point meeting the KKT conditions to ``tol`` (unit-column gradient,
    both solvers) the objective exceeds the optimum by at most the gradient
    times the distance to it, ``tol sum_j s_j |x_j - x*_j| <= 2 tol scale``.
    """
    for A, b, lo, hi, x, _, _ in solved:
        for n in range(len(A)):
            ref = _scipy(A[n], b[n], lo[n], hi[n])
            f, f_ref = (np.sum((A[n] @ v - b[n]) ** 2) for v in (x[n], ref))
            scale = max(_scale(A[n], b[n], x[n]), _scale(A[n], b[n], ref))
            tol = (bk.RTOL + OPS * min(_unit_cond(A[n]), 1e12) * EPS) * scale
            assert f <= f_ref + 2.0 * tol * scale, (n, f, f_ref)


def test_one_sample_at_a_time_is_the_lanes(solved):
    """:func:`solve_one` (the Gauss-Newton kernel's) against :func:`solve_lanes`."""
    one = bk.new_sample()
    for A, b, lo, hi, x, _, _ in solved[:4]:
        N, m, M = A.shape
        for n in range(N):
            one.A[:m, :M], one.b[:m], one.lo[:M], one.hi[:M] = A[n], b[n], lo[n], hi[n]
            bk.solve_one(one, m, M, 10 * M + 10)
            s = np.linalg.norm(A[n], axis=0)
            tol = OPS * _unit_cond(A[n]) * EPS * _scale(A[n], b[n], x[n])
            np.testing.assert_allclose(s * one.x[:M], s * x[n], rtol=0.0, atol=tol)


def test_a_dependent_column_keeps_its_start_value():
    """Parallel columns: the basic minimiser, the later column held at clip(0, lo, hi)."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(40, 3, 3))
    A[:, :, 2] = 2.5 * A[:, :, 0]
    b = np.einsum("nij,nj->ni", A, rng.uniform(0.2, 0.8, (40, 3)))
    x, _ = bk.solve(A, b, 0.0, 1.0)
    want = bvls.bounded_lstsq(A, b, 0.0, 1.0)
    np.testing.assert_array_equal(x[:, 2] == 0.0, want.x[:, 2] == 0.0)
    np.testing.assert_allclose(np.linalg.norm(np.einsum("nij,nj->ni", A, x) - b, axis=-1),
                               want.residual, rtol=0.0, atol=1e-12 * np.abs(b).max())


def _motion(seed: int, m: int, M: int, n: int = 201):
    """Systems along a smooth motion (as a take-off's samples): independent columns, a
    box that several bounds meet, a held variable part of the way."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)[:, None, None]
    A = rng.normal(size=(1, m, M)) + t * rng.normal(size=(1, m, M)) * 0.5
    A = A * 10.0 ** rng.uniform(-2, 2, size=M)
    b = (rng.normal(size=(1, m)) + t[:, :, 0] * rng.normal(size=(1, m))) * 2.0
    lo, hi = np.zeros((n, M)), np.ones((n, M))
    hi[n // 3: n // 2, 0] = 0.0
    return A, b, lo, hi


@pytest.mark.parametrize("m, M", [(5, 5), (5, 3), (3, 3), (4, 2)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_warm_start_from_the_sample_before_is_the_same_minimiser(m, M, seed):
    """Where the minimiser is unique (independent columns) the warm start from the sample
    before reaches the cold start's solution and SciPy's optimum, meeting the optimality
    conditions: with 5 variables in far fewer iterations over a smooth motion, with fewer
    variables in about as many."""
    A, b, lo, hi = _motion(seed, m, M)
    cold, its_cold = bk.solve(A, b, lo, hi)
    warm, its_warm = bk.solve(A, b, lo, hi, warm=True)
    assert its_cold > 0
    assert its_warm <= 1.1 * its_cold and (M < 5 or its_warm < 0.7 * its_cold)
    for i in range(A.shape[0]):
        tol = OPS * _unit_cond(A[i]) * EPS * _scale(A[i], b[i], cold[i])
        s = np.linalg.norm(A[i], axis=0)
        np.testing.assert_allclose(s * warm[i], s * cold[i], rtol=0, atol=max(tol, 1e-300))
        assert _kkt_violation(A[i], b[i], lo[i], hi[i], warm[i]) <= 1.0
        r_warm = np.linalg.norm(A[i] @ warm[i] - b[i])
        r_scipy = np.linalg.norm(A[i] @ _scipy(A[i], b[i], lo[i], hi[i]) - b[i])
        assert r_warm <= r_scipy * (1 + 1e-9) + 1e-12
