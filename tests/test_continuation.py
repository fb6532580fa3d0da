"""Continuation of periodic orbits: branches, bifurcation points, branch switching, CLI.

Pinned to the analytic frequency response in the linear regime, and to brute-force up/down
sweeps (the project's :func:`geardyn.sweep` with the adaptive integrator at tight tolerance)
in the SDOF-like gear oscillator, whose primary resonance softens and folds (contact loss) and
which has period doublings near w_bar = 2."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_orbit import LINEAR, SDOF

import geardyn
from geardyn.cli import main
from geardyn.continuation import (
    bifurcation_tests,
    continue_orbit,
    find_orbit,
    make_parameter,
    switch_branch,
)
from geardyn.continuation.floquet import crossings
from geardyn.continuation.sweeps import project_sweep
from geardyn.errors import ConfigError
from geardyn.numerics.linear import harmonic_response

#: SDOF oscillator with stiffness fluctuation: a subcritical period doubling at w_bar = 1.8591
#: whose period-2 branch folds back at 1.7883 (hysteresis between period 1 and 2)
SDOF_KA = dict(SDOF, ka=0.3, ea=0.05)


def _model(table):
    return geardyn.load({"nondimensional": dict(table)})


def _sweep(model, lo, hi, n, transient=250):
    """Up/down steady states at tight tolerance (geardyn.sweep, adaptive method)."""
    par = make_parameter(model, "omega", lo, hi)
    return project_sweep(model, par, n, transient, 8, rtol=1e-11, atol=1e-13)


def _match_sweep(sw, branches, bif_values, keep_off=0.006):
    """Largest distance (y, y' at the section, max-norm) from each periodic sweep steady state
    to the nearest stable orbit of the branch of its period, away from bifurcations and the
    first point of each direction (its transient starts from the static equilibrium)."""
    worst, n = 0.0, 0
    for i, v in enumerate(sw.values):
        if any(abs(v - b) < keep_off for b in bif_values):
            continue
        for d in (0, 1):
            if (d == 0 and i == 0) or (d == 1 and i == len(sw.values) - 1):
                continue
            per = int(sw.period[d, i])
            cands = [br for br in branches if br.period == per]
            if not cands:
                continue
            sols = [o for br in cands for o in br.solutions_at(v) if o.stable]
            assert sols, f"no stable period-{per} orbit on the branch at w_bar = {v}"
            yq = sw.final[d, i, 8:10]
            dist = min(float(np.max(np.abs(o.poincare[:, 8:10] - yq), axis=1).min())
                       for o in sols)
            worst = max(worst, dist)
            n += 1
    return worst, n


def test_linear_branch_is_the_analytic_frequency_response():
    m = _model(LINEAR)
    br = continue_orbit(m, omega=(0.3, 3.0), guess="equilibrium")
    assert len(br) >= 200 and br.stop_reason.startswith("left the range")
    assert br.values[0] == 0.3 and br.values[-1] == pytest.approx(3.0, abs=1e-12)
    assert br.bifurcations == [] and br.stable.all()
    err = max(np.max(np.abs(br.states[i] - harmonic_response(m.nondim, w, np.array([0.0]))[0]))
              for i, w in enumerate(br.omega))
    assert err < 1e-8
    # y_max/y_min over the orbit: the analytic response on the same 64 samples per period
    for i in range(0, len(br), 25):
        w = br.omega[i]
        y = harmonic_response(m.nondim, w, np.arange(1, 65) * 2 * np.pi / w / 64)[:, 8]
        assert br.y_max[i] == pytest.approx(y.max(), abs=1e-8)
        assert br.y_min[i] == pytest.approx(y.min(), abs=1e-8)
        assert br.y_rms[i] == pytest.approx(np.sqrt(np.mean(y * y)), abs=1e-8)


def test_softening_resonance_folds_bracket_the_sweep_jumps_and_stable_parts_match():
    m = _model(SDOF)
    br = continue_orbit(m, omega=(0.4, 1.0))
    folds = sorted(b.value for b in br.bifurcations if b.kind == "fold")
    assert len(folds) == 2 and [b.kind for b in br.bifurcations] == ["grazing", "fold", "fold"]
    for b in br.bifurcations[1:]:
        assert abs(b.critical - 1) < 1e-6 and b.located
    # the grazing: in contact the oscillator is linear, y = 1 + Fm + |Y| cos(...), |Y| = ea w^2
    # / sqrt((1 - w^2)^2 + (2 xi w)^2), and contact loss begins where |Y| = Fm = ea: w^4 =
    # (1 - w^2)^2 + 4 xi^2 w^2, w = 1 / sqrt(2 - 4 xi^2). y_min is taken on 64 samples per
    # period, at most |Y| (1 - cos(pi / 64)) = 1.2e-4 b above the true minimum, which moves the
    # located point by at most that over d|Y|/dw (about 0.3 b there): 4e-4 in w_bar
    g = br.bifurcations[0]
    xi = SDOF["xi55"]
    assert g.value == pytest.approx(1 / math.sqrt(2 - 4 * xi ** 2), abs=4e-4)
    assert g.flank == "drive" and g.mesh is None and g.critical is None
    assert g.y_min == pytest.approx(1.0, abs=1e-9)
    assert g.value < folds[1]
    # the middle part between the folds is unstable, the outer parts stable
    i0, i1 = sorted(b.index for b in br.bifurcations if b.kind == "fold")
    assert not br.stable[i0 + 1:i1].any() and br.stable[:i0].all() and br.stable[i1 + 1:].all()
    # at w_bar = 0.6 three orbits: two stable, one unstable between them
    sols = br.solutions_at(0.6)
    assert [o.stable for o in sorted(sols, key=lambda o: o.stats["y_max"])] == [True, False,
                                                                                   True]
    sw = _sweep(m, 0.4, 1.0, 61)
    for d, fold in ((0, folds[1]), (1, folds[0])):   # up jumps at the upper fold, down at the lower
        dy = np.abs(np.diff(sw.y_max[d]))
        i = int(np.argmax(dy))
        assert dy[i] > 0.1
        assert sw.values[i] <= fold <= sw.values[i + 1]
    worst, n = _match_sweep(sw, [br], folds)
    assert n > 60 and worst < 1e-6


def test_period_doubling_matches_sweep_onset_and_switched_branch_matches_period_two():
    """Supercritical period doubling at w_bar = 1.9688 (period 2 below it)."""
    m = _model(SDOF)
    br = continue_orbit(m, omega=(1.8, 2.2))
    pds = [b for b in br.bifurcations if b.kind == "period-doubling"]
    assert len(pds) == 1 and abs(pds[0].critical + 1) < 1e-6
    pd = pds[0].value
    assert pd == pytest.approx(1.96878, abs=1e-4)
    assert br.stable[pds[0].index + 1:].all() and not br.stable[:pds[0].index].any()
    child = switch_branch(br, pds[0])
    assert child.period == 2 and child.parent["value"] == pd
    assert child.values[0] == pd and child.stable[1:20].all()   # supercritical: born stable
    assert all(o.minimal_period == 2 for o in child.solutions_at(1.92))
    # the next doubling of the cascade, on the period-2 branch
    assert any(b.kind == "period-doubling" and abs(b.value - 1.86327) < 1e-4
               for b in child.bifurcations)
    sw = _sweep(m, 1.87, 2.1, 24)
    # both sweeps: period 2 below the period doubling, period 1 above (leaving out the points
    # within 0.006 of a bifurcation, where the transients decay too slowly to tell)
    for d in (0, 1):
        first = 0 if d == 0 else len(sw.values) - 1
        for i, v in enumerate(sw.values):
            if i == first or min(abs(v - pd), abs(v - 1.86327)) < 0.006:
                continue
            assert sw.period[d, i] == (2 if v < pd else 1), (d, v)
    worst, n = _match_sweep(sw, [br, child], [pd, 1.86327])
    assert n > 30 and worst < 1e-6


def test_subcritical_period_doubling_hysteresis():
    """With stiffness fluctuation: the up sweep goes period-2 at the period doubling
    (1.8591), the down sweep falls back to period 1 at the fold of the period-2 branch
    (1.7883), which branch switching finds."""
    m = _model(SDOF_KA)
    br = continue_orbit(m, omega=(1.7, 2.0))
    pd = next(b for b in br.bifurcations if b.kind == "period-doubling")
    child = switch_branch(br, pd)
    fold = [b.value for b in child.bifurcations if b.kind == "fold"]
    assert len(fold) == 1 and fold[0] < pd.value
    sw = _sweep(m, 1.74, 1.9, 17)
    up, down = sw.period
    i = int(np.argmax(up == 2))
    assert (up[:i] == 1).all() and sw.values[i - 1] <= pd.value <= sw.values[i]
    j = int(np.argmax(down == 2))
    assert (down[:j] == 1).all() and (down[j:] == 2).all()
    assert sw.values[j - 1] <= fold[0] <= sw.values[j]


def test_continuation_in_a_config_key_and_in_speed():
    m = _model(SDOF)
    br = continue_orbit(m, param=("ea", 0.02, 0.2), at_omega=0.65)
    assert br.parameter == "ea" and br.values[0] == 0.02
    assert (br.omega == 0.65).all()
    kinds = [b.kind for b in br.bifurcations]
    assert kinds.count("fold") == 2
    start = find_orbit(geardyn.load({"nondimensional": dict(SDOF, ea=0.02)}), omega=0.65)
    assert np.max(np.abs(start.state - br.states[0])) < 1e-8
    # speed on a physical case: w_bar follows the speed
    p = geardyn.load("paper")
    sp = continue_orbit(p, speed=(2500, 2700), max_param_step=0.02)
    assert np.allclose(sp.omega, [p.omega_from_speed(v) for v in sp.values])
    assert sp.unit == "rpm" and len(sp) >= 50
    with pytest.raises(ConfigError, match="unknown key 'kaa'"):
        continue_orbit(m, param=("kaa", 0.0, 0.1), at_omega=1.0)
    with pytest.raises(ConfigError, match="operating point"):
        continue_orbit(m, param=("ka", 0.0, 0.1))
    with pytest.raises(ConfigError, match="exactly one"):
        continue_orbit(m, omega=(0.5, 1.0), speed=(1, 2))
    with pytest.raises(ConfigError, match="a speed"):
        continue_orbit(m, speed=(1000, 2000))
    with pytest.raises(ConfigError, match="empty"):
        continue_orbit(m, omega=(1.0, 1.0))


def test_bifurcation_test_functions_on_constructed_multipliers():
    """fold: tau changes sign; period doubling: a real multiplier passes -1; Neimark-Sacker: a
    complex pair passes the unit circle; neither counts when nothing crosses."""
    base = [0.3, 0.1 + 0.2j, 0.1 - 0.2j]

    def f(*extra):
        return bifurcation_tests(np.array(base + list(extra)))
    assert crossings(f(-0.9), f(-1.1), 1.0, 1.0) == ["period-doubling"]
    assert crossings(f(0.9), f(1.1), 1.0, -1.0) == ["fold"]
    ns = crossings(f(0.9 * np.exp(1j), 0.9 * np.exp(-1j)), f(1.1 * np.exp(1j), 1.1 * np.exp(-1j)),
                   1.0, 1.0)
    assert ns == ["neimark-sacker"]
    assert crossings(f(0.5, 0.6), f(0.55, 0.65), 1.0, 1.0) == []
    # a vertical segment (tau ~ 0 up to noise) is not a fold
    assert crossings(f(0.5), f(0.5), 1e-11, -1e-11) == []


@pytest.mark.parametrize("fmt", ["netcdf", "csv"])
def test_continue_command_writes_branch_bifurcations_and_figure(tmp_path, capsys, fmt):
    import xarray as xr
    cfg = tmp_path / "sdof.toml"
    cfg.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in SDOF.items()))
    out = tmp_path / "c"
    rc = main(["continue", str(cfg), "--omega", "1.8", "2.2", "--sweep-points", "12",
               "--sweep-transient", "100", "--out", str(out), "--format", fmt])
    assert rc == 0
    text = capsys.readouterr().out
    assert "period-doubling" in text and "period-doubled branch" in text
    rep = json.loads((out / "bifurcations.json").read_text())
    kinds = [b["kind"] for b in rep["bifurcations"]]
    assert "period-doubling" in kinds and len(rep["branches"]) == 2
    assert (out / "branch.png").stat().st_size > 5000
    if fmt == "netcdf":
        ds = xr.open_dataset(out / "branch.nc", engine="h5netcdf")
        assert set(np.unique(ds["period"].values)) == {1, 2}
        main_pts = ds["branch"].values == 0
        assert ds["value"].values[main_pts][0] == 1.8
        assert ds["multiplier_abs"].shape[1] == 10
        assert set(ds["kind"].values) >= {"", "period-doubling"}
        assert np.all((ds["stable"].values == 1) == (ds["multiplier_abs"].values.max(1) < 1))
        ds.close()
        assert (out / "sweep.nc").exists()
    else:
        head = (out / "branch.csv").read_text().splitlines()[0].split(",")
        assert head[:9] == ["branch", "period", "omega", "speed_rpm", "y_max", "y_min",
                            "y_rms", "stable", "kind"]
        assert "mu1_abs" in head and (out / "sweep.csv").exists()
    # bad input: one line, exit 2, nothing written
    bad = tmp_path / "bad"
    rc = main(["continue", str(cfg), "--param", "kaa", "0", "0.1", "--at-omega", "1",
               "--out", str(bad)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "'kaa'" in err and not bad.exists()


def test_neimark_sacker_points_of_the_coupled_model_bound_a_quasi_periodic_window():
    """Coupled 10-state case (conftest BASE): the period-1 orbit loses stability to a complex
    pair of multipliers at w_bar = 1.6275 and regains it at 2.1550; just past the first, a
    simulation started next to the orbit settles on a torus (quasi-periodic), which breaks up
    into weak chaos by w_bar = 1.634; past the second the orbit attracts again."""
    from conftest import BASE
    m = _model(BASE)
    br = continue_orbit(m, omega=(1.5, 2.3))
    ns = [b for b in br.bifurcations if b.kind == "neimark-sacker"]
    assert [b.kind for b in br.bifurcations] == ["neimark-sacker", "neimark-sacker"]
    for b in ns:
        assert abs(abs(b.critical) - 1) < 1e-8 and 0.3 < abs(np.angle(b.critical)) < 2.9
    lo, hi = ns[0].value, ns[1].value
    assert lo == pytest.approx(1.62748, abs=1e-4) and hi == pytest.approx(2.15495, abs=1e-4)
    inside = br.values > lo + 1e-6
    inside &= br.values < hi - 1e-6
    assert not br.stable[inside].any() and br.stable[br.values < lo - 1e-6].all()
    # just past the first point: a torus (largest Lyapunov exponent zero within tolerance)
    o = br.solutions_at(1.629)[0]
    r = geardyn.simulate(m, omega=1.629, periods=300, transient=1000,
                         initial=o.state + 1e-4 * np.linspace(1, -1, 10))
    assert r.classification == "quasi-periodic"
    # further in, the torus has broken up: a small positive exponent (0.018 per t_bar, the
    # two-trajectory method agrees), although the 0-1 statistic of 300 samples stays low
    r = geardyn.simulate(m, omega=1.66, periods=300, transient=1000,
                         initial=o.state + 1e-4 * np.linspace(1, -1, 10))
    assert r.classification == "chaotic" and r.diagnostics["zero_one_K"] < 0.5
    o = br.solutions_at(2.2)[0]
    r = geardyn.simulate(m, omega=2.2, periods=50, transient=500,
                         initial=o.state + 1e-4 * np.linspace(1, -1, 10))
    assert r.period == 1 and np.max(np.abs(r.poincare[-1] - o.state)) < 1e-6


def test_a_period_n_start_on_a_lower_period_orbit_is_refused(capsys, tmp_path):
    """The reported case: period 7 at w_bar 1.7 of the nondimensional example converges on the
    period-1 orbit (a fixed point of every P^n); the branch was reported as period-7."""
    from pathlib import Path
    ex = Path(__file__).resolve().parents[1] / "examples" / "nondimensional.toml"
    one = find_orbit(ex, omega=1.7)
    assert one.minimal_period == 1
    with pytest.raises(geardyn.GeardynError, match="the period-7 orbit found at the start, "
                       r"omega = 1.7, is a period-1 orbit \(minimal period 1"):
        continue_orbit(ex, omega=(1.7, 1.8), period=7)
    out = tmp_path / "c"
    rc = main(["continue", str(ex), "--omega", "1.7", "1.8", "--period", "7",
               "--sweep-points", "0", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "continue with period 1" in err[0]
    assert not out.exists()


def test_a_genuine_period_two_branch_still_starts_and_reports_its_period():
    """SDOF oscillator below its period doubling at 1.96878: period 2 (the sweep test above)."""
    m = _model(SDOF)
    br = continue_orbit(m, omega=(1.92, 1.95), period=2, max_points=6)
    assert br.period == 2 and br.minimal_period == 2 and br.to_dict()["minimal_period"] == 2
    o = br.orbit(0)
    assert o.minimal_period == 2
    # the two section states differ: not the period-1 orbit counted twice
    assert np.max(np.abs(o.poincare[0] - o.poincare[1])) > 1e-3
