"""Drive ``geardyn explore`` in the system's headless Chromium (Playwright): the helpers of
``scripts/explorer_screenshots.py``, ``benchmarks/bench_explorer.py`` and
``tests/test_explorer_browser.py``.

Needs ``pip install -e ".[test]"`` (panel, playwright) and Chromium from the OS packages
(``apt-get install chromium``); no browser is downloaded."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("GEARDYN_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
#: a downloaded browser build is not used: the system Chromium, with nothing of its own online
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def start_explorer(config: str = "paper", env: dict | None = None, stderr=None):
    """``geardyn explore CONFIG --port 0 --no-browser`` started in a child process (this
    checkout's ``src`` first on its path, ``env`` added to its environment, ``stderr`` as for
    ``subprocess.Popen``); returns it with ``proc.lines`` (its stdout so far, read by a
    thread) and ``proc.found`` (set once it printed its URL)."""
    full = dict(os.environ, **(env or {}))
    full["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), full.get("PYTHONPATH", "")])
    proc = subprocess.Popen([sys.executable, "-m", "geardyn.cli", "explore", config, "--port",
                             "0", "--no-browser"], stdout=subprocess.PIPE, stderr=stderr,
                            text=True, env=full, cwd=ROOT)
    lines: list[str] = []
    found = threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line)
            if "geardyn explore:" in line:
                found.set()
    threading.Thread(target=read, daemon=True).start()
    proc.lines, proc.found = lines, found
    return proc


def server_url(proc) -> str:
    """The URL a started explorer printed: ``http://127.0.0.1:PORT/``."""
    return re.search(r"http://127\.0\.0\.1:\d+/", "".join(proc.lines)).group(0)


@contextlib.contextmanager
def explorer_server(config: str = "paper", timeout: float = 120):
    """The explorer of :func:`start_explorer`, stopped at the end; yields its URL."""
    proc = start_explorer(config)
    try:
        if not proc.found.wait(timeout):
            raise RuntimeError(f"the server did not start: {''.join(proc.lines)}")
        yield server_url(proc)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()


@contextlib.contextmanager
def chromium():
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            yield b
        finally:
            b.close()


def text(page, css: str) -> str:
    """The text of a Panel pane of class ``css`` (its markup lies in its shadow root)."""
    loc = page.locator(f".{css} div").first
    return loc.inner_text() if loc.count() else ""


def set_input(page, css: str, value: str) -> None:
    box = page.locator(f".{css} input")
    box.fill(value)
    box.press("Enter")


def wait_ready(page, rpm: float | None = None, strip: bool = False, timeout: float = 300) -> float:
    """Wait until the page shows its finished result (at ``rpm``; with ``strip``, the strip
    finished too); returns the seconds waited."""
    t0 = time.perf_counter()
    want = None if rpm is None else f"n1 = {rpm:.6g} rpm"
    while time.perf_counter() - t0 < timeout:
        ok = text(page, "geardyn-status").startswith("ready") and (
            want is None or want in text(page, "geardyn-point"))
        if ok and (not strip or text(page, "geardyn-strip-status").startswith("done")):
            return time.perf_counter() - t0
        time.sleep(0.02)
    raise TimeoutError(f"no result within {timeout} s: {text(page, 'geardyn-status')!r}")
