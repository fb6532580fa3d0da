"""A transient counted in mesh periods is little physical time at a high w_bar: the transient is
measured against the slowest decay time of the linear modes (a warning when it is short), and a
response whose Poincare samples still drift is not called period-n."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_orbit import SDOF

import geardyn
from geardyn.analysis.classify import SETTLE_DECAY_TIMES, is_settled, transient_needed
from geardyn.cli import main
from geardyn.numerics.linear import decay_time

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "nondimensional.toml"


def _settling_warnings(record):
    return [str(w.message) for w in record if "decay times" in str(w.message)
            or "has not settled" in str(w.message)]


def test_decay_time_is_the_slowest_mode_that_shows_in_y():
    # SDOF-like case (k25 = k45 = 0): the mesh mode decays like exp(-xi55 t), the supports like
    # exp(-xi t); the x modes (friction direction) never act on y and are left out
    m = geardyn.load({"nondimensional": dict(SDOF, xi11=1e-3, xi33=1e-3)})
    tau, mode = decay_time(m.nondim)
    assert tau == pytest.approx(1 / SDOF["xi55"], rel=1e-9) and mode.startswith("y (mesh")
    m = geardyn.load({"nondimensional": dict(SDOF, xi22=0.01)})
    tau, mode = decay_time(m.nondim)
    assert tau == pytest.approx(100.0, rel=1e-9)
    # transient needed: 5 tau in mesh periods T = 2 pi / w_bar, rounded up
    assert transient_needed(100.0, 1e4) == math.ceil(SETTLE_DECAY_TIMES * 100.0 * 1e4
                                                     / (2 * math.pi))
    assert transient_needed(math.inf, 1.0) is None


def test_is_settled_on_constructed_sequences():
    k = np.arange(200)
    # period 2, exactly repeating: settled
    y2 = np.where(k % 2 == 0, 1.0, 1.3)
    assert is_settled(y2, -y2, 2, y_ptp=0.5, y_dot_ptp=0.5)
    # period 1 with a drift of 3 % of the amplitude over the window: not settled
    yd = 1.0 + 0.03 * 0.5 * k / k[-1]
    assert not is_settled(yd, np.zeros_like(yd), 1, y_ptp=0.5, y_dot_ptp=0.5)
    # the same drift, 100 times smaller: settled
    assert is_settled(1.0 + (yd - 1.0) / 100, np.zeros_like(yd), 1, y_ptp=0.5, y_dot_ptp=0.5)


@pytest.mark.parametrize("transient", [200, 20000])
def test_high_omega_short_transient_warns_and_is_not_period_one(transient):
    """The reported case: w_bar 1e4, rk4; transients of 200 and 20000 mesh periods are 0.13 and
    13 t_bar against tau = 66 t_bar. Both were called period-1 (y_rms 25.6 and 41.7 b)."""
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        r = geardyn.simulate(EXAMPLE, omega=1e4, method="rk4", transient=transient, periods=200)
    msgs = _settling_warnings(rec)
    tau, _ = decay_time(r.model.nondim)
    need = transient_needed(tau, 1e4)
    assert any(f"transient of {transient} mesh periods" in m and f"{need} mesh periods" in m
               for m in msgs)
    assert any("has not settled" in m for m in msgs)
    s = r.summary
    assert r.classification == "non-periodic" and r.period is None
    assert s["settled"] is False and s["transient_needed"] == need
    assert s["decay_time"] == pytest.approx(tau)


def test_settled_case_gets_no_warning_and_keeps_its_classification(tmp_path, capsys):
    out = tmp_path / "o"
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        rc = main(["simulate", str(EXAMPLE), "--omega", "1.2", "--out", str(out)])
    assert rc == 0 and _settling_warnings(rec) == []
    assert "warning" not in capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    # 500 mesh periods at w_bar 1.2 are 2618 t_bar, 40 decay times
    assert s["classification"] == "period-1" and s["period"] == 1 and s["settled"] is True
    assert s["transient_needed"] < 500


def test_sweep_marks_drifting_points_and_warns_once():
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        ds = geardyn.sweep(EXAMPLE, omega=(1.2, 1e4, 2), periods=200, transient=200)
    msgs = _settling_warnings(rec)
    assert len(msgs) == 1 and "at 1 of the 2 point(s)" in msgs[0]
    assert list(ds["classification"].values[0]) == ["period-1", "non-periodic"]
    assert list(ds["settled"].values[0]) == [1, 0]
    assert list(ds["period"].values[0]) == [1, -1]


def test_chained_sweep_checks_only_the_points_started_from_rest():
    # up/down: only the first point of each chain starts from the static equilibrium
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        geardyn.sweep(EXAMPLE, omega=(1.2, 5.0, 3), direction="both", periods=20,
                      transient=70)
    msgs = _settling_warnings(rec)
    # 5 tau = 331 t_bar: 64 mesh periods at w_bar 1.2 (the up chain's first point: enough),
    # 264 at 5.0 (the down chain's first point: short); the middle point is not checked
    tau = decay_time(geardyn.load(EXAMPLE).nondim)[0]
    assert transient_needed(tau, 1.2) <= 70 < transient_needed(tau, 3.1)
    assert len(msgs) == 1 and "at 1 of the 2 point(s)" in msgs[0]
    assert f">= {transient_needed(tau, 5.0)} mesh periods" in msgs[0]


def test_a_bad_transient_is_still_the_integrators_one_line_error():
    with pytest.raises(geardyn.ConfigError, match="transient must be a whole number >= 0"):
        geardyn.simulate(EXAMPLE, omega=1.2, transient="abc")
