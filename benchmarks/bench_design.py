"""Design search speed: static objectives per core, 1 -> 2 workers, the landing's cost.

1. **Static objectives, one core.**  :func:`pamleg.design.evaluate.evaluate_batch`
   (the batched path: candidates validated and planned vectorised across the
   batch) on 10^4 candidates of a spec on the bi-articular leg (3 muscles)
   and one on the antagonistic leg (5 muscles), 201 take-off samples each,
   every static figure (realised and torque fractions, error, peak pressure,
   muscle states, stiffness reach); beside it, in the same run, the
   candidate-by-candidate path (the leg reader and ``plan_takeoff_pressures``
   per candidate) on a few hundred of the same candidates: the ratio.
   Target: >= 10^4 candidates/s per core.
2. **Scaling.**  :func:`pamleg.design.run.run_design` on a local Dask cluster
   of 1 and of 2 worker processes (started and warmed before the clock),
   the same candidates; the speed-up.  Target: >= 1.7x.
3. **Landing.**  The landing objective's cost per candidate (the candidate's
   own planned jump and a 6-trial landing grid in MuJoCo), and the wall time
   a 10^5-candidate search would need on N cores from the measured rates.

Prints numbers; exits 1 only if the batched and candidate-by-candidate paths
disagree.  Never fails on time.  ``--quick``: fewer candidates.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from pamleg.design import sample_parameters  # noqa: E402
from pamleg.design.evaluate import evaluate_batch  # noqa: E402
from pamleg.design.run import run_design  # noqa: E402
from pamleg.io.designspec import spec_from_dict  # noqa: E402

STATIC = {"realised_fraction": "max", "torque_fraction": "max", "error_mean": "min",
          "peak_pressure": "min"}
SPECS = {
    "bi-articular, 3 muscles": {
        "base": "biarticular",
        "vary": {"segments.l1": [0.24, 0.26], "muscle.bi.l0": [0.325, 0.335],
                 "muscle.bi.insertion.at": [[0.035, 0.012], [0.040, 0.016]],
                 "spring.knee.k": [0.0, 1.0], "spring.hip.k": [0.0, 1.0]},
        "constraints": {"muscles_ok": True, "knee_stiffness": [5.0, 6.0]},
        "objectives": STATIC},
    "antagonistic, 5 muscles": {
        "base": "antagonistic",
        "vary": {"segments.l1": [0.24, 0.26], "muscle.bi.insertion.at": [[0.03, 0.0],
                                                                          [0.05, 0.02]],
                 "spring.knee.k": [0.0, 1.0]},
        "constraints": {"muscles_ok": True},
        "objectives": STATIC},
}


def _static(name: str, doc: dict, n: int, n_slow: int) -> bool:
    spec = spec_from_dict(doc, f"<{name}>")
    X = sample_parameters(spec, n, 1)
    evaluate_batch(spec, X[:64], 0)  # compile and warm up
    best = np.inf
    for _ in range(3):
        t0 = time.process_time()
        fast = evaluate_batch(spec, X, 0)
        best = min(best, time.process_time() - t0)
    t0 = time.process_time()
    slow = evaluate_batch(spec, X[:n_slow], 0, fast=False)
    t_slow = (time.process_time() - t0) / n_slow
    rate = n / best
    ok = (np.array_equal(fast.status[:n_slow], slow.status)
          and np.allclose(fast.metrics[:n_slow], slow.metrics, rtol=1e-9, atol=1e-9,
                          equal_nan=True))
    print(f"  {name}: {rate:,.0f} candidates/s per core ({1e6 / rate:.1f} us each, "
          f"{n} candidates, {np.mean(fast.status == 0):.0%} accepted by the reader); "
          f"one by one {1 / t_slow:,.0f}/s: {rate * t_slow:,.0f}x; paths agree: {ok}")
    return ok


def _scaling(n: int) -> None:
    from distributed import Client, LocalCluster

    spec = spec_from_dict(SPECS["bi-articular, 3 muscles"], "<scaling>")
    times = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=logging.ERROR) as c, \
                Client(c) as client:
            run_design(spec, 256, 9, client=client, inline=False)  # warm the workers
            t0 = time.perf_counter()
            r = run_design(spec, n, 1, client=client, inline=False)
            times[workers] = time.perf_counter() - t0
            print(f"  {workers} worker(s): {n} candidates in {times[workers]:.2f} s, "
                  f"{n / times[workers]:,.0f}/s, {r.evaluated} evaluated, "
                  f"{int(r.feasible.sum())} feasible, front {r.pareto.size}")
    print(f"  speed-up 1 -> 2 workers: {times[1] / times[2]:.2f}x (target >= 1.7x)")


def _landing(n: int, static_rate: float | None) -> None:
    doc = dict(SPECS["bi-articular, 3 muscles"])
    doc = {**doc, "constraints": {}, "objectives": {"landing_stable_fraction": "max",
                                                    "realised_fraction": "max"},
           "landing": {"theta_e_deg": [75.0, 90.0, 105.0], "ratios": [1.0, 2.0]}}
    spec = spec_from_dict(doc, "<landing>")
    X = sample_parameters(spec, n, 3)
    evaluate_batch(spec, X[:1], 0)
    t0 = time.process_time()
    o = evaluate_batch(spec, X, 0)
    per = (time.process_time() - t0) / max(1, int(np.sum(o.status == 0)))
    print(f"  landing objective: {per:.2f} s CPU per candidate ({spec.landing.trials} trials "
          f"and its own planned jump; {int(np.sum(o.status == 0))} of {n} candidates)")
    for cores in (1, 2, 16, 64, 256):
        wall = 1e5 * per / cores
        print(f"  10^5 candidates with landing on {cores:>3} cores: {wall / 3600:8.2f} h"
              + ("" if static_rate is None else
                 f" (static objectives alone: {1e5 / static_rate / cores:.1f} s)"))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer candidates")
    args = p.parse_args(argv)
    n = 2000 if args.quick else 10_000
    print("static objectives, one core:")
    ok = all(_static(k, v, n, 50 if args.quick else 200) for k, v in SPECS.items())
    print("scaling on a local Dask cluster:")
    _scaling(20_000 if args.quick else 100_000)
    print("landing:")
    _landing(4 if args.quick else 12, None)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
