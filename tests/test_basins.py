"""Basins of attraction and attractor identification (``geardyn.basins``, ``geardyn basins``).

Pinned to things outside the basin code: the periodic orbits that shooting and continuation
find (their y_max, y_min and the unstable orbit on the basin boundary), the period detector of
the classification helpers, independent single runs (``geardyn.simulate`` with the adaptive
integrator) and constructed Poincare sequences whose attractors are known."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import geardyn
from geardyn.analysis import attractors as AT
from geardyn.analysis.classify import impact_regime
from geardyn.analysis.periodicity import detect_period
from geardyn.basins import basins
from geardyn.cli import main
from geardyn.continuation import continue_orbit, find_orbit
from geardyn.errors import ConfigError
from geardyn.paper.points import driving_speed

#: the SDOF-like oscillator of the continuation tests (constant stiffness, ka = 0): its primary
#: resonance softens and folds; at w_bar = 0.6 two stable period-1 orbits and an unstable one
SDOF = {"k11": 4.0, "k22": 4.0, "k33": 4.0, "k44": 4.0, "xi11": 0.1, "xi22": 0.1,
        "xi33": 0.1, "xi44": 0.1, "xi55": 0.03, "k25": 0.0, "k45": 0.0, "mu": 0.0, "ka": 0.0,
        "phi": 0.0, "Fm": 0.1, "ea": 0.1, "eb": 0.0, "phia": 0.0, "phib": 0.0}
JUMP = {"nondimensional": SDOF}
JUMP_RANGE = (-0.5, 2.5, -1.0, 1.0)
#: the same with a larger error: at w_bar = 2.2 a period-1 and a period-3 attractor
P1P3 = {"nondimensional": dict(SDOF, ea=0.3)}


def _model(cfg):
    return geardyn.load(cfg)


# ---- identification on constructed sequences --------------------------------------------
def _orbit(points, start, S):
    """S samples of a cyclic orbit through ``points`` (k, d), starting at phase ``start``."""
    k = len(points)
    return np.array([points[(start + j) % k] for j in range(S)], dtype=float)


def test_start_periods_are_detect_period_for_every_start():
    rng = np.random.default_rng(3)
    S, d = 64, 2
    seqs, scales = [], []
    for n in (1, 2, 3, 5, 7, 32):
        base = rng.normal(size=(n, d))
        seqs.append(_orbit(base, 0, S) + rng.normal(scale=1e-7, size=(S, d)))
        scales.append(1.0)
    seqs.append(rng.normal(size=(S, d)))                     # no period
    scales.append(2.0)
    seqs.append(np.full((S, d), 0.3))                        # constant
    scales.append(0.0)
    P = np.array(seqs)
    got = AT.start_periods(P, np.array(scales))
    want = [detect_period(p[-64:], scale=s) for p, s in zip(P, scales)]
    assert [g if g > 0 else None for g in got] == want
    assert want[:6] == [1, 2, 3, 5, 7, 32] and want[6] is None


def test_identify_period_two_phases_are_one_and_distinct_orbits_two():
    S = 64
    orbit2 = np.array([[1.0, 0.5], [0.2, -0.3]])
    other = np.array([[1.0, 0.5], [0.2, -0.1]])             # shares one point with orbit2
    P = np.array([_orbit(orbit2, 0, S), _orbit(orbit2, 1, S), _orbit(other, 1, S),
                  _orbit(orbit2, 1, S)])
    ptp = np.ones((4, 2))
    ident = AT.identify(P, ptp)
    assert ident.labels.tolist() == [0, 0, 1, 0]             # both phases: one attractor
    assert [a.period for a in ident.attractors] == [2, 2]
    assert [a.members for a in ident.attractors] == [3, 1]
    # diverged starts are their own class; NaN samples count as diverged
    P2 = np.concatenate([P, np.full((1, S, 2), np.nan)])
    ident = AT.identify(P2, np.ones((5, 2)), failed=np.array([0, 0, 0, 1, 0], bool))
    assert ident.labels.tolist() == [0, 0, 1, AT.DIVERGED, AT.DIVERGED]


def test_set_distance_is_two_sided():
    """The Hausdorff distance of two point sets is the larger of the two one-sided distances:
    a set that lies on another one but misses one of its points is that point's distance away,
    whichever set is named first."""
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    B = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]])
    assert AT.hausdorff(A, B) == 3.0 and AT.hausdorff(B, A) == 3.0
    assert AT.hausdorff(A, A[::-1]) == 0.0
    C = A + [[0.0, 0.5], [0.25, 0.0]]                   # each point moved: the largest move
    assert AT.hausdorff(A, C) == 0.5 and AT.hausdorff(C, A) == 0.5


def test_identify_keeps_apart_a_period_two_set_that_covers_only_one_side():
    """Two period-2 orbits: a just split one, its points 5e-4 x the amplitude apart (so it is
    period 2, the detector's tolerance is 1e-4, but both points lie within the merge tolerance
    1e-3 of one point), and one through that point and a far one. Every point of the first lies
    on the second, not the other way round: two attractors, whichever start comes first (the
    first start of a period is the one each cluster is grown from)."""
    S = 64
    split = np.array([[1.0, 0.5], [1.0005, 0.5]])
    other = np.array([[1.0, 0.5], [0.2, -0.3]])
    ptp = np.ones((3, 2))
    for order in ((split, other, split), (other, split, other)):
        P = np.array([_orbit(X, phase, S) for X, phase in zip(order, (0, 0, 1))])
        ident = AT.identify(P, ptp)
        assert ident.labels.tolist() == [0, 1, 0], ident.labels
        assert [a.period for a in ident.attractors] == [2, 2]
        assert [a.members for a in ident.attractors] == [2, 1]


def test_identify_clouds_by_their_sets_not_a_sample():
    """Starts on one quasi-periodic circle (an irrational rotation) at different phases share
    no sample, yet are one attractor; a second circle of another radius is another; a start
    converging slowly onto a period-1 point belongs to it."""
    S = 64
    rot = 2 * math.pi * (math.sqrt(5) - 1) / 2

    def circle(r, phase):
        a = phase + rot * np.arange(S)
        return np.column_stack([r * np.cos(a), r * np.sin(a)])
    P = [circle(1.0, p) for p in (0.0, 0.3, 1.1, 2.0, 2.9)] + [circle(0.6, 0.5),
                                                               circle(0.6, 1.7)]
    fixed = np.array([2.0, 0.0])
    P.append(np.tile(fixed, (S, 1)))
    # a slow spiral onto the fixed point: no period, but its last samples lie within 1e-3
    spiral = fixed + 5e-3 * np.exp(-0.05 * np.arange(S))[:, None] * circle(1.0, 0.0)
    P.append(spiral)
    P = np.array(P)
    ptp = np.full((len(P), 2), 2.0)
    ident = AT.identify(P, ptp)
    lab = ident.labels.tolist()
    assert lab[:5] == [lab[0]] * 5 and lab[5] == lab[6] != lab[0]
    assert lab[7] == lab[8] not in (lab[0], lab[5])
    assert len(ident.attractors) == 3
    kinds = {a.id: a.kind for a in ident.attractors}
    assert kinds[lab[0]] == "cloud" and kinds[lab[7]] == "periodic"


# ---- the jump region: two stable period-1 orbits, one unstable -------------------------
@pytest.fixture(scope="module")
def jump_orbits():
    """The three period-1 orbits at w_bar = 0.6 from continuation, refined by shooting with
    128 samples per period (the RK4 grid's step ends: 128 steps per period)."""
    m = _model(JUMP)
    br = continue_orbit(m, omega=(0.4, 1.0))
    sols = sorted(br.solutions_at(0.6), key=lambda o: o.stats["y_max"])
    assert [o.stable for o in sols] == [True, False, True]
    return [find_orbit(m, omega=0.6, guess=o.state, samples_per_period=128) for o in sols]


@pytest.fixture(scope="module")
def jump_basins():
    return basins(JUMP, omega=0.6, grid=12, range=JUMP_RANGE, periods=100, transient=200)


def test_jump_two_attractors_are_the_stable_branch_points(jump_orbits, jump_basins):
    res = jump_basins
    found = res.found
    assert len(found) == 2 and all(a["classification"] == "period-1" for a in found)
    want = sorted((o.stats["y_min"], o.stats["y_max"]) for o in jump_orbits if o.stable)
    got = sorted((a["y_min"], a["y_max"]) for a in found)
    assert np.max(np.abs(np.array(got) - np.array(want))) < 1e-6
    # the attractors' Poincare points are the stable orbits' states at the section
    for a in found:
        o = min((o for o in jump_orbits if o.stable),
                key=lambda o: abs(o.stats["y_max"] - a["y_max"]))
        assert a["poincare"]["y"][0] == pytest.approx(o.state[8], abs=1e-6)
        assert a["poincare"]["y_dot"][0] == pytest.approx(o.state[9], abs=1e-6)
    shares = [a["fraction"] for a in res.attractors]
    assert sum(shares) == pytest.approx(1.0, abs=1e-12) and min(shares) > 0.05
    assert np.array_equal(np.unique(res.labels), [0, 1])


def test_jump_basin_boundary_passes_the_unstable_orbit(jump_orbits, jump_basins):
    res = jump_basins
    saddle = next(o for o in jump_orbits if not o.stable)
    ys, vs = saddle.state[8], saddle.state[9]
    i = int(np.searchsorted(res.x, ys)) - 1        # the cell [x_i, x_i+1] x [v_j, v_j+1]
    j = int(np.searchsorted(res.v, vs)) - 1
    assert 0 <= i < len(res.x) - 1 and 0 <= j < len(res.v) - 1
    block = res.labels[max(j - 1, 0):j + 3, max(i - 1, 0):i + 3]   # the cell and one around
    assert set(np.unique(block)) == {0, 1}
    # and far from it the basins are not mixed at every cell (a real boundary, not noise)
    assert (res.labels == res.labels[0, 0]).sum() > 0.2 * res.labels.size


def test_attractors_json_fields_are_the_attractors(jump_orbits, jump_basins, tmp_path):
    """attractors.json: each attractor's classification, period, amplitudes, impact regime and
    share, a representative initial state (a start of the grid that reaches it: its label
    there is the attractor's id) and its Poincare points in every state."""
    res = jump_basins
    names = list(res.model.system.state_names)
    res.save(tmp_path, plots=False)
    att = json.loads((tmp_path / "attractors.json").read_text())
    assert [a["id"] for a in att] == [0, 1]
    q0 = res.model.system.static_equilibrium()
    for a in att:
        o = min((o for o in jump_orbits if o.stable),
                key=lambda o: abs(o.stats["y_max"] - a["y_max"]))
        assert a["classification"] == "period-1" and a["period"] == 1
        assert a["y_rms"] == pytest.approx(o.stats["y_rms"], abs=1e-6)
        assert a["y_min"] < a["y_rms"] < a["y_max"]
        # the regime of the orbit's own contact fractions: the small orbit keeps contact
        # (y > 1), the large one loses it once a period
        assert a["impact_regime"] == impact_regime(o.stats["contact_loss_fraction"],
                                                   o.stats["back_contact_fraction"])
        assert a["impact_regime"] == ("no-impact" if o.stats["y_min"] > 1 else "single-sided")
        assert a["fraction"] == (res.labels == a["id"]).sum() / res.labels.size
        q = a["initial_state"]
        assert list(q) == names
        i = int(np.flatnonzero(res.x == q["y"])[0])
        j = int(np.flatnonzero(res.v == q["y_dot"])[0])
        assert res.labels[j, i] == a["id"]
        others = [k for k, n in enumerate(names) if n not in ("y", "y_dot")]
        assert [q[names[k]] for k in others] == [float(q0[k]) for k in others]
        # one Poincare point per state: the stable orbit's state at the section
        assert sorted(a["poincare"]) == sorted(names)
        assert [len(v) for v in a["poincare"].values()] == [1] * len(names)
        assert [a["poincare"][n][0] for n in names] == pytest.approx(list(o.state), abs=1e-6)


def _jump_toml(path):
    path.write_text("[nondimensional]\n" + "".join(f"{k} = {float(v)!r}\n"
                                                   for k, v in SDOF.items()))
    return str(path)


def test_cli_flags_are_the_library_call(jump_basins, tmp_path, capsys):
    """--omega --range --grid --periods --transient --workers --out --format netcdf: the
    command's basins.nc and attractors.json are those of the same library call."""
    import xarray as xr
    out = tmp_path / "b"
    assert main(["basins", _jump_toml(tmp_path / "jump.toml"), "--omega", "0.6", "--range",
                 *(str(v) for v in JUMP_RANGE), "--grid", "12", "--periods", "100",
                 "--transient", "200", "--method", "rk4", "--workers", "1", "--format",
                 "netcdf", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "2 attractor(s) over 12 x 12 starts in (y, y_dot)" in text
    # a pair's attractor lines: its one amplitude, no mesh named
    for a in jump_basins.found:
        assert (f"  {a['id']}: {a['classification']}: {a['fraction']:.1%} of the starts, "
                f"y {a['y_min']:.4g} .. {a['y_max']:.4g} b, {a['impact_regime']}\n") in text
    assert sorted(p.name for p in out.iterdir()) == ["attractors.json", "basins.nc",
                                                     "basins.png"]
    ds = xr.open_dataset(out / "basins.nc")
    assert np.array_equal(ds["attractor"].values, jump_basins.labels)
    assert np.array_equal(ds["start_y"].values, np.linspace(-0.5, 2.5, 12))
    assert np.array_equal(ds["start_y_dot"].values, np.linspace(-1.0, 1.0, 12))
    assert ds.attrs["periods"] == 100 and ds.attrs["transient"] == 200
    assert float(ds["fraction"].sum()) == pytest.approx(1.0, abs=1e-12)
    ds.close()
    assert json.loads((out / "attractors.json").read_text()) == json.loads(
        json.dumps(jump_basins.attractors))


def test_adaptive_method_finds_the_same_two_orbits(jump_orbits, tmp_path, capsys):
    """--method adaptive (Dormand-Prince, gap crossings located): the same two stable orbits,
    to the accuracy of its tolerances."""
    out = tmp_path / "a"
    assert main(["basins", _jump_toml(tmp_path / "jump.toml"), "--omega", "0.6", "--range",
                 "0.5", "2.0", "-0.6", "0.6", "--grid", "3", "--periods", "30", "--transient",
                 "200", "--method", "adaptive", "--workers", "1", "--format", "csv", "--out",
                 str(out)]) == 0
    capsys.readouterr()
    att = json.loads((out / "attractors.json").read_text())
    assert len(att) == 2 and all(a["classification"] == "period-1" for a in att)
    want = sorted(o.stats["y_max"] for o in jump_orbits if o.stable)
    assert sorted(a["y_max"] for a in att) == pytest.approx(want, abs=1e-4)
    rows = (out / "basins.csv").read_text().splitlines()
    assert rows[0] == "y,y_dot,attractor,classification,start_period" and len(rows) == 10


def test_train_planes_are_named_after_the_meshes(tmp_path, capsys):
    """A train's basin plane: its meshes' y_<mesh>, y_dot_<mesh> (the first mesh's by
    default); an unknown name lists the train's states."""
    import xarray as xr
    cfg = str(Path(__file__).resolve().parents[1] / "examples" / "idler_train.toml")
    m = geardyn.load(cfg)
    system = m.system
    res = basins(m, speed=1500.0, grid=3, periods=10, transient=10)
    assert res.plane == ("y_m1", "y_dot_m1")
    out = tmp_path / "t"
    assert main(["basins", cfg, "--speed", "1500", "--plane", "y_m2,y_dot_m2", "--grid", "3",
                 "--periods", "10", "--transient", "10", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "in (y_m2, y_dot_m2)" in text
    ds = xr.open_dataset(out / "basins.nc")
    assert ds["attractor"].dims == ("start_y_dot_m2", "start_y_m2")
    i = list(system.state_names).index("y_m2")
    q0 = system.static_equilibrium()
    assert ds["start_y_m2"].values == pytest.approx([q0[i] - 3, q0[i], q0[i] + 3], abs=1e-12)
    rep = ds["representative"].values                       # the other states at equilibrium
    assert np.array_equal(np.delete(rep, [i, i + 1], axis=1),
                          np.tile(np.delete(q0, [i, i + 1]), (rep.shape[0], 1)))
    ds.close()
    att = json.loads((out / "attractors.json").read_text())
    assert [mm["mesh"] for mm in att[0]["meshes"]] == ["m1", "m2"]
    # each mesh's amplitude is that of an independent single run (the adaptive integrator)
    r = geardyn.simulate(m, speed=1500.0, periods=10, transient=50, lyapunov=False)
    assert att[0]["classification"] == r.classification == "period-1"
    for mm, want in zip(att[0]["meshes"], r.summary["meshes"]):
        assert mm["y_max"] == pytest.approx(want["y_max"], abs=1e-4)
    # the printed amplitudes are each mesh's, named (not the first mesh's alone, unnamed)
    line = next(ln for ln in text.splitlines() if ln.startswith("  0: "))
    assert line.endswith("of the starts, " + "; ".join(
        f"mesh {mm['mesh']}: y {mm['y_min']:.4g} .. {mm['y_max']:.4g} b, {mm['impact_regime']}"
        for mm in att[0]["meshes"]))
    capsys.readouterr()
    assert main(["basins", cfg, "--speed", "1500", "--plane", "y,y_dot", "--out",
                 str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("geardyn: error: unknown state 'y'") and err.count("\n") == 1
    assert "y_m1, y_dot_m1, y_m2, y_dot_m2" in err and not (tmp_path / "bad").exists()


# ---- periods -----------------------------------------------------------------------------
def test_period_two_orbit_is_one_attractor_whatever_phase():
    m = _model(JUMP)
    res = basins(m, omega=1.92, grid=8, periods=64, transient=400)
    assert len(res.attractors) == 1 and res.attractors[0]["classification"] == "period-2"
    assert res.attractors[0]["fraction"] == 1.0 and (res.start_period == 2).mean() > 0.8
    # the starts ended on both phases of the orbit at their last section
    last = res.last_section.reshape(-1, 2)[res.start_period.ravel() == 2]
    phases = np.unique(np.round(last[:, 0], 4))
    assert phases.size == 2 and abs(phases[1] - phases[0]) > 0.02
    assert (np.abs(last[:, 0] - phases[0]) < 1e-3).sum() >= 4
    assert (np.abs(last[:, 0] - phases[1]) < 1e-3).sum() >= 4
    # the attractor's two points are the stable period-2 orbit that shooting finds
    a = res.attractors[0]
    q = np.array([a["poincare"][n][0] for n in m.system.state_names])
    o = find_orbit(m, omega=1.92, period=2, guess=q)
    assert o.stable and o.minimal_period == 2
    assert sorted(a["poincare"]["y"]) == pytest.approx(sorted(o.poincare[:, 8]), abs=1e-6)
    assert sorted(phases) == pytest.approx(sorted(o.poincare[:, 8]), abs=1e-4)


def test_period_one_and_period_three_are_two_attractors():
    m = _model(P1P3)
    res = basins(m, omega=2.2, grid=12, periods=64, transient=300)
    found = res.found
    assert sorted(a["classification"] for a in found) == ["period-1", "period-3"]
    assert sum(a["fraction"] for a in res.attractors) == pytest.approx(1.0, abs=1e-12)
    # each is a stable periodic orbit that shooting finds from its Poincare point
    for a in found:
        q = np.array([a["poincare"][n][0] for n in m.system.state_names])
        o = find_orbit(m, omega=2.2, period=a["period"], guess=q, samples_per_period=128)
        assert o.stable and o.minimal_period == a["period"]
        assert a["y_max"] == pytest.approx(o.stats["y_max"], abs=1e-6)


def test_paper_preset_period_three_and_quasi_periodic_coexist():
    """The seed paper's 4199.15 rpm (driving gear 13397.29 rpm in the preset's reading): the
    period-3 response of the static equilibrium and the quasi-periodic attractor of continued
    sweeps, each with its share."""
    m = geardyn.load("paper")
    speed = driving_speed(4199.15, m)
    res = basins(m, speed=speed, grid=13, periods=300, transient=300)
    kinds = sorted(a["classification"] for a in res.found)
    assert kinds == ["period-3", "quasi-periodic"]
    for a in res.found:
        assert 0.1 < a["fraction"] < 0.9
    assert sum(a["fraction"] for a in res.attractors) == pytest.approx(1.0, abs=1e-12)
    # the centre start is the static equilibrium: simulate's response from it is period-3
    p3 = next(a for a in res.found if a["classification"] == "period-3")
    assert res.labels[6, 6] == p3["id"]
    assert geardyn.simulate(m, speed=speed, lyapunov=False).classification == "period-3"


@pytest.mark.slow
def test_paper_quasi_periodic_attractor_confirmed_by_adaptive_run():
    m = geardyn.load("paper")
    speed = driving_speed(4199.15, m)
    res = basins(m, speed=speed, grid=9, periods=300, transient=300)
    qp = next(a for a in res.found if a["classification"] == "quasi-periodic")
    q = [qp["initial_state"][n] for n in m.system.state_names]
    r = geardyn.simulate(m, speed=speed, initial=q, periods=400, transient=300)
    assert r.classification == "quasi-periodic"


# ---- reproducibility -----------------------------------------------------------------------
def _same(a, b):
    assert np.array_equal(a.labels, b.labels)
    assert json.dumps(a.attractors, default=str) == json.dumps(b.attractors, default=str)


def test_labels_bit_identical_across_worker_counts():
    m = geardyn.load("paper")
    kw = dict(speed=13397.29, grid=(10, 9), periods=120, transient=100)
    one = basins(m, workers=1, **kw)
    two = basins(m, workers=2, **kw)
    _same(one, two)
    assert len(one.found) >= 2


def test_package_names_basins_the_function_loaded_on_first_use():
    """geardyn.basins / geardyn.Basins are the package's lazy names: ``import geardyn`` does not
    load the module, and importing the submodule geardyn.basins leaves geardyn.basins the
    function."""
    import subprocess
    import sys
    code = ("import sys, geardyn; print('geardyn.basins' in sys.modules); "
            "import geardyn.basins; m = sys.modules['geardyn.basins']; "
            "print(callable(geardyn.basins), geardyn.basins is m.basins, "
            "geardyn.Basins is m.Basins, 'basins' in dir(geardyn))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[:2] == ["False", "True True True True"], out


# ---- memory, outputs, interruption -----------------------------------------------------------
def test_memory_does_not_grow_with_the_periods(monkeypatch):
    """The lanes keep the last ``samples`` Poincare samples and no series."""
    from geardyn.numerics import integrators
    rk4 = integrators.get("rk4")
    seen = []
    orig = rk4.run_lanes

    def spy(*a, **k):
        seen.append((k["store"], k["n_poincare"], k["periods"]))
        return orig(*a, **k)
    monkeypatch.setattr(rk4, "run_lanes", spy)
    basins(JUMP, omega=0.6, grid=4, periods=300, transient=0, samples=16)
    grid_calls = [s for s in seen if s[1] == 16]
    assert grid_calls and all(store is False for store, _, _ in grid_calls)


def test_files_written(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["basins", "paper", "--speed", "13397.29", "--grid", "6", "5", "--periods",
                 "60", "--transient", "60", "--out", str(out), "--format", "csv"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["attractors.json", "basins.csv",
                                                     "basins.png"]
    att = json.loads((out / "attractors.json").read_text())
    assert isinstance(att, list) and att
    for a in att:
        for key in ("id", "classification", "period", "y_max", "y_min", "y_rms",
                    "impact_regime", "fraction", "initial_state", "poincare"):
            assert key in a
    assert sum(a["fraction"] for a in att) == pytest.approx(1.0)
    rows = (out / "basins.csv").read_text().splitlines()
    assert rows[0] == "y,y_dot,attractor,classification,start_period" and len(rows) == 31
    text = capsys.readouterr().out
    assert "attractor(s) over 6 x 5 starts" in text
    out2 = tmp_path / "n"
    assert main(["basins", "paper", "--speed", "13397.29", "--grid", "3", "--periods", "20",
                 "--transient", "0", "--plane", "y1,y1_dot", "--out", str(out2)]) == 0
    import xarray as xr
    ds = xr.open_dataset(out2 / "basins.nc")
    assert ds["attractor"].dims == ("start_y1_dot", "start_y1")
    assert float(ds.fraction.sum()) + ds.attrs["diverged_fraction"] == pytest.approx(1.0)
    ds.close()


def test_interrupted_run_writes_nothing(tmp_path):
    calls = []

    def stop(done, total):
        calls.append(done)
        if done > 0:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        basins(JUMP, omega=0.6, grid=(30, 20), periods=20, transient=0, progress=stop)
    assert calls[0] == 0 and calls[-1] < 600


def test_ctrl_c_in_the_command_leaves_no_folder(tmp_path, monkeypatch, capsys):
    import importlib
    B = importlib.import_module("geardyn.basins")   # the module (geardyn.basins: the function)

    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(B, "run_chunks", interrupted)
    out = tmp_path / "out"
    assert main(["basins", "paper", "--speed", "13397.29", "--grid", "4", "--out",
                 str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "geardyn: interrupted"
    assert not out.exists()


# ---- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, words", [
    (["--plane", "y,q"], ["unknown state 'q'", "x1, x1_dot", "y, y_dot"]),
    (["--plane", "y,y"], ["twice"]),
    (["--plane", "y"], ["two states", "x1, x1_dot"]),
    (["--range", "1", "1", "0", "2"], ["range of y", "empty"]),
    (["--range", "0", "2", "3", "-3"], ["range of y_dot", "empty"]),
    (["--grid", "1"], ["--grid", "at least 2"]),
    (["--grid", "8", "1"], ["--grid", "at least 2"]),
    (["--grid", "8", "8", "8"], ["--grid"]),
    (["--samples", "500", "--periods", "100"], ["samples (500)"]),
])
def test_bad_input_is_one_line_exit_2_nothing_written(argv, words, tmp_path, capsys,
                                                    monkeypatch):
    import importlib
    B = importlib.import_module("geardyn.basins")

    def no_work(*a, **k):
        raise AssertionError("the starts were integrated")
    monkeypatch.setattr(B, "run_chunks", no_work)   # refused before any work
    out = tmp_path / "out"
    code = main(["basins", "paper", "--speed", "13397.29", *argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("geardyn: error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err
    assert not out.exists()


def test_library_errors_name_the_argument():
    with pytest.raises(ConfigError, match="unknown state 'yy'.*y_dot"):
        basins(JUMP, omega=0.6, plane=("yy", "y_dot"))
    with pytest.raises(ConfigError, match="at least 2"):
        basins(JUMP, omega=0.6, grid=(5, 1))
    with pytest.raises(ConfigError, match="range of y"):
        basins(JUMP, omega=0.6, range=(1.0, 1.0, -1.0, 1.0))
    with pytest.raises(ConfigError, match="operating point|omega"):
        basins(JUMP)


# ---- multi-start sweeps ------------------------------------------------------------------------
MULTI = dict(omega=(0.4, 0.8, 9), periods=64, transient=200)


@pytest.fixture(scope="module")
def jump_multistart():
    return geardyn.sweep(JUMP, starts=12, **MULTI)


def test_multistart_sweep_finds_both_branches_between_the_folds(jump_orbits, jump_multistart):
    """In the softening resonance the up/down branches coexist between the folds (0.5074,
    0.7296, from continuation): two attractors there, one outside; each followed along the
    sweep as one track; at w_bar = 0.6 the two are the stable orbits of shooting."""
    import xarray as xr
    kw = MULTI
    ds = jump_multistart
    x = ds["value"].values
    n_att = ds["n_attractors"].values[0]
    inside = (x > 0.52) & (x < 0.68)
    assert (n_att[inside] == 2).all() and (n_att[(x < 0.5) | (x > 0.74)] == 1).all()
    share = ds["attractor_share"].values[0]
    total = np.nansum(share, axis=1) + ds["diverged_share"].values[0]
    assert np.allclose(total, 1.0, atol=1e-12)
    # the attractor dimension is as long as the most attractors; the rest is padding
    assert ds.sizes["attractor"] == 2
    one = n_att == 1
    assert np.isnan(share[one, 1]).all() and np.isfinite(share[~one]).all()
    assert (ds["attractor_classification"].values[0][one, 1] == "").all()
    assert np.isnan(ds["attractor_y_max"].values[0][one, 1]).all()
    assert (ds["attractor_track"].values[0][one, 1] == -1).all()
    assert np.isnan(ds["attractor_poincare_y"].values[0][one, 1]).all()
    # each share is the fraction of the point's starts labelled with that attractor
    lab = ds["start_attractor"].values[0]
    for a in range(2):
        counts = (lab == a).sum(axis=1) / ds.sizes["start"]
        assert np.array_equal(counts[n_att > a], share[n_att > a, a])
    # the two branches: two tracks, the small response (max y < 1.2) one of them throughout
    tr = ds["attractor_track"].values[0]
    ymax = ds["attractor_y_max"].values[0]
    low = {int(tr[i, a]) for i in range(len(x)) for a in range(n_att[i]) if ymax[i, a] < 1.2}
    high = {int(tr[i, a]) for i in range(len(x)) for a in range(n_att[i]) if ymax[i, a] > 1.3}
    assert len(low) == 1 and len(high) == 1 and low != high
    i = int(np.argmin(np.abs(x - 0.6)))
    got = sorted(ymax[i, :2])
    want = sorted(o.stats["y_max"] for o in jump_orbits if o.stable)
    assert got == pytest.approx(want, abs=1e-6)
    # the plain variables are those of a plain sweep, bit for bit (start 0 is its start)
    plain = geardyn.sweep(JUMP, **kw)
    for v in plain.data_vars:
        xr.testing.assert_identical(plain[v], ds[v])
    # starts: 0 the static equilibrium, the others spread over the plane
    sy, sv = ds["start_y"].values, ds["start_y_dot"].values
    q0 = _model(JUMP).system.static_equilibrium()
    assert (sy[:, 0] == q0[8]).all() and (sv[:, 0] == 0).all()
    assert np.unique(np.round(np.column_stack([sy[0], sv[0]]), 9), axis=0).shape[0] == 12
    assert (np.abs(sy - q0[8]) <= 3).all() and (np.abs(sv) <= 3 * x[:, None]).all()


def test_multistart_figures_draw_every_attractor(jump_multistart):
    """bifurcation.png: each attractor's Poincare y at its point in its track's colour;
    frequency_response.png: each track's rms and peak-to-peak of y; both with the coexistence
    strip (the number of attractors per point)."""
    import matplotlib
    matplotlib.use("Agg")
    from geardyn.plots.basins import attractor_colour
    from geardyn.plots.sweep import plot_bifurcation, plot_frequency_response
    ds = jump_multistart
    x = ds["value"].values
    n_att = ds["n_attractors"].values[0]
    tr = ds["attractor_track"].values[0]
    Y = ds["attractor_poincare_y"].values[0]

    def strip_of(ax):
        steps = [ln for ln in ax.get_lines() if ln.get_drawstyle().startswith("steps")]
        assert len(steps) == 1
        return steps[0].get_ydata()

    fig = plot_bifurcation(ds)
    ax, strip = fig.axes[:2]
    assert np.array_equal(strip_of(strip), n_att)
    drawn = [(float(ln.get_xdata()[0]), tuple(np.round(ln.get_color(), 6)),
              tuple(np.asarray(ln.get_ydata(), float)))
             for ln in ax.get_lines() if ln.get_marker() == "o"]
    want = [(float(x[i]), tuple(np.round(attractor_colour(int(tr[i, a])), 6)),
             tuple(Y[i, a][np.isfinite(Y[i, a])]))
            for i in range(len(x)) for a in range(int(n_att[i]))]
    assert sorted(drawn) == sorted(want)
    assert len({c for _, c, _ in drawn}) == len({int(t) for t in tr.ravel() if t >= 0}) == 2

    fig = plot_frequency_response(ds)
    ax1, ax2, strip = fig.axes[:3]
    assert np.array_equal(strip_of(strip), n_att)
    for axq, name in ((ax1, "attractor_y_rms"), (ax2, "attractor_y_ptp")):
        q = ds[name].values[0]
        curves = {tuple(np.round(ln.get_color(), 6)): np.asarray(ln.get_ydata(), float)
                  for ln in axq.get_lines() if ln.get_linestyle() == "-"}
        for t in (0, 1):
            want = np.full(len(x), np.nan)
            for i in range(len(x)):
                hit = np.flatnonzero(tr[i] == t)
                if hit.size:
                    want[i] = q[i, hit[0]]
            got = curves[tuple(np.round(attractor_colour(t), 6))]
            assert np.array_equal(got, want, equal_nan=True)
        assert np.isnan(curves[tuple(np.round(attractor_colour(1), 6))]).any()


def test_multistart_period_two_is_one_attractor():
    ds = geardyn.sweep(JUMP, omega=(1.92, 1.94, 2), periods=64, transient=400, starts=8)
    assert ds["n_attractors"].values.tolist() == [[1, 1]]
    assert ds["attractor_classification"].values[0, :, 0].tolist() == ["period-2"] * 2


def test_multistart_cli_files_and_errors(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["sweep", "paper", "--speed", "13000", "13400", "2", "--periods", "40",
                 "--transient", "40", "--samples", "40", "--starts", "3", "--format", "csv",
                 "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir() if p.name != "chunks")
    assert names == ["attractors.csv", "bifurcation.png", "frequency_response.png",
                     "poincare.csv", "sweep.csv"]
    rows = (out / "attractors.csv").read_text().splitlines()
    assert rows[0].startswith("speed_rpm,attractor,track,classification")
    capsys.readouterr()
    for argv, words in ((["--starts", "0"], ["--starts", "0"]),
                        (["--starts", "2", "--direction", "up"], ["starts", "independent"])):
        bad = tmp_path / "bad"
        with pytest.raises(SystemExit) as e:
            code = main(["sweep", "paper", "--speed", "13000", "13400", "2", *argv, "--out",
                         str(bad)])
            raise SystemExit(code)
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.startswith("geardyn: error: ") and \
            err.count("\n") == 1, err
        for w in words:
            assert w in err
        assert not bad.exists()
    with pytest.raises(ConfigError, match="starts"):
        geardyn.sweep(JUMP, omega=(0.5, 0.6, 2), starts=0)
    with pytest.raises(ConfigError, match="starts"):
        geardyn.study(JUMP, vary="ea", values=[0.1, 0.2], omega=(0.5, 0.6, 2), starts=2)
