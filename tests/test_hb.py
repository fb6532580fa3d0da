"""Harmonic balance with AFT (geardyn.continuation.hb): a second, independent way to the orbits
and branches of the shooting method.

Pinned to the analytic linear response (in permanent contact HB is exact with a few harmonics),
to finite differences of its own residual, and to the shooting orbits (find_orbit started from
the HB state, continue_orbit's folds) with contact loss, where the error must fall as H grows:
the dead zone's slope jump leaves y''' discontinuous, so the Fourier series converges only
algebraically (measured about H^-4)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BASE
from test_orbit import LINEAR, SDOF

import geardyn
from geardyn.continuation import continue_orbit, find_orbit, harmonic_balance, hb_branch
from geardyn.continuation.hb import HBSystem
from geardyn.errors import ConfigError, GeardynError
from geardyn.model.system import MeshLaw
from geardyn.numerics.linear import harmonic_response

STATS = ("y_max", "y_min", "y_rms")


def _model(table):
    return geardyn.load({"nondimensional": dict(table)})


def _stat_error(a, b):
    return max(abs(a.stats[k] - b.stats[k]) for k in STATS)


def test_linear_regime_equals_the_analytic_harmonic_response():
    """ka = 0, constant friction, permanent contact: HB with H = 3 equals linear.harmonic_response
    (including a second-order error harmonic), from a zero start (Newton must find it)."""
    m = _model(dict(LINEAR, error_harmonics=[[2, 0.01, 0.3]]))
    t = np.linspace(0.0, 30.0, 97)
    for w in (0.7, 1.3, 2.5):
        sol = harmonic_balance(m, w, harmonics=3, guess=np.zeros((5, 7)))
        ref = harmonic_response(m.nondim, w, t)
        assert np.max(np.abs(sol.evaluate(t) - ref)) < 1e-10
        assert sol.iterations >= 1 and sol.residual < 1e-10
        y = harmonic_response(m.nondim, w, np.arange(1, 65) * 2 * np.pi / w / 64)[:, 8]
        assert sol.stats["y_max"] == pytest.approx(y.max(), abs=1e-10)
        assert sol.stats["y_min"] == pytest.approx(y.min(), abs=1e-10)
        assert sol.stats["y_rms"] == pytest.approx(np.sqrt(np.mean(y * y)), abs=1e-10)
        assert sol.stats["contact_loss_fraction"] == 0.0
        # the second error harmonic shows up at harmonic 2, nothing above it
        amp = sol.amplitudes()[4]
        assert amp[2] > 1e-4 and np.all(amp[3:] < 1e-12)
    # H = 1 truncates the second harmonic: no longer the response
    sol = harmonic_balance(m, 1.3, harmonics=1)
    assert np.max(np.abs(sol.evaluate(t) - harmonic_response(m.nondim, 1.3, t))) > 1e-5


@pytest.mark.parametrize("friction", ["constant", "reversing"])
def test_analytic_jacobian_and_omega_derivative_equal_finite_differences(friction):
    """Coupled case with stiffness fluctuation, coefficients with several crossings of |y| = 1
    (and friction jumps): dR/dX incl. the kink corrections, and dR/dw."""
    nd = _model(dict(BASE, friction=friction)).nondim
    for period in (1, 2):
        sysm = HBSystem(nd, period, 6)
        X = np.random.default_rng(period).normal(scale=0.5, size=sysm.size)
        X[4 * sysm.m] = 0.8                              # mean of y: crossings of +1 and -1
        y = sysm.G @ X[4 * sysm.m:]
        assert np.any(y > 1) and np.any(np.abs(y) < 1)
        R, J = sysm.residual(X, 1.2)
        h = 1e-7
        Jfd = np.empty_like(J)
        for j in range(X.size):
            d = np.zeros(X.size)
            d[j] = h
            Jfd[:, j] = (sysm.residual(X + d, 1.2, False)[0] - sysm.residual(X - d, 1.2, False)[0]) \
                / (2 * h)
        assert np.max(np.abs(J - Jfd)) < 1e-6 * np.max(np.abs(J))
        dw = (sysm.residual(X, 1.2 + 1e-6, False)[0] - sysm.residual(X, 1.2 - 1e-6, False)[0]) / 2e-6
        assert np.max(np.abs(sysm.omega_derivative(X, 1.2) - dw)) < 1e-6 * np.max(np.abs(dw))


def test_kink_correction_makes_the_projection_converge_faster_in_nt():
    """The same coefficients (an orbit with contact loss and reversing friction) on AFT grids of
    N_t = 136 and 272 points against a 4352-point grid: with the Euler-Maclaurin corrections the
    projection error falls like N_t^-3 (measured 1.6e-6 -> 1.9e-7), without them like N_t^-1
    (the friction jumps; 6.7e-5 -> 3.3e-5)."""
    m = _model(dict(BASE, friction="reversing"))
    H = 8
    X = harmonic_balance(m, 1.4, harmonics=H, guess=find_orbit(m, omega=1.4)
                         ).coefficients.reshape(-1)
    fine = HBSystem(m.nondim, 1, H, nt=4352).residual(X, 1.4, False)[0]
    e = {}
    for corrected in (True, False):
        e[corrected] = [np.max(np.abs(HBSystem(m.nondim, 1, H, nt=nt, corrected=corrected)
                                      .residual(X, 1.4, False)[0] - fine)) for nt in (136, 272)]
    assert e[True][0] / e[True][1] > 6 and e[False][0] / e[False][1] < 2.5
    assert e[True][1] < e[False][1] / 50


def test_sdof_branch_folds_and_orbits_match_shooting_and_converge_with_H():
    """SDOF gear oscillator, softening primary resonance with contact loss and two folds: the
    HB branch has the shooting folds, and its y_max/y_min/y_rms (stable and unstable orbits)
    approach the shooting orbits as H grows."""
    m = _model(SDOF)
    sh = continue_orbit(m, omega=(0.4, 1.0))
    sh_folds = sorted(b.value for b in sh.bifurcations if b.kind == "fold")
    hb = hb_branch(m, omega=(0.4, 1.0), harmonics=16)
    assert hb.stop_reason.startswith("left the range") and hb.omega[-1] == pytest.approx(1.0)
    folds = sorted(f["omega"] for f in hb.folds)
    assert len(folds) == 2 and np.max(np.abs(np.subtract(folds, sh_folds))) < 2e-6
    pairs = []
    for w in (0.45, 0.55, 0.6, 0.7, 0.75, 0.9):
        sols = hb.solutions_at(w)
        assert len(sols) == (3 if sh_folds[0] < w < sh_folds[1] else 1)
        for s in sols:
            o = find_orbit(m, omega=w, guess=s.state())
            assert np.max(np.abs(o.state - s.state())) < 1e-3   # the same orbit
            pairs.append((s, o))
    assert sum(not o.stable for _, o in pairs) == 3                 # the middle branch
    assert max(o.stats["contact_loss_fraction"] for _, o in pairs) > 0.6
    err = {}
    for H in (8, 16, 32):
        err[H] = [_stat_error(harmonic_balance(m, s.omega, harmonics=H, guess=s), o)
                  for s, o in pairs]
    worst = {H: max(e) for H, e in err.items()}
    # measured: 2.9e-4, 1.5e-5, 5.6e-7 (in-contact orbits ~1e-11 at every H)
    assert worst[8] < 1e-3 and worst[16] < 5e-5 and worst[32] < 2e-6
    assert worst[8] > 5 * worst[16] > 25 * worst[32]
    assert min(min(e) for e in err.values()) < 1e-9                # orbits in contact: exact


def test_coupled_branch_through_contact_loss_matches_shooting():
    """Coupled 10-state case (stiffness fluctuation, friction): from permanent contact at
    w_bar 1.1 through the folds at 1.2814 / 1.2918 where the contact opens."""
    m = _model(BASE)
    sh = continue_orbit(m, omega=(1.1, 1.6))
    sh_folds = sorted(b.value for b in sh.bifurcations if b.kind == "fold")
    worst = {}
    for H in (8, 16):
        hb = hb_branch(m, omega=(1.1, 1.6), harmonics=H)
        folds = sorted(f["omega"] for f in hb.folds)
        assert len(folds) == 2 and np.max(np.abs(np.subtract(folds, sh_folds))) < 1e-5
        errs = []
        for w in (1.2, 1.285, 1.3, 1.4, 1.55):
            for s in hb.solutions_at(w):
                o = find_orbit(m, omega=w, guess=s.state())
                errs.append(_stat_error(s, o))
                assert o.stats["contact_loss_fraction"] > 0.1 or w == 1.2
        assert len(errs) == 7
        worst[H] = max(errs)
    # measured: 4.4e-5 (H = 8), 3.6e-6 (H = 16)
    assert worst[8] < 2e-4 and worst[16] < 1e-5 and worst[8] > 5 * worst[16]


def test_dead_zone_with_a_stiffness_inside_the_gap_is_the_piecewise_law():
    """f(y) = g y inside |y| <= 1, y - (1 - g) above, y + (1 - g) below (continuous at +-1,
    slope g inside and 1 outside): analytic values of the law the HB residual evaluates."""
    g = 0.3
    law = MeshLaw(name="m", dof=0, xi=0.05, gap_ratio=g)
    y = np.array([-3.0, -1.0, -0.25, 0.0, 0.5, 1.0, 2.0])
    want = np.array([-3.0 + (1 - g), -g, -0.25 * g, 0.0, 0.5 * g, g, 2.0 - (1 - g)])
    np.testing.assert_allclose(law.dead_zone(y), want, rtol=0, atol=1e-15)
    h = 1e-6
    for v in (-2.0, -0.5, 0.3, 1.7):
        slope = (law.dead_zone(v + h) - law.dead_zone(v - h)) / (2 * h)
        assert slope == pytest.approx(float(law.dead_zone_slope(v)), abs=1e-8)
        assert float(law.dead_zone_slope(v)) == (g if abs(v) < 1 else 1.0)


def test_orbits_with_a_stiffness_inside_the_gap():
    """gap_stiffness_ratio g = 0.3. (a) The SDOF oscillator at w_bar = 1.2 stays inside the gap
    all the time, where it is the linear oscillator y'' + 2 xi y' + g y = Fm + ea w^2 cos(w t):
    y = Fm / g + Re(ea w^2 e^(i w t) / (g - w^2 + 2 i xi w)), which HB must give exactly.
    (b) The coupled case at w_bar = 0.5 leaves and re-enters the drive flank: the HB orbit
    against the shooting orbit, whose kernels carry the law on their own (measured 2.6e-5 at
    H = 16)."""
    g, w = 0.3, 1.2
    m = _model(dict(SDOF, gap_stiffness_ratio=g))
    sol = harmonic_balance(m, w, harmonics=4)
    t = np.linspace(0.0, 2 * np.pi / w, 41)
    ea, xi, Fm = SDOF["ea"], SDOF["xi55"], SDOF["Fm"]
    y = Fm / g + np.real(ea * w * w * np.exp(1j * w * t) / (g - w * w + 2j * xi * w))
    assert np.all(np.abs(y) < 1.0)                      # inside the gap: g y is the force
    assert np.max(np.abs(sol.evaluate(t)[:, 8] - y)) < 1e-10
    assert sol.stats["contact_loss_fraction"] == 1.0
    m = _model(dict(BASE, gap_stiffness_ratio=g))
    o = find_orbit(m, omega=0.5)
    assert o.stats["y_max"] > 1.0 and 0.3 < o.stats["contact_loss_fraction"] < 0.95
    s = harmonic_balance(m, 0.5, harmonics=16, guess=o)
    assert _stat_error(s, o) < 1e-4, _stat_error(s, o)
    assert np.max(np.abs(s.state() - o.state)) < 1e-3


def test_reversing_friction_orbit_matches_shooting():
    m = _model(dict(BASE, friction="reversing"))
    o = find_orbit(m, omega=1.4)
    assert o.stats["contact_loss_fraction"] > 0.3
    e = [_stat_error(harmonic_balance(m, 1.4, harmonics=H, guess=o), o) for H in (8, 32)]
    assert e[1] < 1e-6 < e[0]          # measured 2.4e-5 (H = 8), 1.2e-7 (H = 32)


def test_period_two_orbit_from_a_shooting_guess():
    """SDOF below its period doubling at 1.9688: the period-2 orbit in harmonics of w/2."""
    m = _model(SDOF)
    o2 = find_orbit(m, omega=1.9, period=2)
    assert o2.minimal_period == 2
    e = {}
    for H in (16, 64):
        s = harmonic_balance(m, 1.9, harmonics=H, period=2, guess=o2)
        e[H] = _stat_error(s, o2)
        assert s.amplitudes()[4, 1] > 0.1        # the subharmonic w/2 is there
    assert e[64] < 1e-7 and e[16] > 10 * e[64]   # measured 1.7e-6, 2.6e-8
    p1 = harmonic_balance(m, 1.9, harmonics=16)   # the (unstable) period-1 orbit differs
    assert abs(p1.stats["y_max"] - o2.stats["y_max"]) > 0.1
    # a period-1 solution as the guess of a period-2 search lands on that period-1 orbit
    p12 = harmonic_balance(m, 1.9, harmonics=32, period=2, guess=p1)
    assert np.max(np.abs(p12.amplitudes()[4, 1::2])) < 1e-12
    assert p12.stats["y_max"] == pytest.approx(p1.stats["y_max"], abs=1e-6)


def test_bad_input_and_non_convergence_are_reported():
    m = _model(SDOF)
    with pytest.raises(ConfigError, match="harmonics"):
        harmonic_balance(m, 0.6, harmonics=0)
    with pytest.raises(ConfigError, match="nt"):
        harmonic_balance(m, 0.6, harmonics=8, nt=40)
    with pytest.raises(ConfigError, match="omega"):
        harmonic_balance(m, -1.0)
    p2 = harmonic_balance(m, 1.9, harmonics=8, period=2,
                          guess=find_orbit(m, omega=1.9, period=2))
    with pytest.raises(ConfigError, match="period"):
        harmonic_balance(m, 1.9, harmonics=8, period=1, guess=p2)
    with pytest.raises(ConfigError, match="shape"):
        harmonic_balance(m, 0.6, guess=np.zeros(5))
    with pytest.raises(GeardynError, match="did not converge"):
        harmonic_balance(m, 0.6, harmonics=8, max_iter=1,
                         guess=np.tile([0.0] + [0.5] * 16, (5, 1)))
    with pytest.raises(ConfigError, match="omega range"):
        hb_branch(m, omega=(0.5, 0.5))


@pytest.mark.slow
def test_sdof_branch_at_H32_folds_within_1e6_of_shooting():
    m = _model(SDOF)
    sh = continue_orbit(m, omega=(0.4, 1.0))
    sh_folds = sorted(b.value for b in sh.bifurcations if b.kind == "fold")
    hb = hb_branch(m, omega=(0.4, 1.0), harmonics=32)
    folds = sorted(f["omega"] for f in hb.folds)
    assert len(folds) == 2 and np.max(np.abs(np.subtract(folds, sh_folds))) < 1e-6
    # without the kink corrections the branch at the same grid is not this clean
    raw = hb_branch(m, omega=(0.4, 1.0), harmonics=16, correction=False)
    assert len(raw.folds) > 2
