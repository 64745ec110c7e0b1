"""Batched bounded least squares, :func:`pamleg.planning.bvls.bounded_lstsq`.

The reference is SciPy's own BVLS, ``scipy.optimize.lsq_linear(method='bvls')``,
called once per problem (with a tight ``tol``, and with fixed variables
substituted, as SciPy wants ``lower < upper``); where SciPy's residual is the
larger, an enumeration of all active sets referees.  Objective values are compared
everywhere; solutions where the minimiser is unique (full column rank).  The
optimality (KKT) conditions are checked on the returned ``x`` directly.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import lsq_linear

from pamleg.planning import bvls
from pamleg.planning.bvls import BoundedLstsqResult, bounded_lstsq

KINDS = ("well", "ill", "rank")


def _problems(seed: int, N: int, m: int, M: int, kind: str, fixed_fraction: float = 0.15
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``N`` random problems: A, b, lower, upper.

    ``well``: standard normal ``A``.  ``ill``: singular values spread over
    1..1e-5 and columns scaled by 1e-2..1e2.  ``rank``: as ``ill`` with the
    smallest singular value zero (rank deficient whatever ``m`` and ``M``).
    ``b = A x_true (+ noise)`` with ``x_true`` often outside the random box,
    so that bounds are active on many samples; some bounds are equal.
    """
    rng = np.random.default_rng(seed)
    if kind == "well":
        A = rng.standard_normal((N, m, M))
    else:
        k = min(m, M)
        U = np.linalg.qr(rng.standard_normal((N, m, m)))[0][:, :, :k]
        V = np.linalg.qr(rng.standard_normal((N, M, M)))[0][:, :, :k]
        cond = 10.0 ** rng.uniform(1, 5, N)
        sigma = cond[:, None] ** -np.linspace(0.0, 1.0, k)[None]
        if kind == "rank":
            sigma[:, -1] = 0.0
        A = np.einsum("nik,nk,njk->nij", U, sigma, V) * 10.0 ** rng.uniform(-2, 2, (N, 1, M))
    x_true = rng.uniform(-1.5, 1.5, (N, M))
    lower = rng.uniform(-1.0, 0.5, (N, M))
    upper = lower + rng.uniform(0.0, 1.5, (N, M))
    fixed = rng.random((N, M)) < fixed_fraction
    upper[fixed] = lower[fixed]
    noise = rng.standard_normal((N, m)) * rng.choice([0.0, 0.1], (N, 1))
    return A, np.einsum("nij,nj->ni", A, x_true) + noise, lower, upper


def _scipy(A: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """SciPy's BVLS solution of one problem; fixed variables substituted first."""
    free = lower < upper
    x = lower.copy()
    if free.any():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x[free] = lsq_linear(A[:, free], b - A[:, ~free] @ lower[~free],
                                 bounds=(lower[free], upper[free]), method="bvls",
                                 tol=1e-13).x
    return x


def _enumerate(A: np.ndarray, b: np.ndarray, lower: np.ndarray, upper: np.ndarray
               ) -> np.ndarray:
    """Exact minimiser of one problem by trying every active set (``3^M`` of them).

    Some minimiser has linearly independent free columns, so taking, for each
    assignment of the variables to lower bound / upper bound / free, the
    least-squares solution on the free set and keeping the best feasible one
    finds the minimum.  Used only to referee where SciPy and
    :func:`bounded_lstsq` disagree (SciPy's BVLS occasionally stops early).
    """
    M = A.shape[1]
    best, x_best = np.inf, None
    for pattern in itertools.product((-1, 0, 1), repeat=M):
        free = np.array(pattern) == 0
        if np.any(free & (lower == upper)):
            continue
        x = np.where(np.array(pattern) == 1, upper, lower).astype(float)
        if free.any():
            x[free] = np.linalg.lstsq(A[:, free], b - A[:, ~free] @ x[~free], rcond=None)[0]
        slack = 1e-12 * (1.0 + np.abs(lower) + np.abs(upper))
        if np.all((x >= lower - slack) & (x <= upper + slack)):
            x = np.clip(x, lower, upper)
            r = np.linalg.norm(A @ x - b)
            if r < best:
                best, x_best = r, x
    return x_best


def _scale(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``||b|| + sum_j ||A_j|| |x_j|`` per sample: the size of the terms of ``b - A x``."""
    return np.linalg.norm(b, axis=-1) + np.einsum("nj,nj->n", np.linalg.norm(A, axis=1),
                                                  np.abs(x))


def _compare_with_scipy(A, b, lower, upper, res: BoundedLstsqResult) -> None:
    """Objective ``||A x - b||^2`` to 1e-9 relative + 1e-11 scale^2; ``x`` where unique.

    The absolute term is in units of the objective (``_scale`` squared): in an
    ill-conditioned problem a multiplier within the solver's tolerance may
    leave ``||A x - b||`` itself, if tiny, off by much more than 1e-11 scale.
    """
    lo, hi = np.broadcast_to(lower, res.x.shape), np.broadcast_to(upper, res.x.shape)
    scale = _scale(A, b, res.x)
    for n in range(len(A)):
        x_ref = _scipy(A[n], b[n], lo[n], hi[n])
        f, f_ref = res.residual[n] ** 2, np.sum((A[n] @ x_ref - b[n]) ** 2)
        tol = 1e-9 * f_ref + 1e-11 * scale[n] ** 2
        if abs(f - f_ref) > tol and f < f_ref:
            x_ref = _enumerate(A[n], b[n], lo[n], hi[n])  # SciPy stopped early?
            f_ref = np.sum((A[n] @ x_ref - b[n]) ** 2)
        assert abs(f - f_ref) <= tol, (n, res.residual[n], np.sqrt(f_ref))
        s = np.linalg.norm(A[n], axis=0)
        cond = np.linalg.cond(A[n] / np.where(s > 0, s, 1.0))
        if A.shape[1] >= A.shape[2] and cond < 1e8:
            # unique minimiser: compare in units of b (column-scaled variables)
            np.testing.assert_allclose(s * res.x[n], s * x_ref, rtol=0,
                                       atol=1e-12 * (1.0 + cond**2) * scale[n])


def _check_kkt(A, b, lower, upper, res: BoundedLstsqResult, tol: float = 1e-8) -> None:
    """Feasibility, the ``active`` code and the sign conditions of the gradient."""
    lo, hi = np.broadcast_to(lower, res.x.shape), np.broadcast_to(upper, res.x.shape)
    x, act = res.x, res.active
    assert np.all((lo <= x) & (x <= hi))
    fixed = lo == hi
    np.testing.assert_array_equal(act[~fixed] == -1, (x == lo)[~fixed])
    np.testing.assert_array_equal(act[~fixed] == 1, (x == hi)[~fixed])
    assert np.all(act[fixed] != 0)
    # gradient of 1/2 ||A x - b||^2 with unit-norm columns, against the size of its terms
    s = np.linalg.norm(A, axis=1)
    grad = np.einsum("nij,ni->nj", A, np.einsum("nij,nj->ni", A, x) - b) / np.where(s > 0, s, 1)
    g = grad / (tol * np.maximum(_scale(A, b, x), np.finfo(float).tiny))[:, None]
    assert np.all(np.abs(g[act == 0]) <= 1.0), "gradient not zero at a free variable"
    assert np.all(g[act == -1] >= -1.0), "gradient < 0 at a lower bound"
    assert np.all(g[act == 1] <= 1.0), "gradient > 0 at an upper bound"
    np.testing.assert_allclose(res.residual,
                               np.linalg.norm(np.einsum("nij,nj->ni", A, x) - b, axis=-1),
                               rtol=1e-12, atol=1e-14 * _scale(A, b, x).max())


problem_args = st.tuples(st.integers(0, 2**32 - 1), st.integers(1, 8), st.integers(1, 6),
                         st.integers(1, 6), st.sampled_from(KINDS))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem_args)
def test_matches_scipy_bvls(args):
    A, b, lo, hi = _problems(*args)
    res = bounded_lstsq(A, b, lo, hi)
    assert res.converged.all()
    _compare_with_scipy(A, b, lo, hi, res)


@settings(max_examples=150, deadline=None)
@given(problem_args)
def test_kkt_conditions_hold(args):
    A, b, lo, hi = _problems(*args)
    res = bounded_lstsq(A, b, lo, hi)
    assert res.converged.all()
    _check_kkt(A, b, lo, hi, res)


@pytest.mark.parametrize(("m", "M"), [(5, 5), (6, 3), (3, 5), (1, 4)])
def test_a_batch_exercising_the_bounds_matches_scipy(m, M):
    # fixed seeds, so that the assertions below keep the comparison meaningful
    A, b, lo, hi = _problems(1000 * m + M, 150, m, M, "well", fixed_fraction=0.05)
    res = bounded_lstsq(A, b, lo, hi)
    assert np.mean((res.active != 0).any(axis=1)) > 0.5
    assert np.mean(res.iterations >= 2) > 0.2
    _compare_with_scipy(A, b, lo, hi, res)
    _check_kkt(A, b, lo, hi, res)


def test_the_checks_can_fail():
    # a feasible x that is not the minimiser, with active and residual to match
    A, b, lo, hi = _problems(7, 30, 4, 4, "well")
    res = bounded_lstsq(A, b, lo, hi)
    x = np.clip(res.x + 0.3, lo, hi)
    active = np.where(lo == hi, res.active, np.where(x == lo, -1, np.where(x == hi, 1, 0)))
    bad = BoundedLstsqResult(**{**res.__dict__, "x": x, "active": active.astype(np.int8),
                                "residual": np.linalg.norm(np.einsum("nij,nj->ni", A, x) - b,
                                                           axis=-1)})
    with pytest.raises(AssertionError, match="gradient"):
        _check_kkt(A, b, lo, hi, bad)
    with pytest.raises(AssertionError):
        _compare_with_scipy(A, b, lo, hi, bad)


@pytest.mark.parametrize("M", [1, 2, 3, 4, 5, 6])
def test_exact_square_systems_inside_the_bounds(M):
    rng = np.random.default_rng(M)
    N = 200
    A = rng.standard_normal((N, M, M)) + 3.0 * np.eye(M)  # well conditioned
    x_true = rng.uniform(-0.9, 0.9, (N, M))
    b = np.einsum("nij,nj->ni", A, x_true)
    res = bounded_lstsq(A, b, -1.0, 1.0)
    np.testing.assert_array_equal(res.iterations, 0)
    assert res.exact.all() and res.converged.all()
    assert np.all(res.active == 0)
    assert np.all(res.residual <= 1e-13 * _scale(A, b, res.x))
    np.testing.assert_allclose(res.x, x_true, rtol=0, atol=1e-13)


def test_exact_flag_is_false_when_bounds_bite():
    A = np.eye(2)[None].repeat(2, axis=0)
    res = bounded_lstsq(A, np.array([[0.5, 0.5], [0.5, 3.0]]), 0.0, 1.0)
    np.testing.assert_array_equal(res.exact, [True, False])
    np.testing.assert_array_equal(res.iterations, [0, 1])
    np.testing.assert_array_equal(res.active, [[0, 0], [0, 1]])
    np.testing.assert_allclose(res.residual, [0.0, 2.0])


def _degenerate(seed: int, N: int, m: int, M: int, log_cond: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact systems whose solution has some variables exactly at a bound of ``[0, 1]``.

    Their multipliers are zero, so rounding decides their sign: a tight
    ``rtol`` makes the solver release such variables, and some of them then
    move the wrong way (Stark and Parker's guard re-binds them).
    """
    rng = np.random.default_rng(seed)
    k = min(m, M)
    U = np.linalg.qr(rng.standard_normal((N, m, m)))[0][:, :, :k]
    V = np.linalg.qr(rng.standard_normal((N, M, M)))[0][:, :, :k]
    A = np.einsum("nik,k,njk->nij", U, (10.0**log_cond) ** -np.linspace(0, 1, k), V)
    x_true = rng.uniform(0.0, 1.0, (N, M))
    x_true[np.arange(M)[None] < rng.integers(1, M, N)[:, None]] = 0.0
    return A, np.einsum("nij,nj->ni", A, x_true), np.zeros(M), np.ones(M)


@pytest.mark.parametrize(("m", "M", "log_cond"), [(6, 6, 7), (3, 6, 5), (8, 4, 6)])
def test_converges_on_degenerate_problems_with_a_tight_rtol(m, M, log_cond):
    A, b, lo, hi = _degenerate(m + M, 2000, m, M, log_cond)
    res = bounded_lstsq(A, b, lo, hi, rtol=1e-14)
    assert res.converged.all()
    _check_kkt(A, b, lo, hi, res, tol=1e-10)


def test_accuracy_on_ill_conditioned_problems():
    # cond(A) = 1e5, tiny residual: the normal equations alone would lose
    # cond^2 eps ~ 1e-6; with refinement the error is that of a QR solve, cond eps
    rng = np.random.default_rng(23)
    N, m, M = 200, 6, 4
    U = np.linalg.qr(rng.standard_normal((N, m, m)))[0][:, :, :M]
    V = np.linalg.qr(rng.standard_normal((N, M, M)))[0]
    A = np.einsum("nik,k,njk->nij", U, 1e5 ** -np.linspace(0, 1, M), V)
    b = np.einsum("nij,nj->ni", A, rng.uniform(-0.5, 1.5, (N, M)))
    b += 1e-9 * rng.standard_normal((N, m))
    res = bounded_lstsq(A, b, 0.0, 1.0)
    assert np.mean(res.iterations > 0) > 0.5
    for n in range(N):
        free = res.active[n] == 0
        x = res.x[n].copy()  # reference: SVD least squares on the final free set
        x[free] = np.linalg.lstsq(A[n][:, free], b[n] - A[n][:, ~free] @ x[~free],
                                  rcond=None)[0]
        np.testing.assert_allclose(res.x[n], x, rtol=0, atol=1e-11)


def test_dependent_columns_keep_their_start_value():
    # column 2 = 0.3 column 0 + 0.7 column 1, up to rounding: a basic solution
    rng = np.random.default_rng(22)
    A = rng.standard_normal((50, 4, 3))
    A[:, :, 2] = 0.3 * A[:, :, 0] + 0.7 * A[:, :, 1]
    b = np.einsum("nij,nj->ni", A, rng.uniform(-1, 1, (50, 3)))
    res = bounded_lstsq(A, b, -1e6, 1e6)
    np.testing.assert_array_equal(res.iterations, 0)
    np.testing.assert_array_equal(res.x[:, 2], 0.0)
    assert res.exact.all()
    res = bounded_lstsq(A, b, 0.5, 1e6)  # start value clip(0, lower, upper) = 0.5
    assert np.all(res.x[:, 2][res.iterations == 0] == 0.5)
    _compare_with_scipy(A, b, 0.5, 1e6, res)


def test_exact_uses_rtol():
    A = np.eye(2)[None]
    b = np.array([[0.5, 1.0 + 1e-8]])
    res = bounded_lstsq(A, b, 0.0, 1.0)
    assert not res.exact[0] and res.residual[0] == pytest.approx(1e-8, rel=1e-6)
    assert bounded_lstsq(A, b, 0.0, 1.0, rtol=1e-7).exact[0]


def test_rank_deficient_and_under_determined():
    # duplicated column, zero column, more unknowns than equations
    A = np.array([[[1.0, 1.0, 0.0], [2.0, 2.0, 0.0]],
                  [[1.0, 0.0, 2.0], [0.0, 1.0, 1.0]],
                  [[1.0, 0.0, 2.0], [0.0, 1.0, 1.0]]])
    b = np.array([[3.0, 6.0], [1.0, 1.0], [10.0, 1.0]])
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([2.0, 2.0, 2.0])
    res = bounded_lstsq(A, b, lo, hi)
    assert res.converged.all()
    np.testing.assert_allclose(res.residual[:2], 0.0, atol=1e-14)
    assert res.exact[:2].all() and not res.exact[2]
    assert res.x[0, 2] == 0.0           # a zero column keeps clip(0, lower, upper)
    _compare_with_scipy(A, b, lo, hi, res)
    _check_kkt(A, b, lo, hi, res)


def test_empty_and_single_batches():
    A, b, lo, hi = _problems(3, 5, 4, 3, "well")
    res0 = bounded_lstsq(A[:0], b[:0], lo[:0], hi[:0])
    for name, shape in (("x", (0, 3)), ("residual", (0,)), ("active", (0, 3)),
                        ("exact", (0,)), ("iterations", (0,)), ("converged", (0,))):
        assert getattr(res0, name).shape == shape
    res = bounded_lstsq(A, b, lo, hi)
    for n in range(5):
        one = bounded_lstsq(A[n:n + 1], b[n:n + 1], lo[n:n + 1], hi[n:n + 1])
        assert one.x.shape == (1, 3) and one.residual.shape == (1,)
        for name in ("x", "residual", "active", "exact", "iterations", "converged"):
            np.testing.assert_array_equal(getattr(one, name)[0], getattr(res, name)[n])
    assert res.active.dtype == np.int8 and res.exact.dtype == bool
    assert res.converged.dtype == bool and np.issubdtype(res.iterations.dtype, np.integer)


def test_bounds_broadcast():
    A, b, _, _ = _problems(4, 30, 4, 3, "well")
    lo, hi = np.array([-0.2, 0.0, -1.0]), np.array([0.3, 0.4, 0.0])
    full = bounded_lstsq(A, b, np.tile(lo, (30, 1)), np.tile(hi, (30, 1)))
    assert np.any(full.active != 0)
    for lower, upper in ((lo, hi), (lo[None], hi), (lo, np.tile(hi, (30, 1)))):
        res = bounded_lstsq(A, b, lower, upper)
        np.testing.assert_array_equal(res.x, full.x)
    # scalar bounds and a per-sample column
    res = bounded_lstsq(A, b, -0.1, 0.1)
    ref = bounded_lstsq(A, b, np.full((30, 3), -0.1), np.full((30, 3), 0.1))
    np.testing.assert_array_equal(res.x, ref.x)
    col = np.linspace(0.0, 0.5, 30)[:, None]
    res = bounded_lstsq(A, b, -col, col)
    np.testing.assert_array_equal(res.x, bounded_lstsq(A, b, -col.repeat(3, 1),
                                                       col.repeat(3, 1)).x)
    assert np.all(np.abs(res.x) <= col)


def test_fixed_variables():
    A, b, lo, hi = _problems(11, 40, 4, 4, "well", fixed_fraction=0.0)
    lo[:, 1] = hi[:, 1] = 0.25          # one fixed variable everywhere
    lo[:3] = hi[:3] = 0.5               # every variable fixed in three samples
    res = bounded_lstsq(A, b, lo, hi)
    np.testing.assert_array_equal(res.x[3:, 1], 0.25)
    np.testing.assert_array_equal(res.x[:3], 0.5)
    _compare_with_scipy(A, b, lo, hi, res)
    _check_kkt(A, b, lo, hi, res)


def _bad_inputs():
    A, b = np.ones((2, 3, 2)), np.ones((2, 3))
    lo, hi = np.zeros(2), np.ones(2)
    nan_A = A.copy()
    nan_A[1, 2, 0] = np.nan
    inf_b = b.copy()
    inf_b[0, 1] = np.inf
    return [
        ("A", (np.ones((3, 2)), b, lo, hi), {}),
        ("A", (nan_A, b, lo, hi), {}),
        ("A", (A + 1j, b, lo, hi), {}),
        ("A", (np.full((2, 3, 2), "x"), b, lo, hi), {}),
        ("b", (A, np.ones((2, 2)), lo, hi), {}),
        ("b", (A, np.ones(3), lo, hi), {}),
        ("b", (A, inf_b, lo, hi), {}),
        ("lower", (A, b, np.zeros(3), hi), {}),
        ("lower", (A, b, np.zeros((3, 2)), hi), {}),
        ("lower", (A, b, np.array([0.0, -np.inf]), hi), {}),
        ("upper", (A, b, lo, np.array([1.0, np.nan])), {}),
        ("upper", (A, b, lo, np.ones((2, 2, 2))), {}),
        ("lower must not exceed upper", (A, b, np.array([0.0, 2.0]), hi), {}),
        ("rtol", (A, b, lo, hi), {"rtol": -1.0}),
        ("rtol", (A, b, lo, hi), {"rtol": 0.0}),
        ("rtol", (A, b, lo, hi), {"rtol": np.nan}),
        ("max_iter", (A, b, lo, hi), {"max_iter": -1}),
        ("max_iter", (A, b, lo, hi), {"max_iter": 2.5}),
    ]


@pytest.mark.parametrize(("name", "args", "kwargs"), _bad_inputs())
def test_bad_inputs_raise_naming_the_argument(name, args, kwargs):
    with pytest.raises(ValueError, match=name):
        bounded_lstsq(*args, **kwargs)


def test_valid_inputs_of_other_types():
    res = bounded_lstsq([[[2.0]]], [[1]], 0, [1])  # nested lists, ints
    np.testing.assert_allclose(res.x, [[0.5]])
    res = bounded_lstsq(np.ones((2, 1, 1), dtype=np.float32), np.ones((2, 1)), 0.0, 2.0,
                        max_iter=np.int64(3), rtol=1e-3)
    np.testing.assert_allclose(res.x, 1.0)


def test_deterministic_and_independent_of_blocking(monkeypatch):
    A, b, lo, hi = _problems(12, 600, 5, 5, "ill")
    first = bounded_lstsq(A, b, lo, hi)
    again = bounded_lstsq(A.copy(), b.copy(), lo.copy(), hi.copy())
    names = ("x", "residual", "active", "exact", "iterations", "converged")
    for name in names:
        assert getattr(first, name).tobytes() == getattr(again, name).tobytes()
    # small blocks: pooling across blocks and compression in other places
    for block, compress, n in ((7, 0.75, 600), (64, 0.0, 600), (64, 1.0, 600), (1, 0.5, 60)):
        monkeypatch.setattr(bvls, "BLOCK", block)
        monkeypatch.setattr(bvls, "_COMPRESS", compress)
        other = bounded_lstsq(A[:n], b[:n], lo[:n], hi[:n])
        for name in names:
            assert getattr(first, name)[:n].tobytes() == getattr(other, name).tobytes(), name


def test_max_iter():
    A, b, lo, hi = _problems(13, 200, 5, 5, "well", fixed_fraction=0.0)
    full = bounded_lstsq(A, b, lo, hi)
    hard = full.iterations > 0
    assert hard.any() and full.converged.all()
    # max_iter=0: the unconstrained solution, clipped, is returned unconverged
    zero = bounded_lstsq(A, b, lo, hi, max_iter=0)
    np.testing.assert_array_equal(zero.converged, ~hard)
    np.testing.assert_array_equal(zero.iterations, 0)
    np.testing.assert_array_equal(zero.x[~hard], full.x[~hard])
    assert np.all((lo <= zero.x) & (zero.x <= hi))
    one = bounded_lstsq(A, b, lo, hi, max_iter=1)
    np.testing.assert_array_equal(one.converged, full.iterations <= 1)
    assert np.all(one.iterations <= 1)
    assert np.all((lo <= one.x) & (one.x <= hi))
    # residuals never increase with more iterations
    assert np.all(one.residual <= zero.residual * (1 + 1e-12) + 1e-14)
    assert np.all(full.residual <= one.residual * (1 + 1e-12) + 1e-14)


def test_scaling_invariance():
    # columns in wildly different units give the same solution in those units
    A, b, lo, hi = _problems(14, 100, 4, 4, "well", fixed_fraction=0.0)
    units = np.array([1e-6, 1.0, 1e3, 1e8])
    res = bounded_lstsq(A, b, lo, hi)
    scaled = bounded_lstsq(A / units, b, lo * units, hi * units)
    np.testing.assert_allclose(scaled.x / units, res.x, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(scaled.active, res.active)
    np.testing.assert_array_equal(scaled.iterations, res.iterations)
