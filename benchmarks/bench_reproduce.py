"""``pamleg reproduce`` on the reference leg as a cold process: wall time in seconds.

Target (with the Dynamics section; 15 s before it was added): under
60 s on a 2-core machine after set-up.  Each run is a
fresh interpreter (imports, Matplotlib, every computation, every figure, the
report), writing into a new temporary folder.  Prints numbers; never fails on
time.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = 3


def _command() -> list[str]:
    script = Path(sys.executable).with_name("pamleg")
    return [str(script)] if script.exists() else [sys.executable, "-m", "pamleg.cli"]


def main() -> None:
    times = []
    for _ in range(REPEATS):
        out = Path(tempfile.mkdtemp(prefix="pamleg-bench-"))
        try:
            t0 = time.perf_counter()
            subprocess.run(_command() + ["reproduce", "--out", str(out)], check=True,
                           stdout=subprocess.DEVNULL)
            times.append(time.perf_counter() - t0)
            n = sum(1 for _ in out.iterdir())
            size = sum(p.stat().st_size for p in out.iterdir()) / 1e6
        finally:
            shutil.rmtree(out, ignore_errors=True)
    print(f"pamleg reproduce, cold process, reference leg: best {min(times):.2f} s, "
          f"median {sorted(times)[len(times) // 2]:.2f} s over {REPEATS} runs "
          f"({n} files, {size:.1f} MB; target < 60 s)")


if __name__ == "__main__":
    main()
