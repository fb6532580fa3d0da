"""geardyn.regime_map / ``geardyn map``: the regime boundaries against the analytic grazing
curves of the linear response, maps against 1-D sweeps and single runs, bad input, files,
resume."""

import csv
import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from sweep_cases import CHAOTIC

import geardyn
from geardyn.cli import main
from geardyn.errors import ConfigError
from geardyn.model.config import model_with_param
from geardyn.numerics.linear import harmonic_response
from geardyn.sweep import engine, maps, regime_map, save_map

ROOT = Path(__file__).resolve().parents[1]
PHYSICAL = ROOT / "examples" / "physical.toml"
CH = {"nondimensional": CHAOTIC}
#: most maps here keep a short transient on purpose (the numbers compared do not need it settled)
pytestmark = pytest.mark.filterwarnings("ignore:the transient of:UserWarning")

#: the SDOF-like gear oscillator: k25 = k45 = 0 (the lateral motion decoupled), constant mesh
#: stiffness, no friction, one error harmonic: y'' + 2 xi55 y' + f(y) = Fm + ea w^2 cos(w t)
XI = 0.1
SDOF = {"k11": 4.0, "k22": 4.0, "k33": 4.0, "k44": 4.0, "xi11": 0.1, "xi22": 0.1,
        "xi33": 0.1, "xi44": 0.1, "xi55": XI, "k25": 0.0, "k45": 0.0, "mu": 0.0, "ka": 0.0,
        "phi": 0.0, "Fm": 0.5, "ea": 0.1, "eb": 0.0, "phia": 0.0, "phib": 0.0}
#: few periods: the mesh mode decays by e^-XI t_bar, e^-20 over 200 t_bar of transient
QUICK = dict(periods=20, transient=60, samples=20)


def amplitude(w, ea, xi=XI):
    """|Y(w)| of y'' + 2 xi y' + y = ea w^2 cos(w t), in closed form."""
    w = np.asarray(w, dtype=float)
    return ea * w ** 2 / np.sqrt((1 - w ** 2) ** 2 + (2 * xi * w) ** 2)


def _near_boundary(analytic: np.ndarray) -> np.ndarray:
    """Points of the grid with a neighbour (one cell away along either axis) of the other
    analytic class: the boundary lies within one grid cell of them."""
    a = analytic
    out = np.zeros_like(a, dtype=bool)
    out[1:] |= a[1:] != a[:-1]
    out[:-1] |= a[1:] != a[:-1]
    out[:, 1:] |= a[:, 1:] != a[:, :-1]
    out[:, :-1] |= a[:, 1:] != a[:, :-1]
    return out


def test_closed_form_amplitude_is_the_linear_harmonic_response():
    """The amplitude the grazing tests use is numerics.linear's steady state of the pair."""
    m = geardyn.load({"nondimensional": dict(SDOF, ea=0.2)})
    for w in (0.5, 1.0, 1.7):
        t = np.linspace(0, 2 * math.pi / w, 4001)
        y = harmonic_response(m, w, t)[:, 8]
        assert 0.5 * (y.max() - y.min()) == pytest.approx(float(amplitude(w, 0.2)), rel=1e-6)
        assert 0.5 * (y.max() + y.min()) == pytest.approx(1 + 0.5, rel=1e-9)  # 1 + Fm


def test_no_impact_boundary_is_the_linear_grazing_curve():
    """In permanent contact the SDOF oscillator is linear: y(t) = 1 + Fm + |Y(w)| cos(w t +
    phase), so the teeth separate exactly where min y = 1 + Fm - |Y| < 1, i.e. |Y(w, ea)| > Fm.
    The map's no-impact region must be that region to within one grid cell (and within the
    sampling of min y on the RK4 steps), and inside it y_min, y_max are the linear ones.

    ``up``: each line of the map continues the linear branch until it grazes (at lower w the
    softening resonance has an impacting branch beside the linear one; a continuation from below
    stays on the linear one)."""
    Fm = SDOF["Fm"]
    ds = regime_map({"nondimensional": SDOF}, omega=(0.3, 2.0, 18),
                    param=("ea", 0.02, 0.3, 8), direction="up", **QUICK)
    assert ds["impact_regime"].dims == ("value", "param")
    W, EA = np.meshgrid(ds["value"].values, ds["param"].values, indexing="ij")
    A = amplitude(W, EA)
    margin = (1 + Fm - A) - 1  # analytic min y - 1
    analytic = margin >= 0
    got = ds["impact_regime"].values == "no-impact"
    assert 10 < analytic.sum() < analytic.size - 10  # the boundary crosses the grid
    wrong = got != analytic
    near = _near_boundary(analytic)
    assert np.all(near[wrong]), (W[wrong], EA[wrong])
    assert np.all(np.abs(margin[wrong]) < 2e-3), margin[wrong]
    # where the analytic response stays in contact the map's response is the linear one
    lin = analytic & (margin > 2e-3)
    np.testing.assert_allclose(ds["y_min"].values[lin], (1 + Fm - A)[lin], atol=1e-3)
    np.testing.assert_allclose(ds["y_max"].values[lin], (1 + Fm + A)[lin], atol=1e-3)
    assert set(ds["classification"].values[lin]) == {"period-1"}


def test_both_grazing_curves_with_a_nearly_linear_dead_zone():
    """Beyond the first grazing the response of the paper's dead zone (g = 0) is no longer
    linear, so its back-flank grazing has no closed form. With gap_stiffness_ratio g = 0.99 it
    has one, with a proven error bound: f(y) = y - (1 - g) clip(y, -1, 1), so y = y0 + d with
    y0 = Fm + |Y| cos(...) the linear (g = 1) steady state and d the response of the linear
    oscillator to (1 - g) clip(y), |d| <= (1 - g) ||h||_1 = D (h its impulse response; this
    also makes the steady state unique, (1 - g) ||h||_1 < 1, so every start reaches it). Hence

    * first grazing, exact: in contact y = Fm + 1 - g + |Y| cos(...), no impact iff
      |Y| < Fm - g;
    * back flank: min y < -1 where Fm - |Y| + D < -1, min y > -1 where Fm - |Y| - D > -1;
      only the points inside that band of width 2 D may go either way.

    Both are checked on an (omega, Fm) map with every point from rest (independent), and
    |y_min - (Fm - |Y|)| <= D everywhere."""
    g, ea = 0.99, 1.0
    case = dict(SDOF, gap_stiffness_ratio=g, ea=ea)
    ds = regime_map({"nondimensional": case}, omega=(0.4, 2.0, 17),
                    param=("Fm", 1.0, 4.0, 7), **QUICK)
    W, FM = np.meshgrid(ds["value"].values, ds["param"].values, indexing="ij")
    A = amplitude(W, ea)
    t = np.linspace(0.0, 400.0, 400001)
    wd = math.sqrt(1 - XI ** 2)
    h1 = np.trapezoid(np.exp(-XI * t) * np.abs(np.sin(wd * t)) / wd, t)
    assert h1 == pytest.approx(1 / math.tanh(math.pi * XI / (2 * wd)), rel=1e-6)  # closed form
    D = (1 - g) * h1
    assert D < 0.07
    regime = ds["impact_regime"].values
    # first grazing: exact
    first = FM + 1 - g - A - 1
    wrong = (regime == "no-impact") != (first >= 0)
    assert np.all(np.abs(first[wrong]) < 2e-3), first[wrong]
    # back flank: outside the band of width 2 D about Fm - |Y| = -1 the map must agree
    back = FM - A + 1
    double = regime == "double-sided"
    assert double[back < -D].all() and not double[back > D].any()
    assert 5 <= (back < -D).sum() and 5 <= (back > D).sum() \
        and (np.abs(back) <= D).sum() <= 0.1 * back.size
    assert {"no-impact", "single-sided", "double-sided"} <= set(regime.ravel())
    assert np.abs(ds["y_min"].values - (FM - A)).max() <= D + 1e-3
    assert np.abs(ds["y_max"].values - (FM + A)).max() <= D + 1e-3


@pytest.mark.parametrize("direction", ["up", "down"])
def test_up_down_map_lines_are_the_1d_continuations(direction):
    """Each line of an up/down map (its M chains run in lock step, M >= 4: the block kernel)
    is, bit for bit, the 1-D sweep continuation of its value of the key; N = 20 > CHAIN_POINTS:
    the chains cross a chunk boundary."""
    kw = dict(omega=(0.7, 1.3, 20), periods=30, transient=50, samples=30, direction=direction)
    ds = regime_map(CH, param=("ea", 0.2, 0.4, 5), **kw)
    assert ds.sizes["value"] == 20 > engine.CHAIN_POINTS
    m = geardyn.load(CH)
    for j in (1, 4):
        one = geardyn.sweep(model_with_param(m, "ea", float(ds["param"][j])), **kw)
        assert list(one["direction"].values) == [direction]
        for v in one.data_vars:
            if v == "lyapunov_tolerance":
                continue
            a, b = ds[v].isel(param=j).values, one[v].isel(direction=0).values
            assert a.shape == b.shape, v
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), v
        np.testing.assert_array_equal(ds["omega"].values[:, j], one["omega"].values)
    # the lines differ (a continuation that ignored the key would not)
    assert not np.array_equal(ds["y_rms"].values[:, 1], ds["y_rms"].values[:, 4])


def test_independent_map_point_is_the_single_sweep_point_and_the_rk4_run():
    kw = dict(periods=40, transient=70, samples=40)
    m = geardyn.load(CH)
    ds = regime_map(m, omega=(0.7, 1.3, 5), param=("ea", 0.4, 0.6, 3), **kw)
    for i, j in ((3, 1), (0, 2)):
        w, v = float(ds["value"][i]), float(ds["param"][j])
        one = geardyn.sweep(m, param=("ea", v, v, 1), at_omega=w, **kw)
        for name in one.data_vars:
            if name == "lyapunov_tolerance":
                continue
            a, b = np.asarray(ds[name].values[i, j]), np.asarray(one[name].values[0, 0])
            assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name
        r = geardyn.simulate(model_with_param(m, "ea", v), omega=w, method="rk4",
                             periods=40, transient=70, steps_per_period=128, lyapunov=False)
        np.testing.assert_array_equal(ds["poincare_y"].values[i, j], r.poincare[-40:, 8])
        assert ds["y_rms"].values[i, j] == r.summary["y_rms"]
        assert ds["classification"].values[i, j] == r.classification


def test_physical_map_quantities_are_per_point():
    """A speed x T1 map of a physical case: the speed is held (w_bar from it), and the dynamic
    factor divides by each point's own static force (T1 changes it)."""
    kw = dict(periods=20, transient=310, samples=20)
    m = geardyn.load(PHYSICAL)
    ds = regime_map(m, speed=(6000, 12000, 2), param=("T1", 40, 120, 2), **kw)
    assert ds["value"].attrs["name"] == "speed_rpm" and ds["param"].attrs["units"] == "N m"
    for i, j in ((0, 0), (1, 1)):
        s, v = float(ds["value"][i]), float(ds["param"][j])
        mv = model_with_param(m, "T1", v)
        one = geardyn.sweep(mv, speed=(s, s, 1), **kw)
        assert ds["omega"].values[i, j] == mv.omega_from_speed(s)
        for name in ("dynamic_factor", "force_max_N", "dte_ptp_um", "impacts_back_per_cycle",
                     "y_rms", "impact_regime"):
            assert ds[name].values[i, j] == one[name].values[0, 0], name
    # the dynamic factor is F_max / F_static with F_static = F_m, the mean load of T1
    Fm = np.array([model_with_param(m, "T1", float(v)).physical.Fm
                   for v in ds["param"].values])
    np.testing.assert_allclose(ds["dynamic_factor"].values,
                               ds["force_max_N"].values / Fm[None, :], rtol=1e-9)


def test_a_torque_map_varies_the_transmitted_load():
    """A map over T1 keeps the torques in balance (T2 = T1 r2/r1): the mean mesh force of the
    steady response is the transmitted load T1/r1 (within the friction arms' 2 %), at 20 N m
    811 N, not the 1099 N of T1 = 20 against the config's T2 = 299 N m; a higher torque, a
    higher mean mesh load."""
    m = geardyn.load(PHYSICAL)
    r1 = m.physical.r1
    ds = regime_map(m, speed=(4000, 20000, 2), param=("T1", 20, 200, 2), periods=40,
                    transient=300, samples=20)
    F = ds["force_mean_N"].values
    T1 = ds["param"].values
    np.testing.assert_allclose(F, np.broadcast_to(T1 / r1, F.shape), rtol=0.03)
    assert np.all(F[:, 1] > F[:, 0])


# ---- bad input: one line, exit 2, before any work, nothing written -------------------------
@pytest.fixture
def no_work(monkeypatch):
    """Fail if any grid point's model is built or any chunk computed."""
    def work(*a, **k):
        pytest.fail("work started")
    monkeypatch.setattr(maps, "model_with_param", work)
    monkeypatch.setattr(engine, "compute_chunks", work)


@pytest.mark.parametrize("args, message", [
    (["--speed", "4000", "8000", "1", "--param", "T1", "10", "100", "3"],
     "--speed: a map needs N >= 2 values on each axis, got 1"),
    (["--speed", "4000", "8000", "3", "--param", "T1", "10", "100", "1"],
     "--param T1: a map needs N >= 2 values on each axis, got 1"),
    (["--speed", "4000", "8000", "3", "--param", "TT", "10", "100", "3"],
     "unknown key 'TT' in the [physical] parameters of case 'physical-example'; did you mean"),
    (["--speed", "4000", "8000", "3", "--param", "z1", "10", "30", "3"],
     "'z1' is a whole number of teeth"),
    (["--speed", "4000", "8000", "3", "--param", "speed", "10", "30", "3"],
     "'speed' is the operating point"),
    (["--speed", "4000", "8000", "3", "--param", "T1", "10", "100", "3", "--quantity",
      "dynamic_fact"], "unknown quantity 'dynamic_fact' (did you mean 'dynamic_factor'?)"),
    (["--speed", "4000", "8000", "3", "--param", "T1", "10", "100", "3", "--direction",
      "both"], "invalid choice: 'both'"),
    (["--param", "T1", "10", "100", "3"], "give one of --omega START STOP N or --speed"),
    (["--omega", "0.5", "1", "3", "--param", "T1", "10", "100", "2.5"],
     "--param T1: N must be a whole number, got '2.5'"),
])
def test_bad_input_is_one_line(args, message, tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"

    def work(*a, **k):
        pytest.fail("work started")
    monkeypatch.setattr(engine, "compute_chunks", work)
    try:
        rc = main(["map", str(PHYSICAL), *args, "--out", str(out)])
    except SystemExit as e:  # argparse's own checks (one line too: geardyn.cli._Parser)
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and err.startswith("geardyn: error: "), err
    assert message in err, err
    assert not out.exists()


def test_grid_beyond_memory_refused_before_any_model_is_built(monkeypatch, tmp_path, capsys,
                                                               no_work):
    from geardyn.numerics import memory
    monkeypatch.setattr(memory, "physical_memory", lambda: 200 * 2 ** 20)  # limit 100 MiB
    N, M, S = 2000, 1000, 200
    with pytest.raises(ConfigError, match=r"this map \(2000 x 1000 = 2000000 points") as e:
        regime_map(CH, omega=(0.5, 2.0, N), param=("ea", 0.1, 0.5, M), samples=S, periods=S)
    need = str(e.value).split("about ")[1].split(" ")
    need = float(need[0]) * 2 ** {"MiB": 20, "GiB": 30, "TiB": 40}[need[1]]
    assert need >= N * M * S * 2 * 8  # at least the Poincare samples (y, y') themselves
    out = tmp_path / "o"
    rc = main(["map", str(PHYSICAL), "--speed", "4000", "8000", str(N), "--param", "T1", "10",
               "100", str(M), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "would need about" in err and "--samples" in err
    assert not out.exists()


def test_library_argument_errors():
    with pytest.raises(ConfigError, match="exactly one of omega"):
        regime_map(CH, param=("ea", 0.1, 0.2, 2))
    with pytest.raises(ConfigError, match="param=\\(KEY, START, STOP, M\\)"):
        regime_map(CH, omega=(0.5, 1.0, 2))
    with pytest.raises(ConfigError, match="run up and down as two maps"):
        regime_map(CH, omega=(0.5, 1.0, 2), param=("ea", 0.1, 0.2, 2), direction="both")
    with pytest.raises(ConfigError, match="param ea: a map needs N >= 2"):
        regime_map(CH, omega=(0.5, 1.0, 2), param=("ea", 0.1, 0.2, 1))
    with pytest.raises(ConfigError, match="param ka = 1.2"):  # ka < 1
        regime_map(CH, omega=(0.5, 1.0, 2), param=("ka", 0.1, 1.2, 2))
    with pytest.raises(ConfigError, match="nondimensional.*omega"):  # a speed needs physical
        regime_map(CH, speed=(1000, 2000, 2), param=("ea", 0.1, 0.2, 2))


# ---- files ----------------------------------------------------------------------------------
def test_cli_files_csv_long_format_and_netcdf_dims(tmp_path, capsys):
    base = ["map", str(PHYSICAL), "--speed", "6000", "12000", "3", "--param", "T1", "40",
            "120", "2", "--periods", "20", "--transient", "40", "--samples", "20"]
    assert main(base + ["--out", str(tmp_path / "nc")]) == 0
    out = capsys.readouterr().out
    assert "impact regimes (6 points): " in out and "classifications (6 points): " in out
    ds = xr.load_dataset(tmp_path / "nc" / "map.nc", engine="h5netcdf")
    assert ds["classification"].dims == ("value", "param")
    assert ds["poincare_y"].dims == ("value", "param", "sample")
    assert ds["dynamic_factor"].dims == ("value", "param")
    assert ds["value"].attrs["name"] == "speed_rpm" and ds["value"].attrs["units"] == "rpm"
    assert ds["param"].attrs["name"] == "T1" and ds["param"].attrs["units"] == "N m"
    np.testing.assert_array_equal(ds["value"].values, [6000, 9000, 12000])
    np.testing.assert_array_equal(ds["param"].values, [40, 120])
    assert (tmp_path / "nc" / "map.png").stat().st_size > 10000
    assert main(base + ["--out", str(tmp_path / "csv"), "--format", "csv"]) == 0
    with open(tmp_path / "csv" / "map.csv") as f:
        rows = list(csv.DictReader(f))
    head = list(rows[0])
    assert head[:3] == ["omega", "speed_rpm", "T1"]
    for col in ("classification", "period", "impact_regime", "y_rms", "y_max", "y_min",
                "dte_ptp_um", "force_max_N", "dynamic_factor", "impacts_drive_per_cycle",
                "impacts_back_per_cycle"):
        assert col in head, col
    assert len(rows) == 6
    for r in rows:  # every row is its grid point of map.nc
        i = list(ds["value"].values).index(float(r["speed_rpm"]))
        j = list(ds["param"].values).index(float(r["T1"]))
        assert float(r["omega"]) == ds["omega"].values[i, j]
        assert r["classification"] == ds["classification"].values[i, j]
        assert r["impact_regime"] == ds["impact_regime"].values[i, j]
        assert float(r["dynamic_factor"]) == ds["dynamic_factor"].values[i, j]
        assert int(r["period"]) == ds["period"].values[i, j]
    with open(tmp_path / "csv" / "poincare.csv") as f:
        prow = list(csv.reader(f))
    assert prow[0] == ["omega", "speed_rpm", "T1", "sample", "y", "y_dot"]
    assert len(prow) == 1 + 6 * 20
    assert not (tmp_path / "csv" / "map.nc").exists()


def test_nondimensional_csv_has_no_speed_column_and_png_defaults_to_y_rms(tmp_path):
    ds = regime_map(CH, omega=(0.7, 1.0, 3), param=("ea", 0.2, 0.4, 2), periods=20,
                    transient=20, samples=20)
    assert maps.default_quantity(ds) == "y_rms"
    paths = save_map(ds, tmp_path, fmt="csv")
    assert [p.name for p in paths] == ["map.csv", "poincare.csv", "map.png"]
    head = (tmp_path / "map.csv").read_text().splitlines()[0].split(",")
    assert head[:2] == ["omega", "ea"] and "speed_rpm" not in head
    with pytest.raises(ConfigError, match="unknown quantity 'dte_ptp_um'"):
        save_map(ds, tmp_path / "x", quantity="dte_ptp_um")  # no physical units here
    assert not (tmp_path / "x").exists()


def test_figure_colours_hatching_and_contour_labels():
    from matplotlib.collections import PatchCollection, QuadMesh

    from geardyn.plots.regime_map import REGIMES, not_periodic, plot_regime_map
    ds = regime_map(CH, omega=(0.7, 1.3, 7), param=("ea", 0.2, 0.6, 4), periods=40,
                    transient=50, samples=40)
    fig = plot_regime_map(ds)
    ax = fig.axes[0]
    mesh = next(c for c in ax.collections if isinstance(c, QuadMesh))
    codes = np.asarray(mesh.get_array()).reshape(4, 7)  # (param, value)
    names = [r for r, _ in REGIMES]
    assert [[names[int(c)] for c in row] for row in codes] == \
        ds["impact_regime"].values.T.tolist()
    hatch = [c for c in ax.collections if isinstance(c, PatchCollection)]
    n_np = int(not_periodic(ds).sum())
    assert n_np > 0 and len(hatch) == 1 and len(hatch[0].get_paths()) == n_np
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:3] == ["no-impact", "single-sided", "double-sided"]
    assert any("not periodic" in t for t in labels) and "contours of y_rms [b]" in labels
    assert all(t.get_text().endswith(" b") for t in ax.texts)  # contour labels carry units
    assert ax.get_xlabel() == "w_bar = w / wn [-]" and ax.get_ylabel() == "ea [-]"


# ---- plan and resume ----------------------------------------------------------------------
def test_plan_never_mixes_structures_and_covers_every_point_once():
    class Sys:
        def __init__(self, k):
            self.k = k

        def structure_key(self):
            return self.k

    class Mod:
        def __init__(self, k):
            self.system = Sys(k)

    N, M = 20, 3
    models = [Mod("a" if j != 1 else "b") for j in range(M) for _ in range(N)]
    flat = {"models": models, "omegas": np.ones(N * M)}
    st = dict(method="rk4", periods=1, transient=0, samples=1, steps_per_period=8,
              rtol=math.nan, atol=math.nan, lyapunov=False, initial=None)
    for d in ("independent", "up", "down"):
        groups = maps._plan(flat, N, M, dict(st, direction=d))
        seen = []
        for g in groups:
            kinds = {s.systems[0].k for s in g} | {sy.k for s in g for sy in s.systems}
            assert len(kinds) == 1
            for s in g:
                seen += list(s.indices)
        assert sorted(seen) == list(range(N * M))
        if d != "independent":  # each chain in order, its chunks one after the other
            for j in range(M):
                keys = [s.key for g in groups for s in g if s.key.startswith(f"{d}-p{j:04d}-")]
                idx = [i for g in groups for s in g if s.key in keys for i in s.indices]
                order = range(N) if d == "up" else range(N - 1, -1, -1)
                assert idx == [j * N + i for i in order]


class Stop(Exception):
    pass


@pytest.mark.parametrize("direction", ["independent", "up"])
def test_resume_reuses_the_finished_chunks_and_is_identical(tmp_path, monkeypatch, direction):
    monkeypatch.setattr(engine, "CHUNK_LANES", 4)
    monkeypatch.setattr(engine, "CHAIN_POINTS", 2)
    kw = dict(omega=(0.7, 1.0, 6), param=("ea", 0.2, 0.4, 2), periods=30, transient=30,
              samples=20, direction=direction)
    full = regime_map(CH, **kw)
    calls = []

    def stop_after_first(done, total):
        calls.append(done)
        if len(calls) == 3:  # the initial call, one chunk (group) finished, ... stop
            raise Stop

    with pytest.raises(Stop):
        regime_map(CH, progress=stop_after_first, out_dir=tmp_path, **kw)
    chunk_files = sorted(p.name[:-4] for p in (tmp_path / "chunks").glob("*.npz"))
    n_chunks = 3 if direction == "independent" else 6  # 12 points in 4s; 2 chains x 3
    assert 0 < len(chunk_files) < n_chunks
    computed = []
    real = engine.compute_chunks

    def spy(specs, starts=None):
        computed.extend(s.key for s in specs)
        return real(specs, starts)
    monkeypatch.setattr(engine, "compute_chunks", spy)
    seen = []
    ds = regime_map(CH, out_dir=tmp_path, resume=True,
                    progress=lambda d, t: seen.append((d, t)), **kw)
    assert not set(computed) & set(chunk_files)
    assert len(computed) + len(chunk_files) == n_chunks
    assert seen[-1] == (12, 12)
    xr.testing.assert_identical(ds, full)
    # another map (another key range) in the same folder is refused on resume
    with pytest.raises(ConfigError, match="different sweep"):
        regime_map(CH, out_dir=tmp_path, resume=True, **dict(kw, param=("ea", 0.2, 0.5, 2)))


def test_cli_interrupt_says_how_to_resume(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine, "CHUNK_LANES", 2)
    real = engine.compute_chunks
    n = []

    def interrupt_second(specs, starts=None):
        n.append(1)
        if len(n) == 2:
            raise KeyboardInterrupt
        return real(specs, starts)
    monkeypatch.setattr(engine, "compute_chunks", interrupt_second)
    out = tmp_path / "o"
    args = ["map", "paper", "--speed", "3000", "3600", "2", "--param", "b", "20e-6", "40e-6",
            "2", "--periods", "20", "--transient", "20", "--samples", "10", "--out", str(out)]
    assert main(args) == 130
    err = capsys.readouterr().err
    assert "geardyn: interrupted; finished chunks are in" in err and "--resume" in err
    assert len(list((out / "chunks").glob("*.npz"))) == 1 and not (out / "map.nc").exists()
    monkeypatch.setattr(engine, "compute_chunks", real)
    assert main(args + ["--resume"]) == 0
    assert (out / "map.nc").exists()


@pytest.mark.slow  # tracemalloc slows the Python parts down: about 12 s
def test_memory_estimate_covers_the_measured_peak(tmp_path):
    save_map(regime_map(CH, omega=(0.5, 2.0, 30), param=("ea", 0.2, 0.4, 10), periods=4,
                        transient=0, samples=2), tmp_path / "warm")
    N, M, S = 40, 40, 40
    tracemalloc.start()
    try:
        ds = regime_map(CH, omega=(0.5, 2.0, N), param=("ea", 0.2, 0.4, M), periods=S,
                        transient=0, samples=S)
        save_map(ds, tmp_path / "o", plots=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    st = {"direction": "independent", "samples": S, "periods": S, "lyapunov": False,
          "method": "rk4"}
    est = maps._grid_memory(N, M, st, None, None) - 50 * 2 ** 20  # less the figure's share
    assert peak <= est <= 4 * peak, (peak, est)


def test_train_map_colours_the_worst_mesh_and_prints_every_mesh(tmp_path, capsys):
    """A train's map: every mesh's impact regime is a variable of its own; map.png colours the
    worst of them at each point (a mesh striking its back flank shows, whichever mesh it is)
    and the command prints each mesh's counts."""
    from matplotlib.collections import QuadMesh

    from geardyn.plots.regime_map import REGIMES, plot_regime_map, regime_codes
    assert main(["map", "examples/idler_train.toml", "--speed", "3000", "5000", "3", "--param",
                 "mesh.m2.ea", "2e-6", "8e-6", "2", "--periods", "6", "--transient", "20",
                 "--out", str(tmp_path / "m")]) == 0
    out = capsys.readouterr().out
    assert "impact regimes of mesh m1 (6 points)" in out and "of mesh m2 (6 points)" in out
    ds = xr.open_dataset(tmp_path / "m" / "map.nc")
    assert ds["impact_regime_m1"].dims == ("value", "param")
    assert (ds["impact_regime_m1"].values == ds["impact_regime"].values).all()
    names = [r for r, _ in REGIMES]
    m1 = np.full((3, 2), "no-impact", dtype=object)
    m2 = m1.copy()
    m1[0, 1], m2[0, 1] = "single-sided", "double-sided"   # m2 the worse
    m1[2, 0] = "double-sided"                              # m1 the worse
    syn = ds.assign(impact_regime_m1=(("value", "param"), m1),
                    impact_regime_m2=(("value", "param"), m2))
    want = np.full((3, 2), float(names.index("no-impact")))
    want[0, 1] = want[2, 0] = names.index("double-sided")
    assert np.array_equal(regime_codes(syn), want)
    fig = plot_regime_map(syn)
    quad = next(c for c in fig.axes[0].collections if isinstance(c, QuadMesh))
    assert np.array_equal(np.asarray(quad.get_array()).reshape(2, 3), want.T)
    assert "the worst of its meshes" in fig._suptitle.get_text()
