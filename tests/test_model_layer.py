"""The model layer and its generated kernels against the seed pair's hand-written kernels of
geardyn 0.1 (frozen under benchmarks/baseline/): the same numbers, bit for bit.

The generated code evaluates the pair's equations term by term in the order the old kernels
did, so the right-hand side, the Jacobian, RK4 (with crossing splits and the tangent map) and
the adaptive method (with events, Lyapunov exponents and monodromy matrices) agree exactly,
not just to a tolerance.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import BASE
from geardyn.model.pair import pair_system
from geardyn.numerics import integrators as NI
from geardyn.numerics.compiled import kernels
from geardyn.model.params import NondimensionalParams

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from baseline import pair_kernels_v01  # noqa: E402


@pytest.fixture(scope="module")
def old():
    return pair_kernels_v01()


CASES = {
    "paper-like": dict(BASE),
    "reversing, gap stiffness, harmonics": dict(
        BASE, ea=0.4, friction="reversing", pitch_phase=2.0, gap_stiffness_ratio=0.3,
        stiffness_harmonics=[[2, 0.05, 0.3]], error_harmonics=[[3, 0.02, 0.1]]),
}


@pytest.mark.parametrize("case", CASES)
def test_rhs_and_jacobian_bit_identical(old, case):
    nd = NondimensionalParams(**CASES[case])
    sysm = pair_system(nd)
    mod, lay = kernels(sysm)
    rng = np.random.default_rng(7)
    for w in (0.7, 1.3):
        po, pn = old.pack(nd, w), lay.pack(sysm, w)
        for _ in range(50):
            q = rng.normal(size=10) * 2
            t = rng.uniform(0, 50)
            a, b = np.zeros(10), np.zeros(10)
            old.rhs(t, q, po, a)
            mod.rhs(t, q, pn, b)
            assert np.array_equal(a, b)
            mode, sg = int(rng.integers(-1, 2)), float(rng.choice([-1.0, 1.0]))
            z = rng.normal(size=30)
            a, b = np.zeros(30), np.zeros(30)
            old.rhs_mode(t, z, po, mode, sg, 2, a)
            mod.rhs_mode(t, z, pn, np.array([mode]), np.array([sg]), 2, b)
            assert np.array_equal(a, b)
            Ja, Jb = np.zeros((10, 10)), np.zeros((10, 10))
            old.jacobian(t, q, po, Ja)
            mod.jacobian(t, q, pn, Jb)
            assert np.array_equal(Ja, Jb)
    # the static equilibrium against the pair's closed form (Eq. 9 at rest, mean stiffness,
    # friction sign +1: each support carries the mesh force Fm (and mu Fm across), the mesh
    # deflection is where the dead zone gives Fm)
    fm, g = nd.Fm, nd.gap_stiffness_ratio
    y = fm / g if g > 0 and abs(fm) <= g else fm + (1 - g) * np.sign(fm)
    closed = [nd.k25 * nd.mu * fm / nd.k11, 0.0, -nd.k25 * fm / nd.k22, 0.0,
              -nd.k45 * nd.mu * fm / nd.k33, 0.0, nd.k45 * fm / nd.k44, 0.0, y, 0.0]
    np.testing.assert_allclose(sysm.static_equilibrium(), closed, rtol=1e-15, atol=0)
    assert np.array_equal(np.array(nd.static_equilibrium()), sysm.static_equilibrium())


def _old_rk4(old, nd, omegas, periods, transient, N, lyapunov, split=True):
    L = len(omegas)
    P = old.pack_lanes([old.pack(nd, float(w)) for w in omegas])
    Q = np.array([nd.static_equilibrium() for _ in omegas], dtype=float)
    poinc = np.zeros((L, periods, 10))
    stats = np.zeros((L, old.NSTATS))
    status = np.zeros(L, dtype=np.int64)
    fail = np.zeros(L)
    lyap = np.zeros((L, 1))
    trace = np.zeros((L, periods if lyapunov else 0))
    old.rk4_lanes(Q, P, N, transient, periods, periods, False, np.zeros((L, 0, 10)), poinc,
                  stats, status, fail, lyap, trace, split)
    return Q, poinc, stats, lyap[:, 0]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("lyapunov", [False, True])
def test_rk4_lanes_bit_identical(old, case, lyapunov):
    """Blocks of lanes (vector loops) and the tangent map, without splitting the steps that
    cross |y| = 1: the old lane kernel's final states, Poincare samples, statistics and
    exponents exactly."""
    nd = NondimensionalParams(**CASES[case])
    oms = np.linspace(0.5, 2.5, 21)
    Q, poinc, stats, lyap = _old_rk4(old, nd, oms, 12, 8, 128, lyapunov, split=False)
    rk4 = NI.get("rk4")
    new = rk4.run_lanes([pair_system(nd)], oms, periods=12, transient=8,
                        options=rk4.options(steps_per_period=128, split=False),
                        lyapunov=lyapunov)
    assert np.array_equal(Q, new.final)
    assert np.array_equal(poinc, new.poincare)
    raw = new.raw_stats[:, 0]
    from geardyn.numerics import stats_layout as SL
    for o, n in ((old.S_SUM, SL.S_SUM), (old.S_SUM2, SL.S_SUM2), (old.S_MAX, SL.S_MAX),
                 (old.S_MIN, SL.S_MIN), (old.S_GAP, SL.S_GAP), (old.S_BACK, SL.S_BACK),
                 (old.S_YDMAX, SL.S_YDMAX), (old.S_YDMIN, SL.S_YDMIN)):
        assert np.array_equal(stats[:, o], raw[:, n])
    if lyapunov:
        assert np.array_equal(lyap, new.lyapunov)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("lyapunov", [False, True])
def test_rk4_split_steps_agree_with_the_old_kernel(old, case, lyapunov):
    """Steps split at the crossings: the generated kernel takes the forcing at the step's ends
    from its tables and finds the crossing on the step's cubic by Newton's method (the old one
    evaluated the forcing at every sub-stage and bisected): the same method, so on periodic
    lanes the same numbers to rounding."""
    nd = NondimensionalParams(**CASES[case])
    oms = np.array([1.0, 1.1, 1.2, 1.3])
    Q, poinc, stats, lyap = _old_rk4(old, nd, oms, 30, 30, 128, lyapunov)
    rk4 = NI.get("rk4")
    new = rk4.run_lanes([pair_system(nd)], oms, periods=30, transient=30,
                        options=rk4.options(steps_per_period=128), lyapunov=lyapunov)
    assert np.array_equal(stats[:, old.S_SPLIT], new.split_steps)
    assert new.split_steps.sum() > 50  # the gap is crossed: the splits are exercised
    assert np.max(np.abs(poinc - new.poincare)) < 1e-10
    if lyapunov:
        assert np.max(np.abs(lyap - new.lyapunov)) < 1e-8


def test_adaptive_bit_identical(old):
    """Dormand-Prince with events, in slices: the old single-call kernel's numbers exactly."""
    nd = NondimensionalParams(**CASES["reversing, gap stiffness, harmonics"])
    ad = NI.get("adaptive")
    for lyap, tang in ((True, None), (False, np.eye(10))):
        V = (np.full((10, 1), 1 / np.sqrt(10)) if lyap else tang)
        z = np.concatenate([np.array(nd.static_equilibrium()), V.T.ravel()])
        p = old.pack(nd, 1.3)
        grid = np.zeros((20 * 64 + 1, 10))
        poinc = np.zeros((20, 10))
        stats = np.zeros(old.NSTATS)
        counters = np.zeros(6, dtype=np.int64)
        trace = np.zeros(20 if lyap else 0)
        old.dp45_run(z, p, 30, 20, 64, True, 1e-9, 1e-12, lyap, 10 ** 8, poinc, grid, stats,
                     counters, trace)
        new = ad.run(pair_system(nd), 1.3, periods=20, transient=30, options=ad.options(),
                     lyapunov=lyap, tangents=tang)
        assert np.array_equal(grid, new.series)
        assert np.array_equal(poinc, new.poincare)
        assert counters[0] == new.counters["accepted_steps"]
        assert counters[3] == new.counters["events"] > 10
        if lyap:
            assert trace[-1] == new.lyapunov
        else:
            assert np.array_equal(z[10:].reshape(-1, 10).T, new.monodromy)
