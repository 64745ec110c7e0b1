"""Batched bounded least squares, :func:`pamleg.planning.bvls.bounded_lstsq`, one core.

Three sets of 10^6 random problems ``min ||A x - b||, 0 <= x <= 1``, with
``A`` standard normal and ``b = A x_true``:

(a) ``M = m = 3``, ``x_true`` inside the box: the plan case, every sample
    done by the unconstrained solve;
(b) ``M = m = 5``, ``x_true`` uniform on ``[-0.06, 1.06]^5``, so that the
    bounds are active on about 40 % of the samples;
(c) ``M = 5, m = 3`` (under-determined), ``x_true`` uniform on ``[0, 1]^5``:
    the unconstrained solve leaves the two variables beyond the rank at
    ``clip(0, 0, 1) = 0``, a bound, and most samples then need iterations to
    find a feasible exact solution.

Prints the best wall-clock and CPU time of a few repeats after a warm-up, and
the time of ``scipy.optimize.lsq_linear(method='bvls')`` called once per
problem on the first 2000 problems, extrapolated to 10^6, and the speed-up.
Target (b): under 2 s.  Never fails on time; exits 1 only if the two solvers'
residuals disagree on the subsample (by more than 1e-9 relative plus 1e-12
of ``||b||``).

Usage: ``python benchmarks/bench_bvls.py [--n N] [--repeats R] [--scipy-n K]``
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import lsq_linear  # noqa: E402

from pamleg.planning.bvls import bounded_lstsq  # noqa: E402

CASES = {
    "(a) M=3, m=3, all inside": (3, 3, (0.1, 0.9)),
    "(b) M=5, m=5, bounds active": (5, 5, (-0.06, 1.06)),
    "(c) M=5, m=3, under-determined": (5, 3, (0.0, 1.0)),
}


def _problems(n: int, M: int, m: int, x_range: tuple[float, float], seed: int
              ) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, m, M))
    x_true = rng.uniform(*x_range, (n, M))
    return A, np.einsum("nij,nj->ni", A, x_true)


def _time(A: np.ndarray, b: np.ndarray, repeats: int) -> tuple[float, float, object]:
    """Best wall-clock and CPU time (s) of ``repeats`` runs, and the last result."""
    bounded_lstsq(A[:1000], b[:1000], 0.0, 1.0)  # warm-up
    wall = cpu = np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = bounded_lstsq(A, b, 0.0, 1.0)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu, res


def _scipy(A: np.ndarray, b: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Wall and CPU time (s) of lsq_linear(method='bvls') over the problems, its residuals."""
    M = A.shape[2]
    bounds = (np.zeros(M), np.ones(M))
    x = np.empty((len(A), M))
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(len(A)):
        x[k] = lsq_linear(A[k], b[k], bounds, method="bvls").x
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall, cpu, np.linalg.norm(np.einsum("nij,nj->ni", A, x) - b, axis=1)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1_000_000, help="problems per case (default 1e6)")
    p.add_argument("--repeats", type=int, default=3, help="timed runs (default 3)")
    p.add_argument("--scipy-n", type=int, default=2000, help="problems given to scipy")
    args = p.parse_args(argv)
    n, k = args.n, min(args.scipy_n, args.n)
    failed = False
    for seed, (label, (M, m, x_range)) in enumerate(CASES.items()):
        A, b = _problems(n, M, m, x_range, seed)
        wall, cpu, res = _time(A, b, args.repeats)
        its = res.iterations
        print(f"{label}: {n:.0e} problems, a bound active on "
              f"{np.mean((res.active != 0).any(axis=1)):.0%}, "
              f"{np.mean(its > 0):.0%} need iterations "
              f"(mean {its.mean():.2f}, max {its.max()}), all converged: {res.converged.all()}")
        print(f"    bounded_lstsq: {wall:.3f} s wall, {cpu:.3f} s CPU "
              f"({cpu / n * 1e9:.0f} ns/problem)")
        w_scipy, t_scipy, r_scipy = _scipy(A[:k], b[:k])
        t_ext = t_scipy / k * n
        print(f"    scipy lsq_linear(method='bvls'), one call per problem: {w_scipy:.2f} s wall, "
              f"{t_scipy:.2f} s CPU for {k} ({t_scipy / k * 1e6:.0f} us/problem), "
              f"{t_ext:.0f} s CPU extrapolated to {n:.0e}: speed-up {t_ext / cpu:.0f}x (CPU)")
        tol = 1e-9 * r_scipy + 1e-12 * np.linalg.norm(b[:k], axis=1)
        worse = res.residual[:k] - r_scipy
        print(f"    residual minus scipy's: max {worse.max():.1e}, min {worse.min():.1e}")
        if np.any(worse > tol):
            print(f"    DISAGREE: bounded_lstsq's residual is larger on {np.sum(worse > tol)} "
                  "problems", file=sys.stderr)
            failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
