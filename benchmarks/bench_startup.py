"""The command line's start: wall and CPU time of short commands against ``import numpy``.

Times, as fresh processes, ``python -c "import numpy"`` (the baseline),
``pamleg --version``, ``pamleg --help`` and ``pamleg stiffness`` at one posture
on the reference leg.  Each round runs the four in turn (so a change in the
machine's load touches all of them alike), after one round of warm-up that
fills the bytecode caches; prints the median over the rounds of each, and its
ratio to the baseline's median in the same run.  Targets: ``--version`` and
``--help`` within 2x the baseline, ``stiffness`` within 3x.  Also prints the
machine (cores, load average).  Never fails on time.

Usage: ``python benchmarks/bench_startup.py [--repeats R]``
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

STIFFNESS = ["stiffness", "--leg", "reference", "--knee-deg", "-60", "--hip-deg", "30",
             "--p-knee-mpa", "0.3", "--p-hip-mpa", "0.3"]


def _pamleg() -> list[str]:
    script = Path(sys.executable).with_name("pamleg")
    return [str(script)] if script.exists() else [sys.executable, "-m", "pamleg.cli"]


#: (label, argv, target as a multiple of the baseline; None for the baseline)
CASES = [
    ('python -c "import numpy"', [sys.executable, "-c", "import numpy"], None),
    ("pamleg --version", _pamleg() + ["--version"], 2.0),
    ("pamleg --help", _pamleg() + ["--help"], 2.0),
    ("pamleg stiffness (one posture)", _pamleg() + STIFFNESS, 3.0),
]


def _run(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one process running `argv`."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=15, help="timed rounds (default 15)")
    args = p.parse_args(argv)
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"machine: {os.cpu_count()} cores, {platform.machine()}, Python "
          f"{platform.python_version()}, load average {load} (1, 5, 15 min)")
    for _, cmd, _ in CASES:  # warm-up: bytecode caches, the page cache
        _run(cmd)
    walls: dict[str, list[float]] = {label: [] for label, _, _ in CASES}
    cpus: dict[str, list[float]] = {label: [] for label, _, _ in CASES}
    for _ in range(args.repeats):
        for label, cmd, _ in CASES:
            wall, cpu = _run(cmd)
            walls[label].append(wall)
            cpus[label].append(cpu)
    base = statistics.median(walls[CASES[0][0]])
    print(f"median of {args.repeats} rounds: wall s (ratio to the baseline; target), CPU s")
    for label, _, target in CASES:
        wall, cpu = statistics.median(walls[label]), statistics.median(cpus[label])
        ratio = wall / base
        goal = "baseline" if target is None else (
            f"target <= {target:g}x: {'met' if ratio <= target else 'NOT met'}")
        print(f"  {label:32s} {wall:6.3f} s  {ratio:4.2f}x ({goal})  CPU {cpu:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
