"""The command line against its engine: where the time of a whole ``geardyn sweep`` goes.

    python benchmarks/bench_cli.py            # 400 points x 800 periods x 128 RK4 steps
    python benchmarks/bench_cli.py --quick    # 100 points x 200 periods

Prints, for the same sweep:
1. the whole command's wall time, cold (empty kernel-source and numba caches: everything
   generated and compiled) and warm (both caches filled by the cold run), best of ``--repeats``;
2. the warm breakdown, measured in a fresh process that does what the command does, step by
   step: import (the CLI and the layers a sweep needs), compile-cache load (the first call of
   the generated kernels: numba's start-up and the cached machine code), compute (the engine: every
   chunk's RK4 lanes, on the local threads), assemble (the labelled Dataset: classification, 0-1 test,
   engineering quantities), write (sweep.nc) and plot (bifurcation.png and
   frequency_response.png, with matplotlib's import);
3. the overhead of the command over its engine: warm wall time - compute (the target set for
   the command: about 0.6 s);
4. the floor of the stack: what a fresh process pays that imports numpy and numba, makes
   numba's first call of a cached function, writes a first xarray Dataset with h5netcdf and
   saves a first matplotlib figure (no geardyn), and the overhead beyond that floor.

Nothing is asserted; the machine is printed first. The figures of one run are noisy on a shared
machine: compare the rows of one run, not runs on different days.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import print_machine

ROOT = Path(__file__).resolve().parents[1]
CFG = str(ROOT / "examples" / "nondimensional.toml")

PHASES = r'''
import json, sys, time, tempfile
T = {}
def clock():
    return time.perf_counter(), time.process_time()
def since(c):
    w, p = clock()
    return [w - c[0], p - c[1]]
c = clock()
import geardyn.cli
from geardyn.commands import sweep as _cmd
from geardyn import load
from geardyn.sweep import api
from geardyn.sweep.dataset import save
import xarray
T["import"] = since(c)
N, P = int(sys.argv[1]), int(sys.argv[2])
model = load(sys.argv[3])
c = clock()
from geardyn.numerics import integrators
rk4 = integrators.get("rk4")
rk4.run_lanes([model.system], [1.0], periods=1, transient=0,
              options=rk4.options(steps_per_period=128), n_poincare=1, check=False)
T["compile-cache load"] = since(c)
acc = {"compute": [0.0, 0.0], "assemble": [0.0, 0.0]}
def wrap(fn, key):
    def timed(*a, **k):
        c0 = clock()
        try:
            return fn(*a, **k)
        finally:
            d = since(c0)
            acc[key][0] += d[0]
            acc[key][1] += d[1]
    return timed
api._run_local = wrap(api._run_local, "compute")
api.assemble = wrap(api.assemble, "assemble")
c = clock()
ds = api.sweep(model, omega=(0.5, 2.5, N), periods=P, transient=200, steps_per_period=128)
total = since(c)
T.update(acc)
T["checks and plan"] = [total[i] - acc["compute"][i] - acc["assemble"][i] for i in (0, 1)]
out = tempfile.mkdtemp()
c = clock()
save(ds, out, plots=False)
T["write"] = since(c)
c = clock()
from geardyn.plots import sweep as Pl
for name, fn in (("bifurcation.png", Pl.plot_bifurcation),
                 ("frequency_response.png", Pl.plot_frequency_response)):
    fn(ds).savefig(f"{out}/{name}", dpi=120)
T["plot"] = since(c)
print(json.dumps(T))
'''


#: what any command on this stack pays in a fresh process before doing its own work: the
#: imports, numba's first call of a cached function (its start-up), a first xarray Dataset
#: written with h5netcdf (with dask installed xarray imports dask.array and distributed on the
#: way) and a first matplotlib figure saved as PNG
FLOOR = r'''
import json, os, sys, tempfile, time
c = time.perf_counter(), time.process_time()
import numpy as np
import numba
@numba.njit(cache=True)
def f(x):
    return x + 1.0
f(1.0)
import xarray as xr
out = tempfile.mkdtemp()
xr.Dataset({"y": ("omega", np.arange(400.0))}, coords={"omega": np.arange(400.0)}).to_netcdf(
    os.path.join(out, "floor.nc"), engine="h5netcdf")
import matplotlib
matplotlib.use("Agg")
from matplotlib.figure import Figure
fig = Figure()
fig.add_subplot().plot(np.arange(400.0))
fig.savefig(os.path.join(out, "floor.png"), dpi=120)
print(json.dumps([time.perf_counter() - c[0], time.process_time() - c[1]]))
'''


def dask_installed() -> bool:
    import importlib.util
    return importlib.util.find_spec("dask") is not None


def command(n, periods, out):
    return [sys.executable, "-m", "geardyn.cli", "sweep", CFG, "--omega", "0.5", "2.5", str(n),
            "--periods", str(periods), "--transient", "200", "--out", out]


def timed_run(cmd, env) -> tuple[float, float]:
    """(wall, CPU = user + system) seconds of one child process."""
    import resource
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    w = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return w, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    n, periods = (100, 200) if a.quick else (400, 800)
    print_machine()
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):  # every module compiled from source again
        print("PYTHONDONTWRITEBYTECODE is set: no bytecode cache, every run compiles geardyn's "
              "modules and its generated kernel module from source (about 0.1 s more here)")
    print(f"geardyn sweep {Path(CFG).name} --omega 0.5 2.5 {n} --periods {periods} --transient "
          f"200 (128 RK4 steps per period: {n * (periods + 200) * 128 / 1e6:.1f} M steps)")
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, GEARDYN_KERNEL_DIR=f"{tmp}/kernels",
                   NUMBA_CACHE_DIR=f"{tmp}/numba")
        cold = timed_run(command(n, periods, f"{tmp}/out0"), env)
        warms = [timed_run(command(n, periods, f"{tmp}/out{i + 1}"), env)
                 for i in range(a.repeats)]
        warm = (min(w for w, _ in warms), min(c for _, c in warms))
        floors = []
        with tempfile.TemporaryDirectory() as ftmp:
            fenv = dict(env, NUMBA_CACHE_DIR=f"{ftmp}/numba")
            script = Path(ftmp) / "floor.py"  # numba caches functions of files only
            script.write_text(FLOOR)
            for _ in range(a.repeats + 1):  # the first fills the floor's own numba cache
                p = subprocess.run([sys.executable, str(script)], env=fenv, check=True,
                                   capture_output=True, text=True, cwd=ftmp)
                floors.append(json.loads(p.stdout.strip().splitlines()[-1]))
        floor = (min(f[0] for f in floors[1:]), min(f[1] for f in floors[1:]))
        rows = []
        for _ in range(a.repeats):
            p = subprocess.run([sys.executable, "-c", PHASES, str(n), str(periods), CFG],
                               env=env, check=True, capture_output=True, text=True)
            rows.append(json.loads(p.stdout.strip().splitlines()[-1]))
    best = {k: (min(r[k][0] for r in rows), min(r[k][1] for r in rows)) for k in rows[0]}
    print("                                                  wall [s]   CPU [s]")
    print(f"whole command, cold (generate + compile kernels) {cold[0]:8.2f} {cold[1]:9.2f}")
    print(f"whole command, warm (best of {a.repeats})                  {warm[0]:8.2f} "
          f"{warm[1]:9.2f}")
    print("warm breakdown (best of each phase over the runs):")
    for k, (w, c) in best.items():
        print(f"  {k:46s} {w:8.3f} {c:9.3f}")
    print(f"  {'sum':46s} {sum(v[0] for v in best.values()):8.3f} "
          f"{sum(v[1] for v in best.values()):9.3f}")
    print(f"overhead of the command over its engine (warm - compute): wall "
          f"{warm[0] - best['compute'][0]:.2f} s, CPU {warm[1] - best['compute'][1]:.2f} s "
          "(target about 0.6 s)")
    print(f"the stack's own floor (a fresh process: numpy, numba's first cached call, a first "
          f"xarray Dataset written with h5netcdf, a first matplotlib PNG; dask installed: "
          f"{dask_installed()}): wall {floor[0]:.2f} s, CPU {floor[1]:.2f} s")
    print(f"geardyn's own overhead (overhead - floor): wall "
          f"{warm[0] - best['compute'][0] - floor[0]:.2f} s, CPU "
          f"{warm[1] - best['compute'][1] - floor[1]:.2f} s")


if __name__ == "__main__":
    main()
