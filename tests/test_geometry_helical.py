"""Helical gear pairs in [geometry] (geardyn.model.geometry.helical, gears, iso6336, table).

Sources
-------
[KS3]   KISSsoft 03/2017 report, ISO 6336:2006 method B, third (parallel helical) stage of the
        NREL 5 MW reference gearbox, in github.com/gfsReboucas/Drivetrain
        (@NREL_5MW/stage_03.rtf): m_n 14 mm, alpha_n 20 deg, beta 10 deg, z 24/95, b 360 mm,
        x 0.4800/0.6691, tip diameters 380.747/1395.376 mm (tip alteration -0.938 mm), bores
        179.10/1193.32 mm, rack 1.25/0.38/1.0 (ISO 53 A), E 206000 N/mm^2, steel 7830 kg/m^3,
        C_R 0.898 (b_s/b 0.250, s_R/m_n 5.000), K_A 1.25, T1 40953.0 N m, n1 1165.9 rpm,
        grade 6. Printed: m_t 14.216 mm, alpha_t 20.284, alpha_wt 22.856, beta_b 9.391 deg,
        a 861.000 mm, d 341.183/1350.517, d_b 320.026/1266.770, d_f 319.623/1334.252 mm,
        p_bt 41.891 mm, g_alpha 61.276 mm, z_n 25.037/99.104, eps_alpha 1.463, eps_beta 1.421,
        eps_gamma 2.884, L_min 483.685 mm ("minimal length of contact line"), F_t 240064.4 N,
        F_t/b 666.85 N/mm, F_a 42329.8 N, C_BS 0.975, c' 13.832, c_gamma_alpha 18.632,
        c_gamma_beta 15.837 N/(mm um), m_red 0.36503 kg/mm, n_E1 2843 rpm, K_v 1.092.
[CL]    The contact lines in the plane of action (docs/geometry.md, section 4a): L(tau) is the
        periodised convolution of boxes of widths eps_alpha and eps_beta; by hand: constant
        for whole eps_beta or eps_alpha, peak-to-peak b/(eps_beta cos beta_b) min(n_a, 1 - n_a)
        for half-whole eps_beta (n_a the fractional part of eps_alpha).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from geardyn.errors import ConfigError
from geardyn.model.geometry import (
    HELICAL_NOTE,
    GearGeometry,
    GearPair,
    Material,
    contact_line_count,
    contact_line_extremes,
    contact_line_harmonics,
    contact_line_length,
    contact_line_mean,
    dynamic_factor_from_table,
    helical_stiffness_cycle,
    model_tables_from_geometry,
    pair_from_table,
    pair_iso_stiffness,
)

PAPER = {"z1": 21, "z2": 67, "module": 2.5e-3, "face_width": 20e-3, "normal_load_per_width": 190e3,
         "k1x": 5e8, "k1y": 5e8, "k2x": 5e8, "k2y": 5e8, "b": 20e-6}

KS3 = dict(z1=24, z2=95, module=14e-3, pressure_angle_deg=20.0, helix_angle_deg=10.0,
           face_width=0.36, x1=0.48, x2=0.6691, tip_diameter_1=0.380747, tip_diameter_2=1.395376,
           bore_diameter_1=0.17910, bore_diameter_2=1.19332, web_thickness_1=0.09,
           rim_thickness_1=0.07, web_thickness_2=0.09, rim_thickness_2=0.07, density=7830.0,
           torque_1=40953.0, application_factor=1.25, accuracy_grade=6)


def quiet(f, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return f(*a, **k)


# ---- beta = 0 is the spur pair ---------------------------------------------------------------

def test_zero_helix_angle_gives_the_spur_numbers_bit_for_bit():
    """helix_angle_deg = 0 (or -0.0) leaves every derived number as without the key (==, not
    approx), adds no helical block, and builds the same gears as the spur constructor."""
    phys, extra = quiet(model_tables_from_geometry, dict(PAPER))
    for beta in (0.0, -0.0, 0):
        p0, e0 = quiet(model_tables_from_geometry, {**PAPER, "helix_angle_deg": beta})
        assert p0 == phys and e0 == extra
    assert "helical" not in extra
    pair = pair_from_table({**PAPER, "helix_angle_deg": 0.0})
    spur = GearPair(*(GearGeometry(z=z, module=2.5e-3, pressure_angle=math.radians(20.0),
                                   face_width=20e-3, bore_diameter=0.5 * 2.5e-3 * z,
                                   material=Material(206e9, 0.3, 7850.0))
                      for z in (21, 67)))
    assert pair == spur
    assert pair.overlap_ratio == 0.0 and pair.total_contact_ratio == pair.contact_ratio
    assert pair.gear1.normal_module == pair.gear1.module
    assert pair.gear1.normal_pressure_angle == pair.gear1.pressure_angle


def test_a_tiny_helix_angle_is_continuous_with_the_spur_pair():
    """beta = 1e-7 deg goes through every helical formula (transverse section, slice average,
    normal values in ISO) and lands on the spur numbers to 1e-6."""
    phys, extra = quiet(model_tables_from_geometry, dict(PAPER))
    ph, eh = quiet(model_tables_from_geometry, {**PAPER, "helix_angle_deg": 1e-7})
    assert "helical" in eh
    for k in ("km", "ka", "r1", "r2", "m1", "I2", "c", "T2", "pitch_phase"):
        assert ph[k] == pytest.approx(phys[k], rel=1e-6), k
    assert eh["mesh_stiffness_iso"]["N/m"] == pytest.approx(extra["mesh_stiffness_iso"]["N/m"],
                                                            rel=1e-9)
    for (n, a, p), (n0, a0, p0) in zip(eh["mesh_stiffness_harmonics"]["values"],
                                       extra["mesh_stiffness_harmonics"]["values"], strict=True):
        assert n == n0 and a == pytest.approx(a0, rel=1e-5, abs=1e-6 * phys["km"])
        assert math.remainder(p - p0, 2 * math.pi) == pytest.approx(0.0, abs=1e-5)


# ---- the contact lines ---------------------------------------------------------------------

def _sampled_contact_lines(phase, p_bt, g_alpha, b, beta_b, n_y=20000):
    """Independent: the plane of action sampled across the face (midpoints y), the contact line
    of tooth j at s = p_bt (theta/2 pi + j) - y tan(beta_b); each sample inside 0 <= s <= g
    adds dy/cos(beta_b)."""
    y = (np.arange(n_y) + 0.5) * b / n_y
    out = []
    for th in np.atleast_1d(phase):
        total = 0.0
        for j in range(-2, int(g_alpha / p_bt + b * math.tan(beta_b) / p_bt) + 3):
            s = p_bt * (th / (2 * math.pi) + j) - y * math.tan(beta_b)
            total += np.count_nonzero((s >= 0) & (s <= g_alpha)) * (b / n_y) / math.cos(beta_b)
        out.append(total)
    return np.array(out)


def test_contact_lines_against_a_sampling_of_the_plane_of_action():
    """[KS3] pair: L(theta) of the closed-form overlap sum against the plane of action sampled
    in 20000 face positions, from the pair's own p_bt, g_alpha, b and beta_b (1e-4 of the mean);
    the teeth in contact against the same sampling."""
    pair = pair_from_table(KS3)
    p_bt, g, b, bb = pair.base_pitch, pair.path_of_contact, pair.face_width, pair.base_helix_angle
    phase = np.linspace(0, 2 * math.pi, 37)
    ref = _sampled_contact_lines(phase, p_bt, g, b, bb)
    L = contact_line_length(phase, pair.contact_ratio, pair.overlap_ratio, b, bb)
    assert np.max(np.abs(L - ref)) < 1e-4 * contact_line_mean(pair.contact_ratio, b, bb)
    # the sampled mean is b eps_alpha / cos(beta_b)
    dense = contact_line_length(np.linspace(0, 2 * math.pi, 20000, endpoint=False),
                                pair.contact_ratio, pair.overlap_ratio, b, bb)
    assert dense.mean() == pytest.approx(b * g / p_bt / math.cos(bb), rel=1e-6)
    # at theta = 0 a contact line enters at the corner: 3 teeth touch the plane ([KS3] eps 2.88)
    assert set(np.unique(contact_line_count(phase, pair.contact_ratio,
                                            pair.overlap_ratio))) <= {2, 3, 4}


@pytest.mark.parametrize("eps_alpha, eps_beta", [(1.463, 1.0), (1.685, 2.0), (1.3, 3.0),
                                                  (2.0, 0.7), (1.0, 1.4)])
def test_contact_line_length_is_constant_for_whole_overlap_or_contact_ratio(eps_alpha, eps_beta):
    """[CL] whole eps_beta (or eps_alpha): L = b eps_alpha/cos(beta_b) at every phase, no
    harmonics, and the closed-form extremes coincide."""
    b, bb = 0.1, math.radians(14.0)
    phase = np.linspace(0, 2 * math.pi, 4001)
    L = contact_line_length(phase, eps_alpha, eps_beta, b, bb)
    mean = b * eps_alpha / math.cos(bb)
    assert np.max(np.abs(L - mean)) < 1e-12 * mean
    lo, hi = contact_line_extremes(eps_alpha, eps_beta, b, bb)
    assert lo == pytest.approx(mean, rel=1e-12) and hi == pytest.approx(mean, rel=1e-12)
    assert max(a for _, a, _ in contact_line_harmonics(eps_alpha, eps_beta, 8, mean)) < 1e-12 * mean


@pytest.mark.parametrize("eps_alpha, eps_beta", [(1.463, 0.5), (1.685, 1.5), (1.3, 2.5),
                                                  (1.8, 0.5)])
def test_contact_line_peak_to_peak_for_half_whole_overlap_ratio(eps_alpha, eps_beta):
    """[CL] half-whole eps_beta: max L - min L = b/(eps_beta cos beta_b) min(n_a, 1 - n_a),
    from the sampled L and from the closed-form extremes."""
    b, bb = 0.1, math.radians(12.0)
    na = eps_alpha - math.floor(eps_alpha)
    ptp = b / (eps_beta * math.cos(bb)) * min(na, 1 - na)
    L = contact_line_length(np.linspace(0, 2 * math.pi, 200001), eps_alpha, eps_beta, b, bb)
    assert float(np.ptp(L)) == pytest.approx(ptp, rel=1e-4)
    lo, hi = contact_line_extremes(eps_alpha, eps_beta, b, bb)
    assert hi - lo == pytest.approx(ptp, rel=1e-12)
    assert float(L.min()) == pytest.approx(lo, rel=1e-6)


@pytest.mark.parametrize("eps_alpha, eps_beta", [(1.463, 1.421), (1.685, 0.0), (1.6, 0.37)])
def test_contact_line_harmonics_against_the_fourier_series_of_the_samples(eps_alpha, eps_beta):
    """[CL] c_n/c_0 = sinc(n eps_alpha) sinc(n eps_beta) exp(-i pi n (eps_alpha + eps_beta))
    against the discrete Fourier transform of 2^17 samples of L (the spur square wave among
    them)."""
    n_s = 2 ** 17
    th = 2 * math.pi * np.arange(n_s) / n_s
    bb = 0.0 if eps_beta == 0 else math.radians(9.0)
    L = contact_line_length(th, eps_alpha, eps_beta, 1.0, bb)
    mean = float(L.mean())
    assert mean == pytest.approx(contact_line_mean(eps_alpha, 1.0, bb), rel=1e-4)
    for n, a, p in contact_line_harmonics(eps_alpha, eps_beta, 4, mean):
        c = np.mean(L * np.exp(-1j * n * th))
        assert a == pytest.approx(2 * abs(c), rel=2e-3, abs=1e-4 * mean)
        if a > 1e-3 * mean:
            assert math.remainder(p - float(np.angle(c)), 2 * math.pi) == pytest.approx(0, abs=2e-3)


def test_the_kissoft_minimum_contact_line_length():
    """[KS3] L_min = 483.685 mm ("minimal length of contact line"): the closed form gives
    483.682 mm (the report's x are rounded to 4 decimals) and the sampled minimum agrees."""
    pair = pair_from_table(KS3)
    lo, hi = contact_line_extremes(pair.contact_ratio, pair.overlap_ratio, pair.face_width,
                                   pair.base_helix_angle)
    assert lo * 1e3 == pytest.approx(483.685, abs=0.005)
    L = contact_line_length(np.linspace(0, 2 * math.pi, 100001), pair.contact_ratio,
                            pair.overlap_ratio, pair.face_width, pair.base_helix_angle)
    assert float(L.min()) == pytest.approx(lo, rel=1e-6) and float(L.max()) == pytest.approx(hi,
                                                                                            rel=1e-6)


# ---- the helical mesh stiffness ------------------------------------------------------------

def test_slice_average_of_the_potential_energy_stiffness():
    """The sampled slice average of the transverse section's potential-energy k against a
    direct average over 2000 face slices (each a spur k at its staggered phase), and its mean
    and first harmonic against the exact (sinc) Fourier terms it carries."""
    pair = pair_from_table({**PAPER, "helix_angle_deg": 15.0, "face_width": 30e-3})
    eb = pair.overlap_ratio
    cyc = helical_stiffness_cycle(pair, n_harmonics=5, n_points=360)
    v = (np.arange(2000) + 0.5) / 2000 * eb
    for i in (0, 50, 123, 300):
        direct = np.mean(pair.mesh_stiffness(cyc.phase[i] - 2 * math.pi * v)[0])
        assert cyc.stiffness[i] == pytest.approx(direct, rel=2e-4)
    assert float(cyc.stiffness.mean()) == pytest.approx(cyc.mean, rel=1e-4)
    c1 = np.mean(cyc.stiffness * np.exp(-1j * cyc.phase))
    n, a, p = cyc.harmonics[0]
    assert n == 1 and a == pytest.approx(2 * abs(c1), rel=1e-3)
    assert math.remainder(p - float(np.angle(c1)), 2 * math.pi) == pytest.approx(0, abs=1e-3)
    # the spur cycle of the same transverse section has the same mean, and more fluctuation
    spur = pair.stiffness_cycle(n_harmonics=5, n_points=360)
    assert spur.mean == cyc.mean and spur.harmonics[0][1] > a


def test_contact_line_stiffness_model():
    """stiffness_model = 'contact_lines': km = ISO c_gamma_alpha b; a spur pair's k steps
    between km/eps_alpha and 2 km/eps_alpha; a helical pair's first harmonic is the closed
    form's."""
    phys, extra = quiet(model_tables_from_geometry, {**PAPER, "stiffness_model": "contact_lines"})
    km, eps = phys["km"], extra["contact_ratio"]["value"]
    assert km == extra["mesh_stiffness_iso"]["N/m"]
    assert extra["mesh_stiffness_range"]["min"]["value"] == pytest.approx(km / eps, rel=1e-12)
    assert extra["mesh_stiffness_range"]["max"]["value"] == pytest.approx(2 * km / eps, rel=1e-12)
    ph, eh = quiet(model_tables_from_geometry, {**PAPER, "stiffness_model": "contact_lines",
                                                "helix_angle_deg": 12.0})
    hel = eh["helical"]
    ea, eb = eh["contact_ratio"]["value"], hel["overlap_ratio"]["value"]
    a1 = 2 * ph["km"] * abs(np.sinc(ea) * np.sinc(eb))
    assert ph["ka"] == pytest.approx(a1, rel=1e-12)
    assert ph["ka"] / ph["km"] < phys["ka"] / km       # the helix lowers the fluctuation


# ---- [KS3]: the NREL 5 MW third stage ------------------------------------------------------

def test_helical_geometry_against_kissoft_stage_3():
    """[KS3] to the printed digits: m_t, alpha_t, alpha_wt, beta_b, a, d, d_b, d_f, p_bt,
    eps_alpha, eps_beta, eps_gamma (g_alpha 61.275 vs 61.276 mm: within 0.002 mm, the x are
    printed to 4 decimals); F_a = F_t tan(beta) = F_bt tan(beta_b) 42329.8 N."""
    pair = pair_from_table(KS3)
    g1, g2 = pair.gear1, pair.gear2
    assert round(g1.module * 1e3, 3) == 14.216
    assert round(math.degrees(g1.pressure_angle), 3) == 20.284
    assert round(math.degrees(pair.working_pressure_angle), 3) == 22.856
    assert round(math.degrees(pair.base_helix_angle), 3) == 9.391
    assert round(pair.centre_distance * 1e3, 3) == 861.000
    assert [round(2e3 * g.reference_radius, 3) for g in (g1, g2)] == [341.183, 1350.517]
    assert [round(2e3 * g.base_radius, 3) for g in (g1, g2)] == [320.026, 1266.770]
    assert [round(2e3 * g.root_radius, 3) for g in (g1, g2)] == [319.623, 1334.252]
    assert round(pair.base_pitch * 1e3, 3) == 41.891
    assert pair.path_of_contact * 1e3 == pytest.approx(61.276, abs=0.002)
    assert round(pair.contact_ratio, 3) == 1.463
    assert round(pair.overlap_ratio, 3) == 1.421
    assert round(pair.total_contact_ratio, 3) == 2.884
    Ft = 40953.0 / g1.reference_radius
    assert round(Ft, 1) == 240064.5 or round(Ft, 1) == 240064.4      # T printed to 0.1 N m
    Fa = Ft / math.cos(g1.pressure_angle) * math.tan(pair.base_helix_angle)
    assert Fa == pytest.approx(Ft * math.tan(math.radians(10.0)), rel=1e-12)
    assert Fa == pytest.approx(42329.8, abs=0.1)


def test_helical_iso_stiffness_and_dynamic_factor_against_kissoft_stage_3():
    """[KS3] through the [geometry] table (normal x, h_fP/m_n, alpha_n and beta into method B):
    z_n 25.037/99.104, C_R 0.898, C_BS 0.975, c' 13.832, c_gamma_alpha 18.632, c_gamma_beta
    15.837 N/(mm um); K_v with eps_gamma 2.884: m_red 0.36503 kg/mm, n_E1 2843 rpm, K_v 1.092
    at 1165.9 rpm (C_a = 0, as the spur-route check)."""
    pair = pair_from_table(KS3)
    Ft = 40953.0 / pair.gear1.reference_radius
    iso = pair_iso_stiffness(pair, Ft, 1.25)
    assert (round(iso.zn1, 3), round(iso.zn2, 3)) == (25.037, 99.104)
    assert round(iso.C_R, 3) == 0.898 and iso.C_B == pytest.approx(0.975, abs=1e-12)
    assert round(iso.c_prime, 3) == 13.832
    assert round(iso.c_gamma_alpha, 3) == 18.632
    assert round(iso.c_gamma_beta, 3) == 15.837
    kv = dynamic_factor_from_table(KS3)
    assert kv.eps_gamma == pytest.approx(pair.total_contact_ratio, rel=1e-15)
    # 0.365025: at the lower end of the printed interval, as the spur-route check of the same
    # blanks in tests/test_iso_dynamic_factor.py (the diameters are printed to 1 um)
    assert 0.365025 - 1e-6 < kv.reduced_mass_kg_per_mm < 0.365035
    assert round(kv.resonance_speed_rpm) == 2843
    assert round(float(kv.dynamic_factor(1165.9)), 3) == 1.092


# ---- config and report ---------------------------------------------------------------------

@pytest.mark.parametrize("value", [45.0, -45.0, 60, -89.9])
def test_helix_angle_outside_45_degrees_is_refused_in_one_line(value):
    with pytest.raises(ConfigError) as e:
        pair_from_table({**PAPER, "helix_angle_deg": value})
    msg = str(e.value)
    assert "'helix_angle_deg'" in msg and f"{value:g}" in msg and "(-45, 45)" in msg
    assert "\n" not in msg


def test_helix_angle_must_be_a_number():
    with pytest.raises(ConfigError, match="'helix_angle_deg' must be a number"):
        pair_from_table({**PAPER, "helix_angle_deg": "10"})


def test_params_says_the_helical_mesh_is_transverse_only(tmp_path, capsys):
    """`geardyn params` of a helical [geometry] case prints the one-line note (and a spur case
    does not); a bad helix angle exits 2 with one line."""
    from geardyn.cli import main
    lines = ["[geometry]"] + [f"{k} = {v!r}" for k, v in PAPER.items()]
    spur = tmp_path / "spur.toml"
    spur.write_text("\n".join(lines) + "\n")
    hel = tmp_path / "hel.toml"
    hel.write_text("\n".join(lines + ["helix_angle_deg = 12.0"]) + "\n")
    bad = tmp_path / "bad.toml"
    bad.write_text("\n".join(lines + ["helix_angle_deg = 50.0"]) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["params", str(spur)]) == 0
        assert HELICAL_NOTE not in capsys.readouterr().out
        assert main(["params", str(hel)]) == 0
        assert capsys.readouterr().out.count(HELICAL_NOTE) == 1
        assert main(["params", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'helix_angle_deg' = 50 deg" in err[0]


def test_mesh_stiffness_of_a_helical_case_is_the_slice_average():
    """`geardyn mesh-stiffness` of a helical case writes the curve the model uses: its mean is
    k_m and its first harmonic the model's ka (1e-3; the spur curve of the transverse section
    would give a first harmonic 30 % larger at beta = 10 deg)."""
    import geardyn
    from geardyn.model.geometry import mesh_stiffness_of_case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = geardyn.load({"geometry": {**PAPER, "helix_angle_deg": 10.0}})
        res = mesh_stiffness_of_case(model, points=720)
    ph = model.physical
    assert float(res.stiffness.mean()) == pytest.approx(ph.km, rel=1e-4)
    c1 = np.mean(res.stiffness * np.exp(-1j * res.phase))
    assert 2 * abs(c1) == pytest.approx(ph.ka, rel=1e-3)
    assert set(np.unique(res.n_pairs)) <= {1, 2, 3}
