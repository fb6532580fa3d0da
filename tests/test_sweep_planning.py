"""Planning a sweep: the RK4 steps check once per distinct parameter set (at its lowest
w_bar), and the progress callback called at once, before the checks and the plan."""


import pytest
from sweep_cases import BASE

import geardyn
from geardyn.numerics.integrators import rk4 as RK4
from geardyn.errors import ConfigError

ND = {"nondimensional": BASE}


# ---- the steps check once per parameter set; the progress bar at once -----------------------
def test_steps_check_once_per_parameter_set_and_progress_first(monkeypatch):
    events = []
    real = RK4.check_steps

    def spy(nd, w, n, speed_rpm=None):
        events.append(("check", round(w, 12)))
        return real(nd, w, n, speed_rpm)
    monkeypatch.setattr(RK4, "check_steps", spy)
    geardyn.sweep(ND, omega=(0.8, 1.2, 50), periods=4, transient=0, samples=2,
                  progress=lambda d, t: events.append(("progress", d, t)))
    assert events[0] == ("progress", 0, 50)
    assert [e for e in events if e[0] == "check"] == [("check", 0.8)]  # the lowest w_bar
    events.clear()
    geardyn.sweep(ND, param=("ka", 0.1, 0.3, 3), at_omega=1.0, periods=4, transient=0,
                  samples=2)
    assert len(events) == 3  # three parameter sets
    # the error names the lowest w_bar, as a check of every point did
    with pytest.raises(ConfigError, match=r"at w_bar = 0\.05 RK4 needs"):
        geardyn.sweep(ND, omega=(0.05, 1.2, 40), periods=4, transient=0, samples=2)
