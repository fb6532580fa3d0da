"""Sweep benchmarks: figures printed with the machine, nothing asserted.

    python benchmarks/bench_sweep.py            # full: 400 speeds x 800 periods x 128 steps
    python benchmarks/bench_sweep.py --quick    # smaller, for development
    python benchmarks/bench_sweep.py --planning # only 5.

1. Throughput of ``geardyn.sweep`` (independent, RK4, 128 steps per period) in RK4 steps/s:
   400 points x (200 transient + 600 kept) periods = 4.1e7 steps. Target >= 1e7 steps/s.
   Beside it, the kernels alone on the same lanes, per core (one thread, CPU time): the
   generated block kernel the sweeps run against geardyn 0.1's lane-by-lane and block kernels
   (benchmarks/baseline/), target >= 2x the lane-by-lane kernel; and the pair
   beside a two-stage train (4 bodies, 2 meshes, 1 shaft) on the generated kernel, in steps per
   CPU second (target: the train at >= 10 / its state count times the pair's rate).
2. Peak memory (max RSS of a fresh process) of that sweep for 200, 800 and 3200 periods: flat,
   and < 500 MB.
3. Side by side with ``scipy.integrate.solve_ivp`` (DOP853 on the same compiled right-hand
   side, no event handling: the plain way) on a subset of periodic points, at matched accuracy
   of the Poincare samples: both against an rtol 1e-12 event-locating reference; scipy's rtol
   is the loosest of 1e-3..1e-11 that is at least as accurate as the sweep's RK4.
4. The adaptive method in the sweep: the loosest rtol that matches RK4's Poincare accuracy,
   and its cost per point.
5. Planning overhead of a 20,000-point w_bar sweep (everything before the first chunk runs:
   checks, steps check, plan, hash, transient check) with the RK4 steps check once per parameter set, against
   the same planning with the check made at every point (as before), and the time until the
   progress callback is first called.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline import pair_kernels_v01
from machine import print_machine

import geardyn
from geardyn.model.pair import pair_system
from geardyn.numerics import integrators
from geardyn.numerics.codegen import BLOCK
from geardyn.numerics.compiled import kernels
from geardyn.numerics.integrators import raise_for_status
from geardyn.numerics.integrators.rk4 import check_steps


#: the coupled case of the core tests: contact loss, friction, stiffness fluctuation
CASE = {"k11": 0.8, "k22": 1.2, "k33": 0.9, "k44": 1.4, "xi11": 0.02, "xi22": 0.02,
        "xi33": 0.02, "xi44": 0.02, "xi55": 0.05, "k25": 0.4, "k45": 0.3, "mu": 0.05,
        "ka": 0.2, "phi": 0.0, "Fm": 0.1, "ea": 0.2, "eb": 0.03, "phia": 0.0, "phib": 0.5}
CFG = {"nondimensional": CASE}
OMEGA = (0.5, 2.0)


def sweep_throughput(n, periods, transient, repeats=2):
    geardyn.sweep(CFG, omega=(*OMEGA, 4), periods=2, transient=0, samples=1)  # compile
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        ds = geardyn.sweep(CFG, omega=(*OMEGA, n), periods=periods, transient=transient,
                           steps_per_period=128)
        best = min(best, time.perf_counter() - t0)
    steps = n * (periods + transient) * 128
    return steps / best, best, ds


def baseline_kernels():
    """geardyn 0.1's pair kernels (frozen under benchmarks/baseline/), compiled once."""
    return pair_kernels_v01()


def kernel_comparison(n, periods, transient, repeats=5):
    """On the same lanes: the generated block kernel the sweeps use (inner loops vectorised
    across lanes, through the registry's RK4 ``run_lanes``) against geardyn 0.1's lane-by-lane
    kernel (scalar arithmetic per lane) and its block kernel.

    Per core: one numba thread for the comparison, CPU time (``time.process_time``), the three
    kernels taking turns over the repeats and the best of each kept, so a shared, busy machine
    slows all three alike rather than whichever ran while it was busiest."""
    import numba
    old = baseline_kernels()
    nd = geardyn.load(CFG).nondim
    system = pair_system(nd)
    om = np.linspace(*OMEGA, n)
    P = old.pack_lanes([old.pack(nd, float(w)) for w in om])
    rk4 = integrators.get("rk4")
    options = rk4.options(steps_per_period=128)

    def run(kind):
        if kind == "generated":
            t0 = time.process_time()
            r = rk4.run_lanes([system], om, periods=periods, transient=transient,
                              options=options, n_poincare=64, check=False)
            return time.process_time() - t0, r.final
        Q = np.tile(nd.static_equilibrium(), (n, 1)).astype(float)
        poinc = np.zeros((n, 64, 10))
        stats = np.zeros((n, old.NSTATS))
        status = np.zeros(n, dtype=np.int64)
        fail = np.zeros(n)
        t0 = time.process_time()
        if kind == "lane":
            old.rk4_lanes(Q, P, 128, transient, periods, 64, False, np.zeros((n, 0, 10)), poinc,
                          stats, status, fail, np.zeros((n, 1)), np.zeros((n, 0)), True)
        else:
            old.rk4_block_lanes(Q, P, 128, transient, periods, 64, poinc, stats, status, fail,
                                True)
        return time.process_time() - t0, Q

    kinds = ("lane", "block", "generated")
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        finals = {kind: run(kind)[1] for kind in kinds}  # compiles on first use
        best = dict.fromkeys(kinds, math.inf)
        for _ in range(repeats):
            for kind in kinds:
                best[kind] = min(best[kind], run(kind)[0])
    finally:
        numba.set_num_threads(threads)
    out = {kind: n * (periods + transient) * 128 / best[kind] for kind in kinds}
    # geardyn 0.1's two kernels agree bit for bit; the generated one takes the split steps
    # differently (unsplit steps bit-identical, split ones to rounding): its largest difference
    same = np.array_equal(finals["lane"], finals["block"])
    diff = float(np.max(np.abs(finals["generated"] - finals["lane"])))
    return out, same, diff


def two_stage_train():
    """The two-stage train of the throughput target: 4 bodies (pinion1, gear1 = pinion2 on a flexible shaft,
    gear2), 2 meshes, 1 shaft: examples/two_stage.toml without its motor rotor and input shaft
    (6 states in relative coordinates)."""
    import tomllib
    cfg = tomllib.loads((Path(__file__).resolve().parents[1] / "examples" / "two_stage.toml")
                        .read_text())
    cfg.pop("rotor")
    cfg["shaft"] = [sh for sh in cfg["shaft"] if sh["name"] != "input_shaft"]
    cfg["train"]["input"] = "pinion1"
    cfg["case"]["name"] = "two-stage (4 bodies)"
    return geardyn.load(cfg)


def train_throughput(n, pair_steps, repeats=3):
    """RK4 steps/s of the generated block kernel (``run_lanes``, statistics and crossing splits
    included) on the pair (CASE) and on the two-stage train, each over n lanes and about the
    same number of steps; the target is a train rate of at least 10 / (its state count) times
    the pair's."""
    rk4 = integrators.get("rk4")
    options = rk4.options(steps_per_period=128)
    out = {}
    for label, model, omegas in (
            ("pair", geardyn.load(CFG), np.linspace(*OMEGA, n)),
            ("two-stage train", two_stage_train(), np.linspace(0.3, 1.2, n))):
        system = model.system
        probe = rk4.run_lanes([system], omegas[:1], periods=1, transient=0, options=options,
                              n_poincare=1, check=False)
        per_T = int(probe.options["steps_per_period_T"])
        periods = max(2, round(pair_steps / per_T))
        best = math.inf
        for _ in range(repeats):
            t0 = time.process_time()
            r = rk4.run_lanes([system], omegas, periods=periods, transient=0, options=options,
                              n_poincare=1, check=False)
            best = min(best, time.process_time() - t0)
        out[label] = {"states": len(system.state_names), "meshes": len(system.meshes),
                      "steps": n * periods * per_T, "rate": n * periods * per_T / best,
                      "split_share": float(np.mean(r.split_steps)) / (periods * per_T),
                      "diverged": int(np.count_nonzero(r.status))}
    return out


def peak_rss_mb(n, periods):
    code = ("import resource, geardyn, json;"
            f"geardyn.sweep({CFG!r}, omega={(*OMEGA, n)!r}, periods={periods}, transient=200);"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def plain_solve_ivp(nd, omega, periods, transient, rtol):
    """solve_ivp DOP853 on the full piecewise right-hand side, Poincare samples via t_eval."""
    from scipy.integrate import solve_ivp
    system = pair_system(nd)
    mod, lay = kernels(system)
    p = lay.pack(system, omega)
    out = np.zeros(10)

    def f(t, q):
        mod.rhs(t, q, p, out)
        return out.copy()
    T = 2 * math.pi / omega
    te = (transient + np.arange(1, periods + 1)) * T
    sol = solve_ivp(f, (0.0, te[-1]), np.array(nd.static_equilibrium()), method="DOP853",
                    rtol=rtol, atol=rtol * 1e-2, t_eval=te)
    return sol.y[8]


def matched_accuracy(ds_full, n_sub, periods, transient, rk4_per_point_period):
    nd = geardyn.load(CFG).nondim
    # a subset of the big sweep's period-1 points, spread over the range (accuracy of a
    # chaotic point is not defined: nearby trajectories diverge)
    p1 = ds_full["omega"].values[ds_full["classification"].values[0] == "period-1"]
    omegas = p1[np.linspace(0, p1.size - 1, n_sub).round().astype(int)]
    print(f"  subset w_bar = {', '.join(f'{w:.4f}' for w in omegas)}")
    ad = integrators.get("adaptive")
    ref = [raise_for_status(ad.run(pair_system(nd), float(w), periods=periods,
                                   transient=transient, options=ad.options(rtol=1e-12, atol=1e-14),
                                   store=False)).poincare[:, 8] for w in omegas]

    def sweep_points(**kw):
        dss = [geardyn.sweep(CFG, omega=(float(w), float(w), 1), periods=periods,
                             transient=transient, samples=periods, **kw) for w in omegas]
        return np.array([d["poincare_y"].values[0, 0] for d in dss])
    t0 = time.perf_counter()
    P = sweep_points(steps_per_period=128)
    t_rk4 = (time.perf_counter() - t0) / n_sub
    err_rk4 = max(np.max(np.abs(P[i] - ref[i])) for i in range(n_sub))
    print(f"  RK4 128 steps/period (sweep): max Poincare error {err_rk4:.2e} b, "
          f"{1e3 * t_rk4:.2f} ms per point ({periods + transient} periods)")
    rows = {}
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11):
        t0 = time.perf_counter()
        errs = [np.max(np.abs(plain_solve_ivp(nd, float(w), periods, transient, rtol) - r))
                for w, r in zip(omegas, ref)]
        rows[rtol] = (max(errs), (time.perf_counter() - t0) / n_sub)
        print(f"  solve_ivp DOP853 rtol {rtol:.0e}: max Poincare error {max(errs):.2e} b, "
              f"{rows[rtol][1]:.3f} s per point")
        if max(errs) <= err_rk4:
            break
    rtol_m, (e_m, t_m) = next(((r, v) for r, v in rows.items() if v[0] <= err_rk4),
                              list(rows.items())[-1])
    tot = periods + transient
    print(f"  matched: solve_ivp rtol {rtol_m:.0e} (error {e_m:.2e} <= {err_rk4:.2e}): "
          f"{1e6 * t_m / tot:.0f} us per point-period vs the full RK4 sweep's "
          f"{1e6 * rk4_per_point_period:.1f} us: sweep {t_m / tot / rk4_per_point_period:.0f}x "
          f"faster (on this {n_sub}-point subset alone, lanes idle: {t_m / t_rk4:.0f}x)")
    # adaptive method in the sweep at matched accuracy
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        t0 = time.perf_counter()
        PA = sweep_points(method="adaptive", rtol=rtol, atol=rtol * 1e-2, workers=1)
        ta = (time.perf_counter() - t0) / n_sub
        ea = max(np.max(np.abs(PA[i] - ref[i])) for i in range(n_sub))
        print(f"  adaptive sweep rtol {rtol:.0e}: max Poincare error {ea:.2e} b, "
              f"{1e3 * ta:.1f} ms per point (one core)")
        if ea <= err_rk4:
            print(f"  matched: adaptive {1e6 * ta / tot:.0f} us per point-period (one core) = "
                  f"{ta / tot / rk4_per_point_period:.1f}x the RK4 sweep (two cores)")
            break


def planning_overhead(n=20000, repeats=3):
    """Seconds spent planning an n-point sweep, now and with a steps check per point."""
    from geardyn.sweep import api as A
    model = geardyn.load(CFG)
    omega = (*OMEGA, n)

    def plan(per_point):
        t0 = time.perf_counter()
        st = A._settings(model, "independent", 800, None, None, "rk4", 128, None, None, False,
                         None)
        axis = A._axis(model, omega, None, None, None, None)
        if per_point:  # the former check: one eigenvalue problem per point
            for m, w in zip(axis["models"], axis["omegas"]):
                check_steps(m.system, float(w), st["steps_per_period"])
        else:
            A._check_steps(axis, st["steps_per_period"])
        A._meta(model, axis, st, A._plan(axis, st))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            A._check_transient(axis, st)
        return time.perf_counter() - t0

    plan(False)  # imports, first calls
    now = min(plan(False) for _ in range(repeats))
    before = min(plan(True) for _ in range(repeats))
    first = []

    class Stop(Exception):
        pass

    def progress(done, total):
        first.append(time.perf_counter() - t0)
        raise Stop
    t0 = time.perf_counter()
    try:
        geardyn.sweep(CFG, omega=omega, progress=progress)
    except Stop:
        pass
    return now, before, first[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--planning", action="store_true", help="only the planning overhead (5.)")
    args = ap.parse_args()
    print_machine()
    if args.planning:
        report_planning()
        return
    import numba
    print(f"numba {numba.__version__}, threading layer {numba.threading_layer()}, "
          f"{numba.get_num_threads()} threads")
    n, periods, transient = (100, 300, 100) if args.quick else (400, 600, 200)
    rate, wall, ds = sweep_throughput(n, periods, transient)
    print(f"1. sweep {n} points x {periods + transient} periods x 128 RK4 steps = "
          f"{n * (periods + transient) * 128:.3g} steps in {wall:.2f} s: "
          f"{rate / 1e6:.1f} M steps/s (target >= 10)")
    rates, same, diff = kernel_comparison(n, periods, transient)
    print(f"   kernels on the same lanes (one thread, CPU time, best of 5 taking turns): "
          f"geardyn 0.1 lane-by-lane {rates['lane'] / 1e6:.1f} "
          f"M steps/s, geardyn 0.1 block of {baseline_kernels().BLOCK} lanes in vector loops "
          f"{rates['block'] / 1e6:.1f} M steps/s (x{rates['block'] / rates['lane']:.2f}), "
          f"generated block of {BLOCK} lanes (the sweeps' kernel) "
          f"{rates['generated'] / 1e6:.1f} M steps/s (x{rates['generated'] / rates['lane']:.2f}"
          f"); final states: 0.1 block = 0.1 lane bit for bit: {same}, generated - 0.1 "
          f"max |difference| {diff:.1e} b")
    tr = train_throughput(n, (periods + transient) * 128 // 4)
    pr, tt = tr["pair"], tr["two-stage train"]
    target = 10.0 / tt["states"]
    print(f"   pair and a two-stage train (4 bodies, 2 meshes, 1 shaft) on the generated kernel, "
          f"{n} lanes, CPU time: pair ({pr['states']} states) {pr['rate'] / 1e6:.1f} M steps/s, "
          f"train ({tt['states']} states, {tt['meshes']} meshes) {tt['rate'] / 1e6:.1f} M "
          f"steps/s: x{tt['rate'] / pr['rate']:.2f} the pair's (target x{target:.2f} = 10 / "
          f"{tt['states']} states); split steps {pr['split_share']:.1%} / "
          f"{tt['split_share']:.1%} of the steps")
    counts = {}
    for c in ds["classification"].values.ravel():
        counts[c] = counts.get(c, 0) + 1
    print(f"   classifications: {json.dumps(counts)}")
    print(f"2. peak RSS of a fresh process, {n} points (target flat, < 500 MB):")
    for p in ((200, 800) if args.quick else (200, 800, 3200)):
        print(f"   {p:5d} kept periods: {peak_rss_mb(n, p):.0f} MB")
    sub = 3 if args.quick else 4
    per = 100 if args.quick else 300
    print(f"3./4. matched accuracy, {sub} periodic points, {per} kept + 100 transient periods:")
    matched_accuracy(ds, sub, per, 100, wall / (n * (periods + transient)))
    report_planning()


def report_planning(n=20000):
    now, before, first = planning_overhead(n)
    print(f"5. planning a {n}-point w_bar sweep (checks, steps check, plan, hash, transient "
          f"check): {now:.3f} s "
          f"with the steps check once per parameter set, {before:.2f} s with it at every point "
          f"(x{before / now:.0f}); progress first called after {first:.3f} s")


if __name__ == "__main__":
    main()
