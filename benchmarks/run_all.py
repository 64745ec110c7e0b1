"""Run every ``benchmarks/bench_*.py`` in turn, each in its own process, and print its output.

Each benchmark runs in a fresh interpreter (so one's JIT caches, thread pools
or memory do not colour the next) with this interpreter and the arguments
given here passed on.  Benchmarks print numbers and never fail on time; this
script exits 1 only if a benchmark exits non-zero, which a benchmark does
when two of its paths give different numbers.

Usage: ``python benchmarks/run_all.py [-k SUBSTRING] [-- ARGS...]`` (``make bench``)
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("-k", default="", metavar="SUBSTRING",
                   help="run only the benchmarks whose file name contains SUBSTRING")
    p.add_argument("args", nargs="*", help="arguments passed to every benchmark (after --)")
    args = p.parse_args(argv)
    scripts = [s for s in sorted(HERE.glob("bench_*.py")) if args.k in s.name]
    if not scripts:
        print(f"no benchmarks/bench_*.py matches {args.k!r}", file=sys.stderr)
        return 2
    failed = []
    for script in scripts:
        print(f"=== {script.name} ===", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.run([sys.executable, str(script), *args.args]).returncode
        print(f"=== {script.name}: exit {rc}, {time.perf_counter() - t0:.1f} s ===\n", flush=True)
        if rc != 0:
            failed.append(script.name)
    if failed:
        print(f"benchmarks that exited non-zero: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
