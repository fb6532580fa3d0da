"""Planetary sets in the model layer (geardyn.model.planetary): the description and its checks,
the kinematics and mesh phases, Lin & Parker's (1999) mode structure, the speed terms of Cooley &
Parker (2012) and the static load sharing, each against a count, an analytic value or an
independent computation written here."""

from __future__ import annotations

import copy
import math
import warnings

import numpy as np
import pytest

from geardyn.errors import ConfigError
from geardyn.model.planetary import (
    linear_model,
    mesh_frequency_hz,
    mesh_phases,
    modes_at_speed,
    natural_modes,
    planetary_from_config,
    speeds,
    static_load_sharing,
)

#: the issue's [[planetary]] example (Lin & Parker's 1999 example stage, their Table 1 values)
ISSUE_EXAMPLE = {
    "name": "s1", "planets": 3, "planet_angles_deg": [0.0, 120.0, 240.0],
    "pin_errors": [[0.0, 20e-6], [0.0, 0.0], [0.0, 0.0]], "lateral": True,
    "sun": {"teeth": 26, "base_radius": 0.0355, "inertia": 4.9e-4, "mass": 0.4, "kx": 1e8,
            "ky": 1e8, "k_theta": 0.0},
    "ring": {"teeth": 94, "base_radius": 0.1282, "inertia": 0.0493, "mass": 2.35, "kx": 1e8,
             "ky": 1e8, "fixed": True},
    "carrier": {"radius": 0.090, "inertia": 0.051, "mass": 5.43, "kx": 1e8, "ky": 1e8},
    "planet": {"teeth": 34, "base_radius": 0.0464, "inertia": 1.3e-3, "mass": 0.66,
               "bearing_k": 1e8},
    "sun_mesh": {"km": 5e8, "c": 300.0, "b": 20e-6, "ea": 2e-6},
    "ring_mesh": {"km": 5e8, "c": 300.0, "b": 20e-6},
}

ALPHA = math.radians(20.0)


def generic(n=4, module=0.003, zs=40, zp=20, zr=80, **over):
    """A consistent standard-geometry set (base radii m z cos 20 / 2, r_c = m (z_s + z_p) / 2)
    that fits up to 6 planets; ``over``: "<table>.<key>" -> value (None deletes)."""
    rb = lambda z: module * z * math.cos(ALPHA) / 2  # noqa: E731
    t = {"name": "g", "planets": n,
         "sun": {"teeth": zs, "base_radius": rb(zs), "inertia": 2e-3, "mass": 1.2, "kx": 2e8,
                 "ky": 2e8},
         "ring": {"teeth": zr, "base_radius": rb(zr), "inertia": 0.09, "mass": 3.0, "kx": 5e8,
                  "ky": 5e8, "k_theta": 3e7},
         "carrier": {"radius": module * (zs + zp) / 2, "inertia": 0.06, "mass": 5.0, "kx": 3e8,
                     "ky": 3e8},
         "planet": {"teeth": zp, "base_radius": rb(zp), "inertia": 4e-4, "mass": 0.5,
                    "bearing_k": 1.5e8},
         "sun_mesh": {"km": 4e8, "c": 0.0, "b": 20e-6},
         "ring_mesh": {"km": 6e8, "c": 0.0, "b": 20e-6}}
    for path, v in over.items():
        if "." in path:
            table, key = path.split(".")
            if v is None:
                t[table].pop(key, None)
            else:
                t[table][key] = v
        else:
            t[path] = v
    return t


def build(table):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return planetary_from_config(table)


# ---- the issue's numbers -------------------------------------------------------------------
def test_issue_example_is_consistent_within_its_digits():
    """26/34/94 teeth with base radii 0.0355/0.0464/0.1282 m and r_c = 0.090 m: standard teeth
    (94 = 26 + 2 x 34), operating pressure angles 24.49 and 24.65 deg (both cosines in (0, 1)),
    the base pitches within 6.5e-4 of each other (warned about: four-digit radii), the assembly
    condition whole ((26 + 94) / 3 = 40), no overlap of 3 planets."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        s = planetary_from_config(copy.deepcopy(ISSUE_EXAMPLE))
    msgs = [str(x.message) for x in w]
    assert len(msgs) == 2 and all("base pitch" in m for m in msgs)
    assert s.cos_alpha_sun == pytest.approx((0.0355 + 0.0464) / 0.090, rel=1e-14)
    assert s.cos_alpha_ring == pytest.approx((0.1282 - 0.0464) / 0.090, rel=1e-14)
    assert math.degrees(s.alpha_sun) == pytest.approx(24.4946, abs=1e-4)
    assert math.degrees(s.alpha_ring) == pytest.approx(24.6477, abs=1e-4)
    pb = [2 * math.pi * r / z for r, z in ((0.0355, 26), (0.0464, 34), (0.1282, 94))]
    assert max(pb) / min(pb) - 1 == pytest.approx(1.14e-3, abs=1e-5)
    assert s.held == "ring" and s.equally_spaced
    # 5 planets of this geometry would overlap (centres 105.8 mm apart, tips need 108 mm)
    five = {k: v for k, v in copy.deepcopy(ISSUE_EXAMPLE).items() if k != "planet_angles_deg"}
    five.update(planets=5, pin_errors=[[0.0, 0.0]] * 5)
    with pytest.raises(ConfigError, match="planets 1 and 2 overlap"):
        build(five)


def test_issue_example_made_consistent():
    """Module 3 mm (r_c = m (26 + 34) / 2 = 90 mm) and cos a = 0.91: base radii m z cos a / 2 =
    35.49, 46.41, 128.31 mm give equal base pitches (no warning) and equal operating pressure
    angles (standard geometry); the issue's four-digit 128.2 mm ring is 8.5e-4 short."""
    t = copy.deepcopy(ISSUE_EXAMPLE)
    for table, z in (("sun", 26), ("planet", 34), ("ring", 94)):
        t[table]["base_radius"] = 0.003 * z * 0.91 / 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = planetary_from_config(t)
    assert s.alpha_sun == pytest.approx(s.alpha_ring, abs=1e-12)
    assert s.cos_alpha_sun == pytest.approx(0.91, rel=1e-14)
    assert 0.1282 / t["ring"]["base_radius"] - 1 == pytest.approx(-8.6e-4, abs=1e-5)


# ---- kinematics and phases -----------------------------------------------------------------
def test_speeds_follow_willis_for_each_held_member():
    s = build(generic(n=3))                 # ring held (k_theta)
    zs, zr, zp = 40, 80, 20
    w = speeds(s, "sun", 1200.0)
    assert w["ring"] == 0 and w["carrier"] == pytest.approx(1200.0 * zs / (zs + zr), rel=1e-14)
    assert w["planet_relative"] == pytest.approx(-(zs / zp) * (1200.0 - w["carrier"]),
                                                 rel=1e-14)
    # ring-planet rolling: z_p (w_p - w_c) = z_r (w_r - w_c)
    assert zp * w["planet_relative"] == pytest.approx(zr * (w["ring"] - w["carrier"]), rel=1e-13)
    assert mesh_frequency_hz(s, "sun", 1200.0) == pytest.approx(zr * w["carrier"] / 60, rel=1e-13)
    # carrier held (a star gear): ring = -sun z_s / z_r, mesh frequency z_s n_s / 60
    t = generic(n=3, **{"ring.k_theta": None, "carrier.fixed": True})
    w = speeds(build(t), "sun", 1200.0)
    assert w["carrier"] == 0 and w["ring"] == pytest.approx(-1200.0 * zs / zr, rel=1e-14)
    assert w["mesh_frequency"] == pytest.approx(zs * 1200.0, rel=1e-14)
    # sun held, ring in: carrier = ring z_r / (z_s + z_r)
    t = generic(n=3, **{"ring.k_theta": None, "sun.fixed": True})
    w = speeds(build(t), "ring", 600.0)
    assert w["carrier"] == pytest.approx(600.0 * zr / (zs + zr), rel=1e-14)
    with pytest.raises(ConfigError, match="held member"):
        speeds(build(t), "sun", 600.0)


def test_mesh_phases_parker_lin():
    """gamma_sn = z_s psi_n / 2 pi mod 1, gamma_rn = z_r psi_n / 2 pi mod 1, by hand for the
    issue's stage (26 x 120 / 360 = 8 2/3, 94 x 240 / 360 = 62 2/3) and for unequal angles."""
    s = build(copy.deepcopy(ISSUE_EXAMPLE))
    ph = mesh_phases(s)
    assert ph["sun"] == pytest.approx((0.0, 2 / 3, 1 / 3), abs=1e-12)
    assert ph["ring"] == pytest.approx((0.0, 1 / 3, 2 / 3), abs=1e-12)
    assert ph["sun_ring"] == 0.0
    t = generic(n=3, planet_angles_deg=[10.0, 127.0, 250.0], sun_ring_phase=0.25)
    ph = mesh_phases(build(t))
    assert ph["sun"][1] == pytest.approx((40 * 117 / 360) % 1, abs=1e-12)   # 0.0
    assert ph["sun"][2] == pytest.approx((40 * 240 / 360) % 1, abs=1e-12)   # 2/3
    assert ph["ring"][1] == pytest.approx((80 * 117 / 360) % 1, abs=1e-12)  # 0.0
    assert ph["ring_absolute"][2] == pytest.approx(((80 * 240 / 360) + 0.25) % 1, abs=1e-12)


# ---- Lin & Parker's structure -------------------------------------------------------------
def _pairs_equal(freqs):
    f = np.sort(freqs)
    return len(f) % 2 == 0 and np.allclose(f[0::2], f[1::2], rtol=1e-9, atol=0)


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_lin_parker_mode_structure(n):
    """Equally spaced, isotropic supports, every member with 3 coordinates (the ring held
    elastically): 6 rotational modes (one the rigid rotation at 0 Hz), 6 translational pairs,
    3 groups of N - 3 planet modes: 6 + 12 + 3 (N - 3) = 3 N + 9. The ring fixed rigidly: 5
    rotational; its centre fixed too: 5 translational pairs."""
    m = natural_modes(build(generic(n=n)))
    assert len(m.frequency_hz) == 3 * n + 9
    assert (m.count("rotational"), m.count("translational"), m.count("planet"),
            m.count("mixed")) == (6, 12, 3 * (n - 3), 0)
    assert m.frequency_hz[0] == 0.0 and m.kinds[0] == "rotational"
    f = m.frequency_hz
    kinds = np.array(m.kinds)
    assert _pairs_equal(f[kinds == "translational"])
    planet = np.sort(f[kinds == "planet"])
    if n > 3:
        groups = planet.reshape(3, n - 3)
        assert np.allclose(groups, groups[:, :1], rtol=1e-9, atol=0)
        assert len(set(np.round(groups[:, 0], 3))) == 3
    # rotational frequencies distinct
    rot = np.sort(f[kinds == "rotational"])
    assert np.all(np.diff(rot) > 1.0)

    m = natural_modes(build(generic(n=n, **{"ring.k_theta": None, "ring.fixed": True})))
    assert (m.count("rotational"), m.count("translational"), m.count("planet")) == \
        (5, 12, 3 * (n - 3))
    t = generic(n=n, **{"ring.k_theta": None, "ring.fixed": True, "ring.mass": None,
                        "ring.kx": None, "ring.ky": None})
    m = natural_modes(build(t))
    assert len(m.frequency_hz) == 3 * n + 6
    assert (m.count("rotational"), m.count("translational"), m.count("planet")) == \
        (5, 10, 3 * (n - 3))


def test_planet_modes_independent_of_every_central_member_parameter():
    base = natural_modes(build(generic(n=5)))
    ref = np.sort(base.frequency_hz[np.array(base.kinds) == "planet"])
    assert len(ref) == 6
    changes = [{"sun.mass": 3.7}, {"sun.kx": 9e7, "sun.ky": 9e7}, {"sun.inertia": 7e-3},
               {"ring.mass": 11.0}, {"ring.k_theta": 4e9}, {"ring.kx": 1e7, "ring.ky": 1e7},
               {"carrier.inertia": 0.3}, {"carrier.mass": 1.0}, {"carrier.kx": 2e9,
                                                                  "carrier.ky": 2e9}]
    for ch in changes:
        m = natural_modes(build(generic(n=5, **ch)))
        f = np.sort(m.frequency_hz[np.array(m.kinds) == "planet"])
        np.testing.assert_allclose(f, ref, rtol=1e-9, atol=0, err_msg=str(ch))
    # ... and they do depend on the planet's own parameters (the test can tell)
    m = natural_modes(build(generic(n=5, **{"planet.bearing_k": 3e8})))
    f = np.sort(m.frequency_hz[np.array(m.kinds) == "planet"])
    assert not np.allclose(f, ref, rtol=1e-3)


def test_translational_pairs_split_with_carrier_speed():
    """At Omega = 0 each translational pair is degenerate; the gyroscopic terms split it, the
    more the faster the carrier; the planet modes stay N - 3 fold (central members still)."""
    s = build(generic(n=4))
    m0 = modes_at_speed(s, 0.0)
    np.testing.assert_allclose(m0.frequency_hz, natural_modes(s).frequency_hz, rtol=1e-8,
                               atol=1e-6)

    def splits(omega):
        m = modes_at_speed(s, omega)
        f = m.frequency_hz[np.array(m.kinds) == "translational"]
        assert len(f) == 12
        f = np.sort(f)
        return f[1::2] - f[0::2]

    s0, s1, s2 = splits(0.0), splits(50.0), splits(150.0)
    assert np.all(np.abs(s0) < 1e-6)
    assert np.all(s1 > 1e-3)
    assert np.all(s2 > s1)
    # to first order the split is linear in the speed
    np.testing.assert_allclose(s2 / s1, 3.0, rtol=0.1)


def test_rigid_rotation_stays_zero_with_the_bearing_preload():
    """The centripetal term softens the planets' tangential motion; the centrifugal preload of
    the bearings gives it back to the carrier rotation, so the rigid rotation stays (nearly) a
    zero mode at speed (O(m_p Omega^2 / k_p)); without the preload it diverges."""
    s = build(generic(n=3))
    omega = 200.0
    with_pre = modes_at_speed(s, omega).frequency_hz[0]
    without = modes_at_speed(s, omega, preload=False).frequency_hz[0]
    assert without < -1.0                    # a divergence [Hz, growth rate]
    assert abs(with_pre) < 0.02 * abs(without)


def test_anisotropic_support_refused_at_speed():
    s = build(generic(n=3, **{"sun.ky": 1e8}))
    natural_modes(s)
    with pytest.raises(ConfigError, match="anisotropic"):
        modes_at_speed(s, 10.0)


# ---- reductions ------------------------------------------------------------------------------
def _pair_frequency(s):
    ms = s.sun.inertia / s.sun.radius ** 2
    mp = s.planet.inertia / s.planet.base_radius ** 2
    return math.sqrt(s.sun_mesh.km * (1 / ms + 1 / mp)) / (2 * math.pi)


def test_one_planet_with_a_fixed_carrier_is_a_spur_pair():
    """N = 1, carrier fixed, no ring mesh: sun and planet are a pair on a fixed centre distance,
    torsional frequency sqrt(k (1/m_s + 1/m_p)) / 2 pi with m = I / r_b^2 (exact in the torsional
    model; with stiff bearings and supports in the lateral one)."""
    over = {"ring.k_theta": None, "carrier.fixed": True, "ring_mesh.km": 0.0}
    s = build(generic(n=1, lateral=False, **over))
    f = natural_modes(s).frequency_hz
    f_pair = _pair_frequency(s)
    assert np.sum(f > 0) == 1
    assert f.max() == pytest.approx(f_pair, rel=1e-12)
    stiff = {**over, "sun.kx": 1e15, "sun.ky": 1e15, "planet.bearing_k": 1e15,
             "carrier.mass": None, "carrier.kx": None, "carrier.ky": None,
             "ring.mass": None, "ring.kx": None, "ring.ky": None}
    m = natural_modes(build(generic(n=1, **stiff)))
    f = m.frequency_hz
    closest = f[np.argmin(np.abs(f - f_pair))]
    assert closest == pytest.approx(f_pair, rel=1e-5)
    assert np.sort(f[f > 0])[1] > 50 * f_pair     # the others far above


def test_stiff_bearings_and_supports_give_the_torsional_model():
    stiff = {"sun.kx": 1e15, "sun.ky": 1e15, "ring.kx": 1e15, "ring.ky": 1e15,
             "carrier.kx": 1e15, "carrier.ky": 1e15, "planet.bearing_k": 1e15}
    lat = natural_modes(build(generic(n=4, **stiff))).frequency_hz
    tor = natural_modes(build(generic(n=4, lateral=False))).frequency_hz
    assert len(tor) == 3 + 4        # sun, ring, carrier rotations and 4 planets
    for f in tor:
        assert np.min(np.abs(lat - f)) <= 1e-5 * max(f, 1.0)


# ---- static load sharing -----------------------------------------------------------------------
@pytest.mark.parametrize("n", [3, 4, 5])
def test_equal_load_sharing_without_errors(n):
    s = build(generic(n=n))
    r = static_load_sharing(s, 800.0)
    np.testing.assert_allclose(r.sun_mesh_forces, 800.0 / (n * s.sun.radius), rtol=1e-10)
    np.testing.assert_allclose(r.ring_mesh_forces, r.sun_mesh_forces, rtol=1e-10)
    assert r.load_sharing_factor == pytest.approx(1.0, abs=1e-10)


def _hand_torsional(s, T, errors):
    """N springs in parallel: planet n's path sun -> ring is k_s and k_r in series, pre-deflected
    by eps_n = e_t (cos a_s + cos a_r) - e_r (sin a_r - sin a_s) (its pin moved by e_r, e_t);
    sum_n k_eq (u_s - eps_n) r_bs = T."""
    ks, kr = s.sun_mesh.km, s.ring_mesh.km
    keq = ks * kr / (ks + kr)
    a_s, a_r = s.alpha_sun, s.alpha_ring
    eps = np.array([et * (math.cos(a_s) + math.cos(a_r)) - er * (math.sin(a_r) - math.sin(a_s))
                    for er, et in errors])
    n = len(errors)
    us = (T / s.sun.radius + keq * eps.sum()) / (n * keq)
    return keq * (us - eps)


def test_pin_errors_against_the_torsional_hand_calculation():
    errors = [[5e-6, 20e-6], [0.0, -8e-6], [-3e-6, 0.0], [0.0, 0.0]]
    t = generic(n=4, lateral=False, pin_errors=errors,
                **{"ring.k_theta": None, "ring.fixed": True})
    s = build(t)
    r = static_load_sharing(s, 600.0)
    F = _hand_torsional(s, 600.0, errors)
    np.testing.assert_allclose(r.sun_mesh_forces, F, rtol=1e-10)
    np.testing.assert_allclose(r.ring_mesh_forces, F, rtol=1e-10)
    assert r.load_sharing_factor == pytest.approx(4 * F.max() / F.sum(), rel=1e-12)
    assert r.load_sharing_factor > 1.2
    # the lateral model with fixed centres and stiff bearings tends to it
    t = generic(n=4, pin_errors=errors,
                **{"ring.k_theta": None, "ring.fixed": True, "planet.bearing_k": 1e14,
                   **{f"{h}.{k}": None for h in ("sun", "ring", "carrier")
                      for k in ("mass", "kx", "ky")}})
    r = static_load_sharing(build(t), 600.0)
    np.testing.assert_allclose(r.sun_mesh_forces, F, rtol=1e-4)


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _independent_stiffness(s):
    """K and the pin-error forces written from rigid-body kinematics: each mesh's deflection is
    the relative displacement of the two tangent points along the line of action, a point P of
    body (X, theta) moving by X + theta rot90(P - C); the lines of action built as the common
    tangents of the base circles (checked to be tangent). Coordinates as the module's."""
    lin = linear_model(s)
    names = list(lin.names)
    n = len(names)

    def index(name):
        return names.index(f"{s.name}.{name}")

    def rot90(v):
        return np.array([-v[1], v[0]])

    def body_point_jac(member, P, C, radius):
        """d(displacement of point P of the member)/dq, a 2 x n array."""
        J = np.zeros((2, n))
        if member.startswith("planet"):
            psi = s.psi[int(member[6:]) - 1]
            er, et = np.array([math.cos(psi), math.sin(psi)]), np.array([-math.sin(psi),
                                                                          math.cos(psi)])
            J[:, index(f"{member}.x")] += er
            J[:, index(f"{member}.y")] += et
        elif f"{s.name}.{member}.x" in names:
            J[0, index(f"{member}.x")] += 1
            J[1, index(f"{member}.y")] += 1
        if f"{s.name}.{member}.u" in names:
            J[:, index(f"{member}.u")] += rot90(P - C) / radius   # theta = u / r
        return J

    K = np.zeros((n, n))
    f = np.zeros(n)
    rc = s.carrier.radius
    rs, rr, rp = s.sun.radius, s.ring.radius, s.planet.base_radius
    for i, psi in enumerate(s.psi):
        pl = f"planet{i + 1}"
        Cp = rc * np.array([math.cos(psi), math.sin(psi)])
        # sun-planet: u on the sun's base circle, the line r_bs u + t rot90(u) touching the planet
        # circle from the far side (crossed tangent)
        phi = psi - math.acos((rs + rp) / rc)
        u = np.array([math.cos(phi), math.sin(phi)])
        d = rot90(u)
        Ts, Tp = rs * u, Cp - rp * u
        assert abs(cross(d, Tp - Ts)) < 1e-12 and abs(cross(d, Cp - Ts)) == \
            pytest.approx(rp, rel=1e-12)
        b = d @ (body_point_jac("sun", Ts, np.zeros(2), rs) - body_point_jac(pl, Tp, Cp, rp))
        K += s.sun_mesh.km * np.outer(b, b)
        # ring-planet: the internal tangent on the same side
        phi = psi + math.acos((rr - rp) / rc)
        u = np.array([math.cos(phi), math.sin(phi)])
        d = rot90(u)
        Tr, Tp = rr * u, Cp + rp * u
        assert abs(cross(d, Tp - Tr)) < 1e-12
        b = d @ (body_point_jac("ring", Tr, np.zeros(2), rr) - body_point_jac(pl, Tp, Cp, rp))
        K += s.ring_mesh.km * np.outer(b, b)
        # bearing: the pin (a point of the carrier at Cp) against the planet centre, plus the error
        Jb = body_point_jac("carrier", Cp, np.zeros(2), rc) - body_point_jac(pl, Cp, Cp, rp)
        er, et = s.pin_errors[i]
        e = er * np.array([math.cos(psi), math.sin(psi)]) + et * np.array([-math.sin(psi),
                                                                            math.cos(psi)])
        K += s.planet.bearing_k * Jb.T @ Jb
        f -= s.planet.bearing_k * Jb.T @ e
    for h in ("sun", "ring", "carrier"):
        m = s.member(h)
        if m.translates:
            K[index(f"{h}.x"), index(f"{h}.x")] += m.kx
            K[index(f"{h}.y"), index(f"{h}.y")] += m.ky
        if m.k_theta > 0:
            K[index(f"{h}.u"), index(f"{h}.u")] += m.k_theta / m.radius ** 2
    return names, K, f


def test_pin_error_lateral_against_an_independent_stiffness():
    errors = [[4e-6, 15e-6], [0.0, 0.0], [-2e-6, 5e-6]]
    s = build(generic(n=3, pin_errors=errors))
    names, K, f = _independent_stiffness(s)
    lin = linear_model(s)
    np.testing.assert_allclose(lin.K, K, rtol=1e-10, atol=1e-6 * np.abs(K).max())
    T = 450.0
    f[names.index("g.sun.u")] += T / s.sun.radius
    keep = [i for i, nm in enumerate(names) if nm != "g.carrier.u"]
    q = np.zeros(len(names))
    q[keep] = np.linalg.lstsq(K[np.ix_(keep, keep)], f[keep], rcond=None)[0]
    r = static_load_sharing(s, T)
    np.testing.assert_allclose(r.q, q, rtol=1e-8, atol=1e-14)
    # the sun's torque balance: sum F_n r_bs = T
    assert r.sun_mesh_forces.sum() * s.sun.radius == pytest.approx(T, rel=1e-10)
    assert r.load_sharing_factor > 1.0


def test_floating_sun_improves_load_sharing():
    """A tangential pin error of 20 um on planet 1 (it unloads that planet): the softer the
    sun's support, the nearer the load sharing factor to 1 (1.055 stiff, 1.002 at 1e6 N/m)."""
    errors = [[0.0, 20e-6], [0.0, 0.0], [0.0, 0.0]]
    lsf = {}
    for k in (1e11, 1e8, 1e6):
        s = build(generic(n=3, pin_errors=errors, **{"sun.kx": k, "sun.ky": k}))
        lsf[k] = static_load_sharing(s, 800.0).load_sharing_factor
    assert lsf[1e11] > lsf[1e8] > lsf[1e6] >= 1.0
    assert lsf[1e11] > 1.05 and lsf[1e6] < 1.005


def test_issue_example_load_sharing():
    s = build(copy.deepcopy(ISSUE_EXAMPLE))
    r = static_load_sharing(s, 500.0)
    assert r.sun_mesh_forces.sum() * 0.0355 == pytest.approx(500.0, rel=1e-10)
    assert 1.0 < r.load_sharing_factor < 1.5 and not r.notes


# ---- bad input ---------------------------------------------------------------------------------
@pytest.mark.parametrize("over, match", [
    ({"sun.tooth": 40}, r"unknown key 'tooth'.*did you mean 'teeth'"),
    ({"plnets": 3}, r"unknown key 'plnets'.*did you mean 'planets'"),
    ({"sun_mesh.line_of_action_deg": 90.0}, r"unknown key 'line_of_action_deg'"),
    ({"ring.teeth": 78, "ring.base_radius": 0.003 * 78 * math.cos(ALPHA) / 2},
     r"'ring.teeth' = 78 is fewer than sun \+ 2 planets = 40 \+ 2 x 20 = 80"),
    ({"carrier.radius": 0.05}, r"sun-planet meshes cannot exist.*1\.\d+"),
    ({"sun.base_radius": 0.07}, r"base pitch of the sun.*cannot mesh"),
    ({"ring.k_theta": None}, r"exactly one of sun, ring, carrier must be held.*none"),
    ({"sun.fixed": True}, r"must be held.*sun, ring"),
    ({"planet_angles_deg": [0.0, 120.0]}, r"'planet_angles_deg' has 2 angles for planets = 4"),
    ({"pin_errors": [[0.0, 0.0]]}, r"'pin_errors' has 1 entries for planets = 4"),
    ({"planet_angles_deg": [0.0, 40.0, 180.0, 270.0]}, r"planets 1 and 2 overlap"),
    ({"planet.tip_radius": 0.065}, r"planets 1 and 2 overlap.*tip radius 65 mm"),
    ({"sun.mass": -1.0}, r"'sun.mass' must be > 0, got -1.0"),
    ({"planet.bearing_k": -5.0}, r"'planet.bearing_k' must be >= 0, got -5.0"),
    ({"ring_mesh.km": -1e8}, r"'ring_mesh.km' must be >= 0, got -100000000.0"),
    ({"carrier.inertia": 0.0}, r"'carrier.inertia' must be > 0, got 0.0"),
    ({"sun.kx": None}, r"needs 'mass', 'kx' and 'ky' \(missing 'sun.kx'\)"),
    ({"planet.mass": None}, r"missing key 'planet.mass'"),
    ({"sun.teeth": 40.5}, r"'teeth' must be a whole number, got 40.5"),
])
def test_bad_input_is_one_clear_error(over, match):
    with pytest.raises(ConfigError, match=match):
        build(generic(n=4, **over))


def test_assembly_condition_warns():
    # 40 + 80 = 120 is not divisible by 7 (and 7 planets of 20 teeth fit on r_c = 90 mm)
    with pytest.warns(UserWarning, match=r"\(40 \+ 80\) / 7 = 17.1429 is not whole"):
        planetary_from_config(generic(n=7))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        planetary_from_config(generic(n=6))
