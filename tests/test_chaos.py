"""Chaos diagnostics: the 0-1 test, the largest Lyapunov exponent by two methods, and the
classification that uses them (shared by simulate and the sweeps)."""

import math

import numpy as np
import pytest
from sweep_cases import CHAOTIC, LINEAR, QUASI, QUASI_OMEGA

import geardyn
from geardyn.analysis.classify import classify, impact_regime, lyapunov_tolerance
from geardyn.analysis.lyapunov import largest_lyapunov
from geardyn.analysis.zero_one import zero_one_test
from geardyn.errors import ConfigError
from geardyn.numerics.linear import system_matrix
from geardyn.model.params import NondimensionalParams


def logistic(n, r=3.97, x0=0.3):
    x = np.empty(n)
    x[0] = x0
    for i in range(n - 1):
        x[i + 1] = r * x[i] * (1 - x[i])
    return x


# ---- 0-1 test on constructed sequences -----------------------------------------------------------
def test_zero_one_logistic_map_is_chaotic():
    # r = 3.97: chaotic (Lyapunov exponent ~ 0.4); Gottwald-Melbourne report K ~ 1
    assert zero_one_test(logistic(1000)) > 0.95


def test_zero_one_logistic_map_periodic_window():
    # r = 3.83: the period-3 window (after its transient)
    x = logistic(1500, r=3.83)[500:]
    assert abs(zero_one_test(x)) < 0.1


@pytest.mark.parametrize("seq", [
    np.tile([0.1, 0.5, 0.3], 300),                                    # period 3
    np.tile([1.0, -2.0, 0.5, 3.0, 0.0], 200),                         # period 5
    np.sin(2 * np.pi * (math.sqrt(5) - 1) / 2 * np.arange(800)),      # quasi-periodic
])
def test_zero_one_regular_sequences(seq):
    assert abs(zero_one_test(seq)) < 0.1


def test_zero_one_white_noise_is_one():
    # i.i.d. noise is the extreme of "diffusive" p, q: K -> 1
    x = np.random.default_rng(3).normal(size=1000)
    assert zero_one_test(x) > 0.9


def test_zero_one_edge_cases():
    assert zero_one_test(np.full(100, 2.5)) == 0.0       # period-1 point
    assert math.isnan(zero_one_test(np.arange(5.0)))      # too short
    x = logistic(400)
    assert zero_one_test(x) == zero_one_test(x)           # fixed seed: reproducible


# ---- Lyapunov exponent ----------------------------------------------------------------------------
def test_lyapunov_linear_limit_matches_eigenvalues():
    """Permanent contact, constant stiffness: lambda = max Re(eig(A)) (analytic)."""
    nd = NondimensionalParams(**LINEAR)
    w = 1.3
    exact = float(np.max(np.linalg.eigvals(system_matrix(nd, w, mode=1)).real))
    periods, T = 300, 2 * math.pi / w
    tol = 3.0 / (periods * T)  # log of the initial alignment factor over the averaging time
    for method, integ in (("variational", "adaptive"), ("variational", "rk4"),
                          ("two-trajectory", "adaptive")):
        r = largest_lyapunov(nd, w, periods=periods, transient=100, method=method,
                             integrator=integ)
        assert r.exponent < 0
        assert abs(r.exponent - exact) < tol, (method, integ, r.exponent, exact)
        assert r.trace.shape == r.time.shape


def test_rk4_simulate_lyapunov_after_a_long_transient():
    """simulate(method="rk4", lyapunov=True) with a transient four times the kept time: the
    exponent is the log growth over the kept periods divided by the kept time only; against the
    exact max Re(eig(A)) of the linear limit and against the two-trajectory estimator."""
    nd = NondimensionalParams(**LINEAR)
    w, periods, transient = 1.3, 100, 400
    exact = float(np.max(np.linalg.eigvals(system_matrix(nd, w, mode=1)).real))
    tol = 3.0 / (periods * 2 * math.pi / w)
    r = geardyn.simulate({"nondimensional": LINEAR}, omega=w, periods=periods,
                         transient=transient, method="rk4", lyapunov=True)
    assert r.stats["y_min"] > 1  # permanent contact: the linear limit
    assert abs(r.lyapunov - exact) < tol, (r.lyapunov, exact)
    other = largest_lyapunov(nd, w, periods=periods, transient=transient,
                             method="two-trajectory", integrator="rk4")
    assert abs(r.lyapunov - other.exponent) < tol, (r.lyapunov, other.exponent)
    # the running estimate after the last kept period is the exponent
    assert r.lyapunov == pytest.approx(r.lyapunov_trace[-1], rel=1e-12)


def test_two_trajectory_exponent_does_not_depend_on_the_renormalisation_interval():
    """Permanent contact at constant stiffness: the flow is affine, so the separation of the two
    trajectories evolves by the linear part alone (the RK4 map of an affine system is affine)
    and pulling it back to d0 every 1, 3 or 4 periods only rescales it. The log growth over the
    same 120 periods is the same however it is split, so is the exponent (to the rounding of
    the separations, measured 3e-7 of it), and it is the analytic max Re(eig(A)) to the
    initial alignment; the running estimate has one point per renormalisation."""
    nd = NondimensionalParams(**LINEAR)
    w, periods = 1.3, 120
    T = 2 * math.pi / w
    exact = float(np.max(np.linalg.eigvals(system_matrix(nd, w, mode=1)).real))
    runs = {k: largest_lyapunov(nd, w, periods=periods, transient=100, method="two-trajectory",
                                integrator="rk4", renorm_periods=k) for k in (1, 3, 4)}
    for k, r in runs.items():
        assert r.options["renorm_periods"] == k
        assert r.trace.size == periods // k and r.time[-1] == pytest.approx(periods * T)
        assert abs(r.exponent - runs[1].exponent) < 1e-5 * abs(exact), \
            (k, r.exponent, runs[1].exponent)
        assert abs(r.exponent - exact) < 3.0 / (periods * T), (k, r.exponent, exact)
    assert exact < -0.01  # a decay rate that a wrong time base would change


def test_lyapunov_negative_for_period_n():
    nd = NondimensionalParams(**CHAOTIC)
    for w, label in ((0.7, "period-1"), (1.25, "period-3")):
        a = largest_lyapunov(nd, w, periods=300, transient=300, method="variational")
        b = largest_lyapunov(nd, w, periods=300, transient=300, method="two-trajectory")
        assert a.exponent < -1e-3 and b.exponent < -1e-3, (w, a.exponent, b.exponent)
        resp = geardyn.simulate({"nondimensional": CHAOTIC}, omega=w, periods=200,
                                transient=300, lyapunov=True)
        assert resp.classification == label


def test_lyapunov_zero_for_quasi_periodic():
    nd = NondimensionalParams(**QUASI)
    periods = 400
    tol = lyapunov_tolerance(periods * 2 * math.pi / QUASI_OMEGA)
    for method in ("variational", "two-trajectory"):
        r = largest_lyapunov(nd, QUASI_OMEGA, periods=periods, transient=10, method=method)
        assert abs(r.exponent) < tol, (method, r.exponent, tol)
    resp = geardyn.simulate({"nondimensional": QUASI}, omega=QUASI_OMEGA, periods=periods,
                            transient=10, method="rk4", lyapunov=True)
    assert resp.stats["y_min"] > 1  # permanent contact: the linear case it is meant to be
    assert resp.period is None
    assert resp.classification == "quasi-periodic"
    assert abs(resp.diagnostics["zero_one_K"]) < 0.2


def test_lyapunov_positive_and_methods_agree_on_chaotic_case():
    """Stated tolerance: the two methods within 15% over 600 periods (different finite-time
    trajectories of the same attractor; measured difference ~ 4%)."""
    nd = NondimensionalParams(**CHAOTIC)
    a = largest_lyapunov(nd, 1.0, periods=600, transient=100, method="variational",
                         integrator="adaptive")
    b = largest_lyapunov(nd, 1.0, periods=600, transient=100, method="two-trajectory",
                         integrator="adaptive")
    c = largest_lyapunov(nd, 1.0, periods=600, transient=100, method="variational",
                         integrator="rk4", steps_per_period=256)
    assert a.exponent > 0.05 and b.exponent > 0.05 and c.exponent > 0.05
    assert abs(a.exponent - b.exponent) < 0.15 * a.exponent
    assert abs(a.exponent - c.exponent) < 0.15 * a.exponent
    assert a.per_period == pytest.approx(a.exponent * 2 * math.pi)
    # the running estimate has settled: the last third varies by < 20%
    tail = a.trace[400:]
    assert np.ptp(tail) < 0.2 * a.exponent


def test_simulate_reports_chaos_diagnostics(tmp_path):
    resp = geardyn.simulate({"nondimensional": CHAOTIC}, omega=1.0, periods=300, transient=200,
                            lyapunov=True)
    assert resp.classification == "chaotic"
    s = resp.summary
    assert s["lyapunov"] > 0.05 and s["zero_one_K"] > 0.8
    resp.save(tmp_path, plot=False)
    import json
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["zero_one_K"] == pytest.approx(s["zero_one_K"])
    # the exponent is computed by default
    r1 = geardyn.simulate({"nondimensional": CHAOTIC}, omega=1.0, periods=300, transient=200)
    assert r1.lyapunov == pytest.approx(resp.lyapunov)
    # without the exponent the 0-1 test decides
    r2 = geardyn.simulate({"nondimensional": CHAOTIC}, omega=1.0, periods=300, transient=200,
                          lyapunov=False)
    assert r2.classification == "chaotic" and r2.lyapunov is None


def test_lyapunov_bad_arguments():
    nd = NondimensionalParams(**CHAOTIC)
    with pytest.raises(ConfigError, match="unknown Lyapunov method"):
        largest_lyapunov(nd, 1.0, periods=10, transient=0, method="wolf")
    with pytest.raises(ConfigError, match="d0"):
        largest_lyapunov(nd, 1.0, periods=10, transient=0, method="two-trajectory", d0=1.0)


# ---- classification rules -------------------------------------------------------------------------
def test_classify_rules():
    assert classify(2, lyapunov=0.5) == "period-2"
    assert classify(None, lyapunov=0.05, kept_time=1e4) == "chaotic"
    assert classify(None, lyapunov=1e-4, kept_time=1e4) == "quasi-periodic"
    assert classify(None, lyapunov=-0.05, kept_time=1e4) == "non-periodic"
    assert classify(None, zero_one_K=0.97) == "chaotic"
    assert classify(None, zero_one_K=0.02) == "quasi-periodic"
    assert classify(None) == "non-periodic"
    # the tolerance shrinks like 1/t down to its floor
    assert lyapunov_tolerance(100.0) == pytest.approx(0.1)
    assert lyapunov_tolerance(1e6) == pytest.approx(1e-3)


def test_impact_regime():
    assert impact_regime(0.0, 0.0) == "no-impact"
    assert impact_regime(0.3, 0.0) == "single-sided"
    assert impact_regime(0.3, 0.1) == "double-sided"


def test_zero_one_many_is_the_row_by_row_test_bit_for_bit():
    """The sweep's batched, threaded 0-1 test gives each row exactly what the scalar test
    gives: random (K ~ 1), quasi-periodic (K ~ 0), constant (0) and non-finite (NaN) rows."""
    import numpy as np

    from geardyn.analysis.zero_one import zero_one_many, zero_one_test
    rng = np.random.default_rng(3)
    n = np.arange(300)
    X = np.vstack([rng.normal(size=(7, 300)),
                   np.sin(np.outer(rng.uniform(0.3, 2.0, 6), n)),
                   np.ones((2, 300)), np.full((1, 300), np.nan)])
    want = np.array([zero_one_test(x) for x in X])
    for workers in (1, 3):
        got = zero_one_many(X, workers=workers)
        np.testing.assert_array_equal(got, want)
    assert np.all(want[:7] > 0.8) and np.all(np.abs(want[7:13]) < 0.2)
    assert np.all(want[13:15] == 0.0) and np.isnan(want[15])
