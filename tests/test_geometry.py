"""Gear geometry -> model parameters (geardyn.model.geometry), each check pinned outside the code.

Sources
-------
[ISO]   ISO 6336-1:2006/2019, method B: q', c'_th, C_M = 0.8, C_B, c' and c_gamma_alpha.
[TR30]  ISO/TR 6336-30:2017, calculation example 1 (m_n = 8 mm, z = 17/103, x = 0.145/0,
        beta = 15.8 deg, b = 100 mm, basic rack D with h_fP = 1.4 m_n, a_w = 500 mm,
        T1 = 9 kN m): reference values z_n = 18.905/114.543, c'_th = 17.85584,
        c' = 12.37047, c_gamma_alpha = 17.46485, c_gamma_beta = 14.84512 N/(mm um), as
        tabulated with the example in github.com/gfsReboucas/Drivetrain (ISO_6336.m,
        example_01).
[KS5MW] KISSsoft 03/2017 report of the first (planetary) stage of the NREL 5 MW reference
        gearbox, ISO 6336:2006 method B, in github.com/gfsReboucas/Drivetrain
        (@NREL_5MW/stage_01.rtf): sun/planet z = 19/17, x = 0.6170/0.8021, m_n = 45 mm, spur,
        rack 1.25/0.38/1.0, F_t/b = 1587.48 N/mm, eps_alpha = 1.115, C_R = 0.862,
        C_M = 0.800, C_BS = 0.975, E/E_st = 1.000 -> c' = 12.362, c_gamma_alpha = 13.426
        N/(mm um) (the planet, the smaller gear, is the pinion of the q' fit).
[KHK]   KHK Gear Technical Reference, profile-shifted spur gears, worked example: m = 3,
        alpha = 20 deg, z = 12/24, x = 0.6/0.36 -> inv(alpha_w) = 0.034316,
        alpha_w = 26.0886 deg, a = 56.4999 mm.
[YL87]  Yang & Lin (1987), Hertzian contact stiffness k_h = pi E L / (4 (1 - nu^2)).
[ROSS]  ROSS rotordynamics (petrobras/ross), ross/gear_element.py, Mesh docstring example:
        two 62-tooth gears, m = 2 mm, alpha = 0.349066 rad, b = 20 mm, bore 35 mm, steel
        (E = 211 GPa, G = 81.2 GPa) -> maximum mesh stiffness 4.29787e8 N/m by the
        potential-energy method (Ma et al. 2014 tooth with a trochoid fillet, Sainsot
        foundation): an independent implementation of the same method.
[ISO-C] ISO 6336-1 method C / DIN 3990: c' ~ 14 and c_gamma ~ 20 N/(mm um) for solid steel
        spur gears with the standard basic rack; docs/paper.md takes the same 20 N/(mm um).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import integrate

from geardyn.errors import ConfigError
from geardyn.model.geometry import (
    GearGeometry,
    GearPair,
    Material,
    inverse_involute,
    involute,
    iso6336_stiffness,
    model_tables_from_geometry,
    pair_from_table,
    transverse_contact_ratio,
)
from geardyn.model.config import model_with_param
from geardyn.model.params import PhysicalParams

PAPER = {"z1": 21, "z2": 67, "module": 2.5e-3, "face_width": 20e-3, "normal_load_per_width": 190e3,
             "k1x": 5e8, "k1y": 5e8, "k2x": 5e8, "k2y": 5e8, "b": 20e-6}


def tables(**changes):
    t = dict(PAPER)
    t.update(changes)
    for k in [k for k, v in t.items() if v is None]:
        del t[k]
    return model_tables_from_geometry(t)


# ---- involute geometry (hand-derivable) ----------------------------------------------------

def test_base_radii_centre_distance_and_contact_ratio_by_hand():
    pair = pair_from_table(dict(PAPER))
    a = math.radians(20)
    rb1, rb2 = 26.25e-3 * math.cos(a), 83.75e-3 * math.cos(a)
    assert pair.gear1.base_radius == pytest.approx(rb1, rel=1e-14)
    assert pair.gear2.base_radius == pytest.approx(rb2, rel=1e-14)
    assert pair.centre_distance == pytest.approx(0.110, rel=1e-12)   # m (z1 + z2)/2
    # eps = [sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a sin(alpha)] / (pi m cos(alpha))
    ra1, ra2 = 28.75e-3, 86.25e-3
    eps = ((math.sqrt(ra1 ** 2 - rb1 ** 2) + math.sqrt(ra2 ** 2 - rb2 ** 2)
            - 0.110 * math.sin(a)) / (math.pi * 2.5e-3 * math.cos(a)))
    assert pair.contact_ratio == pytest.approx(eps, rel=1e-12)
    assert pair.contact_ratio == pytest.approx(1.6852, abs=1e-4)


def test_profile_shifted_centre_distance_matches_khk_example():
    """[KHK]: z = 12/24, m = 3 mm, x = 0.6/0.36."""
    g = {"module": 3e-3, "pressure_angle": math.radians(20), "face_width": 0.03}
    pair = GearPair(GearGeometry(z=12, x=0.6, bore_diameter=0.01, **g),
                    GearGeometry(z=24, x=0.36, bore_diameter=0.02, **g))
    assert float(involute(pair.working_pressure_angle)) == pytest.approx(0.034316, abs=5e-7)
    assert math.degrees(pair.working_pressure_angle) == pytest.approx(26.0886, abs=1e-4)
    assert pair.centre_distance * 1e3 == pytest.approx(56.4999, abs=1e-4)


def test_inverse_involute_round_trip():
    for a in (1e-3, 0.2, math.radians(20), 0.8, 1.3):
        assert inverse_involute(float(involute(a))) == pytest.approx(a, rel=1e-12)


def test_pitch_point_in_the_middle_of_the_path_for_equal_gears():
    """Equal gears: approach and recess are equally long, so the pitch point is reached after
    half the path of contact, eps/2 base pitches after the pair enters."""
    pair = pair_from_table(dict(PAPER, z1=40, z2=40))
    frac = (pair.contact_ratio / 2) % 1.0
    assert pair.pitch_point_phase == pytest.approx(2 * math.pi * frac, rel=1e-12)


def test_disc_mass_and_inertia_by_hand():
    """Bored disc: m = rho pi b (ro^2 - ri^2), I = m (ro^2 + ri^2)/2; solid limit m r^2/2."""
    mat = Material(206e9, 0.3, 7850.0)
    g = GearGeometry(z=40, module=2e-3, pressure_angle=math.radians(20), face_width=0.01,
                     bore_diameter=0.02, material=mat)
    m = 7850.0 * math.pi * 0.01 * (0.04 ** 2 - 0.01 ** 2)
    assert g.mass == pytest.approx(m, rel=1e-14)
    assert g.polar_inertia == pytest.approx(m * (0.04 ** 2 + 0.01 ** 2) / 2, rel=1e-14)
    tiny = GearGeometry(z=40, module=2e-3, pressure_angle=math.radians(20), face_width=0.01,
                        bore_diameter=1e-9, material=mat)
    assert tiny.polar_inertia == pytest.approx(tiny.mass * 0.04 ** 2 / 2, rel=1e-12)
    tip = GearGeometry(z=40, module=2e-3, pressure_angle=math.radians(20), face_width=0.01,
                       bore_diameter=0.02, material=mat, blank_diameter="tip")
    assert tip.blank_outer_radius == pytest.approx(0.042)


# ---- ISO 6336-1 method B -------------------------------------------------------------------

def test_iso_method_b_against_tr_6336_30_example_1():
    """[TR30] example 1, including the transverse contact ratio from the example's geometry
    (tip diameters d + 2 m_n (1 + x), no tip shortening)."""
    mn, an, beta = 8.0, math.radians(20), math.radians(15.8)
    at = math.atan(math.tan(an) / math.cos(beta))
    mt = mn / math.cos(beta)
    d1, d2 = 17 * mt, 103 * mt
    aw = 500.0
    awt = math.acos((d1 + d2) / 2 * math.cos(at) / aw)
    eps = transverse_contact_ratio((d1 + 2 * mn * 1.145) / 2, d1 * math.cos(at) / 2,
                                   (d2 + 2 * mn) / 2, d2 * math.cos(at) / 2, aw, awt,
                                   math.pi * mt * math.cos(at))
    Ft = 2 * 9.0e6 / d1     # N, T1 = 9 kN m
    iso = iso6336_stiffness(17, 103, 0.145, 0.0, eps, Ft / 100.0, dedendum_coeff=1.4,
                            helix_angle_deg=15.8)
    assert Ft == pytest.approx(127352.0, rel=1e-5)
    assert iso.zn1 == pytest.approx(18.905, rel=1e-4)
    assert iso.zn2 == pytest.approx(114.543, rel=1e-5)
    assert iso.c_th == pytest.approx(17.85584, rel=1e-6)
    assert iso.C_B == pytest.approx(0.9)
    assert iso.c_prime == pytest.approx(12.37047, rel=1e-6)
    # the example's a_w = 500 mm is rounded (x gives 499.998 mm): 2e-4 relative on eps
    assert iso.c_gamma_alpha == pytest.approx(17.46485, rel=3e-4)
    assert iso.c_gamma_beta == pytest.approx(14.84512, rel=3e-4)
    assert iso.load_factor == 1.0 and iso.notes == ()


def test_iso_method_b_with_wheel_profile_shift_by_hand():
    """[ISO] q' with x2 != 0 (the [TR30] example has x2 = 0, so C6, C7 and C9 are not seen
    there), by hand from the coefficients printed in ISO 6336-1 (typed here, not taken from
    the code), on the geometry of [KS5MW]: zn1 = 17, zn2 = 19, x1 = 0.8021, x2 = 0.617."""
    C1, C2, C3, C4, C5 = 0.04723, 0.15551, 0.25791, -0.00635, -0.11654
    C6, C7, C8, C9 = -0.00193, -0.24188, 0.00529, 0.00182
    zn1, zn2, x1, x2 = 17.0, 19.0, 0.8021, 0.617
    terms = [C1, C2 / zn1, C3 / zn2, C4 * x1, C5 * x1 / zn1,
             C6 * x2, C7 * x2 / zn2, C8 * x1 ** 2, C9 * x2 ** 2]
    # 0.04723 + 0.0091476 + 0.0135742 - 0.0050933 - 0.0054986
    #   - 0.0011908 - 0.0078547 + 0.0034034 + 0.0006929 = 0.0544106 mm um/N
    q_hand = sum(terms)
    assert q_hand == pytest.approx(0.0544106, abs=1e-7)
    iso = iso6336_stiffness(17, 19, 0.8021, 0.617, 1.115, 1587.48, C_R=0.862)
    assert iso.zn1 == 17 and iso.zn2 == 19
    assert iso.q_prime == pytest.approx(q_hand, rel=1e-6)
    assert iso.c_th == pytest.approx(1.0 / q_hand, rel=1e-6)
    assert iso.C_B == pytest.approx(0.975, rel=1e-12) and iso.load_factor == 1.0
    # [KS5MW]'s published values, to their printed precision (c' to 5 digits, and C_R = 0.862
    # rounded to 3: up to 6e-4 relative)
    assert iso.c_prime == pytest.approx(12.362, rel=1e-3)
    assert iso.c_gamma_alpha == pytest.approx(13.426, rel=1e-3)


def test_iso_low_load_correction_and_factor_list():
    """[ISO]: below F_t K_A/b = 100 N/mm, c' is multiplied by (F_t K_A/b / 100)^0.25."""
    hi = iso6336_stiffness(21, 67, 0, 0, 1.6, 150.0)
    lo = iso6336_stiffness(21, 67, 0, 0, 1.6, 40.0)
    assert lo.load_factor == pytest.approx(0.4 ** 0.25)
    assert lo.c_prime == pytest.approx(hi.c_prime * 0.4 ** 0.25, rel=1e-12)
    assert any("100 N/mm" in n for n in lo.notes)
    # the factors multiply to c'
    assert hi.c_prime == pytest.approx(hi.c_th * hi.C_M * hi.C_R * hi.C_B * hi.cos_beta
                                       * hi.material_factor * hi.load_factor, rel=1e-14)
    with pytest.warns(UserWarning, match="100 N/mm"):
        _, extra = tables(normal_load_per_width=50e3)
    assert extra["iso_factors"]["load_factor"] < 1


def test_iso_standard_values_for_the_paper_gear():
    """[ISO-C]: solid steel spur gears with the standard rack: c' ~ 14, c_gamma ~ 20."""
    _, extra = tables()
    assert extra["single_tooth_stiffness_iso"]["N/(mm um)"] == pytest.approx(14, rel=0.1)
    assert extra["mesh_stiffness_iso"]["N/(mm um)"] == pytest.approx(20, rel=0.1)
    assert extra["mesh_stiffness_iso"]["N/m"] == pytest.approx(
        extra["mesh_stiffness_iso"]["N/(mm um)"] * 1e9 * 20e-3, rel=1e-12)


# ---- potential-energy mesh stiffness -------------------------------------------------------

def test_hertz_stiffness_of_yang_and_lin():
    """[YL87]."""
    pair = pair_from_table(dict(PAPER))
    assert pair.hertz_stiffness() == pytest.approx(
        math.pi * 206e9 * 20e-3 / (4 * (1 - 0.3 ** 2)), rel=1e-14)


def test_potential_energy_against_ross_example():
    """[ROSS]: an independent potential-energy implementation; 6 % apart here (its fillet is a
    trochoid and its u_f is measured from the contact point; ours a straight flank and the
    intersection of the line of action with the centreline)."""
    mat = Material(211e9, 211e9 / (2 * 81.2e9) - 1, 7810)
    gear = {"z": 62, "module": 2e-3, "pressure_angle": 0.349066, "face_width": 0.02,
                "bore_diameter": 0.035, "material": mat}
    pair = GearPair(GearGeometry(**gear), GearGeometry(**gear))
    assert pair.check() == []
    k = pair.stiffness_cycle().stiffness
    assert k.max() == pytest.approx(4.29787e8, rel=0.08)


def test_potential_energy_is_iso_sized():
    """[ISO-C], [ISO]: the potential-energy single-pair maximum and the mean mesh stiffness
    of the paper's gear are within 15 % of ISO's c' b and c_gamma_alpha b (published
    comparisons put the two methods 5-30 % apart; here 4 % and 7 %)."""
    _, extra = tables()
    assert extra["mesh_stiffness_max_single_pair"]["N/m"] == pytest.approx(
        extra["single_tooth_stiffness_iso"]["N/m"], rel=0.15)
    assert extra["mesh_stiffness_mean"]["N/m"] == pytest.approx(
        extra["mesh_stiffness_iso"]["N/m"], rel=0.15)
    # order 1e8 N/m per tooth pair for a 20 mm face (Tian 2004; Chaari et al. 2009)
    assert 1e8 < extra["mesh_stiffness_range"]["min"]["value"] < 5e8


def test_energy_integrals_against_adaptive_quadrature_in_radius():
    """The Gauss-Legendre integrals in the profile angle against scipy.quad over the radius,
    with dy/dr by finite differences of the involute: an independent parametrisation."""
    g = pair_from_table(dict(PAPER)).gear2          # root circle outside the base circle
    rho = 0.6 * math.sqrt(g.tip_radius ** 2 - g.base_radius ** 2) + 0.4 * g.form_roll_length
    rb, a2, E, G, L = g.base_radius, g.base_half_angle, 206e9, 206e9 / 2.6, g.face_width
    rc = math.hypot(rb, rho)
    a1 = rho / rb - a2
    psi_c = float(g.half_angle(rc))
    yc, hc = rc * math.cos(psi_c), rc * math.sin(psi_c)

    def yh(r):
        p = float(g.half_angle(r))
        return r * math.cos(p), r * math.sin(p)

    def f(r, kind):
        y, h = yh(r)
        dy = (yh(r + 1e-9)[0] - yh(r - 1e-9)[0]) / 2e-9
        if kind == "bending":
            return 3 * ((yc - y) * math.cos(a1) - hc * math.sin(a1)) ** 2 / (2 * E * L * h ** 3) * dy
        if kind == "shear":
            return 1.2 * math.cos(a1) ** 2 / (2 * G * L * h) * dy
        return math.sin(a1) ** 2 / (2 * E * L * h) * dy

    comp = g.tooth_compliance([rho])
    for kind in ("bending", "shear", "axial"):
        ref, _ = integrate.quad(f, g.root_radius, rc, args=(kind,), epsabs=0, epsrel=1e-10,
                                limit=200)
        assert comp[kind][0] == pytest.approx(ref, rel=1e-6), kind


def test_root_circle_inside_and_outside_the_base_circle_meet_continuously():
    """Both tooth models (straight flank below the base circle; involute to the root circle)
    give the same tooth when the root circle passes through the base circle."""
    z, m, a = 30, 2e-3, math.radians(20)
    hf_equal = (z / 2) * (1 - math.cos(a))            # r_f = r_b
    comps = []
    for hf in (hf_equal - 1e-7, hf_equal + 1e-7):
        g = GearGeometry(z=z, module=m, pressure_angle=a, face_width=0.01, dedendum_coeff=hf,
                         bore_diameter=0.02)
        rho = g.base_radius * math.tan(a)
        comps.append(g.tooth_compliance([rho]))
    assert (comps[0]["bending"][0] != comps[1]["bending"][0])   # the two branches ran
    for kind in ("bending", "shear", "axial", "fillet"):
        assert comps[0][kind][0] == pytest.approx(comps[1][kind][0], rel=1e-4), kind
    assert GearGeometry(z=21, module=m, pressure_angle=a, face_width=0.01).root_inside_base
    assert not GearGeometry(z=67, module=m, pressure_angle=a, face_width=0.01).root_inside_base


def test_contact_zones_and_fourier_series_of_a_square_wave(monkeypatch):
    """With a constant pair stiffness k1 the mesh stiffness is a square wave: k1 with one pair,
    2 k1 with two over a fraction eps - 1 of the cycle; mean k1 eps and
    a_n = 2 k1 |sin(n pi (eps - 1))| / (n pi)."""
    pair = pair_from_table(dict(PAPER))
    k1 = 2.0e8
    monkeypatch.setattr(GearPair, "pair_stiffness", lambda self, r: np.full_like(r, k1))
    eps = pair.contact_ratio
    cyc = pair.stiffness_cycle(n_harmonics=6, n_points=1000)
    assert cyc.mean == pytest.approx(k1 * eps, rel=1e-12)
    for n, a, _ in cyc.harmonics:
        assert a == pytest.approx(2 * k1 * abs(math.sin(n * math.pi * (eps - 1))) / (n * math.pi),
                                  rel=1e-9, abs=1e-6 * k1)
    in_double = cyc.phase < 2 * math.pi * (eps - 1)
    assert np.all(cyc.n_pairs[in_double] == 2) and np.all(cyc.n_pairs[~in_double] == 1)
    assert cyc.zone_boundaries == pytest.approx((0.0, 2 * math.pi * (eps - 1)))


def test_fourier_mean_and_first_harmonic_match_dense_sampling():
    pair = pair_from_table(dict(PAPER))
    cyc = pair.stiffness_cycle(n_harmonics=3)
    th = (np.arange(20000) + 0.5) * 2 * math.pi / 20000
    k, _ = pair.mesh_stiffness(th)
    assert cyc.mean == pytest.approx(np.mean(k), rel=1e-5)
    c1 = np.mean(k * np.exp(-1j * th))
    assert cyc.harmonics[0][1] == pytest.approx(2 * abs(c1), rel=1e-3)
    assert cyc.harmonics[0][2] == pytest.approx(np.angle(c1), abs=1e-3)


def test_static_deflection_is_load_over_stiffness():
    _phys, extra = tables()
    d = extra["static_transmission_deflection"]
    Fn = 190e3 * 20e-3
    assert d["max"]["value"] == pytest.approx(Fn / extra["mesh_stiffness_range"]["min"]["value"])
    assert d["min"]["value"] == pytest.approx(Fn / extra["mesh_stiffness_range"]["max"]["value"])
    assert 5e-6 < d["mean"]["value"] < 20e-6     # ~10 um: 190 N/mm over ~19 N/(mm um)


# ---- model tables --------------------------------------------------------------------------

def test_model_tables_build_physical_params():
    phys, extra = tables(n_harmonics=3, mu=0.05, friction="reversing")
    assert set(PhysicalParams.REQUIRED) <= set(phys)
    p = PhysicalParams(**phys)
    assert p.km == pytest.approx(extra["mesh_stiffness_mean"]["N/m"])
    assert p.ka == pytest.approx(extra["mesh_stiffness_harmonics"]["values"][0][1])
    assert [h[0] for h in p.stiffness_harmonics] == [2, 3]
    assert p.pitch_phase == pytest.approx(extra["pitch_point_phase"]["value"])
    assert p.beta == pytest.approx(math.radians(20))       # working pressure angle, x = 0
    # mesh damping c = 2 zeta sqrt(km m), m of Eq. (7)
    assert p.c == pytest.approx(2 * 0.05 * math.sqrt(p.km * p.m), rel=1e-12)
    # steady state: F_m = m (r1 T1/I1 + r2 T2/I2) equals the normal load when mu = 0
    p0 = PhysicalParams(**tables()[0])
    assert p0.Fm == pytest.approx(190e3 * 20e-3, rel=1e-12)
    nd = p.to_nondimensional()
    assert 0 < nd.ka < 1
    import json
    json.dumps(extra)                                       # JSON-ready


def test_torque_and_load_per_width_agree():
    p1, _ = tables()
    rb1 = 26.25e-3 * math.cos(math.radians(20))
    p2, _ = tables(normal_load_per_width=None, torque_1=190e3 * 20e-3 * rb1)
    assert p2["T1"] == pytest.approx(p1["T1"], rel=1e-12)
    with pytest.raises(ConfigError, match="exactly one"):
        tables(torque_1=10.0)


def test_iso_scaled_model_has_the_iso_mean():
    phys, extra = tables(stiffness_model="iso_scaled")
    assert phys["km"] == pytest.approx(extra["mesh_stiffness_iso"]["N/m"], rel=1e-12)


# ---- invalid input -------------------------------------------------------------------------

@pytest.mark.parametrize("changes, match", [
    ({"modul": 2e-3}, "unknown key 'modul'.*did you mean 'module'"),
    ({"z1": 14}, "undercut"),
    ({"z1": 20.5}, "whole number"),
    ({"addendum_coeff": 0.5}, "contact ratio"),
    ({"z1": 12, "x1": 1.0}, "pointed"),
    ({"bore_diameter_1": 0.05}, "bore_diameter_1"),
    ({"pressure_angle_deg": 50}, "pressure_angle_deg"),
    ({"dedendum_coeff": 0.9}, "dedendum_coeff"),
    ({"k1x": None}, "missing key 'k1x'"),
    ({"friction": "sometimes"}, "friction"),
    ({"n_harmonics": 0}, "n_harmonics"),
    ({"mesh_damping": 100.0, "mesh_damping_ratio": 0.05}, "not both"),
])
def test_invalid_geometry_is_refused_with_the_reason(changes, match):
    with pytest.raises(ConfigError, match=match), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tables(**changes)


def test_interference_is_refused():
    """x1 = 1 puts the lowest involute point of the pinion on its reference circle (the rack's
    straight flank ends h_FfP = 1.0 m below its reference line); the wheel's tip reaches
    below it, into the fillet."""
    with pytest.raises(ConfigError, match="interference"):
        tables(x1=1.0)


def test_thin_rim_is_warned():
    with pytest.warns(UserWarning, match="rim"):
        tables(bore_diameter_1=0.044)


def test_low_contact_ratio_warning_of_iso():
    with pytest.warns(UserWarning, match="1.2"):
        tables(addendum_coeff=0.65)


# ---- command line --------------------------------------------------------------------------

def test_mesh_stiffness_command_writes_figure_and_data(tmp_path):
    from pathlib import Path

    import xarray as xr

    from geardyn.cli import main
    example = Path(__file__).resolve().parents[1] / "examples" / "geometry.toml"
    out = tmp_path / "ms"
    assert main(["mesh-stiffness", str(example), "--out", str(out)]) == 0
    assert (out / "mesh_stiffness.png").stat().st_size > 1000
    ds = xr.open_dataset(out / "mesh_stiffness.nc", engine="h5netcdf")
    assert ds["stiffness"].attrs["units"] == "N/m"
    assert float(ds["stiffness"].mean()) == pytest.approx(ds.attrs["mesh_stiffness_mean_N_per_m"],
                                                          rel=1e-3)
    ds.close()
    out2 = tmp_path / "csv"
    assert main(["mesh-stiffness", str(example), "--out", str(out2), "--format", "csv"]) == 0
    rows = (out2 / "mesh_stiffness.csv").read_text().splitlines()
    assert rows[0].startswith("phase_rad,stiffness_N_per_m") and len(rows) == 721


def test_mesh_stiffness_command_refuses_a_physical_config(tmp_path, capsys):
    from geardyn.cli import main
    cfg = tmp_path / "p.toml"
    phys, _ = tables()
    lines = ["[physical]"]
    for k, v in phys.items():
        lines.append(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"')
    cfg.write_text("\n".join(lines).replace("'", '"'))
    assert main(["mesh-stiffness", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "[geometry]" in capsys.readouterr().err


def test_a_geometry_key_can_be_swept():
    """config.model_with_param (what a sweep over a [geometry] key calls) re-derives k_m:
    the compliances scale with 1/b, so k_m is proportional to the face width."""
    import geardyn
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m1 = geardyn.load({"geometry": dict(PAPER)})
        m2 = model_with_param(m1, "face_width", 30e-3)
    assert m2.physical.km == pytest.approx(1.5 * m1.physical.km, rel=1e-9)
    assert m2.physical.m1 == pytest.approx(1.5 * m1.physical.m1, rel=1e-12)


def test_geometry_case_runs_through_simulate():
    simulate = pytest.importorskip("geardyn.simulate").simulate
    from pathlib import Path

    import geardyn
    example = Path(__file__).resolve().parents[1] / "examples" / "geometry.toml"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = geardyn.load(str(example))
    resp = simulate(model, speed=6000.0, periods=20, transient=20)
    assert np.all(np.isfinite(np.asarray(resp.states)))


# ---- the mesh stiffness of a case: the library function behind `geardyn mesh-stiffness` ------

EXAMPLE = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples" / "geometry.toml"


def test_mesh_stiffness_of_case_is_the_load_over_the_deflection_and_saves_what_it_holds(
        tmp_path):
    """The result's arrays agree with the case's own derived quantities (its mean is k_m, its
    deflection is F_n/k, its series is the model's), and .to_xarray() and .save() hold those
    arrays (the CSV to its 10 printed digits)."""
    import csv

    import geardyn
    from geardyn.model.geometry import mesh_stiffness_of_case
    model = geardyn.load(EXAMPLE)
    res = mesh_stiffness_of_case(model, points=400)
    phys = model.physical
    assert res.phase.shape == (400,) and res.phase[1] == pytest.approx(2 * math.pi / 400)
    # the sample mean misses the exact k_m by at most one step per jump: 2 jumps of < 1.9e8 N/m
    # (k: 2.52e8 ... 4.41e8 N/m) over 400 samples, 2.5e-3 relative
    assert np.mean(res.stiffness) == pytest.approx(phys.km, rel=3e-3)
    Fn = 190e3 * 20e-3                                    # examples/geometry.toml: 190 N/mm x 20 mm
    assert np.allclose(res.deflection * res.stiffness, Fn, rtol=1e-14, atol=0)
    series = phys.km + phys.ka * np.cos(res.phase + phys.phi)
    for n, a, p in phys.stiffness_harmonics:
        series = series + a * np.cos(n * res.phase + p)
    assert np.allclose(res.fourier, series, rtol=1e-12, atol=0)
    assert set(np.unique(res.n_pairs)) == {1, 2}
    assert np.mean(res.n_pairs) == pytest.approx(res.contact_ratio, abs=2 / 400)

    ds = res.to_xarray()
    assert np.array_equal(ds["stiffness"].values, res.stiffness)
    assert list(ds["order"].values) == list(range(1, len(res.harmonics) + 1))
    assert ds.attrs["mesh_stiffness_mean_N_per_m"] == phys.km

    paths = res.save(tmp_path / "csv", "csv", plot=False)
    assert sorted(p.name for p in paths) == ["mesh_stiffness.csv", "mesh_stiffness.json",
                                             "mesh_stiffness_harmonics.csv"]
    assert sorted(p.name for p in (tmp_path / "csv").iterdir()) == sorted(p.name for p in paths)
    with open(tmp_path / "csv" / "mesh_stiffness.csv") as f:
        rows = list(csv.DictReader(f))
    assert np.allclose([float(r["stiffness_N_per_m"]) for r in rows], res.stiffness,
                       rtol=1e-9, atol=0)
    assert [int(r["n_pairs"]) for r in rows] == list(res.n_pairs)
    with pytest.raises(ConfigError, match="format"):
        res.save(tmp_path / "x", "hdf")


def test_mesh_stiffness_command_writes_what_the_library_saves(tmp_path, monkeypatch, capsys):
    """`geardyn mesh-stiffness` only checks its flags, calls mesh_stiffness_of_case and saves
    the result: its files are byte for byte the library's."""
    import geardyn
    from geardyn.cli import main
    from geardyn.model import geometry
    res = geometry.mesh_stiffness_of_case(geardyn.load(EXAMPLE), points=64)
    res.save(tmp_path / "lib", "csv")
    calls = []
    real = geometry.mesh_stiffness_of_case
    monkeypatch.setattr(geometry, "mesh_stiffness_of_case",
                        lambda m, points: calls.append(points) or real(m, points=points))
    assert main(["mesh-stiffness", str(EXAMPLE), "--points", "64", "--format", "csv",
                 "--out", str(tmp_path / "cli")]) == 0
    assert calls == [64]
    for name in ("mesh_stiffness.csv", "mesh_stiffness_harmonics.csv", "mesh_stiffness.json",
                 "mesh_stiffness.png"):
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "lib" / name).read_bytes()
    assert "contact ratio 1.6852" in capsys.readouterr().out


def test_mesh_stiffness_library_errors_name_its_arguments_not_the_flags():
    """The library names its own argument ('points'); '--points' is the command line's."""
    import geardyn
    from geardyn.model.geometry import mesh_stiffness_of_case
    model = geardyn.load(EXAMPLE)
    with pytest.raises(ConfigError, match="points must be a whole number >= 16") as e:
        mesh_stiffness_of_case(model, points=5)
    assert "--" not in str(e.value)
    with pytest.raises(ConfigError, match="points"):
        mesh_stiffness_of_case(model, points=100.0)
    with pytest.raises(ConfigError, match=r"\[geometry\] table; case 'paper'"):
        mesh_stiffness_of_case(geardyn.load("paper"))


def test_geometry_package_computes_without_the_interface_layer():
    """The geometry package (physics layer) derives a case and its mesh-stiffness cycle
    without importing the command line or the figures."""
    import subprocess
    import sys
    code = ("import sys, geardyn.model.geometry as g\n"
            "import geardyn.model.config as c\n"
            f"m = c.load({str(EXAMPLE)!r})\n"
            "r = g.mesh_stiffness_of_case(m, points=32)\n"
            "r.to_xarray()\n"
            "bad = [n for n in sys.modules if n.startswith(('geardyn.commands', 'geardyn.cli',"
            " 'geardyn.plotting', 'geardyn.plots', 'matplotlib'))]\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
