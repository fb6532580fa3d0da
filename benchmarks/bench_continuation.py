"""Continuation benchmark: figures printed with the machine, nothing asserted.

    python benchmarks/bench_continuation.py            # all
    python benchmarks/bench_continuation.py --quick    # the target case only

Target: a branch over w_bar from 0.3 to 3 with at least 200 points in under 30 s.

1. The SDOF-like gear oscillator (lateral DOFs decoupled; softening primary resonance with two
   folds, two period doublings): the period-1 branch over 0.3..3, then the period-2 branch
   switched onto at its first period-doubling point.
2. The coupled 10-state model of ``tests/conftest.py`` (BASE: stiffness fluctuation, friction,
   lateral coupling), the period-1 branch over 0.3..3.
3. The ``paper`` preset (physical), the period-1 branch over the w_bar range 0.3..3 mapped to
   driving-gear speed.
Each figure: wall time (the first call includes nothing to compile: a warm-up orbit runs
first), points, map evaluations (one period-1 integration each; half carry the 10 tangent
vectors), and the time per point.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import print_machine

import geardyn
from geardyn.continuation import continue_orbit, find_orbit, switch_branch

SDOF = {"k11": 4.0, "k22": 4.0, "k33": 4.0, "k44": 4.0, "xi11": 0.1, "xi22": 0.1,
        "xi33": 0.1, "xi44": 0.1, "xi55": 0.03, "k25": 0.0, "k45": 0.0, "mu": 0.0, "ka": 0.0,
        "phi": 0.0, "Fm": 0.1, "ea": 0.1, "eb": 0.0, "phia": 0.0, "phib": 0.0}
BASE = {"k11": 0.8, "k22": 1.2, "k33": 0.9, "k44": 1.4, "xi11": 0.02, "xi22": 0.02,
        "xi33": 0.02, "xi44": 0.02, "xi55": 0.05, "k25": 0.4, "k45": 0.3, "mu": 0.05,
        "ka": 0.2, "phi": 0.0, "Fm": 0.1, "ea": 0.2, "eb": 0.03, "phia": 0.0, "phib": 0.5}


def report(name, br, wall):
    kinds = {}
    for b in br.bifurcations:
        kinds[b.kind] = kinds.get(b.kind, 0) + 1
    print(f"{name}: {wall:6.2f} s, {len(br)} points ({int(br.stable.sum())} stable), "
          f"{br.counters['map_evaluations']} map evaluations, "
          f"{1e3 * wall / max(len(br), 1):.2f} ms/point; bifurcations {kinds or 'none'}; "
          f"{br.stop_reason}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the target case")
    args = ap.parse_args(argv)
    print_machine()
    sdof = geardyn.load({"nondimensional": SDOF})
    find_orbit(sdof, omega=1.0)  # warm-up (compiled kernels loaded from the cache)
    t0 = time.perf_counter()
    br = continue_orbit(sdof, omega=(0.3, 3.0))
    wall = time.perf_counter() - t0
    report("SDOF oscillator, period-1 branch over w_bar 0.3..3 (target: >= 200 points < 30 s)",
           br, wall)
    if args.quick:
        return 0
    pd = next(b for b in br.bifurcations if b.kind == "period-doubling")
    t0 = time.perf_counter()
    ch = switch_branch(br, pd)
    report(f"SDOF oscillator, period-2 branch from the period doubling at {pd.value:.6f}", ch,
           time.perf_counter() - t0)
    base = geardyn.load({"nondimensional": BASE})
    t0 = time.perf_counter()
    br = continue_orbit(base, omega=(0.3, 3.0))
    report("coupled 10-state case (conftest BASE), period-1 branch over w_bar 0.3..3", br,
           time.perf_counter() - t0)
    paper = geardyn.load("paper")
    lo, hi = paper.speed_from_omega(0.3), paper.speed_from_omega(3.0)
    t0 = time.perf_counter()
    br = continue_orbit(paper, speed=(lo, hi))
    report(f"paper preset, period-1 branch over {lo:.0f}..{hi:.0f} rpm (w_bar 0.3..3)", br,
           time.perf_counter() - t0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
