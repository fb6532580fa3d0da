"""geardyn.sweep / geardyn.study: numbers against single-point runs, continuation, failures,
argument checks, files, resume."""

import json
import math
import tracemalloc

import numpy as np
import pytest
import xarray as xr
from sweep_cases import CHAOTIC, UNSTABLE

import geardyn
from geardyn.cli import main
from geardyn.errors import ConfigError
from geardyn.model.pair import pair_system
from geardyn.numerics import integrators
from geardyn.numerics.integrators import raise_for_status
from geardyn.sweep import engine, save

CH = {"nondimensional": CHAOTIC}
RK4 = integrators.get("rk4")


def _rk4(nd, omega, *, periods, transient, steps_per_period, initial=None, lyapunov=False):
    """One RK4 lane on its own (the sweeps run blocks of lanes)."""
    return raise_for_status(RK4.run(pair_system(nd), omega, periods=periods,
                                    transient=transient, initial=initial, store=False,
                                    options=RK4.options(steps_per_period=steps_per_period),
                                    lyapunov=lyapunov))


@pytest.fixture(scope="module")
def chaotic_sweep():
    return geardyn.sweep(CH, omega=(0.7, 1.3, 5), periods=300, transient=200, lyapunov=True)


def test_layout_and_attrs(chaotic_sweep):
    ds = chaotic_sweep
    assert ds["poincare_y"].dims == ("direction", "value", "sample")
    assert ds.sizes == {"direction": 1, "value": 5, "sample": 200}
    assert list(ds["direction"].values) == ["independent"]
    assert ds["value"].attrs["name"] == "omega"
    np.testing.assert_allclose(ds["omega"].values, np.linspace(0.7, 1.3, 5))
    assert np.all(np.isnan(ds["speed_rpm"].values))  # nondimensional case
    for v in ("poincare_y", "poincare_y_dot", "period", "y_rms", "y_ptp", "y_max", "y_min",
              "contact_loss_fraction", "lyapunov"):
        assert "units" in ds[v].attrs and "long_name" in ds[v].attrs
    assert json.loads(ds.attrs["config_json"])["nondimensional"]["ea"] == 0.6
    assert ds.attrs["method"] == "rk4" and ds.attrs["geardyn_version"] == geardyn.__version__


def test_sweep_points_equal_single_point_runs(chaotic_sweep):
    """Each lane of the sweep is exactly the single-lane RK4 run of its point."""
    ds = chaotic_sweep
    nd = geardyn.load(CH).nondim
    for i, w in enumerate(ds["omega"].values):
        r = _rk4(nd, float(w), periods=300, transient=200, steps_per_period=128, lyapunov=True)
        np.testing.assert_array_equal(ds["poincare_y"].values[0, i], r.poincare[-200:, 8])
        assert ds["y_rms"].values[0, i] == r.stats["y_rms"]
        assert ds["lyapunov"].values[0, i] == r.lyapunov


def test_classification_along_the_sweep(chaotic_sweep):
    ds = chaotic_sweep
    c = dict(zip(np.round(ds["omega"].values, 3), ds["classification"].values[0]))
    assert c[0.7] == "period-1" and c[1.0] == "chaotic" and c[1.15] == "chaotic"
    lam = ds["lyapunov"].values[0]
    K = ds["zero_one_K"].values[0]
    chaotic = ds["classification"].values[0] == "chaotic"
    assert np.all(lam[chaotic] > 0.05) and np.all(K[chaotic] > 0.5)
    assert np.all(lam[~chaotic] < 0) and np.all(ds["period"].values[0][~chaotic] >= 1)
    assert np.all(ds["period"].values[0][chaotic] == -1)
    assert set(ds["impact_regime"].values[0]) <= {"no-impact", "single-sided", "double-sided"}


def test_adaptive_sweep_matches_rk4_on_periodic_points():
    kw = dict(omega=(0.6, 0.75, 3), periods=50, transient=400, samples=20)
    a = geardyn.sweep(CH, method="adaptive", rtol=1e-10, atol=1e-12, workers=1, **kw)
    b = geardyn.sweep(CH, method="rk4", steps_per_period=256, **kw)
    assert list(a["classification"].values[0]) == ["period-1"] * 3
    np.testing.assert_allclose(a["poincare_y"].values, b["poincare_y"].values, atol=2e-5)


def test_up_down_continuation_and_jump():
    ds = geardyn.sweep(CH, omega=(0.75, 0.85, 3), direction="both", periods=200, transient=300)
    assert list(ds["direction"].values) == ["up", "down"]
    up, down = ds["y_rms"].sel(direction="up").values, ds["y_rms"].sel(direction="down").values
    # at w_bar = 0.85 the resonant branch (reached going up) and the low branch (coming down
    # from the chaotic band) coexist: a jump, hysteresis
    assert up[-1] > 2.5 * down[-1]
    # continuation: the second 'up' point starts from the first one's final state
    nd = geardyn.load(CH).nondim
    r0 = _rk4(nd, 0.75, periods=200, transient=300, steps_per_period=128)
    r1 = _rk4(nd, 0.8, periods=200, transient=300, steps_per_period=128,
              initial=r0.final_state)
    np.testing.assert_array_equal(ds["poincare_y"].sel(direction="up").values[1],
                                  r1.poincare[-200:, 8])


def test_failed_points_are_marked_and_the_sweep_goes_on():
    for method, extra in (("rk4", {"steps_per_period": 128}), ("adaptive", {"workers": 1})):
        ds = geardyn.sweep({"nondimensional": UNSTABLE}, omega=(1.0, 2.0, 3), periods=300,
                           transient=0, samples=50, method=method, **extra)
        failed = ds["failed"].values[0]
        assert list(failed) == [False, False, True], method
        assert "blew up" in ds["failure_reason"].values[0, 2]
        assert ds["classification"].values[0, 2] == "failed"
        assert ds["period"].values[0, 2] == -1 and np.isnan(ds["y_rms"].values[0, 2])
        assert np.isfinite(ds["y_rms"].values[0, :2]).all()


@pytest.mark.parametrize("kwargs, match", [
    (dict(omega=(1.2, 0.8, 5)), "START 1.2 > STOP 0.8"),
    (dict(omega=(0.8, 1.2, 0)), "N must be >= 1"),
    (dict(omega=(0.8, 1.2, 2.5)), "whole number"),
    (dict(omega=(0.8, 0.8, 3)), "needs N = 1"),
    (dict(param=("kaa", 0, 0.5, 3), at_omega=1.0), "unknown key 'kaa'.*did you mean 'ka'"),
    (dict(param=("ka", 0.5, 1.5, 3), at_omega=1.0), "ka = 1"),
    (dict(param=("ka", 0, 0.5, 3)), "needs the operating point"),
    (dict(speed=(1000, 2000, 3)), "needs a \\[physical\\]"),
    (dict(omega=(0.8, 1.2, 3), direction="sideways"), "direction"),
    (dict(omega=(0.8, 1.2, 3), method="scipy"), "unknown sweep method"),
    (dict(omega=(0.8, 1.2, 3), rtol=1e-6), "rtol/atol"),
    (dict(omega=(0.8, 1.2, 3), steps_per_period=8), "too few"),
    (dict(omega=(0.8, 1.2, 3), samples=900), "samples"),
    (dict(omega=(0.8, 1.2, 3), resume=True), "resume needs out_dir"),
    (dict(omega=(0.8, 1.2, 3), speed=(1, 2, 3)), "exactly one"),
])
def test_bad_arguments_fail_before_any_work(kwargs, match, monkeypatch):
    def boom(*a, **k):
        raise AssertionError("work started")
    monkeypatch.setattr(engine, "compute_chunks", boom)
    with pytest.raises(ConfigError, match=match) as e:
        geardyn.sweep(CH, **kwargs)
    assert "\n" not in str(e.value)


def test_cli_bad_argument_one_line(tmp_path, capsys):
    out = tmp_path / "o"
    rc = main(["sweep", "paper", "--param", "bb", "1e-5", "2e-5", "3", "--speed", "3600",
               "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "unknown key 'bb'" in err[0] and "did you mean 'b'" in err[0]
    assert not out.exists()
    rc = main(["sweep", "paper", "--speed", "4000", "3000", "5", "--out", str(out)])
    assert rc == 2 and "START 4000 > STOP 3000" in capsys.readouterr().err


def test_param_sweep_physical_key_at_speed():
    ds = geardyn.sweep("paper", param=("b", 20e-6, 40e-6, 3), at_speed=3600, periods=40,
                       transient=20, samples=10)
    assert ds["value"].attrs["name"] == "b" and ds["value"].attrs["units"] == "m"
    np.testing.assert_allclose(ds["speed_rpm"].values, 3600.0)
    m = geardyn.load("paper")
    # b does not change wn: the same w_bar at every point
    np.testing.assert_allclose(ds["omega"].values, m.omega_from_speed(3600.0), rtol=1e-12)
    m2 = geardyn.model.config.model_with_param(m, "b", 40e-6)
    r = _rk4(m2.nondim, m2.omega_from_speed(3600.0), periods=40, transient=20,
             steps_per_period=128)
    np.testing.assert_array_equal(ds["poincare_y"].values[0, 2], r.poincare[-10:, 8])


def test_netcdf_round_trip_and_csv(tmp_path, chaotic_sweep):
    ds = chaotic_sweep
    paths = save(ds, tmp_path / "nc")
    assert {p.name for p in paths} == {"sweep.nc", "bifurcation.png", "frequency_response.png"}
    back = xr.load_dataset(tmp_path / "nc" / "sweep.nc", engine="h5netcdf")
    xr.testing.assert_identical(back, ds)
    save(ds, tmp_path / "csv", fmt="csv", plots=False)
    import csv
    rows = list(csv.DictReader((tmp_path / "csv" / "sweep.csv").read_text().splitlines()))
    assert len(rows) == 5 and rows[2]["classification"] == ds["classification"].values[0, 2]
    assert float(rows[2]["y_rms"]) == ds["y_rms"].values[0, 2]
    prow = list(csv.DictReader((tmp_path / "csv" / "poincare.csv").read_text().splitlines()))
    assert len(prow) == 5 * 200
    assert float(prow[201]["y"]) == ds["poincare_y"].values[0, 1, 1]
    assert prow[0].keys() == {"omega", "direction", "sample", "y", "y_dot"}


class Stop(Exception):
    pass


@pytest.mark.parametrize("direction", ["independent", "both"])
def test_resume_after_interruption_is_identical(tmp_path, monkeypatch, direction):
    monkeypatch.setattr(engine, "CHUNK_LANES", 2)
    monkeypatch.setattr(engine, "CHAIN_POINTS", 2)
    kw = dict(omega=(0.7, 1.0, 6), periods=60, transient=40, samples=30, direction=direction,
              out_dir=tmp_path)
    full = geardyn.sweep(CH, omega=kw["omega"], periods=60, transient=40, samples=30,
                         direction=direction)
    calls = []

    def stop_after_first(done, total):
        calls.append(done)
        if len(calls) == 3:  # initial call, then one chunk (or group) finished ... stop
            raise Stop

    with pytest.raises(Stop):
        geardyn.sweep(CH, progress=stop_after_first, **kw)
    chunk_files = sorted(p.name for p in (tmp_path / "chunks").glob("*.npz"))
    assert 0 < len(chunk_files) < (3 if direction == "independent" else 6)
    assert not list((tmp_path / "chunks").glob(".*"))  # no partial files left
    computed = []
    real = engine.compute_chunks

    def spy(specs, starts=None):
        computed.extend(s.key for s in specs)
        return real(specs, starts)
    monkeypatch.setattr(engine, "compute_chunks", spy)
    seen = []
    ds = geardyn.sweep(CH, resume=True, progress=lambda d, t: seen.append((d, t)), **kw)
    assert not set(computed) & {f[:-4] for f in chunk_files}  # nothing computed twice
    assert len(computed) + len(chunk_files) == (3 if direction == "independent" else 6)
    assert seen[-1][0] == seen[-1][1]
    xr.testing.assert_identical(ds, full)
    # a different sweep in the same folder is refused on resume
    with pytest.raises(ConfigError, match="different sweep"):
        geardyn.sweep(CH, resume=True, **dict(kw, periods=61))


def test_study_stacks_sweeps(tmp_path):
    ds = geardyn.study(CH, vary="ka", values=[0.0, 0.2], omega=(0.7, 0.8, 2), periods=50,
                       transient=50, samples=10)
    assert ds["poincare_y"].dims == ("variant", "direction", "value", "sample")
    assert ds["variant"].attrs["name"] == "ka" and list(ds["variant"].values) == [0.0, 0.2]
    one = geardyn.sweep(dict(CH, nondimensional=dict(CHAOTIC, ka=0.2)), omega=(0.7, 0.8, 2),
                        periods=50, transient=50, samples=10)
    np.testing.assert_array_equal(ds["y_rms"].values[1], one["y_rms"].values)
    assert not np.array_equal(ds["y_rms"].values[0], ds["y_rms"].values[1])
    paths = save(ds, tmp_path)
    assert (tmp_path / "study.nc").exists() and len(paths) == 3
    with pytest.raises(ConfigError, match="ka = 1.2"):
        geardyn.study(CH, vary="ka", values=[0.1, 1.2], omega=(0.7, 0.8, 2))


def test_cli_sweep_and_study(tmp_path, capsys):
    out = tmp_path / "s"
    rc = main(["sweep", "paper", "--speed", "3000", "3600", "3", "--periods", "30",
               "--transient", "10", "--samples", "10", "--direction", "both", "--format", "csv",
               "--out", str(out)])
    assert rc == 0
    assert {p.name for p in out.iterdir()} >= {"sweep.csv", "poincare.csv", "bifurcation.png",
                                                "frequency_response.png"}
    text = (out / "sweep.csv").read_text().splitlines()
    head = text[0].split(",")
    assert head[:3] == ["speed_rpm", "direction", "omega"] and len(set(head)) == len(head)
    assert len(text) == 1 + 2 * 3
    out2 = tmp_path / "p"
    rc = main(["study", "paper", "--vary", "b", "20e-6", "125e-6", "--speed", "3600",
               "--phase-portraits", "--periods", "20", "--transient", "10", "--out", str(out2)])
    assert rc == 0 and (out2 / "phase_portraits.png").exists()
    summ = json.loads((out2 / "phase_portraits.json").read_text())
    assert [s["b"] for s in summ] == [20e-6, 125e-6]


@pytest.mark.filterwarnings("ignore:the transient")
def test_study_values_are_printed_and_drawn_with_the_keys_units(tmp_path, capsys):
    """A study's values of b [m] read '20 um', '125 um' in its printed lines, the phase
    portraits' panel titles and the study figures' titles and legends; the data keep the
    values in SI."""
    from geardyn.plots.common import value_texts
    from geardyn.plots.sweep import plot_bifurcation, plot_frequency_response, \
        plot_phase_portraits
    from geardyn.sweep import phase_portraits
    assert value_texts([2e-5, 125e-6], "m") == ["20 um", "125 um"]
    assert value_texts([0.5e-3, 1.5e-3], "m") == ["0.5 mm", "1.5 mm"]
    assert value_texts([0.2, 0.5], "m") == ["200 mm", "500 mm"]
    assert value_texts([0.2, 2.0], "m") == ["0.2 m", "2 m"]     # one unit for the set
    assert value_texts([3.0], "m") == ["3 m"]
    assert value_texts([6e7], "N/m") == ["6e+07 N/m"] and value_texts([0.2], "-") == ["0.2"]
    out = tmp_path / "p"
    assert main(["study", "paper", "--vary", "b", "20e-6", "125e-6", "--speed", "3600",
                 "--phase-portraits", "--periods", "20", "--transient", "10", "--out",
                 str(out)]) == 0
    summ = json.loads((out / "phase_portraits.json").read_text())
    assert [s["b"] for s in summ] == [20e-6, 125e-6]
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"b = {t}: {s['classification']}" for t, s in zip(("20 um", "125 um"), summ)]
    resps = phase_portraits("paper", vary="b", values=[20e-6, 125e-6], speed=3600.0,
                            periods=20, transient=10)
    titles = [ax.get_title() for ax in plot_phase_portraits(resps, "b", [20e-6, 125e-6]).axes]
    assert [t.split(":")[0] for t in titles] == ["b = 20 um", "b = 125 um"]
    ds = geardyn.study("paper", vary="b", values=[20e-6, 125e-6], speed=(3000, 3600, 2),
                       periods=10, transient=10, samples=5)
    assert [ax.get_title() for ax in plot_bifurcation(ds).axes] == ["b = 20 um", "b = 125 um"]
    legend = [t.get_text() for t in plot_frequency_response(ds).axes[0].get_legend().texts]
    assert legend == ["b = 20 um", "b = 125 um"]


def test_memory_flat_in_periods():
    """Time histories are reduced as they are computed: the Python-side peak does not grow with
    the number of periods (RK4 sweep, no Lyapunov trace)."""
    peaks = []
    for periods in (100, 1600):
        tracemalloc.start()
        geardyn.sweep(CH, omega=(0.7, 1.3, 8), periods=periods, transient=0, samples=20,
                      steps_per_period=64)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.3 * peaks[0] + 200_000, peaks


def test_omega_and_speed_coordinates_physical():
    ds = geardyn.sweep("paper", speed=(3000, 4000, 3), periods=20, transient=5, samples=5)
    m = geardyn.load("paper")
    assert ds["value"].attrs["units"] == "rpm"
    np.testing.assert_allclose(ds["omega"].values,
                               [m.omega_from_speed(s) for s in (3000, 3500, 4000)])
    assert math.isclose(ds["speed_rpm"].values[1], 3500.0)


def test_adaptive_process_pool_identical_to_serial(monkeypatch):
    monkeypatch.setattr(engine, "ADAPTIVE_CHUNK_POINTS", 3)
    kw = dict(omega=(0.7, 1.0, 7), periods=40, transient=20, samples=20, method="adaptive")
    serial = geardyn.sweep(CH, workers=1, **kw)
    pooled = geardyn.sweep(CH, workers=2, **kw)
    xr.testing.assert_identical(serial, pooled)
