"""The compiled runs go in slices of about settings.SLICE_SECONDS of work each, which may end
inside a period T (a train's T can hold 10^5 mesh cycles, minutes of work): a run cut into
many slices, down to one step per compiled call, takes the steps of one unsliced call and gives
the same numbers to the last bit, RK4 and adaptive, pair and train."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn
from conftest import BASE
from geardyn import settings
from geardyn.model.pair import pair_system
from geardyn.model.params import NondimensionalParams
from geardyn.numerics import integrators as NI
from geardyn.numerics.integrators import adaptive as AD
from geardyn.numerics.integrators import rk4 as RK


def _pair():
    return pair_system(NondimensionalParams(**dict(BASE, friction="reversing", pitch_phase=2.0))), 1.3


def _train():
    return geardyn.load("examples/two_stage.toml").system, 1.1


SYSTEMS = {"pair": _pair, "two-stage train": _train}


def _sliced(monkeypatch, module, first, seconds):
    monkeypatch.setattr(module, "FIRST_SLICE_STEPS", first)
    monkeypatch.setattr(settings, "SLICE_SECONDS", seconds)


def _same(a, b):
    """Arrays equal bit for bit (NaN where both are NaN)."""
    if a is None or b is None:
        assert a is None and b is None
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("kind", ["lyapunov", "tangents"])
def test_adaptive_in_one_step_slices_is_one_call(name, kind, monkeypatch):
    system, w = SYSTEMS[name]()
    ad = NI.get("adaptive")
    kw = dict(periods=3, transient=2, options=ad.options(samples_per_period=16))
    if kind == "lyapunov":
        kw["lyapunov"] = True
    else:
        kw["tangents"] = np.eye(system.n_state)
    _sliced(monkeypatch, AD, 10 ** 12, 1e9)  # one compiled call for the whole run
    calls = []
    one = ad.run(system, w, progress=lambda d, t: calls.append(d), **kw)
    assert len(calls) == 1
    _sliced(monkeypatch, AD, 1, 1e-12)  # a step budget of 1: one step per compiled call
    seen = []
    cut = ad.run(system, w, progress=lambda d, t: seen.append(d), **kw)
    steps = one.counters["accepted_steps"] + one.counters["rejected_steps"]
    assert len(seen) >= steps > 200  # every step a slice of its own, most inside a period
    assert sum(d != int(d) for d in seen) > 0.9 * len(seen)
    assert seen == sorted(seen) and seen[-1] == 5
    assert cut.counters == one.counters
    _same(cut.series, one.series)
    _same(cut.poincare, one.poincare)
    _same(cut.final_state, one.final_state)
    assert cut.mesh_stats == one.mesh_stats
    if kind == "lyapunov":
        _same(cut.lyapunov_trace, one.lyapunov_trace)
    else:
        _same(cut.monodromy, one.monodromy)


@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("lanes, lyapunov", [(1, True), (20, False)])
def test_rk4_in_one_step_slices_is_one_call(name, lanes, lyapunov, monkeypatch):
    system, w = SYSTEMS[name]()
    rk4 = NI.get("rk4")
    omegas = w * np.linspace(0.9, 1.1, lanes)
    kw = dict(periods=3, transient=1, options=rk4.options(steps_per_period=128), store=True,
              lyapunov=lyapunov, series_periods=2)
    _sliced(monkeypatch, RK, 10 ** 12, 1e9)
    calls = []
    one = rk4.run_lanes([system], omegas, progress=lambda d, t: calls.append(d), **kw)
    assert calls == [4]
    _sliced(monkeypatch, RK, 1, 1e-12)
    seen = []
    cut = rk4.run_lanes([system], omegas, progress=lambda d, t: seen.append(d), **kw)
    NT = RK.steps_per_T(system, 128)
    assert len(seen) == 4 * NT  # one step per compiled call
    assert seen[-1] == 4 and seen[NT - 1] == 1 and seen[0] == 1 / NT
    assert (one.split_steps > 0).any()  # the steps across the gap are exercised
    for key in ("final", "poincare", "raw_stats", "status", "series", "split_steps",
                "lyapunov", "lyapunov_trace"):
        _same(getattr(cut, key), getattr(one, key))


def test_a_period_too_long_for_one_slice_is_cut_inside(monkeypatch):
    """One period T of many steps (the pair at a low w_bar, as a train's long T): with a slice
    time far below one period's work, the compiled calls end inside the period, each reporting
    the fraction of it done (no wall-clock bound: the count of slices is what is checked)."""
    system = pair_system(NondimensionalParams(**BASE))
    ad = NI.get("adaptive")
    monkeypatch.setattr(settings, "SLICE_SECONDS", 1e-5)
    done = []
    run = ad.run(system, 0.002, periods=1, transient=0, store=False, options=ad.options(),
                 progress=lambda d, t: done.append(d))
    assert run.status == 0 and run.counters["accepted_steps"] > 5000
    inside = [d for d in done if 0 < d < 1]
    assert len(inside) > 5, done  # slices that ended inside the one period
    assert inside == sorted(inside) and done[-1] == 1
