"""The explorer's computations, off the page's thread (no web framework here).

:class:`LatestWorker` runs the latest job handed to it on its own thread: a job handed over
while another runs supersedes it (the running one stops at its next progress report, about a
quarter second of integration at most, and its result is dropped). :func:`run_point` is the
job of one operating point, :func:`run_strip` the bifurcation strip, :func:`warm_up` compiles
the integrators once per process.
"""

from __future__ import annotations

import math
import re
import threading
import time
import traceback
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, GeardynError


class Superseded(Exception):
    """Raised inside a job whose result is no longer wanted (a newer job was handed over)."""


# ---- warnings of the jobs: collected for the page, not printed on the server's console ------
_local = threading.local()
_hook_lock = threading.Lock()
_previous_showwarning = None


def _showwarning(message, category, filename, lineno, file=None, line=None):
    sink = getattr(_local, "notes", None)
    if sink is not None:
        sink.append(str(message))
        return None
    return _previous_showwarning(message, category, filename, lineno, file, line)


#: the warnings of geardyn's own functions (and of the jobs that call them), each time: under
#: the default action a text repeated from the same line is shown once, while any change of the
#: warning filters (``warnings.catch_warnings`` on any thread, as xarray does) forgets what was
#: shown, so a job's notes would come and go (the Lyapunov pass of a point loses the notes of
#: its first pass)
_ALWAYS = ("always", None, Warning, re.compile(r"geardyn\b"), 0)


def _install_warning_hook() -> None:
    """Route the warnings raised on the explorer's threads to their job (every other thread's
    warnings go where they went before), geardyn's every time (:data:`_ALWAYS`); again where
    a ``warnings.catch_warnings`` block elsewhere has put back the filters or the hook."""
    global _previous_showwarning
    with _hook_lock:
        if warnings.showwarning is not _showwarning:
            _previous_showwarning = warnings.showwarning
            warnings.showwarning = _showwarning
        if not warnings.filters or warnings.filters[0] != _ALWAYS:
            warnings.filterwarnings("always", category=Warning, module=r"geardyn\b")


class collect_notes:
    """Context manager: the warnings raised on this thread inside it, as a list of texts."""

    def __enter__(self):
        _install_warning_hook()
        self.notes: list[str] = []
        self._before = getattr(_local, "notes", None)
        _local.notes = self.notes
        return self.notes

    def __exit__(self, *exc):
        _local.notes = self._before
        return False


# ---- one thread that runs the latest job ---------------------------------------------------------
class LatestWorker:
    """A background thread running the latest job submitted.

    ``submit(job, done)``: ``job(check)`` runs on the worker thread and calls ``check()`` now
    and then (from the integrators' progress reports), which raises :class:`Superseded` once a
    newer job has been submitted; ``done(result)`` is then called on the worker thread with the
    job's return value, or with the exception it raised (a :class:`GeardynError` for bad input)
    -- never for a superseded job."""

    def __init__(self, name: str):
        self._cond = threading.Condition()
        self._job = None
        self._generation = 0
        self._closed = False
        self.busy = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def submit(self, job, done) -> int:
        with self._cond:
            self._generation += 1
            self._job = (self._generation, job, done)
            self._cond.notify()
            return self._generation

    def cancel(self) -> None:
        """Drop the pending job and stop the running one (its result is not delivered)."""
        with self._cond:
            self._generation += 1
            self._job = None

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._generation += 1
            self._job = None
            self._cond.notify()

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    def idle(self) -> bool:
        with self._cond:
            return self._job is None and not self.busy

    def _check(self, generation: int) -> None:
        if generation != self._generation or self._closed:
            raise Superseded()

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._job is None and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                generation, job, done = self._job
                self._job = None
                self.busy = True
            try:
                try:
                    result = job(lambda g=generation: self._check(g))
                except Superseded:
                    continue
                except Exception as e:  # noqa: BLE001 - handed to the page, never lost
                    if not isinstance(e, GeardynError):
                        e.explorer_traceback = traceback.format_exc()
                    result = e
                if generation == self._generation and not self._closed:
                    try:
                        done(result)
                    except Exception:  # noqa: BLE001 - a page that went away
                        traceback.print_exc()
            finally:
                with self._cond:
                    self.busy = False


# ---- warm-up: compile the integrators once per process -------------------------------------------
_warm = threading.Event()
_warm_lock = threading.Lock()
_warm_error: list = []


def warm_up(model, method: str = "rk4") -> None:
    """Compile the kernels the explorer's first runs need (a short run without and with the
    Lyapunov exponent, and a two-point sweep for the strip), once per process; later calls
    return at once. Thread-safe: a second caller waits for the first."""
    with _warm_lock:
        if _warm.is_set():
            return
        from .. import simulate, sweep
        try:
            with collect_notes():
                point = _any_point(model)
                for lyap in (False, True):
                    simulate(model, **point, method=method, periods=4, transient=2,
                             lyapunov=lyap and method != "scipy")
                if model.speed_from_omega(1.0) is not None:
                    s = point.get("speed") or model.speed_from_omega(point["omega"])
                    sweep(model, speed=(s, 1.1 * s, 2), periods=4, transient=2, samples=4,
                          steps_per_period=strip_steps(model, model.omega_from_speed(s)))
                else:
                    w = point["omega"]
                    sweep(model, omega=(w, 1.1 * w, 2), periods=4, transient=2, samples=4,
                          steps_per_period=strip_steps(model, w))
        except GeardynError as e:  # e.g. a case that cannot run at w_bar = 1: said by the job
            _warm_error.append(str(e))
        finally:
            _warm.set()


def is_warm() -> bool:
    return _warm.is_set()


def _any_point(model) -> dict:
    from .controls import default_point, speed_axis
    axis = speed_axis(model)
    return axis.kwargs(default_point(model, axis))


def strip_steps(model, omega_low: float) -> int:
    """RK4 steps per shortest excitation period for the strip: the sweeps' default (128), or
    more where the stiffest mode needs them at the lowest w_bar of the strip."""
    from ..numerics.linear import required_steps_per_period
    from .. import settings
    need, _, _ = required_steps_per_period(model.system, omega_low)
    return int(max(settings.SWEEP["steps_per_period"], math.ceil(1.1 * need)))


# ---- one operating point -----------------------------------------------------------------------
@dataclass
class PointResult:
    """A finished run of one operating point."""

    response: object            # geardyn.Response
    value: float                # the operating point in the axis' quantity
    lyapunov_pass: bool         # the run computed the Lyapunov exponent
    notes: list = field(default_factory=list)
    seconds: float = 0.0


def run_point(model, axis, value, method, periods, transient, lyapunov, check) -> PointResult:
    """simulate at ``value`` (rpm or w_bar, see ``axis``); ``check`` is called at every
    progress report (a superseded run stops there)."""
    from .. import simulate
    t0 = time.perf_counter()
    with collect_notes() as notes:
        check()
        resp = simulate(model, **axis.kwargs(value), method=method, periods=periods,
                        transient=transient, lyapunov=lyapunov,
                        progress=lambda done, total: check())
    seen = set()
    notes = [n for n in notes if not (n in seen or seen.add(n))]
    return PointResult(resp, float(value), lyapunov, notes, time.perf_counter() - t0)


# ---- the bifurcation strip ---------------------------------------------------------------------
@dataclass
class StripResult:
    """The strip so far: swept values (rpm or w_bar), Poincare samples of y (first mesh),
    the classification of each value, whether each apparent period had settled (the sweep's
    ``settled``: 1, 0 (classified non-periodic), -1 where no period was found), the sweep's
    warnings (``notes``, each once) and the sweep Datasets of the blocks done."""

    values: np.ndarray
    poincare_y: np.ndarray      # (n_values, samples)
    classification: list
    done: int
    total: int
    datasets: list = field(default_factory=list)
    settled: np.ndarray | None = None
    notes: list = field(default_factory=list)

    def unsettled(self) -> int:
        """Points done whose apparent period still drifts (classified non-periodic)."""
        return int(np.sum(self.settled[:self.done] == 0)) if self.settled is not None else 0

    def dataset(self):
        """The strip as one sweep Dataset (the blocks concatenated along ``value``)."""
        import xarray as xr
        if not self.datasets:
            return None
        if len(self.datasets) == 1:
            return self.datasets[0]
        ds = xr.concat(self.datasets, dim="value", data_vars="minimal", coords="minimal",
                       compat="override", combine_attrs="override")
        return ds


STRIP_PERIODS = 100
STRIP_TRANSIENT = 300
STRIP_SAMPLES = 40


def strip_settings(model) -> dict:
    cycles = model.system.ref_cycles
    per = max(20, math.ceil(STRIP_PERIODS / cycles))
    return {"periods": per, "transient": max(20, math.ceil(STRIP_TRANSIENT / cycles)),
            "samples": min(STRIP_SAMPLES, per)}


def run_strip(model, axis, lo: float, hi: float, n: int, block: int, check, report) -> StripResult:
    """A speed (or w_bar) sweep from ``lo`` to ``hi`` in ``n`` points, in blocks of ``block``
    points; ``report(StripResult)`` after each block (the strip fills in), ``check`` at every
    progress report."""
    from .. import sweep
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ConfigError(f"the strip's range must be 0 < from < to, got {lo:g} .. {hi:g}")
    values = np.linspace(lo, hi, n)
    st = strip_settings(model)
    w_low = lo if axis.name == "omega" else model.omega_from_speed(lo)
    steps = strip_steps(model, w_low)
    res = StripResult(values, np.full((n, st["samples"]), np.nan), [""] * n, 0, n,
                      settled=np.full(n, -1, dtype=np.int8))
    for i0 in range(0, n, block):
        check()
        i1 = min(n, i0 + block)
        rng = (float(values[i0]), float(values[i1 - 1]), i1 - i0)
        with collect_notes() as notes:
            ds = sweep(model, **{axis.name: rng}, periods=st["periods"],
                       transient=st["transient"], samples=st["samples"],
                       steps_per_period=steps, progress=lambda done, total: check())
        res.notes += [t for t in notes if t not in res.notes]
        res.values[i0:i1] = ds["value"].values  # the values computed (to the last bit)
        res.poincare_y[i0:i1] = ds["poincare_y"].values[0]
        res.classification[i0:i1] = [str(c) for c in ds["classification"].values[0]]
        res.settled[i0:i1] = ds["settled"].values[0]
        res.datasets.append(ds)
        res.done = i1
        report(res)
    return res
