"""Fixes from the review (B5, B8, C2, C3, I3): paper --config with a nondimensional case, no
files left by a failed sweep, the report's impact wording from classify.impact_regime, the
continuation's reference sweep by geardyn.sweep for descending ranges, and continue's
--omega/--speed as the operating point of --param."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import numpy as np
import pytest
from test_orbit import SDOF

import geardyn
import geardyn.continuation
from geardyn import paper as P
from geardyn.paper import studies as paper_studies
from geardyn.analysis.classify import impact_regime
from geardyn.cli import main
from geardyn.continuation import make_parameter
from geardyn.continuation.sweeps import project_sweep
from geardyn.errors import ConfigError, GeardynError

#: the package geardyn.sweep (the name geardyn.sweep is the function)
SWEEP_PKG = importlib.import_module("geardyn.sweep")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
ND = {"nondimensional": dict(SDOF)}
#: a cheap chained sweep: 2 chains of 16 points, so 2 chunks for "up"
CHEAP = dict(omega=(0.5, 1.5, 32), direction="up", periods=4, transient=2, samples=4)


# ---- B5: paper --config with a nondimensional case ----------------------------------------
def test_paper_with_a_nondimensional_config_is_one_line_naming_config(tmp_path, capsys):
    out = tmp_path / "p"
    rc = main(["paper", "--config", str(EXAMPLES / "nondimensional.toml"), "--reduced",
               "--quiet", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("geardyn: error: --config")
    assert "physical" in err and "Traceback" not in err
    assert not out.exists()
    with pytest.raises(ConfigError, match="needs a physical case"):  # the flag: CLI only
        P.build_report(tmp_path / "q", reduced=True, model=str(EXAMPLES / "nondimensional.toml"))


# ---- B8: a failed sweep leaves nothing behind ---------------------------------------------
def _stop_at(n_done):
    def progress(done, total):
        if done >= n_done:
            raise RuntimeError("stop")
    return progress


def test_failed_sweep_before_any_chunk_removes_chunks_and_created_out(tmp_path):
    out = tmp_path / "a" / "b"
    with pytest.raises(RuntimeError, match="stop"):
        geardyn.sweep(ND, **CHEAP, out_dir=out, progress=_stop_at(0))
    assert not (tmp_path / "a").exists()  # both folders were created by the sweep
    assert list(tmp_path.iterdir()) == []


def test_failed_sweep_keeps_an_existing_out_folder_and_its_files(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(RuntimeError):
        geardyn.sweep(ND, **CHEAP, out_dir=tmp_path, progress=_stop_at(0))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_failed_sweep_after_a_chunk_keeps_the_chunks_for_resume(tmp_path):
    with pytest.raises(RuntimeError):
        geardyn.sweep(ND, **CHEAP, out_dir=tmp_path, progress=_stop_at(1))
    chunks = tmp_path / "chunks"
    assert (chunks / "plan.json").exists()
    assert len(list(chunks.glob("*.npz"))) == 1  # the first chain chunk, not the second
    resumed = geardyn.sweep(ND, **CHEAP, out_dir=tmp_path, resume=True)
    full = geardyn.sweep(ND, **CHEAP)
    np.testing.assert_array_equal(resumed["poincare_y"].values, full["poincare_y"].values)


def test_sweep_cli_unreachable_scheduler_leaves_no_files(tmp_path, capsys, monkeypatch):
    distributed = pytest.importorskip("distributed")

    def refuse(*a, **k):
        raise OSError("Timed out trying to connect to tcp://127.0.0.1:1")
    monkeypatch.setattr(distributed, "Client", refuse)
    out = tmp_path / "out" / "sweep"
    rc = main(["sweep", str(EXAMPLES / "nondimensional.toml"), "--omega", "0.5", "1.5", "3",
               "--scheduler", "tcp://127.0.0.1:1", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot reach the dask scheduler" in err
    assert not (tmp_path / "out").exists()


# ---- C2: the report's impact wording is classify.impact_regime's ------------------------
@pytest.mark.parametrize("loss, back", [(0.0, 0.0), (0.3, 0.0), (0.3, 0.1), (1.0, 0.0),
                                        (0.6, 0.4)])
def test_paper_impact_label_follows_classify_impact_regime(loss, back):
    label = paper_studies._impact_label({"contact_loss_fraction": loss, "back_contact_fraction": back})
    assert label == P.IMPACT_WORDING[impact_regime(loss, back)]
    if loss == 1.0:  # never in contact: no impacts (it used to say "single-sided impacts")
        assert label.startswith("no impacts")
    assert not hasattr(P, "zero_one_K")  # no second zero_one_K with another signature


# ---- C3: the continuation's reference sweep is geardyn.sweep, also for START > STOP ------
def test_project_sweep_descending_range_is_the_ascending_one_reversed(monkeypatch):
    m = geardyn.load(ND)
    calls = []
    real = SWEEP_PKG.sweep

    def spy(*a, **k):
        calls.append(k)
        return real(*a, **k)
    monkeypatch.setattr(SWEEP_PKG, "sweep", spy)
    kw = dict(points=5, transient=30, periods=4)
    asc = project_sweep(m, make_parameter(m, "omega", 1.2, 1.3), **kw)
    desc = project_sweep(m, make_parameter(m, "omega", 1.3, 1.2), **kw)
    assert len(calls) == 2 and calls[1]["omega"] == (1.2, 1.3, 5)  # sorted ascending
    assert desc.source == asc.source == "geardyn.sweep"
    np.testing.assert_array_equal(desc.values, asc.values[::-1])
    assert desc.values[0] == 1.3
    for q in ("y_max", "y_min", "y_rms", "period", "omega"):
        np.testing.assert_array_equal(getattr(desc, q), getattr(asc, q)[..., ::-1])
    np.testing.assert_array_equal(desc.poincare, asc.poincare[:, ::-1])
    assert not hasattr(geardyn.continuation, "brute_force_sweep")


def test_project_sweep_lets_errors_of_geardyn_sweep_surface(monkeypatch):
    m = geardyn.load(ND)

    def broken(*a, **k):
        raise GeardynError("sweep broke")
    monkeypatch.setattr(SWEEP_PKG, "sweep", broken)
    with pytest.raises(GeardynError, match="sweep broke"):
        project_sweep(m, make_parameter(m, "omega", 1.3, 1.2), 3, 10, 4)


# ---- I3: continue --param takes --omega W / --speed RPM like sweep ------------------------
@pytest.fixture
def spy_continue(monkeypatch):
    """Record continue_orbit's keywords and stop there (exit 2, one line)."""
    seen = {}

    def fake(model, **kw):
        seen.update(kw)
        raise GeardynError("stopped by the test")
    monkeypatch.setattr(geardyn.continuation, "continue_orbit", fake)
    return seen


@pytest.mark.parametrize("point, expect", [
    (["--omega", "0.65"], {"at_omega": 0.65, "at_speed": None}),
    (["--at-omega", "0.65"], {"at_omega": 0.65, "at_speed": None}),
    (["--speed", "3000"], {"at_omega": None, "at_speed": 3000.0}),
    (["--at-speed", "3000"], {"at_omega": None, "at_speed": 3000.0}),
])
def test_continue_param_operating_point_forms(tmp_path, capsys, spy_continue, point, expect):
    rc = main(["continue", "paper", "--param", "ea", "1e-6", "2e-6", *point,
               "--out", str(tmp_path / "c")])
    assert rc == 2 and "stopped by the test" in capsys.readouterr().err
    assert spy_continue["param"] == ("ea", 1e-6, 2e-6)
    assert {k: spy_continue[k] for k in expect} == expect


def test_continue_range_forms(tmp_path, capsys, spy_continue):
    assert main(["continue", "paper", "--omega", "1.3", "1.2", "--out", str(tmp_path)]) == 2
    assert spy_continue["omega"] == (1.3, 1.2) and "param" not in spy_continue
    spy_continue.clear()
    assert main(["continue", "paper", "--speed", "2500", "2700", "--out", str(tmp_path)]) == 2
    assert spy_continue["speed"] == (2500.0, 2700.0)
    capsys.readouterr()


@pytest.mark.parametrize("args, msg", [
    (["--param", "ea", "0", "1", "--omega", "1", "2"], "with --param, --omega takes one value"),
    (["--param", "ea", "0", "1", "--omega", "1", "--speed", "3000"], "not both"),
    (["--param", "ea", "0", "1", "--omega", "1", "--at-omega", "1"], "give one"),
    (["--omega", "1.2"], "--omega takes START STOP"),
    (["--omega", "1", "2", "3"], "got 3 values"),
    (["--omega", "1", "2", "--at-omega", "1"], "go with --param only"),
    ([], "give one of --omega START STOP"),
    (["--omega", "1", "2", "--speed", "1", "2"], "give one of --omega START STOP"),
])
def test_continue_axis_errors_are_one_line(tmp_path, capsys, spy_continue, args, msg):
    rc = main(["continue", "paper", *args, "--out", str(tmp_path / "c")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and msg in err
    assert spy_continue == {}  # refused before continuing


def test_continue_param_without_operating_point_says_so(tmp_path, capsys):
    cfg = tmp_path / "sdof.toml"
    cfg.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in SDOF.items()))
    rc = main(["continue", str(cfg), "--param", "ea", "0.02", "0.05", "--out",
               str(tmp_path / "c")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    # the library's at_omega / at_speed read as the command's --omega / --speed
    assert "needs the operating point" in err and "--omega (w_bar)" in err and "not both" not in err


def test_continue_param_with_omega_runs_and_descending_sweep_uses_geardyn_sweep(tmp_path,
                                                                               capsys):
    cfg = tmp_path / "sdof.toml"
    cfg.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in SDOF.items()))
    out = tmp_path / "c"
    rc = main(["continue", str(cfg), "--param", "ea", "0.05", "0.02", "--omega", "0.65",
               "--sweep-points", "3", "--sweep-transient", "20", "--sweep-periods", "4",
               "--no-switch", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    rep = json.loads((out / "bifurcations.json").read_text())
    assert rep["parameter"] == "ea" and rep["sweep"]["source"] == "geardyn.sweep"
    assert rep["branches"][0]["points"] > 10
    import xarray as xr
    with xr.open_dataset(out / "sweep.nc", engine="h5netcdf") as sw:
        np.testing.assert_allclose(sw["value"].values, [0.05, 0.035, 0.02])  # as asked
    with xr.open_dataset(out / "branch.nc", engine="h5netcdf") as br:
        assert br["value"].values[0] == 0.05 and np.all(br["omega"].values == 0.65)
