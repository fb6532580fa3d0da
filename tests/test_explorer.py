"""The explorer without a browser: its controls and how a change applies, the background
worker (a new job supersedes the running one), the downloads, the notebook object, the rich
reprs of results, and ``geardyn explore``'s one-line errors."""

from __future__ import annotations

import html
import io
import math
import socket
import threading
import time
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

import geardyn
from geardyn.cli import main
from geardyn.errors import ConfigError
from geardyn.explorer import controls as C
from geardyn.explorer import jobs

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CASES = ["paper", str(EXAMPLES / "nondimensional.toml"), str(EXAMPLES / "geometry.toml"),
         str(EXAMPLES / "idler_train.toml")]
PNG = b"\x89PNG\r\n\x1a\n"


def _toml_with(model, table_edit) -> dict:
    import copy
    cfg = copy.deepcopy(model.config)
    table_edit(cfg)
    return cfg


# ---- controls ----------------------------------------------------------------------------------
@pytest.mark.parametrize("config", CASES)
def test_every_control_applies_like_the_config_key_it_names(config):
    """Each numeric control set to 1.25 x its value gives the case of a config holding that
    value (built independently, from the edited config dict)."""
    model = geardyn.load(config)
    ctrls = C.controls(model)
    assert ctrls and len({c.key for c in ctrls}) == len(ctrls)
    numeric = [c for c in ctrls if c.choices is None]
    assert {c.key.rsplit(".", 1)[-1] for c in numeric} >= {"ea", "eb", "mu",
                                                          "gap_stiffness_ratio"}
    for c in numeric:
        old = float(c.value) if c.value else 0.0
        new = 0.3 if c.key.endswith("gap_stiffness_ratio") else (1.25 * old or 0.01)
        text = f"{new:.6g}"
        got = C.apply(model, {c.key: text})

        def edit(cfg, key=c.key, v=float(text)):
            parts = key.split(".")
            if len(parts) == 3:
                for el in cfg[parts[0]]:
                    if el["name"] == parts[1]:
                        el[parts[2]] = v
            elif len(parts) == 2:
                cfg.setdefault(parts[0], {})[parts[1]] = v
            else:
                cfg[C.parameter_table(model)][key] = v
        want = geardyn.load(_toml_with(model, edit))
        if model.is_train:
            assert got.train == want.train, c.key
        else:
            assert got.nondim == want.nondim, c.key


@pytest.mark.parametrize("config", CASES)
def test_friction_choice_applies(config):
    model = geardyn.load(config)
    fr = [c for c in C.controls(model) if c.choices is not None]
    assert fr and all(set(c.choices) == {"constant", "reversing"} for c in fr)
    for c in fr:
        got = C.apply(model, {c.key: "reversing"})
        if model.is_train:
            name = c.mesh
            assert next(m for m in got.train.meshes if m.name == name).friction == "reversing"
        else:
            assert got.nondim.friction == "reversing"


def test_refused_values_carry_the_message_of_a_config_holding_them(tmp_path, capsys):
    """A bad value in a control is refused with the library's message: the line geardyn
    simulate prints for a config file with that value."""
    import tomli_w
    model = geardyn.load("paper")
    for key, value in (("b", "-1e-05"), ("ka", "5e8"), ("mu", "-0.1"), ("gap_stiffness_ratio",
                                                                          "1.5")):
        with pytest.raises(ConfigError) as e:
            C.apply(model, {key: value})
        cfg = _toml_with(model, lambda c: c["physical"].__setitem__(key, float(value)))
        path = tmp_path / f"bad_{key}.toml"
        path.write_text(tomli_w.dumps(cfg))
        capsys.readouterr()
        assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
        assert capsys.readouterr().err.strip() == f"geardyn: error: {e.value}"
    with pytest.raises(ConfigError, match="'b' must be a number, got 'wide'"):
        C.apply(model, {"b": "wide"})
    with pytest.raises(ConfigError, match="'friction' must be one of"):
        C.apply(model, {"friction": "sticky"})


def test_speed_axis_and_ranges():
    paper = geardyn.load("paper")
    ax = C.speed_axis(paper)
    assert ax.name == "speed" and ax.unit == "rpm"
    # w_bar 1 in rpm: w = 2 pi n1 z1 / 60 = wn
    n1 = C.default_point(paper, ax)
    assert 2 * math.pi * n1 * paper.physical.z1 / 60 == pytest.approx(paper.physical.omega_n,
                                                                       rel=1e-12)
    lo, hi = C.strip_range(paper, ax, n1)
    assert lo <= n1 <= hi
    assert lo <= paper.physical.speed_rpm(0.5) and hi >= paper.physical.speed_rpm(3.5)
    nd = geardyn.load(str(EXAMPLES / "nondimensional.toml"))
    assert C.speed_axis(nd).name == "omega" and C.default_point(nd, C.speed_axis(nd)) == 1.0
    # the config's [simulation] table: the explorer's defaults
    assert C.run_defaults(nd) == {"method": "adaptive", "periods": 200, "transient": 500}
    assert C.run_defaults(paper) == {"method": "rk4", "periods": 200, "transient": 500}
    train = geardyn.load(str(EXAMPLES / "idler_train.toml"))
    cycles = train.system.ref_cycles
    assert cycles > 1
    d = C.run_defaults(train)
    assert d["periods"] == max(20, math.ceil(200 / cycles))


def _primary_resonances(model, cycles_per_rev):
    """The input speeds [rpm] where a tooth-passing frequency (``cycles_per_rev`` cycles per
    input revolution) meets a natural frequency of geardyn.modes, up to its Campbell range."""
    from geardyn.modes import modes
    md = modes(model)
    return sorted(60.0 * f / cycles_per_rev for f in md.frequency_hz
                  if 60.0 * f / cycles_per_rev <= md.speed_range[1])


def test_a_trains_defaults_span_its_resonance_speeds():
    """The idler train: both meshes pass 23 teeth per pinion revolution; its primary resonances
    (3474 .. 19977 rpm) and its example speed (3000 rpm) lie in the strip's default range,
    which is no longer w_bar 0.5 .. 3.5 of the reference mesh (8470 .. 59400 rpm); without a
    [simulation] speed the explorer starts at the lowest resonance, with one at that speed."""
    train = geardyn.load(str(EXAMPLES / "idler_train.toml"))
    ax = C.speed_axis(train)
    res = _primary_resonances(train, 23.0)
    assert len(res) == 4
    point = C.default_point(train, ax)
    lo, hi = C.strip_range(train, ax, point)
    assert lo <= 0.8 * res[0] < 3000.0 < res[0] and res[-1] < hi <= 1.21 * res[-1]
    assert lo < 0.5 * train.speed_from_omega(0.5)  # the old range missed the resonances
    assert point == pytest.approx(res[0], rel=1e-12)
    assert res == pytest.approx(C.resonance_speeds(train), rel=1e-12)
    cfg = dict(train.config, simulation={"speed": 3000.0})
    at_3000 = geardyn.load(cfg)
    assert C.default_point(at_3000, ax) == 3000.0
    lo, hi = C.strip_range(at_3000, ax, 3000.0)
    assert lo <= 0.8 * 3000.0 and hi >= res[-1]
    # a pair keeps the seed paper's w_bar range
    paper = geardyn.load("paper")
    assert C.strip_range(paper, C.speed_axis(paper), 9000.0) == C.strip_range(
        paper, C.speed_axis(paper), C.default_point(paper, C.speed_axis(paper)))


def _settled_cli_warnings(**kwargs) -> list[str]:
    """The warnings geardyn.simulate gives for a run (what geardyn simulate prints)."""
    import warnings
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        geardyn.simulate(**kwargs)
    out = []
    for w in rec:
        if str(w.message) not in out:
            out.append(str(w.message))
    return out


def test_an_unsettled_response_says_so():
    """The reported kind of case (tests/test_settling.py): w_bar 1e4, a transient of 200 mesh
    periods against 5 decay times of 2.9e5: simulate classifies it non-periodic with
    settled: false; the page labels it "not settled", says so in its details and shows
    simulate's warning."""
    case = str(EXAMPLES / "nondimensional.toml")
    ex = geardyn.explore(case, strip_points=2)
    try:
        ex.w_method.value = "rk4"
        ex.w_periods.value = "200"
        ex.w_transient.value = "200"
        ex.set_point(1e4)

        def done():
            r = ex.response
            return (r is not None and r.omega == 1e4 and r.transient == 200 and r.method == "rk4"
                    and r.lyapunov is not None and ex.idle())
        _wait(ex, done)
        r = ex.response
        assert r.diagnostics["settled"] is False and r.classification == "non-periodic"
        assert ex.label.object == "non-periodic (not settled)"
        details = html.unescape(ex.details.object)
        assert "<td class='geardyn-settled'>no: not settled" in details
        want = _settled_cli_warnings(model=case, omega=1e4, method="rk4", periods=200,
                                     transient=200, lyapunov=True)
        drift = [w for w in want if "has not settled" in w]
        assert len(drift) == 1 and f"note: {drift[0]}<" in details
    finally:
        ex.close()


def test_an_absurd_speed_is_warned_as_geardyn_simulate_warns():
    """1e9 rpm (w_bar 1.1e5 for the paper's pair) is no error for geardyn simulate: it warns
    that the transient is a fraction of the decay time and that the response has not settled.
    The explorer shows those warnings, the same texts, and its strip the sweep's."""
    ex = geardyn.explore("paper", strip_points=2)
    try:
        ex.w_periods.value = "40"
        ex.w_transient.value = "50"
        ex.set_point(1e9)

        def done():
            r = ex.response
            return (r is not None and r.speed_rpm == 1e9 and r.periods == 40
                    and r.lyapunov is not None and ex.idle())
        _wait(ex, done)
        want = _settled_cli_warnings(model="paper", speed=1e9, method="rk4", periods=40,
                                     transient=50, lyapunov=True)
        assert any("decay times" in w for w in want) and any("has not settled" in w for w in want)
        details = html.unescape(ex.details.object)
        for w in want:
            assert f"note: {w}<" in details, (w, details)
        assert ex.label.object == "non-periodic (not settled)"
    finally:
        ex.close()
    model = geardyn.load("paper")
    res = jobs.run_strip(model, C.speed_axis(model), 5e8, 1e9, 2, 2, lambda: None,
                         lambda r: None)
    assert len(res.notes) == 1 and "shorter than 5 decay times" in res.notes[0]
    assert list(res.settled) == [0, 0] and res.unsettled() == 2


def test_the_strip_marks_the_points_that_have_not_settled():
    """w_bar 1.2 settles within the strip's transient (300 mesh periods), 1e4 does not: the
    strip keeps the sweep's settled flags, colours the second red and says so, with the sweep's
    warning."""
    case = str(EXAMPLES / "nondimensional.toml")
    model = geardyn.load(case)
    axis = C.speed_axis(model)
    res = jobs.run_strip(model, axis, 1.2, 1e4, 2, 2, lambda: None, lambda r: None)
    st = jobs.strip_settings(model)
    import warnings
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        ds = geardyn.sweep(model, omega=(1.2, 1e4, 2), periods=st["periods"],
                           transient=st["transient"], samples=st["samples"],
                           steps_per_period=jobs.strip_steps(model, 1.2))
    assert list(res.settled) == list(ds["settled"].values[0]) == [1, 0]
    assert res.classification == ["period-1", "non-periodic"] and res.unsettled() == 1
    assert res.notes == [str(w.message) for w in rec]
    ex = geardyn.explore(case, strip_points=2)
    try:
        ex.w_strip_lo.value = "1.2"
        ex.w_strip_hi.value = "10000"
        _wait(ex, lambda: ex.idle() and ex.strip is not None and ex.strip.done == 2
              and ex.strip.values[-1] == 1e4)
        data = ex.strip_source.data
        red = {float(x) for x, c in zip(data["x"], data["color"]) if c == "#d62728"}
        black = {float(x) for x, c in zip(data["x"], data["color"]) if c == "black"}
        assert red == {1e4} and black == {1.2}
        status = html.unescape(ex.strip_status.object)
        assert "1 not settled" in status and f"note: {res.notes[0]}<" in status
    finally:
        ex.close()


def test_every_figure_starts_with_finite_ranges():
    """BokehJS logs "could not set initial ranges" at each render of a plot whose range has no
    start or end: an auto-ranged range over a source still empty, which is every figure until
    the first result. Every range of the page has finite limits from the start (and Bokeh's
    Python logger says nothing while the page is built)."""
    pn = pytest.importorskip("panel")
    import logging
    from bokeh.models import Plot
    got = []

    class Catch(logging.Handler):
        def emit(self, record):
            got.append(record.getMessage())
    handler = Catch(level=logging.WARNING)
    logging.getLogger("bokeh").addHandler(handler)
    try:
        for case in ("paper", str(EXAMPLES / "idler_train.toml")):
            ex = geardyn.explore(case, strip_points=2)
            try:
                root = pn.panel(ex).get_root()
                plots = [m for m in root.references() if isinstance(m, Plot)]
                assert len(plots) == 5
                for f in plots:
                    for rng in (f.x_range, f.y_range):
                        assert isinstance(rng.start, (int, float)) and math.isfinite(rng.start)
                        assert isinstance(rng.end, (int, float)) and math.isfinite(rng.end)
                        assert rng.start < rng.end, f.name
            finally:
                ex.close()
    finally:
        logging.getLogger("bokeh").removeHandler(handler)
    assert got == []


# ---- the worker -----------------------------------------------------------------------------------
def test_a_new_job_supersedes_the_running_one():
    w = jobs.LatestWorker("test-worker")
    got: list = []
    started = threading.Event()

    def slow(check):
        started.set()
        for _ in range(500):
            check()
            time.sleep(0.01)
        return "slow"

    try:
        w.submit(slow, got.append)
        assert started.wait(5)
        w.submit(lambda check: "fast", got.append)
        t0 = time.monotonic()
        while not w.idle() and time.monotonic() - t0 < 5:
            time.sleep(0.01)
        assert got == ["fast"]  # the first one stopped at a check, its result never delivered
        assert time.monotonic() - t0 < 2
        w.submit(lambda check: 1 / 0, got.append)
        t0 = time.monotonic()
        while len(got) < 2 and time.monotonic() - t0 < 5:
            time.sleep(0.01)
        assert isinstance(got[1], ZeroDivisionError)  # handed over, never lost
    finally:
        w.close()
        w.join(5)


def test_a_superseded_simulation_stops_at_its_next_progress_report():
    """The explorer's check is called from simulate's progress reports: a superseded run ends
    at the report after the one that superseded it, and reports nothing more."""
    model = geardyn.load("paper")
    axis = C.speed_axis(model)
    calls = []

    def check():
        calls.append(1)
        if len(calls) > 2:
            raise jobs.Superseded()
    with pytest.raises(jobs.Superseded):
        jobs.run_point(model, axis, 9571.43, "rk4", 3000, 0, False, check)
    assert len(calls) == 3  # one before the run, two reports (of many), then stopped


def test_warnings_of_a_job_are_its_notes_not_the_console(recwarn):
    import warnings
    with jobs.collect_notes() as notes:
        warnings.warn("inside the job")
    warnings.warn("outside")
    assert notes == ["inside the job"]


# ---- downloads ------------------------------------------------------------------------------------
@pytest.mark.parametrize("config", CASES)
def test_config_download_loads_back_and_simulates(config, tmp_path, capsys):
    from geardyn.explorer import export
    model = geardyn.load(config)
    ax = C.speed_axis(model)
    point = ax.kwargs(C.default_point(model, ax))
    text = export.config_toml(model, point, {"method": "rk4", "periods": 7, "transient": 5})
    path = tmp_path / "config.toml"
    path.write_text(text)
    back = geardyn.load(path)
    if model.is_train:
        assert back.train == model.train
    else:
        assert back.nondim == model.nondim
    sim = back.config["simulation"]
    assert sim["method"] == "rk4" and sim["periods"] == 7 and sim["transient"] == 5
    assert {k: sim[k] for k in point} == point and len({"speed", "omega"} & set(sim)) == 1
    if config == "paper":  # geardyn simulate accepts it as it is
        assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 0
        assert "rk4" in capsys.readouterr().out


def test_figure_and_data_downloads():
    from geardyn.explorer import export
    model = geardyn.load("paper")
    resp = geardyn.simulate(model, speed=9571.43, method="rk4", periods=20, transient=20,
                            lyapunov=False)
    assert export.response_png(resp)[:8] == PNG
    ds = geardyn.sweep(model, speed=(9000, 12000, 4), periods=20, transient=20, samples=10)
    assert export.strip_png(ds, mark=9571.43)[:8] == PNG
    z = zipfile.ZipFile(io.BytesIO(export.data_zip(resp, ds, "# config\n")))
    assert set(z.namelist()) == {"summary.json", "response.nc", "bifurcation.nc", "config.toml"}
    import json
    assert json.loads(z.read("summary.json"))["classification"] == resp.classification


def test_strip_blocks_equal_one_sweep():
    """The strip, computed in blocks for its progress, holds the sweep of the whole range."""
    model = geardyn.load("paper")
    axis = C.speed_axis(model)
    reports = []
    res = jobs.run_strip(model, axis, 8000.0, 16000.0, 10, 4, lambda: None,
                         lambda r: reports.append(r.done))
    assert reports == [4, 8, 10]
    st = jobs.strip_settings(model)
    ds = geardyn.sweep(model, speed=(8000.0, 16000.0, 10), periods=st["periods"],
                       transient=st["transient"], samples=st["samples"],
                       steps_per_period=jobs.strip_steps(model, model.omega_from_speed(8000)))
    np.testing.assert_allclose(res.values, ds["value"].values, rtol=1e-12)
    # the blocks' values may differ from the whole range's in the last bit, which a chaotic
    # point amplifies: the periodic points agree to rounding
    periodic = ds["period"].values[0] > 0
    assert periodic.sum() >= 5
    np.testing.assert_allclose(res.poincare_y[periodic], ds["poincare_y"].values[0][periodic],
                               rtol=0, atol=1e-7)
    assert [c for c, p in zip(res.classification, periodic) if p] == \
        [str(c) for c, p in zip(ds["classification"].values[0], periodic) if p]
    assert res.dataset().sizes["value"] == 10


# ---- the diagrams ---------------------------------------------------------------------------------
def test_diagram_data_of_a_period_one_response():
    from geardyn.explorer.diagrams import diagram_data
    resp = geardyn.simulate("paper", speed=9571.43, method="rk4", periods=60, transient=500,
                            lyapunov=False)
    assert resp.classification == "period-1"
    d = diagram_data(resp)
    t, y = d["time"]["x"], d["time"]["y"]
    assert t[0] == 0 and t[-1] == pytest.approx(10, rel=1e-9)  # the last 10 mesh periods
    M = resp.samples_per_period
    np.testing.assert_allclose(y[M:], y[:-M], atol=1e-6 * np.ptp(y))  # repeats every period
    f, a = d["spectrum"]["x"], d["spectrum"]["y"]
    assert f[np.argmax(a)] == pytest.approx(1.0)  # the mesh frequency
    (x0, x1), (v0, v1) = d["poincare_window"]
    px, pv = d["poincare"]["x"], d["poincare"]["y"]
    assert x0 < px.min() <= px.max() < x1 and v0 < pv.min() <= pv.max() < v1


def test_a_trains_time_history_spans_whole_periods_T():
    """The idler train at 3000 rpm (its T is 23 mesh cycles, a pinion revolution with its
    torque order 1): its y rises over the 10 mesh cycles the page showed (1.17 .. 1.23 b),
    read as a drift of an unsettled response. It is period-1 and settled: a run with a ten
    times longer transient gives the same Poincare sample, and over the 2 periods T now shown
    y repeats every T, with the samples at t = k T marked."""
    from geardyn.explorer import diagrams
    case = str(EXAMPLES / "idler_train.toml")
    resp = geardyn.simulate(case, speed=3000.0, method="rk4", periods=20, transient=22,
                            lyapunov=False)
    long = geardyn.simulate(case, speed=3000.0, method="rk4", periods=4, transient=220,
                            lyapunov=False)
    iy, _ = resp.mesh_columns(0)
    assert resp.classification == "period-1" and resp.diagnostics["settled"] is True
    np.testing.assert_allclose(long.poincare[:, iy], resp.poincare[-1, iy], rtol=0, atol=1e-9)
    d = diagrams.diagram_data(resp)
    t, y = d["time"]["x"], d["time"]["y"]
    assert t[0] == 0 and t[-1] == pytest.approx(46, rel=1e-9)  # 2 T of 23 cycles
    M = resp.samples_per_period  # per period T
    assert y.size == 2 * M + 1
    np.testing.assert_allclose(y[M:], y[:-M], rtol=0, atol=1e-9 * np.ptp(y))
    assert np.ptp(y[: M // 2]) > 0.5 * np.ptp(y)  # the motion within T is no drift
    np.testing.assert_allclose(d["section"]["x"], [0, 23, 46], atol=1e-9)
    np.testing.assert_allclose(d["section"]["y"], resp.poincare[-3:, iy], rtol=0, atol=0)
    assert diagrams.time_title(resp.model.system) == (
        "(a) time history, last 2 periods T = 46 cycles of m1")


# ---- the notebook object --------------------------------------------------------------------------
def test_explore_returns_the_app_and_computes_off_a_server():
    pn = pytest.importorskip("panel")
    ex = geardyn.explore("paper", strip_points=6)
    try:
        assert isinstance(ex, pn.viewable.Viewer)
        root = pn.panel(ex).get_root()  # what a notebook renders
        from bokeh.models import ColumnDataSource
        names = {m.name for m in root.references() if isinstance(m, ColumnDataSource)}
        assert {"geardyn-time", "geardyn-spectrum", "geardyn-phase", "geardyn-poincare",
                "geardyn-strip"} <= names
        ex.set_point(9571.43)
        t0 = time.monotonic()
        while (ex.response is None or ex.response.speed_rpm != 9571.43 or ex.response.lyapunov
               is None or not ex.idle()) and time.monotonic() - t0 < 300:
            time.sleep(0.1)
        want = geardyn.simulate("paper", speed=9571.43, **C.run_defaults(ex.base))
        assert ex.response.classification == want.classification
        np.testing.assert_allclose(ex.sources["poincare"].data["x"], want.poincare[:, 8],
                                   atol=1e-12)
        assert ex.label.object == want.classification
        # the details: K_v, DTE [um] and mesh force [N] of the library's summary
        ws = want.summary
        details = html.unescape(ex.details.object)
        for text in (f"dynamic factor K_v</td><td class='geardyn-kv'>{ws['dynamic_factor']:.4g}<",
                     f"{ws['dte_ptp_um']:.4g} um<",
                     f"{ws['force_min_N']:.4g} .. {ws['force_max_N']:.4g} N<"):
            assert text in details, (text, details)
        assert ex.strip is not None and ex.strip.done == 6
        text = ex.config_text()
        assert tomllib.loads(text)["simulation"]["speed"] == 9571.43
        ex.w_params["b"].value = "-1e-05"  # refused, with the library's message
        t0 = time.monotonic()
        while not ex.error.visible and time.monotonic() - t0 < 30:
            time.sleep(0.05)
        with pytest.raises(ConfigError) as e:
            C.apply(ex.base, {"b": "-1e-05"})
        assert ex.error.visible and html.unescape(ex.error.object) == str(e.value)
        assert ex.label.object == want.classification  # the last valid result stays
    finally:
        ex.close()


def _wait(ex, ready, timeout=300):
    t0 = time.monotonic()
    while not ready() and time.monotonic() - t0 < timeout:
        time.sleep(0.05)
    assert ready(), "the explorer did not get there"


def test_method_and_periods_controls_run_what_they_say():
    """The method and periods fields are the run's; a bad periods value is refused with the
    message of geardyn simulate's --periods (the last result stays)."""
    ex = geardyn.explore("paper", strip_points=2)
    try:
        ex.set_point(9571.43)
        ex.w_method.value = "adaptive"
        ex.w_periods.value = "30"
        ex.w_transient.value = "400"

        def done():
            r = ex.response
            return (r is not None and r.method == "adaptive" and r.periods == 30
                    and r.lyapunov is not None and ex.idle())
        _wait(ex, done)
        r = ex.response
        assert (r.speed_rpm, r.transient) == (9571.43, 400)
        want = geardyn.simulate("paper", speed=9571.43, method="adaptive", periods=30,
                                transient=400)
        np.testing.assert_allclose(r.poincare, want.poincare, rtol=0, atol=1e-12)
        assert ex.label.object == want.classification
        ex.w_periods.value = "0"
        assert ex.error.visible  # refused at once, on the page's thread
        err = io.StringIO()
        import contextlib
        with contextlib.redirect_stderr(err), pytest.raises(SystemExit):
            main(["simulate", "paper", "--periods", "0"])
        line = err.getvalue().strip()
        assert line.endswith(": " + html.unescape(ex.error.object)) and "--periods" in line
        assert ex.response is r
    finally:
        ex.close()


def test_train_mesh_selector_shows_its_keys_and_diagrams():
    """A train: the mesh selector lists its meshes, shows only the chosen mesh's keys and draws
    that mesh's diagrams."""
    path = str(EXAMPLES / "idler_train.toml")
    ex = geardyn.explore(path, strip_points=2)
    try:
        names = list(ex.base.system.mesh_names)
        assert len(names) == 2 and ex.w_mesh.visible and list(ex.w_mesh.options) == names
        _wait(ex, lambda: ex.response is not None and ex.response.lyapunov is not None)
        for name in names:
            ex.w_mesh.value = name
            shown = {k for k, w in ex.w_params.items() if w.visible}
            assert shown == {"train.input_torque"} | {
                f"mesh.{name}.{k}" for k in (*C.MESH_KEYS, "friction")}
            iy, iv = ex.response.mesh_columns(name)
            np.testing.assert_array_equal(ex.sources["poincare"].data["x"],
                                          ex.response.poincare[:, iy])
            np.testing.assert_array_equal(ex.sources["poincare"].data["y"],
                                          ex.response.poincare[:, iv])
            row = next(r for r in ex.response.summary["meshes"] if r["name"] == name)
            assert (f"<td class='geardyn-kv'>{row['dynamic_factor']:.4g}<"
                    in html.unescape(ex.details.object))
        assert iy != ex.response.mesh_columns(names[0])[0]
    finally:
        ex.close()


def test_explore_refuses_a_bad_config_in_one_line():
    with pytest.raises(ConfigError, match="neither a config file nor a preset"):
        geardyn.explore("no-such-case")


# ---- rich reprs -----------------------------------------------------------------------------------
def test_response_reprs():
    resp = geardyn.simulate("paper", speed=11485.7, method="rk4", periods=200, transient=500)
    text = resp._repr_html_()
    assert resp.classification in text and "data:image/png;base64," in text
    assert f"{resp.lyapunov:.4g}" in text
    assert resp._repr_png_()[:8] == PNG
    assert geardyn.view(resp) is resp
    s = resp.summary
    assert f"dynamic factor K_v</th><td style='text-align:left'>{s['dynamic_factor']:.4g}<" \
        in text
    assert f"{s['dte_ptp_um']:.4g} um<" in text
    assert f"{s['force_min_N']:.4g} .. {s['force_max_N']:.4g} N<" in text


def test_sweep_view():
    ds = geardyn.sweep("paper", speed=(9000, 12000, 5), periods=40, transient=100, samples=20)
    v = geardyn.view(ds)
    text = v._repr_html_()
    counts = {}
    for c in ds["classification"].values.ravel():
        counts[str(c)] = counts.get(str(c), 0) + 1
    for k, n in counts.items():
        assert f"{k}: {n}" in text
    assert "5 points" in text and "data:image/png;base64," in text
    assert v._repr_png_()[:8] == PNG
    assert "_repr_html_" in type(ds).__dict__  # xarray's own view is kept
    with pytest.raises(geardyn.GeardynError, match="view\\(\\) takes"):
        geardyn.view(42)


# ---- geardyn explore: bad input ------------------------------------------------------------------
def test_explore_cli_bad_config_is_the_line_of_geardyn_simulate(capsys, tmp_path):
    """A config that does not load: geardyn explore prints the one line geardyn simulate
    prints for it, and serves nothing."""
    import tomli_w
    cfg = geardyn.load("paper").config
    bad = tmp_path / "bad.toml"
    bad.write_text(tomli_w.dumps(dict(cfg, physical=dict(cfg["physical"], mu=-0.1))))
    for config in ("no-such-case.toml", str(bad)):
        capsys.readouterr()
        assert main(["explore", config, "--no-browser", "--port", "0"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert main(["simulate", config, "--out", str(tmp_path / "out")]) == 2
        assert len(err) == 1 and err == capsys.readouterr().err.strip().splitlines()
        assert config in err[0] or "'mu'" in err[0]
    assert err[0].startswith("geardyn: error: ") and not (tmp_path / "out").exists()


def test_the_command_line_loads_no_web_framework():
    """Building every command's parser (explore's included) imports neither Panel nor Bokeh
    (nor the numerics): geardyn explore imports them when it runs."""
    import subprocess
    import sys
    code = ("import sys, geardyn.cli as c; c.build_parser(); print([m for m in ('panel', "
            "'bokeh', 'tornado', 'numba', 'scipy', 'xarray', 'matplotlib') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_explore_cli_port_in_use_says_so_and_suggests_a_free_one(capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        assert main(["explore", "paper", "--port", str(port), "--no-browser"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"geardyn: error: --port {port}: 127.0.0.1:"
                                                f"{port} is in use; try --port ")
    free = int(err[0].rsplit(" ", 1)[1])
    assert free != port
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s2:
        s2.bind(("127.0.0.1", free))  # the suggested port is free


def test_explore_cli_port_out_of_range(capsys):
    with pytest.raises(SystemExit) as e:
        main(["explore", "paper", "--port", "70000"])
    assert e.value.code == 2
    assert "argument --port: expected a port number 0..65535, got '70000'" in \
        capsys.readouterr().err
