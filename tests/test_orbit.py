"""Shooting: periodic orbits, the variational monodromy, Floquet multipliers, ``geardyn orbit``.

Pinned to things outside the shooting code: central finite differences of the period map (the
monodromy, and with it the claim that no saltation matrix is needed at the gap crossings), the
analytic steady state and the matrix exponential of the linear system in contact, and long
simulations (a stable orbit is where the transient ends)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg
from conftest import BASE

import geardyn
from geardyn.cli import main
from geardyn.continuation import PeriodMap, find_orbit
from geardyn.continuation.floquet import floquet_multipliers, spectral_radius
from geardyn.errors import ConfigError, GeardynError
from geardyn.numerics import integrators
from geardyn.numerics.integrators import raise_for_status
from geardyn.numerics.linear import harmonic_response, system_matrix

#: BASE with a large error: at w_bar = 1.2 a stable period-1 orbit that leaves the drive flank
#: for about 29 % of each mesh period (two gap crossings per period)
IMPACT = dict(BASE, ea=0.8)
#: the linear regime: constant stiffness, a heavy mean load and a small error, so the teeth stay
#: in contact (y > 2.8 b at every w_bar in 0.3..3)
LINEAR = dict(BASE, ka=0.0, Fm=2.0, ea=0.02, eb=0.0)
#: the SDOF-like gear oscillator (k25 = k45 = 0: lateral motion decoupled and damped),
#: y'' + 2 xi55 y' + f(y) = Fm + ea w^2 cos(w t)
SDOF = {"k11": 4.0, "k22": 4.0, "k33": 4.0, "k44": 4.0, "xi11": 0.1, "xi22": 0.1,
        "xi33": 0.1, "xi44": 0.1, "xi55": 0.03, "k25": 0.0, "k45": 0.0, "mu": 0.0, "ka": 0.0,
        "phi": 0.0, "Fm": 0.1, "ea": 0.1, "eb": 0.0, "phia": 0.0, "phib": 0.0}


def _model(table, **changes):
    return geardyn.load({"nondimensional": dict(table, **changes)})


@pytest.mark.parametrize("friction", ["constant", "reversing"])
def test_monodromy_matches_finite_differences_across_gap_crossings(friction):
    """The variational monodromy (no saltation correction) equals central differences of P.

    The orbit crosses |y| = 1 twice per period; with reversing friction the right-hand side also
    jumps in time at the pitch point. Neither needs a jump correction: the vector field is
    continuous across |y| = 1, and the friction switch times do not depend on the state."""
    m = _model(IMPACT, friction=friction, mu=0.2, pitch_phase=2.0)
    orbit = find_orbit(m, omega=1.2)
    assert orbit.stats["contact_loss_fraction"] > 0.1
    pm = PeriodMap(m.nondim, 1.2, 1)
    ev = pm(orbit.state)
    assert ev.counters["events"] >= 2
    M_fd = pm.finite_difference_monodromy(orbit.state, h=1e-6)
    err = np.max(np.abs(M_fd - ev.monodromy)) / np.max(np.abs(ev.monodromy))
    assert err < 1e-7
    # and off the orbit, at an arbitrary state that crosses the gap too
    q = orbit.state + 0.05 * np.linspace(-1, 1, 10)
    ev = pm(q)
    assert ev.counters["events"] >= 1
    M_fd = pm.finite_difference_monodromy(q, h=1e-6)
    assert np.max(np.abs(M_fd - ev.monodromy)) / np.max(np.abs(ev.monodromy)) < 1e-7


@pytest.mark.parametrize("omega", [0.35, 0.72, 1.3, 2.6])
def test_linear_orbit_is_the_analytic_steady_state(omega):
    """In contact at constant stiffness: the orbit is the harmonic response, and the Floquet
    multipliers are the eigenvalues of exp(A T)."""
    m = _model(LINEAR)
    orbit = find_orbit(m, omega=omega, guess="equilibrium")
    exact = harmonic_response(m.nondim, omega, np.array([0.0]))[0]
    assert np.max(np.abs(orbit.state - exact)) < 1e-8
    assert orbit.stats["contact_loss_fraction"] == 0.0
    A = system_matrix(m.nondim, omega, 1)
    mu_exact = np.linalg.eigvals(scipy.linalg.expm(A * 2 * math.pi / omega))
    got = np.sort_complex(orbit.multipliers)
    # the tangent vectors ride on the steps chosen for the state (not error-controlled): 1e-6
    assert np.max(np.abs(got - np.sort_complex(mu_exact))) < 1e-6
    assert orbit.stable


def _by_modulus(lam):
    """Largest modulus first, a conjugate pair with its positive imaginary part first."""
    return np.array(sorted(np.asarray(lam, complex), key=lambda z: (-abs(z), -z.imag)))


def test_multipliers_are_ordered_largest_modulus_first_conjugates_by_imaginary_part():
    """A real matrix with known eigenvalues (2x2 rotation-scaling blocks for the complex pairs,
    moved off the diagonal by a change of basis)."""
    lam = [0.05, -0.7, 0.2 + 0.3j, 1.5, 0.6 - 0.8j, -0.9]
    want = [1.5, 0.6 + 0.8j, 0.6 - 0.8j, -0.9, -0.7, 0.2 + 0.3j, 0.2 - 0.3j, 0.05]
    blocks = [np.array([[z.real, z.imag], [-z.imag, z.real]]) if isinstance(z, complex)
              else np.array([[z]]) for z in lam]
    D = scipy.linalg.block_diag(*blocks)
    V = np.eye(8) + 0.3 * np.random.default_rng(5).normal(size=(8, 8))
    got = floquet_multipliers(V @ D @ np.linalg.inv(V))
    assert np.max(np.abs(got - np.array(want))) < 1e-10, got
    assert spectral_radius(got) == pytest.approx(abs(got[0]), rel=1e-14)


def test_orbit_reports_the_largest_multiplier_first(tmp_path, capsys):
    """The linear regime at w_bar = 1.3: the multipliers are exp(lambda T) of the eigenvalues of
    A; the orbit lists them largest modulus first, and ``geardyn orbit`` prints the largest as
    its leading multiplier (orbit.json lists them in the same order)."""
    w = 1.3
    m = _model(LINEAR)
    A = system_matrix(m.nondim, w, 1)
    want = _by_modulus(np.linalg.eigvals(scipy.linalg.expm(A * 2 * math.pi / w)))
    assert np.min(np.abs(np.diff(np.unique(np.round(np.abs(want), 9))))) > 1e-4  # apart
    orbit = find_orbit(m, omega=w, guess="equilibrium")
    assert np.max(np.abs(orbit.multipliers - want)) < 1e-6, (orbit.multipliers, want)
    assert abs(orbit.multipliers[0]) == pytest.approx(orbit.spectral_radius, rel=1e-14)
    m_path = tmp_path / "linear.toml"
    m_path.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in LINEAR.items()))
    rc = main(["orbit", str(m_path), "--omega", str(w), "--out", str(tmp_path / "o"),
               "--no-plot"])
    assert rc == 0
    out = capsys.readouterr().out
    lead = complex(out.split("leading multiplier ")[1].split(")")[0].replace("i", "j"))
    assert abs(lead - want[0]) < 1e-5, (out, want[0])
    d = json.loads((tmp_path / "o" / "orbit.json").read_text())
    got = np.array([z["re"] + 1j * z["im"] for z in d["multipliers"]])
    assert np.max(np.abs(got - want)) < 1e-6


def test_stable_orbit_attracts_and_unstable_orbit_repels_a_simulation():
    m = _model(IMPACT)
    orbit = find_orbit(m, omega=1.2)
    assert orbit.stable and orbit.minimal_period == 1
    kick = 1e-3 * np.linspace(1, -1, 10)
    ad = integrators.get("adaptive")
    r = raise_for_status(ad.run(m.system, 1.2, periods=1, transient=600, store=False,
                                options=ad.options(rtol=1e-11, atol=1e-13),
                                initial=orbit.state + kick))
    assert np.max(np.abs(r.final_state - orbit.state)) < 1e-7
    # an unstable orbit: the period-1 orbit of the SDOF oscillator inside its period-2 window
    s = _model(SDOF)
    p1 = find_orbit(s, omega=1.92, guess=find_orbit(s, omega=1.92, period=2).state)
    assert not p1.stable
    r = raise_for_status(ad.run(s.system, 1.92, periods=1, transient=200, store=False,
                                options=ad.options(),
                                initial=p1.state + 1e-6 * np.linspace(1, -1, 10)))
    assert np.max(np.abs(r.final_state - p1.state)) > 1e-3
    # the statistics are those of the orbit
    _, q = orbit.series(256)
    assert orbit.stats["y_max"] == pytest.approx(q[:, 8].max(), abs=5e-3)
    assert orbit.stats["y_min"] == pytest.approx(q[:, 8].min(), abs=5e-3)


def test_period_two_orbit_and_the_unstable_period_one_orbit_beside_it():
    """SDOF oscillator at w_bar = 1.92: below the period doubling at 1.9688 the period-1 orbit
    has a multiplier below -1 and a stable period-2 orbit takes over."""
    m = _model(SDOF)
    p2 = find_orbit(m, omega=1.92, period=2)
    assert p2.minimal_period == 2 and p2.stable
    assert np.max(np.abs(p2.poincare[0] - p2.state)) > 1e-2   # the two points differ
    p1 = find_orbit(m, omega=1.92, period=1, guess=p2.state)
    assert p1.minimal_period == 1 and not p1.stable
    crit = p1.multipliers[np.argmax(np.abs(p1.multipliers))]
    assert abs(crit.imag) < 1e-9 and crit.real < -1
    # the period-2 orbit's multipliers are those of the period-2 map
    assert np.all(np.abs(p2.multipliers) < 1)


def test_find_orbit_reports_bad_input_and_failure():
    m = _model(SDOF)
    with pytest.raises(ConfigError, match="period"):
        find_orbit(m, omega=1.0, period=0)
    with pytest.raises(ConfigError, match="unknown guess 'lin'"):
        find_orbit(m, omega=1.0, guess="lin")
    with pytest.raises(ConfigError, match="10 values"):
        find_orbit(m, omega=1.0, guess=[1.0, 2.0])
    with pytest.raises(ConfigError, match="a speed"):
        find_orbit(m, speed=3000)
    with pytest.raises(GeardynError, match="did not converge at w_bar = 1.6"):
        find_orbit(m, omega=1.6, guess="equilibrium", max_iter=1)


def test_orbit_command_writes_json_and_figure(tmp_path, capsys):
    m_path = tmp_path / "sdof.toml"
    m_path.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in SDOF.items()))
    out = tmp_path / "o"
    rc = main(["orbit", str(m_path), "--omega", "1.92", "--period", "2", "--out", str(out)])
    assert rc == 0
    d = json.loads((out / "orbit.json").read_text())
    assert d["period"] == 2 and d["minimal_period"] == 2 and d["stable"] is True
    assert len(d["multipliers"]) == 10 and d["spectral_radius"] < 1
    assert d["residual"] <= 1e-9 and (out / "orbit.png").stat().st_size > 1000
    assert "period-2 orbit (stable" in capsys.readouterr().out
    # bad input: one line, exit 2, nothing written
    bad = tmp_path / "bad"
    with pytest.raises(SystemExit) as exc:
        main(["orbit", str(m_path), "--omega", "1.0", "--guess", "lin", "--out", str(bad)])
    rc = exc.value.code
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "lin" in err and not bad.exists()
    rc = main(["orbit", "paper", "--speed", "3000", "--period", "1", "--out", str(tmp_path / "p"),
               "--no-plot"])
    assert rc == 0
    d = json.loads((tmp_path / "p" / "orbit.json").read_text())
    assert d["speed_rpm"] == 3000
