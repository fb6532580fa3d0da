"""Wall time of ``geardyn paper``, cold and warm: figures printed, nothing asserted.

    python benchmarks/bench_paper.py              # full and --reduced, cold then warm twice
    python benchmarks/bench_paper.py --reduced    # --reduced only

Cold: an empty numba compile cache (``NUMBA_CACHE_DIR`` set to a new folder), as on the first run
after an install, so every compiled kernel the report uses is compiled first. Warm: the same
cache, filled by the cold run. The machine's load average is printed first (1, 5 and 15 minutes,
``machine.print_machine``), and beside each time the 1-minute load average before the run and
its range during the run (sampled every second): on a shared machine the times grow with the
load, so a figure is quoted with the load it was measured under. The load during a run counts
the run itself too (up to one per thread it keeps busy).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import LoadDuring, print_machine


def bench_paper(reduced: bool) -> list[float]:
    times = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold (empty compile cache)", "warm (cached)", "warm (cached)"):
            with tempfile.TemporaryDirectory() as out:
                cmd = [sys.executable, "-m", "geardyn.cli", "paper", "--quiet", "--out",
                       str(Path(out) / "paper")] + (["--reduced"] if reduced else [])
                with LoadDuring() as load:
                    t0 = time.perf_counter()
                    subprocess.run(cmd, env=env, check=True, capture_output=True)
                    times.append(time.perf_counter() - t0)
            print(f"'geardyn paper{' --reduced' if reduced else ''}' {label}: "
                  f"{times[-1]:.1f} s (load average {load})", flush=True)
    return times


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reduced", action="store_true", help="only the --reduced report")
    args = ap.parse_args()
    print_machine()
    if not args.reduced:
        bench_paper(False)
    bench_paper(True)


if __name__ == "__main__":
    main()
