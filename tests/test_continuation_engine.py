"""The continuation engine shared by shooting and harmonic balance, branch switching as a library
function, and the continuation results' output protocol (to_xarray / save / plot).

Pinned to an analytic fold (a residual written here), to the two independent formulations of the
same branch (shooting and harmonic balance locate their folds with the one engine routine and
agree), to the parent branch's located period-doubling point, and to the objects' own arrays
read back from their files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_orbit import SDOF

import geardyn
from geardyn._version import __version__
from geardyn.cli import main
from geardyn.continuation import (
    BranchSet,
    Engine,
    HBResidual,
    Residual,
    ShootingResidual,
    continue_orbit,
    find_orbit,
    follow_period_doublings,
    harmonic_balance,
    hb_branch,
)
from geardyn.continuation import continuation as cont_mod
from geardyn.continuation import engine as engine_mod
from geardyn.errors import ConfigError, GeardynError


def _model(table):
    return geardyn.load({"nondimensional": dict(table)})


# ---- the engine ---------------------------------------------------------------------------------
class _Parabola(Residual):
    """G(x, s) = x^2 + s - 1/2: a branch that folds at s = 1/2, x = 0."""

    tol = 1e-13

    def evaluate(self, u):
        x, s = u[0], u[1]
        return np.array([x * x + s - 0.5]), np.array([[2 * x, 1.0]]), None

    def solve_fixed(self, x0, s):
        x = float(x0[0])
        for it in range(50):
            g = x * x + s - 0.5
            if abs(g) <= self.tol:
                u = np.array([x, s])
                G, J, d = self.evaluate(u)
                return u, G, J, d, it
            x -= g / (2 * x)
        return None

    def statistics(self, p):
        return {"y_max": float(p.x[0])}


def test_engine_locates_an_analytic_fold_and_ends_on_the_range():
    eng = Engine(_Parabola(), min_step=1e-8, max_step=0.05, max_param_step=0.02, max_points=500)
    first = eng.solve_fixed(np.array([-0.7]), 0.0)
    pts, stop = eng.trace(first, 0.01)
    folds = [p for p in pts if p.kind == "fold"]
    assert len(folds) == 1 and stop.startswith("left the range at s = 0")
    assert folds[0].s == pytest.approx(0.5, abs=1e-12) and abs(folds[0].x[0]) < 1e-5
    # the branch came back down the other side and ended exactly on s = 0
    assert pts[-1].s == 0.0 and pts[-1].x[0] == pytest.approx(math.sqrt(0.5), abs=1e-12)
    # steps of at most max_param_step in s (predicted): at least 2 x 0.5 / 0.02 points
    assert len(pts) >= 50


def test_shooting_and_hb_branches_locate_their_folds_by_the_same_engine_routine(monkeypatch):
    """SDOF softening resonance from the in-contact orbit at w_bar 0.70 up to its fold at
    0.72965 and back along the unstable orbits: the fold of the shooting branch and that of the
    harmonic-balance branch (H = 16), each located by Engine.locate_on_step, agree to 1e-6
    (tests/test_hb.py compares the whole branches)."""
    calls = []
    real = engine_mod.Engine.locate_on_step

    def spy(self, a, b, h_b, kind):
        calls.append((type(self.residual), kind))
        return real(self, a, b, h_b, kind)

    monkeypatch.setattr(engine_mod.Engine, "locate_on_step", spy)
    m = _model(SDOF)
    sh = continue_orbit(m, omega=(0.70, 0.75), guess="linear", max_param_step=0.04)
    hb = hb_branch(m, omega=(0.70, 0.75), harmonics=16, max_param_step=0.04)
    # the shooting branch also locates where contact loss begins (its y_min passes 1) on the
    # way up; harmonic balance locates folds only
    assert calls == [(ShootingResidual, "grazing/0/drive"), (ShootingResidual, "fold"),
                     (HBResidual, "fold")]
    sh_folds = [b.value for b in sh.bifurcations if b.kind == "fold"]
    hb_folds = [f["omega"] for f in hb.folds]
    assert len(sh_folds) == len(hb_folds) == 1 and 0.70 < sh_folds[0] < 0.75
    assert abs(sh_folds[0] - hb_folds[0]) < 1e-6
    # both went round the fold and back to the start of the range
    assert sh.values[-1] == pytest.approx(0.70) and hb.omega[-1] == pytest.approx(0.70)


# ---- branch switching in the library -------------------------------------------------------------
@pytest.fixture(scope="module")
def pd_branch():
    """SDOF over w_bar 1.8..2.2: a supercritical period doubling at 1.96878."""
    return continue_orbit(_model(SDOF), omega=(1.8, 2.2))


def test_follow_period_doublings_starts_at_the_located_point_with_twice_the_period(pd_branch):
    br = pd_branch
    pd = next(b for b in br.bifurcations if b.kind == "period-doubling")
    res = follow_period_doublings(br)
    assert isinstance(res, BranchSet) and len(res) == 2 and res.main is br and res.notes == []
    child = res[1]
    assert child.period == 2 * br.period and child.minimal_period == 2
    assert child.branch_id == 1 and child.parent["index"] == pd.index
    # it starts on the parent's located period-doubling point
    assert child.values[0] == pd.value and np.array_equal(child.states[0], pd.state)
    # and its orbits have twice the period (the two section states differ)
    o = child.solutions_at(1.92)[0]
    assert o.minimal_period == 2 and np.max(np.abs(o.poincare[0] - o.poincare[1])) > 1e-3
    # the child's own doubling (1.86327) is followed one generation further only
    assert any(b.kind == "period-doubling" for b in child.bifurcations)
    assert len(follow_period_doublings(br, depth=0)) == 1
    with pytest.raises(ConfigError, match="depth"):
        follow_period_doublings(br, depth=-1)
    with pytest.raises(ConfigError, match="amplitude"):      # raised, not turned into a note
        follow_period_doublings(br, amplitude=-1.0)


def test_continue_command_writes_what_the_library_saves(tmp_path, capsys):
    cfg = tmp_path / "sdof.toml"
    cfg.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in SDOF.items()))
    assert main(["continue", str(cfg), "--omega", "1.8", "2.2", "--sweep-points", "0",
                 "--format", "csv", "--out", str(tmp_path / "cli")]) == 0
    capsys.readouterr()
    br = continue_orbit(cfg, omega=(1.8, 2.2))
    paths = follow_period_doublings(br).save(tmp_path / "lib", fmt="csv")
    assert [p.name for p in paths] == ["branch.csv", "bifurcations.json", "branch.png"]
    assert (tmp_path / "cli" / "branch.csv").read_text() == \
        (tmp_path / "lib" / "branch.csv").read_text()

    def strip(d):
        if isinstance(d, dict):
            return {k: strip(v) for k, v in d.items() if k != "wall_time_s"}
        return [strip(v) for v in d] if isinstance(d, list) else d
    rep = [strip(json.loads((tmp_path / w / "bifurcations.json").read_text()))
           for w in ("cli", "lib")]
    assert rep[0] == rep[1] and rep[0]["geardyn_version"] == __version__


# ---- results: to_xarray / save / plot ------------------------------------------------------------
def _read_csv(path):
    lines = path.read_text().splitlines()
    return lines[0].split(","), [ln.split(",") for ln in lines[1:]]


def test_branch_save_and_to_xarray_round_trip(tmp_path):
    import xarray as xr
    m = _model(SDOF)
    br = continue_orbit(m, omega=(0.9, 1.0), max_param_step=0.1)
    paths = br.save(tmp_path, fmt="netcdf")
    assert [p.name for p in paths] == ["branch.nc", "bifurcations.json", "branch.png"]
    with xr.open_dataset(tmp_path / "branch.nc", engine="h5netcdf") as ds:
        assert ds.identical(br.to_xarray())
        assert np.array_equal(ds["value"].values, br.values)
        assert np.array_equal(ds["section_state"].values, br.states)
        assert np.array_equal(ds["multiplier_re"].values + 1j * ds["multiplier_im"].values,
                              br.multipliers)
        assert ds.attrs["geardyn_version"] == __version__
        again = geardyn.load(json.loads(ds.attrs["config_json"]))
        assert again.nondim == m.nondim
        assert json.loads(ds.attrs["branches_json"])[0]["options"]["tol"] == br.options["tol"]
    rep = json.loads((tmp_path / "bifurcations.json").read_text())
    assert geardyn.load(rep["config"]).nondim == m.nondim
    # CSV: the same numbers to 12 digits; the other format's file is removed
    br.save(tmp_path, fmt="csv", plot=False)
    assert not (tmp_path / "branch.nc").exists() and not (tmp_path / "branch.png").exists()
    head, rows = _read_csv(tmp_path / "branch.csv")
    vals = np.array([float(r[head.index("omega")]) for r in rows])
    ys = np.array([float(r[head.index("y")]) for r in rows])
    assert len(rows) == len(br) and np.allclose(vals, br.values, rtol=1e-11, atol=0)
    assert np.allclose(ys, br.states[:, 8], rtol=1e-11, atol=1e-15)
    with pytest.raises(ConfigError, match="format"):
        br.save(tmp_path, fmt="xls")


def test_branch_and_sweep_csv_write_each_column_once(tmp_path):
    """Over omega the parameter's values are the omega column (no second column named omega);
    over a config key they keep a column of their own, named after the key, before omega."""
    from geardyn.continuation.output import write_branches_csv, write_sweep_csv
    from geardyn.continuation.sweeps import SweepResult
    m = _model(SDOF)
    br = continue_orbit(m, omega=(0.9, 1.0), max_param_step=0.1)
    write_branches_csv([br], tmp_path / "w.csv")
    head, rows = _read_csv(tmp_path / "w.csv")
    assert len(head) == len(set(head)) and all(len(r) == len(head) for r in rows)
    assert head[:9] == ["branch", "period", "omega", "speed_rpm", "y_max", "y_min", "y_rms",
                        "stable", "kind"]
    assert np.allclose([float(r[2]) for r in rows], br.values, rtol=1e-11, atol=0)
    assert np.allclose([float(r[head.index("y")]) for r in rows], br.states[:, 8],
                       rtol=1e-11, atol=1e-15)
    kb = continue_orbit(m, param=("ea", 0.1, 0.12), at_omega=0.95, max_param_step=0.5)
    write_branches_csv([kb], tmp_path / "k.csv")
    head, rows = _read_csv(tmp_path / "k.csv")
    assert head[:4] == ["branch", "period", "ea", "omega"] and len(head) == len(set(head))
    assert np.allclose([float(r[2]) for r in rows], kb.values, rtol=1e-11, atol=0)
    assert {float(r[3]) for r in rows} == {0.95}
    # an up/down sweep's CSV: the same rule
    values = np.array([0.9, 1.0])
    stats = np.array([[1.0, 2.0], [3.0, 4.0]])
    for par, omega in (("omega", values), ("ea", np.full(2, 0.95))):
        sw = SweepResult(parameter=par, unit="-", values=values, omega=omega, y_max=stats,
                         y_min=-stats, y_rms=stats / 2, period=np.ones((2, 2), int),
                         final=np.zeros((2, 2, 10)), poincare=np.zeros((2, 2, 1, 10)),
                         options={}, wall_time_s=0.0)
        write_sweep_csv(sw, tmp_path / "s.csv")
        head, rows = _read_csv(tmp_path / "s.csv")
        lead = ["direction", "omega"] if par == "omega" else ["direction", "ea", "omega"]
        assert head == lead + ["y_max", "y_min", "y_rms", "period"]
        assert [r[0] for r in rows] == ["up", "up", "down", "down"]
        assert [float(r[head.index("omega")]) for r in rows] == list(omega) + list(omega[::-1])
        assert [float(r[1]) for r in rows] == [0.9, 1.0, 1.0, 0.9]
        assert [float(r[head.index("y_max")]) for r in rows] == [1.0, 2.0, 4.0, 3.0]


def test_periodic_orbit_save_round_trip(tmp_path):
    import xarray as xr
    m = _model(SDOF)
    o = find_orbit(m, omega=1.92, period=2)
    o.save(tmp_path)
    with xr.open_dataset(tmp_path / "orbit.nc", engine="h5netcdf") as ds:
        assert np.array_equal(ds["section_state"].values, o.state)
        assert np.array_equal(ds["poincare"].values, o.poincare)
        assert np.array_equal(ds["monodromy"].values, o.monodromy)
        assert np.array_equal(ds["multiplier_abs"].values, np.abs(o.multipliers))
        # the series starts on the section state and closes on it after n periods
        q0 = np.array([ds[n].values[0] for n in m.system.state_names])
        q1 = np.array([ds[n].values[-1] for n in m.system.state_names])
        assert np.array_equal(q0, o.state) and np.max(np.abs(q1 - o.state)) < 1e-8
        assert ds["t"].values[-1] == pytest.approx(2 * o.mesh_period)
        assert ds.attrs["geardyn_version"] == __version__ and ds.attrs["period"] == 2
        assert json.loads(ds.attrs["options_json"])["tol"] == o.options["tol"]
    rep = json.loads((tmp_path / "orbit.json").read_text())
    assert rep["minimal_period"] == 2 and geardyn.load(rep["config"]).nondim == m.nondim
    assert (tmp_path / "orbit.png").stat().st_size > 5000
    o.save(tmp_path, fmt="csv", plot=False)
    head, rows = _read_csv(tmp_path / "orbit.csv")
    assert head == ["t"] + list(m.system.state_names) and not (tmp_path / "orbit.nc").exists()
    assert np.allclose([float(v) for v in rows[0][1:]], o.state, rtol=1e-11, atol=1e-14)


def test_hb_solution_and_branch_save_round_trip(tmp_path):
    import xarray as xr
    from matplotlib.figure import Figure
    m = _model(SDOF)
    sol = harmonic_balance(m, 0.9, harmonics=8)
    sol.save(tmp_path / "s")
    with xr.open_dataset(tmp_path / "s" / "hb_solution.nc", engine="h5netcdf") as ds:
        assert np.array_equal(ds["coefficients"].values, sol.coefficients)
        assert list(ds["coefficient"].values[:3]) == ["a0", "a1", "b1"]
        q0 = np.array([ds[n].values[0] for n in m.system.state_names])
        assert np.max(np.abs(q0 - sol.state())) < 1e-14
        assert ds.attrs["harmonics"] == 8 and ds.attrs["geardyn_version"] == __version__
    rep = json.loads((tmp_path / "s" / "hb_solution.json").read_text())
    assert rep["coefficients"]["y"] == sol.coefficients[4].tolist()
    assert geardyn.load(rep["config"]).nondim == m.nondim
    hb = hb_branch(m, omega=(0.9, 1.0), harmonics=8, max_param_step=0.1)
    hb.save(tmp_path / "b")
    with xr.open_dataset(tmp_path / "b" / "hb_branch.nc", engine="h5netcdf") as ds:
        assert ds.identical(hb.to_xarray())
        assert np.array_equal(ds["omega"].values, hb.omega)
        assert np.array_equal(ds["coefficients"].values, hb.coefficients)
        assert np.array_equal(ds["section_state"].values, hb.states)
        assert geardyn.load(json.loads(ds.attrs["config_json"])).nondim == m.nondim
    hb.save(tmp_path / "b", fmt="csv")
    head, rows = _read_csv(tmp_path / "b" / "hb_branch.csv")
    assert head[:6] == ["omega", "speed_rpm", "y_max", "y_min", "y_rms", "kind"]
    assert np.allclose([float(r[2]) for r in rows], hb.y_max, rtol=1e-11, atol=0)
    assert (tmp_path / "b" / "hb_branch.png").stat().st_size > 5000
    # plot(ax=...) draws into the Axes given
    fig = Figure()
    axs = fig.subplots(1, 3)
    assert sol.plot(ax=axs) is fig
    fig2 = Figure()
    assert hb.plot(ax=fig2.subplots()) is fig2


# ---- errors name the user's arguments, before any long work ------------------------------------
def test_bad_settings_are_refused_before_the_first_orbit_is_sought(monkeypatch):
    m = _model(SDOF)

    def no_work(*a, **k):
        raise AssertionError("started work on bad input")

    monkeypatch.setattr(cont_mod, "initial_guess", no_work)
    with pytest.raises(ConfigError, match="max_param_step"):
        continue_orbit(m, omega=(0.5, 1.0), max_param_step=2.0)
    with pytest.raises(ConfigError, match="max_angle_deg"):
        continue_orbit(m, omega=(0.5, 1.0), max_angle_deg=0.0)
    with pytest.raises(ConfigError, match="max_step"):
        hb_branch(m, omega=(0.5, 1.0), max_step=-1.0)


def test_a_shooting_failure_names_the_arguments_not_command_line_flags():
    m = _model(SDOF)
    with pytest.raises(GeardynError) as e:
        find_orbit(m, omega=1.6, guess="equilibrium", max_iter=1)
    msg = str(e.value)
    assert "guess" in msg and "transient" in msg and "period" in msg and "--" not in msg


def test_a_period_doubling_whose_location_ends_on_a_jump_is_marked_not_located():
    """det(M + I) changed sign, but the located point has no multiplier near -1 (the test
    function jumped between the two points, as the multipliers of an orbit grazing a flank
    can): the point is kept, marked not located, said so in its line and its JSON, and not
    switched at; one with a multiplier at -1 is located."""
    par = cont_mod.make_parameter(_model(SDOF), "omega", 1.8, 2.2, None, None)
    res = ShootingResidual(par, 1, 1e-10, 1e-12, 1e-9, 1e-6, 64)
    for lam, located in (([-1.0 + 1e-7, 0.3, 0.01 + 0.2j, 0.01 - 0.2j], True),
                         ([-8e-12, 0.3, 1.2, 0.01], False)):
        p = engine_mod.Point(np.zeros(3), np.array([0, 0, 1.0]), 1, None,
                             {"multipliers": np.array(lam, dtype=complex)})
        assert res.accept(p, "period-doubling")
        assert (not p.info.get("unlocated", False)) == located
    bif = cont_mod.BifurcationPoint(
        kind="period-doubling", index=3, value=2.0, omega=2.0, speed_rpm=None,
        state=np.zeros(2), multipliers=np.array(lam, dtype=complex), critical=-8e-12 + 0j,
        period=1, y_max=1.3, y_min=0.9, located=False)
    assert "NOT LOCATED" in bif.describe() and bif.to_dict()["located"] is False
