"""Long runs that say what they do: ``simulate`` reports its progress (a bar on a terminal, from
the integrator's slices, fractions of a long period T included), ``basins`` keeps its finished
chunks of starts and resumes them (``--resume``: the same basins as an uninterrupted run), and
the first run of a gearbox layout says that it compiles its kernels (a cold kernel cache), with
an estimate, and a warm one says nothing."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import geardyn
from geardyn import settings
from geardyn.basins import basins
from geardyn.cli import main

ROOT = Path(__file__).resolve().parents[1]
SDOF = {"k11": 4.0, "k22": 4.0, "k33": 4.0, "k44": 4.0, "xi11": 0.1, "xi22": 0.1,
        "xi33": 0.1, "xi44": 0.1, "xi55": 0.03, "k25": 0.0, "k45": 0.0, "mu": 0.0, "ka": 0.0,
        "phi": 0.0, "Fm": 0.1, "ea": 0.1, "eb": 0.0, "phia": 0.0, "phib": 0.0}
JUMP = {"nondimensional": SDOF}   # two coexisting period-1 orbits at w_bar = 0.6 (test_basins)


def _three_stage() -> dict:
    """A three-stage hunting-tooth train, 19/61 x 22/67 x 25/73 (a torque order 1 of the
    input: T = 4087 input revolutions, 77,653 stage-1 mesh cycles)."""
    gears = [("pinion1", 19, 0.0223, 1.1e-4), ("gear1", 61, 0.0716, 1.1e-2),
             ("pinion2", 22, 0.0310, 3.3e-4), ("gear2", 67, 0.0944, 2.8e-2),
             ("pinion3", 25, 0.0400, 1.0e-3), ("gear3", 73, 0.1168, 8.0e-2)]
    return {
        "case": {"name": "three-stage"},
        "train": {"input": "motor", "output": "gear3", "input_torque": 120.0,
                  "torque_harmonics": [[1.0, 5.0, 0.0]]},
        "rotor": [{"name": "motor", "inertia": 0.012}],
        "gear": [{"name": n, "teeth": z, "base_radius": r, "inertia": j} for n, z, r, j in gears],
        "shaft": [{"name": "input_shaft", "between": ["motor", "pinion1"], "k": 4e4, "c": 4.0},
                  {"name": "intermediate", "between": ["gear1", "pinion2"], "k": 2.5e5,
                   "c": 10.0},
                  {"name": "intermediate2", "between": ["gear2", "pinion3"], "k": 6e5,
                   "c": 20.0}],
        "mesh": [{"name": f"stage{i + 1}", "driving": f"pinion{i + 1}", "driven": f"gear{i + 1}",
                  "km": km, "ka": ka, "c": c, "b": b, "ea": 10e-6}
                 for i, (km, ka, c, b) in enumerate(((4e8, 5e7, 800.0, 20e-6),
                                                     (5e8, 6e7, 1100.0, 25e-6),
                                                     (6e8, 7e7, 1500.0, 30e-6)))]}


THREE = _three_stage()


def _jump_toml(path):
    path.write_text("[nondimensional]\n" + "".join(f"{k} = {v}\n" for k, v in SDOF.items()))
    return str(path)


# ---- simulate's progress -----------------------------------------------------------------
def test_simulate_reports_the_periods_done_within_a_period(monkeypatch):
    from geardyn.numerics.integrators import adaptive
    monkeypatch.setattr(adaptive, "FIRST_SLICE_STEPS", 10)
    monkeypatch.setattr(settings, "SLICE_SECONDS", 1e-6)
    seen = []
    r = geardyn.simulate("paper", omega=1.2, periods=3, transient=2, lyapunov=False,
                         progress=lambda d, t: seen.append((d, t)))
    assert r.classification
    done = [d for d, _ in seen]
    assert all(t == 5 for _, t in seen) and done[-1] == 5 and done == sorted(done)
    assert len(done) > 10 and any(0 < d < 1 for d in done)  # inside the first period


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_simulate_command_shows_a_bar_on_a_terminal_only(tmp_path, monkeypatch, capsys):
    import geardyn.commands.simulate as C
    monkeypatch.setattr(C, "PROGRESS_DELAY_S", 0.0)
    args = ["simulate", "paper", "--omega", "1.2", "--periods", "20", "--transient", "20",
            "--no-lyapunov"]
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    monkeypatch.undo()
    assert "simulate paper" in term.getvalue() and "40.00/40 periods T" in term.getvalue()
    capsys.readouterr()
    assert main(args + ["--out", str(tmp_path / "b")]) == 0  # not a terminal: no bar
    err = capsys.readouterr().err
    assert "periods T" not in err and "wrote " in err


# ---- basins --resume ---------------------------------------------------------------------
def _stop_after_chunks(monkeypatch, n):
    """KeyboardInterrupt once n chunks have finished (and been stored)."""
    from geardyn.sweep import runner
    real = runner.finish
    count = [0]

    def finish(res, store, results, prog):
        real(res, store, results, prog)
        count[0] += 1
        if count[0] == n:
            raise KeyboardInterrupt
    monkeypatch.setattr(runner, "finish", finish)


KW = dict(omega=0.6, grid=(30, 20), periods=30, transient=60, samples=16, workers=1)


def test_basins_resume_gives_the_basins_of_one_run(tmp_path, monkeypatch):
    from geardyn.sweep import engine as E
    ref = basins(JUMP, **KW)
    out = tmp_path / "run"
    _stop_after_chunks(monkeypatch, 1)
    with pytest.raises(KeyboardInterrupt):
        basins(JUMP, out_dir=out, **KW)
    monkeypatch.undo()
    kept = sorted(p.name for p in (out / "chunks").glob("*.npz"))
    assert kept == ["basin-00000.npz"]   # 600 starts: 3 chunks of 256, one finished
    ran = []
    real = E.compute_chunks

    def spy(group, starts=None):
        ran.extend(s.key for s in group)
        return real(group, starts)
    monkeypatch.setattr(E, "compute_chunks", spy)
    seen = []
    res = basins(JUMP, out_dir=out, resume=True, progress=lambda d, t: seen.append(d), **KW)
    assert ran == ["basin-00001", "basin-00002"]      # the finished chunk is not rerun
    assert seen[:2] == [0, 256]
    assert np.array_equal(res.labels, ref.labels)
    assert np.array_equal(res.start_period, ref.start_period)
    assert np.array_equal(res.y_rms, ref.y_rms)
    assert [a["fraction"] for a in res.attractors] == [a["fraction"] for a in ref.attractors]
    assert len({a["classification"] for a in ref.attractors}) >= 1 and len(ref.attractors) >= 2


def test_basins_command_resume(tmp_path, monkeypatch, capsys):
    cfg = _jump_toml(tmp_path / "jump.toml")
    args = ["basins", cfg, "--omega", "0.6", "--grid", "30", "20", "--periods", "30",
            "--transient", "60", "--samples", "16", "--workers", "1"]
    ref = tmp_path / "ref"
    assert main(args + ["--out", str(ref)]) == 0
    assert sorted(p.name for p in ref.iterdir()) == ["attractors.json", "basins.nc",
                                                     "basins.png"]
    out = tmp_path / "run"
    _stop_after_chunks(monkeypatch, 2)
    capsys.readouterr()
    assert main(args + ["--out", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == (f"geardyn: interrupted; finished chunks are in {out}/chunks: rerun the same "
                   "command with --resume to compute only the rest")
    monkeypatch.undo()
    assert len(list((out / "chunks").glob("*.npz"))) == 2 and not (out / "basins.nc").exists()
    # another grid does not take these chunks
    assert main(args[:5] + ["31", "20"] + args[7:] + ["--out", str(out), "--resume"]) == 2
    assert "belong to a different" in capsys.readouterr().err
    assert main(args + ["--out", str(out), "--resume"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["attractors.json", "basins.nc",
                                                     "basins.png"]  # the chunks are done
    assert json.loads((out / "attractors.json").read_text()) == \
        json.loads((ref / "attractors.json").read_text())
    import xarray as xr
    a = xr.load_dataset(ref / "basins.nc", engine="h5netcdf")
    b = xr.load_dataset(out / "basins.nc", engine="h5netcdf")
    assert np.array_equal(a["attractor"].values, b["attractor"].values)


# ---- the first run of a layout compiles: said, with an estimate -----------------------------
_STOP_AT_COMPILE = (
    "import sys\n"
    "import geardyn.commands.common as C\n"
    "real = C._say_compiling\n"
    "def stop(system, entries):\n"  # say it, then stop before minutes of compiling
    "    real(system, entries)\n"
    "    raise KeyboardInterrupt\n"
    "C._say_compiling = stop\n"
    "from geardyn.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n")


def _run(env, out):
    return subprocess.run(
        [sys.executable, "-c", _STOP_AT_COMPILE, "simulate", "examples/two_stage.toml",
         "--speed", "1500", "--periods", "2", "--transient", "1", "--no-lyapunov", "--out",
         str(out)], capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)


def test_a_cold_kernel_cache_is_said_and_a_warm_one_not(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    # warm: this session's caches (compiled here first, if this test runs alone)
    from geardyn.numerics.compiled import is_compiled
    two = geardyn.load("examples/two_stage.toml")
    geardyn.simulate(two, speed=1500, periods=1, transient=0, lyapunov=False)
    assert is_compiled(two.system, ("dp45_run",))
    warm = _run(env, tmp_path / "w")
    assert warm.returncode == 0, warm.stderr
    assert "compiling kernels" not in warm.stderr
    # cold: empty kernel and numba cache folders
    cold_env = dict(env, GEARDYN_KERNEL_DIR=str(tmp_path / "k"),
                    NUMBA_CACHE_DIR=str(tmp_path / "n"))
    cold = _run(cold_env, tmp_path / "c")
    assert cold.returncode == 130, cold.stderr
    line = [s for s in cold.stderr.splitlines() if s.startswith("compiling kernels")]
    assert len(line) == 1, cold.stderr
    assert line[0].startswith("compiling kernels for this gearbox (first run only): about ")
    assert not (tmp_path / "c").exists()


def test_the_estimate_grows_with_the_gearbox():
    from geardyn.commands.common import compile_estimate_s
    pair = geardyn.load("paper").system
    two = geardyn.load("examples/two_stage.toml").system
    three = geardyn.load(THREE).system
    # against the measured cold compiles on an idle machine (CPU time; docstring of
    # COMPILE_CPU_S): within a factor 1.5
    for s, entry, measured in ((pair, "dp45_run", 8.4), (two, "dp45_run", 8.3),
                               (three, "dp45_run", 9.7), (pair, "rk4_run_w16", 23.0),
                               (three, "rk4_run_w16", 75.0)):
        e = compile_estimate_s(s, (entry,), load=0.0)
        assert measured / 1.5 < e < measured * 1.5, (entry, e, measured)
    # a loaded machine: the compiler gets a share of a core
    e = compile_estimate_s(two, ("dp45_run",), load=0.0)
    assert compile_estimate_s(two, ("dp45_run",), load=8.0 * os.cpu_count()) == \
        pytest.approx(8 * e)
    assert compile_estimate_s(two, ("rk4_run_w16", "rk4_run_w1t"), load=0.0) > \
        compile_estimate_s(two, ("rk4_run_w16",), load=0.0)
