"""The explorer in a real browser: headless Chromium (the system's, from the OS packages)
driven by Playwright against ``geardyn explore`` on a free loopback port.

Every test checks, when it ends, that no request of the page left 127.0.0.1 (every script and
style is served by the local server, even with ``BOKEH_RESOURCES=cdn`` in the server's
environment) and that the browser's console logged no error. The tests skip, saying why, only
where no Chromium is installed."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
from explorer_browser import (ARGS, CHROMIUM, server_url, set_input,  # noqa: E402
                              start_explorer, text)

if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
    pytest.skip(f"no system Chromium at {CHROMIUM} (apt-get install chromium, or set "
                "GEARDYN_CHROMIUM; .ci/run installs it where it can)", allow_module_level=True)

# the test extra's packages (pip install -e ".[test]"): missing, the tests fail, never skip
from playwright import sync_api  # noqa: E402

#: the paper preset's speeds [rpm] (driving gear) where the classification differs
PERIODIC_RPM, CHAOTIC_RPM = 9571.43, 11485.7
#: the page's plots, by the names of their Bokeh data sources (geardyn-NAME)
SOURCES = ("time", "spectrum", "phase", "poincare")
#: seconds a page may take to show a result (the server compiles its kernels at start)
READY_S = 240


# ---- the server and the browser ------------------------------------------------------------------
@pytest.fixture(scope="module")
def server_process():
    """``geardyn explore paper --port 0 --no-browser`` started in a child process (the browser
    starts meanwhile). Its environment asks Bokeh for CDN resources: the server serves its own
    anyway."""
    proc = start_explorer("paper", env={"BOKEH_RESOURCES": "cdn"}, stderr=subprocess.PIPE)
    yield proc
    proc.send_signal(signal.SIGTERM)
    try:
        rc = proc.wait(30)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = proc.wait()
    err = proc.stderr.read()
    assert "Traceback" not in err, err
    assert rc == 143 and "geardyn: terminated" in err, (rc, err)


@pytest.fixture(scope="module")
def server(server_process, browser):
    """The URL the server printed: ``http://127.0.0.1:PORT/``."""
    proc = server_process
    if not proc.found.wait(120):
        proc.kill()
        pytest.fail(f"the server did not start: {''.join(proc.lines)} {proc.stderr.read()}")
    return server_url(proc)


@pytest.fixture(scope="module")
def browser(server_process):
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


class Page:
    """A page of the explorer, with every request and console message it made."""

    def __init__(self, browser, url):
        self.url = url
        self.context = browser.new_context(viewport={"width": 1400, "height": 1250},
                                           accept_downloads=True)
        self.page = self.context.new_page()
        self.requests: list[str] = []
        self.console: list[tuple[str, str]] = []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("console", lambda m: self.console.append((m.type, m.text)))
        self.page.on("pageerror", lambda e: self.console.append(("pageerror", str(e))))
        self.sockets: list[str] = []
        self.page.on("websocket", lambda w: self.sockets.append(w.url))
        self.page.goto(url)

    def text(self, css: str) -> str:
        """The text of a pane (its markup lies in the pane's shadow root)."""
        return text(self.page, css)

    def set_input(self, css: str, value: str) -> None:
        set_input(self.page, css, value)

    def wait_ready(self, rpm: float | None = None, timeout: float = READY_S) -> None:
        """Until the page shows a finished result (at ``rpm``: its operating point text)."""
        t0 = time.monotonic()
        want = None if rpm is None else f"n1 = {rpm:.6g} rpm"
        while time.monotonic() - t0 < timeout:
            status = self.text("geardyn-status")
            if status.startswith("ready") and (want is None or want in self.text("geardyn-point")):
                return
            time.sleep(0.05)
        pytest.fail(f"no result within {timeout} s: status {self.text('geardyn-status')!r}, "
                    f"point {self.text('geardyn-point')!r}, error {self.text('geardyn-error')!r}")

    def source(self, name: str) -> dict:
        """The data of a plot as the browser holds it (Bokeh's document)."""
        return self.page.evaluate(
            "n => { const m = Bokeh.documents[0].get_model_by_name(n);"
            " return {x: Array.from(m.data.x), y: Array.from(m.data.y)} }", f"geardyn-{name}")

    def wait_strip(self, timeout: float = READY_S) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if self.text("geardyn-strip-status").startswith("done"):
                return
            time.sleep(0.05)
        pytest.fail(f"the strip did not finish: {self.text('geardyn-strip-status')!r}")

    def check_clean(self) -> None:
        """No request (nor web socket) left 127.0.0.1; no error in the console, nor BokehJS's
        "could not set initial ranges" (a plot drawn with a range that has no limits yet)."""
        origin = self.url.rstrip("/")
        outside = [u for u in self.requests
                   if not (u.startswith(origin + "/") or u == origin
                           or u.startswith(f"blob:{origin}/") or u.startswith("data:"))]
        assert not outside, outside
        ws = origin.replace("http://", "ws://", 1)
        assert all(u.startswith(ws + "/") for u in self.sockets), self.sockets
        errors = [c for c in self.console if c[0] in ("error", "pageerror")]
        assert not errors, errors
        ranges = [c for c in self.console if "could not set initial ranges" in c[1]]
        assert not ranges, f"{len(ranges)} x {ranges[:1]}"

    def close(self) -> None:
        self.context.close()


@pytest.fixture(scope="module")
def shared_page(browser, server):
    """One page for the module's tests (each sets the state it needs): a page's session costs
    its first result and its strip."""
    p = Page(browser, server)
    yield p
    p.close()


@pytest.fixture
def page(shared_page):
    yield shared_page
    shared_page.check_clean()  # after each test


def _library(rpm):
    """The response the page should show at ``rpm`` (the explorer's default run settings)."""
    import geardyn
    from geardyn.explorer.controls import run_defaults
    model = geardyn.load("paper")
    return geardyn.simulate(model, speed=float(f"{rpm:.6g}"), **run_defaults(model),
                            lyapunov=True)


# ---- the tests -------------------------------------------------------------------------------------
def test_page_shows_four_plots_and_follows_the_speed(page, tmp_path):
    """The four diagrams are drawn with data; a speed change from the paper's period-1 speed to
    its chaotic one changes the label and the plotted data to the library's."""
    p = page
    p.wait_ready()
    for name in ("time", "spectrum", "phase", "poincare", "strip"):
        assert p.page.locator(f".geardyn-plot-{name} canvas").count() >= 1, name
    p.set_input("geardyn-speed", f"{PERIODIC_RPM}")
    p.wait_ready(PERIODIC_RPM)
    ref = _library(PERIODIC_RPM)
    assert ref.classification == "period-1"  # the seed paper's regime at this speed
    assert p.text("geardyn-classification") == ref.classification
    before = {k: p.source(k) for k in SOURCES}
    for k in SOURCES:
        assert len(before[k]["x"]) > 0 and len(before[k]["x"]) == len(before[k]["y"]), k
    iy, _ = ref.mesh_columns(0)
    # the plotted Poincare samples are the library's
    assert np.allclose(before["poincare"]["x"], ref.poincare[:, iy], rtol=0, atol=1e-9)
    p.page.screenshot(path=str(tmp_path / "periodic.png"))

    p.set_input("geardyn-speed", f"{CHAOTIC_RPM}")
    p.wait_ready(CHAOTIC_RPM)
    ref2 = _library(CHAOTIC_RPM)
    assert ref2.classification == "chaotic"
    assert p.text("geardyn-classification") == ref2.classification
    after = {k: p.source(k) for k in SOURCES}
    assert np.allclose(after["poincare"]["x"], ref2.poincare[:, iy], rtol=0, atol=1e-9)
    # period-1: one point in the Poincare map; chaotic: a cloud as wide as the motion
    assert np.ptp(before["poincare"]["x"]) < 1e-3 * np.ptp(before["time"]["y"])
    assert np.ptp(after["poincare"]["x"]) > 0.1 * np.ptp(after["time"]["y"])
    assert not np.allclose(after["time"]["y"][:50], before["time"]["y"][:50])
    lyap = p.page.locator(".geardyn-details .geardyn-lyapunov").inner_text()
    assert float(lyap.split()[0]) == pytest.approx(ref2.lyapunov, rel=1e-3)  # 4 digits shown
    assert p.page.locator(".geardyn-details .geardyn-impact").inner_text() == _regime(ref2)
    kv = p.page.locator(".geardyn-details .geardyn-kv").inner_text()
    assert float(kv) == pytest.approx(ref2.summary["dynamic_factor"], rel=1e-3)


def _regime(resp):
    from geardyn.analysis.classify import impact_regime
    return impact_regime(resp.stats["contact_loss_fraction"], resp.stats["back_contact_fraction"])


def test_clicking_the_strip_moves_the_operating_point(page, tmp_path):
    p = page
    p.wait_ready()
    p.wait_strip()
    strip = p.source("strip")
    assert len(strip["x"]) > 100 and np.all(np.isfinite(strip["y"]))
    old = p.page.locator(".geardyn-speed input").input_value()
    # a point at 30 % of the strip's width, and the speed Bokeh maps it to
    geo = p.page.evaluate("""() => {
        const f = Bokeh.documents[0].get_model_by_name('geardyn-plot-strip');
        const v = Bokeh.index.find_one(f); const b = v.frame.bbox;
        const r = v.el.getBoundingClientRect();
        const px = b.left + 0.3 * b.width;
        return {x: r.left + px, y: r.top + b.top + 0.5 * b.height, value: v.frame.x_scale.invert(px),
                per_px: (f.x_range.end - f.x_range.start) / b.width} }""")
    p.page.mouse.click(geo["x"], geo["y"])
    t0 = time.monotonic()
    while p.page.locator(".geardyn-speed input").input_value() == old:
        assert time.monotonic() - t0 < 20, "the click did not move the operating point"
        time.sleep(0.1)
    value = float(p.page.locator(".geardyn-speed input").input_value())
    assert value == pytest.approx(geo["value"], abs=2 * geo["per_px"])
    p.wait_ready(value)
    mark = p.page.evaluate("() => Bokeh.documents[0].get_model_by_name('geardyn-strip-mark')"
                           ".location")
    assert mark == pytest.approx(value, rel=1e-12)
    assert p.text("geardyn-classification") == _library(value).classification
    # the data download: the point's files, the strip's sweep and the config
    with p.page.expect_download() as d:
        p.page.locator(".geardyn-download-data button").click()
    data = tmp_path / "data.zip"
    d.value.save_as(data)
    import xarray as xr
    with zipfile.ZipFile(data) as z:
        assert set(z.namelist()) == {"summary.json", "response.nc", "bifurcation.nc",
                                     "config.toml"}
        summary = json.loads(z.read("summary.json"))
        assert summary["speed_rpm"] == value
        assert summary["classification"] == p.text("geardyn-classification")
        z.extract("bifurcation.nc", tmp_path)
        z.extract("config.toml", tmp_path)
    from geardyn.explorer.controls import STRIP_POINTS
    with xr.open_dataset(tmp_path / "bifurcation.nc", engine="h5netcdf") as ds:
        values = ds["value"].values  # the strip as plotted: its speeds and samples
        assert values.size == STRIP_POINTS
        np.testing.assert_allclose(np.unique(strip["x"]), values, rtol=1e-12)
        y = ds["poincare_y"].values[0]
        np.testing.assert_allclose(np.sort(strip["y"]), np.sort(y[np.isfinite(y)]), rtol=1e-12)
    import geardyn
    assert geardyn.load(tmp_path / "config.toml").config["simulation"]["speed"] == value


def _cli_error(argv, capsys) -> str:
    from geardyn.cli import main
    capsys.readouterr()
    try:
        rc = main(argv)
    except SystemExit as e:  # a flag's value: refused by the parser
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_invalid_values_are_refused_with_the_cli_message(page, tmp_path, capsys):
    import tomli_w

    import geardyn
    p = page
    p.wait_ready()
    label = p.text("geardyn-classification")
    # a backlash the config cannot have: the message geardyn simulate gives for such a config
    p.set_input("geardyn-param-b", "-1e-05")
    cfg = dict(geardyn.load("paper").config)
    cfg["physical"] = dict(cfg["physical"], b=-1e-05)
    bad = tmp_path / "bad.toml"
    bad.write_text(tomli_w.dumps(cfg))
    line = _cli_error(["simulate", str(bad), "--out", str(tmp_path / "out")], capsys)
    t0 = time.monotonic()
    while not p.text("geardyn-error"):
        assert time.monotonic() - t0 < 30, "no error shown"
        time.sleep(0.1)
    assert line == "geardyn: error: " + p.text("geardyn-error")
    assert "'b'" in line
    assert p.text("geardyn-classification") == label  # the last valid result stays
    # a speed that is not a number: the CLI's --speed message
    p.set_input("geardyn-param-b", "2e-05")
    p.wait_ready()
    assert not p.text("geardyn-error")
    p.set_input("geardyn-speed", "fast")
    t0 = time.monotonic()
    while not p.text("geardyn-error"):
        assert time.monotonic() - t0 < 30, "no error shown"
        time.sleep(0.1)
    line = _cli_error(["simulate", "paper", "--speed", "fast"], capsys)
    assert line.endswith(": " + p.text("geardyn-error")) and "--speed" in line


def test_downloaded_config_loads_and_reproduces_the_view(page, tmp_path):
    import geardyn
    p = page
    p.set_input("geardyn-param-mu", "0.08")
    p.set_input("geardyn-speed", f"{PERIODIC_RPM}")
    p.wait_ready(PERIODIC_RPM)
    with p.page.expect_download() as d:
        p.page.locator(".geardyn-download-config button").click()
    path = tmp_path / "config.toml"
    d.value.save_as(path)
    model = geardyn.load(path)
    base = geardyn.load("paper")
    assert model.physical.mu == 0.08
    keep = {k: v for k, v in base.config["physical"].items() if k != "mu"}
    assert {k: model.config["physical"][k] for k in keep} == keep
    assert model.config["simulation"]["speed"] == float(f"{PERIODIC_RPM:.6g}")
    # geardyn simulate takes it as it is, and reproduces the page's result
    from geardyn.cli import main
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "rk4" and summary["speed_rpm"] == float(f"{PERIODIC_RPM:.6g}")
    assert summary["classification"] == p.text("geardyn-classification")
    assert math.isfinite(summary["lyapunov"])
    with p.page.expect_download() as d:
        p.page.locator(".geardyn-download-figure button").click()
    png = tmp_path / "response.png"
    d.value.save_as(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_request_left_127_0_0_1_and_the_console_has_no_error(shared_page):
    """Over all the tests above (their page): the scripts came from the local server (which
    was told BOKEH_RESOURCES=cdn), nothing else was asked of any other host, and the console
    logged no error (each test checks this too when it ends)."""
    p = shared_page
    origin = p.url.rstrip("/")
    assert any(u.startswith(f"{origin}/static/js/bokeh.min.js") for u in p.requests), \
        p.requests
    assert any(u.startswith(f"{origin}/static/extensions/panel/") for u in p.requests)
    assert p.sockets and all(u.startswith(origin.replace("http://", "ws://") + "/")
                             for u in p.sockets), p.sockets
    p.check_clean()
