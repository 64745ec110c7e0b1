"""``pamleg design`` end to end: candidates per second from the command itself, one worker.

1. **The command.**  The installed ``pamleg design SPEC --samples N --workers 1
   --json`` (a subprocess, timed from outside and by its own ``rate``), on a
   3-muscle spec (``muscle.bi.l0`` varied on ``biarticular``, every muscle
   ``ok``, realised fraction and peak pressure), three times: the best run.
   Target: >= 10^4 candidates/s from the command.
2. **Beside it, in the same run:** the batched evaluation alone
   (:func:`pamleg.design.evaluate.evaluate_batch` on the same candidates in
   this process, warmed up) and one candidate read and planned alone
   (``fast=False``): what the command adds to the kernel, and the ratio.
3. **Static objectives, torque on, 3 and 5 muscles** (the two specs of
   ``bench_design.py``, segments varied: every candidate has its own take-off
   and torque): candidates/s per core and the 5-muscle rate as a fraction of
   the 3-muscle one, and the active-set iterations per take-off sample of each
   plan.  Targets: >= 10^4/s, and >= 0.8x.
4. **Coverage:** specs outside the batched path before (``pam.p_max``, the
   ``[takeoff]`` keys, Chou's law keys ``alpha0_deg`` and ``max_contraction``,
   on 3 and 5 muscles): batched against one by one, and whether the verdicts,
   lines and figures are the same (1e-9).  Target: >= 2,000/s.

``--before SRC``: also time the command and the static rates with the
``pamleg`` package found in the folder SRC (e.g. an exported earlier commit's
``src``), in the same run, for the speed-up.  Prints numbers; never fails on
time; exits 1 only if the command's front differs from the in-process one.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

SPEC = """base = "biarticular"
[vary]
"muscle.bi.l0" = [0.325, 0.335]
[constraints]
muscles_ok = true
[objectives]
realised_fraction = "max"
peak_pressure = "min"
"""

_STATIC = r"""
import json, sys, time
import numpy as np
sys.path.insert(0, {bench!r})
from bench_design import SPECS
from bench_design_command import batched_rate, iterations_per_sample
from pamleg.design import sample_parameters
from pamleg.io.designspec import spec_from_dict
out = {{}}
for name, doc in SPECS.items():
    spec = spec_from_dict(doc, "<" + name + ">")
    out[name] = batched_rate(spec, sample_parameters(spec, {n}, 1))
    out[name + " iterations"] = iterations_per_sample(spec, sample_parameters(spec, 1000, 1))
print(json.dumps(out))
"""


def iterations_per_sample(spec, X) -> list[float]:  # noqa: ANN001
    """Active-set iterations per take-off sample of the stiffness plan and of the torque plan."""
    import numpy as np

    from pamleg.design.evaluate import design_base, foot_stiffness_target
    from pamleg.design.fastlegs import candidate_batch
    from pamleg.design.static import static_metrics

    base = design_base(spec)
    batch, _, _ = candidate_batch(spec, X, np.arange(X.shape[0]), base=base.fast)
    K_F = foot_stiffness_target(spec, base.fast.leg, batch.t.reshape(-1, batch.t.shape[-1])[0])
    per = batch.size * batch.t.shape[-1]
    stiff = static_metrics(batch, K_F, torque=False).iterations.sum() / per
    both = static_metrics(batch, K_F, torque=True).iterations.sum() / per
    return [float(stiff), float(both - stiff)]


def batched_rate(spec, X) -> float:  # noqa: ANN001
    """Candidates per CPU second of the batched evaluation of `X`: warmed, best of three."""
    import numpy as np

    from pamleg.design.evaluate import evaluate_batch

    evaluate_batch(spec, X[:64], 0)
    best = np.inf
    for _ in range(3):
        t0 = time.process_time()
        evaluate_batch(spec, X, 0)
        best = min(best, time.process_time() - t0)
    return X.shape[0] / best


def _python(src: str | None) -> tuple[list[str], dict[str, str]]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = src
    return [sys.executable], env


def _command(spec: Path, n: int, src: str | None) -> tuple[float, float, dict]:
    """Best of three runs: (the command's own rate, the rate from outside, its JSON)."""
    py, env = _python(src)
    best = (0.0, 0.0, {})
    for _ in range(3):
        t0 = time.perf_counter()
        run = subprocess.run(py + ["-c", "import sys; from pamleg.cli import main; "
                                   "sys.exit(main())", "design", str(spec), "--samples", str(n),
                                   "--workers", "1", "--json"],
                             env=env, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        doc = json.loads(run.stdout)
        if doc["rate"] > best[0]:
            best = (float(doc["rate"]), n / wall, doc)
    return best


def _static(n: int, src: str | None) -> dict[str, float]:
    py, env = _python(src)
    code = _STATIC.format(bench=str(Path(__file__).parent), n=n)
    run = subprocess.run(py + ["-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


def _in_process(spec_path: Path, n: int) -> tuple[float, float, list[int]]:
    from pamleg.design import sample_parameters
    from pamleg.design.evaluate import evaluate_batch
    from pamleg.design.run import run_design
    from pamleg.io.designspec import load_spec

    spec = load_spec(spec_path)
    X = sample_parameters(spec, n, 0)
    rate = batched_rate(spec, X)
    t0 = time.process_time()
    evaluate_batch(spec, X[:200], 0, fast=False)
    one = (time.process_time() - t0) / 200
    front = sorted(int(i) for i in run_design(spec, n, 0, inline=True).pareto)
    return rate, 1.0 / one, front


_FIGURES = {"realised_fraction": "max", "torque_fraction": "max", "peak_pressure": "min"}
#: Specs outside the batched path before: the keys, laws' keys and take-off it now covers.
COVERAGE = {
    "pam.p_max and segments.l1": {
        "base": "biarticular", "vary": {"pam.p_max": [4e5, 8e5], "segments.l1": [0.24, 0.26]}},
    "take-off keys (duration, lift-off point, jump height)": {
        "base": "biarticular",
        "vary": {"takeoff.duration": [0.35, 0.45], "takeoff.liftoff": [[0.015, 0.50],
                                                                       [0.025, 0.515]],
                 "takeoff.jump_height": [0.03, 0.07]}},
    "take-off keys, 5 muscles": {
        "base": "antagonistic",
        "vary": {"takeoff.duration": [0.35, 0.45], "takeoff.start": [[0.0, 0.375],
                                                                     [0.004, 0.39]],
                 "takeoff.jump_distance": [0.05, 0.15]}},
    "Chou's law keys ([pam] alpha0_deg, max_contraction)": {
        "base": "biarticular",
        "vary": {"pam.alpha0_deg": [25.0, 35.0], "pam.max_contraction": [0.15, 0.3]}},
    "Chou's law keys, 5 muscles": {
        "base": "antagonistic",
        "vary": {"pam.alpha0_deg": [25.0, 35.0], "pam.max_contraction": [0.15, 0.3]}},
}


def _coverage(n: int) -> None:
    """The specs of :data:`COVERAGE`: batched against one by one (the path before), torque on."""
    import numpy as np

    from pamleg.design import sample_parameters
    from pamleg.design.evaluate import evaluate_batch
    from pamleg.io.designspec import spec_from_dict

    for name, doc in COVERAGE.items():
        spec = spec_from_dict({**doc, "constraints": {"muscles_ok": True},
                               "objectives": _FIGURES}, f"<{name}>")
        X = sample_parameters(spec, n, 2)
        rate = batched_rate(spec, X)
        t0 = time.process_time()
        slow = evaluate_batch(spec, X[:100], 0, fast=False)
        one = 100 / (time.process_time() - t0)
        fast = evaluate_batch(spec, X[:100], 0)
        same = (np.array_equal(fast.status, slow.status) and fast.reasons == slow.reasons
                and np.allclose(fast.metrics, slow.metrics, rtol=1e-9, atol=1e-9,
                                equal_nan=True))
        print(f"  {name}: {rate:,.0f}/s batched, {one:,.0f}/s one by one (the path before): "
              f"{rate / one:.0f}x (target >= 2,000/s); {np.mean(fast.status == 0):.0%} "
              f"accepted; same verdicts, lines and figures: {same}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer candidates")
    p.add_argument("--before", metavar="SRC", help="an earlier pamleg's src folder")
    args = p.parse_args(argv)
    n = 16384 if args.quick else 65536
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.toml"
        spec.write_text(SPEC)
        print(f"pamleg design, 3 muscles (muscle.bi.l0 varied), {n} candidates, --workers 1:")
        rate, outside, doc = _command(spec, n, None)
        kernel, one, front = _in_process(spec, n)
        same = sorted(m["index"] for m in doc["pareto"]) == front
        print(f"  the command: {rate:,.0f} candidates/s by its own clock, {outside:,.0f}/s "
              f"with its start (target >= 10^4/s); front {len(front)}, same as in-process: "
              f"{same}")
        print(f"  the batched evaluation alone: {kernel:,.0f}/s per core (the command reaches "
              f"{rate / kernel:.2f}x of it); one candidate alone {one:,.0f}/s "
              f"({rate / one:,.0f}x)")
        if args.before:
            b_rate, b_outside, _ = _command(spec, n, args.before)
            print(f"  before ({args.before}): {b_rate:,.0f}/s by its own clock, "
                  f"{b_outside:,.0f}/s with its start: now {rate / b_rate:.1f}x")
    ns = 2000 if args.quick else 10_000
    print(f"static objectives, torque on, segments varied ({ns} candidates, one core):")
    now = _static(ns, None)
    rates = {k: v for k, v in now.items() if not k.endswith("iterations")}
    three, five = rates.values()
    for name, r in rates.items():
        stiff, torque = now[name + " iterations"]
        print(f"  {name}: {r:,.0f} candidates/s; active-set iterations per sample: "
              f"{stiff:.3f} (stiffness plan), {torque:.3f} (torque plan)")
    print(f"  5 muscles / 3 muscles: {five / three:.2f}x (targets >= 10^4/s and >= 0.8x)")
    print("specs outside the batched path before, torque on, one core:")
    _coverage(ns)
    if args.before:
        then = _static(ns, args.before)
        for name, r in then.items():
            if name.endswith("iterations"):
                print(f"  before, {name} per sample: {r[0]:.3f} and {r[1]:.3f}")
            else:
                print(f"  before, {name}: {r:,.0f}/s: now {now[name] / r:.2f}x")
        b3, b5 = (v for k, v in then.items() if not k.endswith("iterations"))
        print(f"  before, 5 muscles / 3 muscles: {b5 / b3:.2f}x")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
