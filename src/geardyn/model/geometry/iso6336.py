"""ISO 6336-1 method B: tooth stiffness and dynamic factor K_v of spur and helical gears.

Stiffness. :func:`iso6336_stiffness` evaluates ISO 6336-1:2006/2019, clause 9 (tooth stiffness
parameters), method B: the theoretical single stiffness c'_th = 1/q' from the q' fit in the
virtual numbers of teeth and the profile shifts (z_n2 -> infinity for an internal gear), the
single stiffness c' = c'_th C_M C_R C_B cos(beta) (E/E_st) and the mesh stiffness
c_gamma_alpha = c' (0.75 eps_alpha + 0.25), c_gamma_beta = 0.85 c_gamma_alpha, with the load
factor (F_t K_A K_gamma/b / 100)^0.25 below 100 N/mm. The gear blank factor C_R of a webbed
blank is :func:`gear_blank_factor`. Every factor is kept in :class:`IsoStiffness`; where ISO
flags a case (x1 + x2 outside -0.5 ... 2.0, x1 < x2, helix angle above 45 deg, eps_alpha < 1.2,
low specific load) a note says so. :func:`pair_iso_stiffness` applies it to a
:class:`~.gears.GearPair` (the pinion is the gear with fewer teeth).

Dynamic factor. :func:`iso6336_dynamic_factor` evaluates ISO 6336-1:2006, clause 6.5 (method
B, K_v-B): the reduced mass m_red of the pair from the blanks (6.5.9), the resonance speed
n_E1 and the resonance ratio N = n1/n_E1 (6.5.2), the lower limit N_S of the main resonance
range (6.5.3), and K_v in the subcritical (6.5.4), main resonance (6.5.5), supercritical
(6.5.6) and intermediate (6.5.7) ranges from B_p, B_f, B_k and C_v1 ... C_v7 (Table 8, by the
total contact ratio eps_gamma). Its inputs: the effective base pitch and profile form
deviations after running-in, f_pb - y_p and f_falpha - y_f, with the deviations given or taken
from an ISO 1328-1:1995 accuracy grade (:func:`iso1328_tolerances`) and the running-in
allowances y_alpha of ISO 6336-1 clause 8 (:func:`running_in_allowance`). The result,
:class:`IsoDynamicFactor`, keeps every factor and gives K_v at any driving-gear speed
(:meth:`IsoDynamicFactor.dynamic_factor`, vectorised). :func:`pair_iso_dynamic_factor` applies
it to a :class:`~.gears.GearPair`.

The ISO formulas are evaluated in ISO's units (mm, um, N/mm, N/(mm um) = 1e9 N/m^2, kg/mm,
N/mm^2, rpm) and converted at the boundary; names carry the unit (``_um``, ``_mm``,
``_rpm``, ``_N_per_mm``). Clause numbers are those of ISO 6336-1:2006 (the 2019 edition keeps
the formulas). Formulas and validation (ISO/TR 6336-30:2017 example 1, KISSsoft reports of a
planetary and a helical stage): ``docs/geometry.md``, sections 3 and 5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

#: ISO 6336-1:2006/2019, method B, Eq. for q' [mm um/N]: coefficients C1 ... C9.
ISO_Q_COEFFS = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529,
                0.00182)
#: ISO 6336-1 theoretical correction factor C_M (solid disc gears).
ISO_C_M = 0.8
#: Young's modulus of the ISO 6336-1 reference material (steel) [Pa].
ISO_E_STEEL = 206.0e9
#: ISO 6336-1 material classes of the running-in allowance y_alpha (clause 8):
#: "case_hardened" (Eh, IF, NT, NV), "through_hardened" (St, V, GGG perl./bai., GTS),
#: "cast_iron" (GG, GGG ferr.).
HEAT_TREATMENTS = ("case_hardened", "through_hardened", "cast_iron")


@dataclass(frozen=True)
class IsoStiffness:
    """ISO 6336-1 method B tooth stiffness and every factor used (per unit face width).

    Stiffness values are in N/(mm um) (ISO's unit, = 1e9 N/m^2); multiply by the face width
    [m] and 1e9 for N/m (:meth:`single_tooth_stiffness`, :meth:`mesh_stiffness`).
    """

    zn1: float
    zn2: float
    x1: float
    x2: float
    q_prime: float          # [mm um/N]
    c_th: float             # c'_th = 1/q' [N/(mm um)]
    C_M: float
    C_R: float
    C_B: float
    cos_beta: float
    load_factor: float      # (F_t K_A/b / 100 N/mm)^0.25 below 100 N/mm, else 1
    material_factor: float  # E/E_st
    specific_load: float    # F_t K_A / b [N/mm]
    eps_alpha: float
    c_prime: float          # [N/(mm um)]
    c_gamma_alpha: float    # [N/(mm um)]
    c_gamma_beta: float     # 0.85 c_gamma_alpha [N/(mm um)]
    notes: tuple[str, ...] = ()

    def single_tooth_stiffness(self, face_width: float) -> float:
        """c' b [N/m] for a face width [m]."""
        return self.c_prime * 1e9 * face_width

    def mesh_stiffness(self, face_width: float) -> float:
        """c_gamma_alpha b [N/m] for a face width [m]."""
        return self.c_gamma_alpha * 1e9 * face_width


def iso6336_stiffness(z1: float, z2: float, x1: float, x2: float, eps_alpha: float,
                      specific_load: float, dedendum_coeff: float = 1.25,
                      pressure_angle_deg: float = 20.0, helix_angle_deg: float = 0.0,
                      C_R: float = 1.0, youngs_modulus_1: float = ISO_E_STEEL,
                      youngs_modulus_2: float = ISO_E_STEEL,
                      dedendum_coeff_2: float | None = None, internal: bool = False,
                      shift_names: tuple[str, str] = ("x1", "x2")) -> IsoStiffness:
    """ISO 6336-1 (2006, 2019) method B single stiffness c' and mesh stiffness c_gamma_alpha.

    Parameters
    ----------
    z1, z2 : float
        Teeth of the pinion and the wheel [-] (the pinion is the smaller; the q' fit is not
        symmetric), both positive.
    x1, x2 : float
        Profile shift coefficients of pinion and wheel [-] (an internal wheel's in the sign
        convention of ISO 21771).
    eps_alpha : float
        Transverse contact ratio [-].
    specific_load : float
        F_t K_A K_gamma / b [N/mm], nominal transverse tangential load at the reference circle
        per face width, times the application and mesh load factors.
    dedendum_coeff : float
        h_fP/m_n of the basic rack [-] (both gears unless ``dedendum_coeff_2``).
    pressure_angle_deg, helix_angle_deg : float
        Normal pressure angle alpha_n and helix angle beta [deg].
    C_R : float
        Gear blank factor [-] (1 for solid discs and plain bored discs).
    youngs_modulus_1, youngs_modulus_2 : float
        Young's moduli [Pa]; c' is scaled by E/E_st, E = 2 E1 E2/(E1 + E2), E_st = 206 GPa.
    internal : bool
        The wheel is an internal gear: ISO 6336-1 (9.3.2) takes z_n2 -> infinity in q' (the
        terms C3/z_n2 and C7 x2/z_n2 vanish).
    shift_names : (str, str)
        How the notes name the pinion's and the wheel's profile shift (config keys).

    Returns
    -------
    IsoStiffness
        q' = C1 + C2/zn1 + C3/zn2 + C4 x1 + C5 x1/zn1 + C6 x2 + C7 x2/zn2 + C8 x1^2 + C9 x2^2
        [mm um/N]; c'_th = 1/q'; c' = c'_th C_M C_R C_B cos(beta) (E/E_st) [load factor];
        c_gamma_alpha = c' (0.75 eps_alpha + 0.25); c_gamma_beta = 0.85 c_gamma_alpha.

    Notes
    -----
    Validity stated by ISO 6336-1 (9.3.2) and checked here with a note: -0.5 <= x1 + x2 <= 2.0,
    x1 >= x2, helix angle <= 45 deg, eps_alpha >= 1.2 for the c_gamma_alpha formula. Below
    100 N/mm the load factor (F_t K_A K_gamma/b / 100)^0.25 applies (9.3.1).
    """
    notes = []
    beta = math.radians(helix_angle_deg)
    an = math.radians(pressure_angle_deg)
    bb = math.asin(math.sin(beta) * math.cos(an))
    f = math.cos(bb) ** 2 * math.cos(beta)
    zn1, zn2 = z1 / f, (math.inf if internal else z2 / f)
    C = ISO_Q_COEFFS
    # ISO 6336-1:2006, 9.3.2, q' with the coefficients C1 ... C9 of its Table 9
    q = (C[0] + C[1] / zn1 + C[2] / zn2 + C[3] * x1 + C[4] * x1 / zn1 + C[5] * x2
         + C[6] * x2 / zn2 + C[7] * x1 ** 2 + C[8] * x2 ** 2)
    c_th = 1.0 / q

    def cb(h):
        return (1 + 0.5 * (1.2 - h)) * (1 - 0.02 * (20.0 - pressure_angle_deg))

    h2 = dedendum_coeff if dedendum_coeff_2 is None else dedendum_coeff_2
    C_B = 0.5 * (cb(dedendum_coeff) + cb(h2))
    E1, E2 = youngs_modulus_1, youngs_modulus_2
    mat = (2 * E1 * E2 / (E1 + E2)) / ISO_E_STEEL
    if specific_load < 100.0:
        lf = (max(specific_load, 0.0) / 100.0) ** 0.25
        notes.append(f"specific load F_t K_A/b = {specific_load:.4g} N/mm < 100 N/mm: c' "
                     f"multiplied by (F_t K_A/b / 100)^0.25 = {lf:.4g}")
    else:
        lf = 1.0
    if not -0.5 <= x1 + x2 <= 2.0:
        notes.append(f"x1 + x2 = {x1 + x2:.4g} is outside the range -0.5 ... 2.0 of the ISO "
                     "q' fit")
    if x1 < x2:
        p_name, w_name = shift_names
        notes.append(f"'{p_name}' = {x1:g} (pinion) < '{w_name}' = {x2:g} (wheel): the ISO "
                     "6336-1 q' fit of method B is given for a pinion shift not below the "
                     "wheel's (x1 >= x2)")
    if helix_angle_deg > 45.0:
        notes.append("helix angle above 45 deg is outside the ISO method B range")
    if eps_alpha < 1.2:
        notes.append(f"eps_alpha = {eps_alpha:.4g} < 1.2: ISO gives c_gamma_alpha = "
                     "c'(0.75 eps_alpha + 0.25) for eps_alpha >= 1.2")
    c_prime = c_th * ISO_C_M * C_R * C_B * math.cos(beta) * mat * lf
    c_ga = c_prime * (0.75 * eps_alpha + 0.25)
    return IsoStiffness(zn1=zn1, zn2=zn2, x1=x1, x2=x2, q_prime=q, c_th=c_th, C_M=ISO_C_M,
                        C_R=C_R, C_B=C_B, cos_beta=math.cos(beta), load_factor=lf,
                        material_factor=mat, specific_load=specific_load, eps_alpha=eps_alpha,
                        c_prime=c_prime, c_gamma_alpha=c_ga, c_gamma_beta=0.85 * c_ga,
                        notes=tuple(notes))



def gear_blank_factor(web_thickness_mm: float | None, face_width_mm: float,
                      rim_thickness_mm: float | None, module_mm: float) -> tuple[float, list]:
    """ISO 6336-1:2006, 9.3.4: the gear blank factor C_R of one gear and notes.

    C_R = 1 + ln(b_s/b) / (5 exp(s_R/(5 m_n))) for a webbed blank with web thickness b_s and
    rim thickness s_R, with b_s/b taken in 0.2 ... 1.2 and s_R/m_n >= 1 (the limits of the
    formula); C_R = 1 for a solid disc (``web_thickness_mm`` None).
    """
    if web_thickness_mm is None:
        return 1.0, []
    notes = []
    ratio = web_thickness_mm / face_width_mm
    if ratio < 0.2:
        notes.append(f"web thickness / face width = {ratio:.4g} < 0.2: C_R taken at 0.2, the "
                     "lower limit of the ISO formula")
    ratio = min(max(ratio, 0.2), 1.2)
    rim = rim_thickness_mm / module_mm
    if rim < 1.0:
        notes.append(f"rim thickness / module = {rim:.4g} < 1: C_R taken at 1, the lower "
                     "limit of the ISO formula")
    rim = max(rim, 1.0)
    return 1.0 + math.log(ratio) / (5.0 * math.exp(rim / 5.0)), notes


def pair_blank_factor(pair) -> tuple[float, tuple[float, float], list]:
    """(C_R of the pair, (C_R of gear 1, of gear 2), notes): the mean of the two gears' C_R
    when their blanks differ (:func:`gear_blank_factor`)."""
    crs, notes = [], []
    for i, g in ((1, pair.gear1), (2, pair.gear2)):
        web = None if g.web_thickness is None else g.web_thickness * 1e3
        rim = None if g.rim_thickness is None else g.rim_thickness * 1e3
        c, n = gear_blank_factor(web, g.face_width * 1e3, rim, g.normal_module * 1e3)
        crs.append(c)
        notes += [f"gear {i}: {t}" for t in n]
    return 0.5 * (crs[0] + crs[1]), (crs[0], crs[1]), notes


def _pinion_wheel(pair):
    """(pinion index, wheel index): the pinion is the gear with fewer teeth (the external gear
    of an internal pair)."""
    g1, g2 = pair.gear1, pair.gear2
    if getattr(pair, "internal", False) or g1.z <= g2.z:
        return 1, 2
    return 2, 1


def pair_iso_stiffness(pair, tangential_load: float, application_factor: float = 1.0,
                       mesh_load_factor: float = 1.0) -> IsoStiffness:
    """ISO 6336-1 method B for a :class:`~.gears.GearPair` under a transverse tangential load
    F_t [N] at the reference circle, an application factor K_A [-] and a mesh load factor
    K_gamma [-] (the pinion is the gear with fewer teeth, or the external gear of an internal
    pair; the face width is the narrower one's; C_R the mean of the gears' blank factors,
    :func:`pair_blank_factor`). A helical pair (its gears the transverse sections of
    :func:`.helical.transverse_section`) enters with its normal values: x_n, h_fP/m_n, alpha_n
    and beta, so that z_n = z/(cos^2(beta_b) cos(beta)) and the factor cos(beta) of c' apply
    (ISO 6336-1:2006, 9.3.2 and 9.3.1); eps_alpha is the transverse contact ratio."""
    g1, g2 = pair.gear1, pair.gear2
    ip, iw = _pinion_wheel(pair)
    p, w = (g1, g2) if ip == 1 else (g2, g1)
    b_mm = min(g1.face_width, g2.face_width) * 1e3
    C_R, _, cr_notes = pair_blank_factor(pair)
    iso = iso6336_stiffness(
        p.z, w.z, p.normal_x, w.normal_x, pair.contact_ratio,
        tangential_load * application_factor * mesh_load_factor / b_mm,
        dedendum_coeff=p.normal_dedendum_coeff, dedendum_coeff_2=w.normal_dedendum_coeff,
        pressure_angle_deg=math.degrees(g1.normal_pressure_angle),
        helix_angle_deg=math.degrees(pair.helix_angle), C_R=C_R,
        youngs_modulus_1=p.material.youngs_modulus,
        youngs_modulus_2=w.material.youngs_modulus, internal=getattr(pair, "internal", False),
        shift_names=(f"x{ip}", f"x{iw}"))
    if cr_notes:
        iso = replace(iso, notes=iso.notes + tuple(cr_notes))
    return iso


# ---- ISO 1328-1:1995 tolerances (accuracy grades) ------------------------------------------

#: ISO 1328-1:1995: limits of the reference-diameter classes [mm] (5 <= d <= 20, 20 < d <= 50,
#: ...); the tolerance formulas take the geometric mean of the class limits.
ISO1328_DIAMETER_LIMITS_MM = (5.0, 20.0, 50.0, 125.0, 280.0, 560.0, 1000.0, 1600.0, 2500.0,
                              4000.0, 6000.0, 8000.0, 10000.0)
#: ISO 1328-1:1995: limits of the (normal) module classes [mm].
ISO1328_MODULE_LIMITS_MM = (0.5, 2.0, 3.5, 6.0, 10.0, 16.0, 25.0, 40.0, 70.0)


def _class_mean(value: float, limits, what: str) -> float:
    """Geometric mean of the limits of the ISO 1328-1 class that holds ``value``."""
    if not limits[0] <= value <= limits[-1]:
        raise ValueError(f"{what} = {value:g} mm is outside {limits[0]:g} ... {limits[-1]:g} "
                         "mm, the range of the ISO 1328-1:1995 tolerances")
    for lo, hi in zip(limits[:-1], limits[1:]):
        if value <= hi:
            return math.sqrt(lo * hi)
    raise AssertionError("unreachable")


def _iso1328_round(value_um: float) -> float:
    """ISO 1328-1:1995 rounding of a tolerance: above 10 um to a whole um, from 5 to 10 um to
    0.5 um, below 5 um to 0.1 um (halves rounded up)."""
    step = 1.0 if value_um > 10.0 else (0.5 if value_um >= 5.0 else 0.1)
    return round(math.floor(value_um / step + 0.5) * step, 10)


@dataclass(frozen=True)
class Iso1328Tolerances:
    """ISO 1328-1:1995 tolerances of one gear for an accuracy grade [um]."""

    grade: int
    module_class_mm: float       # geometric mean of the module class limits
    diameter_class_mm: float     # geometric mean of the reference-diameter class limits
    single_pitch_um: float       # f_pt
    profile_form_um: float       # f_f_alpha
    total_profile_um: float      # F_alpha
    base_pitch_um: float         # f_pb = f_pt cos(alpha_t)


def iso1328_tolerances(grade: int, module_mm: float, diameter_mm: float,
                       transverse_pressure_angle_deg: float = 20.0) -> Iso1328Tolerances:
    """The single pitch, profile form and total profile tolerances of ISO 1328-1:1995.

    For grade 5: f_pt = 0.3 (m + 0.4 sqrt(d)) + 4, f_f_alpha = 2.5 sqrt(m) + 0.17 sqrt(d) + 0.5,
    F_alpha = 3.2 sqrt(m) + 0.22 sqrt(d) + 0.7 [um] with m, d [mm] the geometric means of their
    class limits; other grades Q multiply by 2^((Q - 5)/2); the results are rounded as
    :func:`_iso1328_round`. The base pitch tolerance is f_pb = f_pt cos(alpha_t).

    Parameters
    ----------
    grade : int
        Accuracy grade 0 ... 12.
    module_mm, diameter_mm : float
        Module and reference diameter [mm] (the magnitude for an internal gear).
    """
    if isinstance(grade, bool) or not float(grade).is_integer() or not 0 <= grade <= 12:
        raise ValueError(f"accuracy grade must be a whole number 0 ... 12 (ISO 1328-1:1995), "
                         f"got {grade!r}")
    m = _class_mean(module_mm, ISO1328_MODULE_LIMITS_MM, "the module")
    d = _class_mean(abs(diameter_mm), ISO1328_DIAMETER_LIMITS_MM, "the reference diameter")
    step = 2.0 ** (0.5 * (int(grade) - 5))
    f_pt = _iso1328_round((0.3 * (m + 0.4 * math.sqrt(d)) + 4.0) * step)
    f_fa = _iso1328_round((2.5 * math.sqrt(m) + 0.17 * math.sqrt(d) + 0.5) * step)
    F_a = _iso1328_round((3.2 * math.sqrt(m) + 0.22 * math.sqrt(d) + 0.7) * step)
    return Iso1328Tolerances(
        grade=int(grade), module_class_mm=m, diameter_class_mm=d, single_pitch_um=f_pt,
        profile_form_um=f_fa, total_profile_um=F_a,
        base_pitch_um=f_pt * math.cos(math.radians(transverse_pressure_angle_deg)))


# ---- running-in (ISO 6336-1 clause 8 and 6.5.4) --------------------------------------------

def running_in_allowance(deviation_um, heat_treatment: str, contact_fatigue_limit_MPa: float,
                         speed_m_per_s=0.0):
    """ISO 6336-1:2006, clause 8 (transverse load factors): the running-in allowance y_alpha
    [um] of one gear for a deviation f [um] (f_pb gives y_p, f_f_alpha gives y_f).

    * "through_hardened" (St, V, GGG perl./bai., GTS): y = 160/sigma_Hlim f, at most
      12800/sigma_Hlim for 5 < v <= 10 m/s and 6400/sigma_Hlim above 10 m/s;
    * "cast_iron" (GG, GGG ferr.): y = 0.275 f, at most 22 um for 5 < v <= 10 m/s and 11 um
      above 10 m/s;
    * "case_hardened" (Eh, IF, NT, NV): y = 0.075 f, at most 3 um.

    sigma_Hlim in N/mm^2; the pitch-line velocity v [m/s] may be an array (the result is one
    too). A pair takes the mean of its two gears' values (:meth:`IsoDynamicFactor.running_in`).
    """
    f = np.asarray(deviation_um, dtype=float)
    v = np.asarray(speed_m_per_s, dtype=float)
    if heat_treatment == "case_hardened":
        return np.minimum(0.075 * f, 3.0) + 0.0 * v
    if heat_treatment == "through_hardened":
        s = contact_fatigue_limit_MPa
        cap = np.where(v > 10.0, 6400.0 / s, np.where(v > 5.0, 12800.0 / s, np.inf))
        return np.minimum(160.0 / s * f, cap)
    if heat_treatment == "cast_iron":
        cap = np.where(v > 10.0, 11.0, np.where(v > 5.0, 22.0, np.inf))
        return np.minimum(0.275 * f, cap)
    raise ValueError(f"heat_treatment must be one of {', '.join(HEAT_TREATMENTS)}, got "
                     f"{heat_treatment!r}")


def running_in_tip_relief(contact_fatigue_limit_MPa: float) -> float:
    """ISO 6336-1:2006, 6.5.4: the tip relief worn in by running-in,
    C_ay = (sigma_Hlim/97 - 18.45)^2 / 18 + 1.5 [um] (sigma_Hlim in N/mm^2)."""
    return (contact_fatigue_limit_MPa / 97.0 - 18.45) ** 2 / 18.0 + 1.5


# ---- masses --------------------------------------------------------------------------------

def equivalent_mass_per_width(mean_diameter_mm: float, base_diameter_mm: float,
                              inner_diameter_mm: float, density_kg_per_mm3: float) -> float:
    """ISO 6336-1:2006, 6.5.9: the mass per face width of one gear referred to the line of
    action, m* = J*/r_b^2 = (pi/8) rho d_m^4 (1 - q^4)/d_b^2 [kg/mm], with d_m = (d_a + d_f)/2,
    q = d_i/d_m (a bored disc of the mean tooth diameter)."""
    q = inner_diameter_mm / mean_diameter_mm
    return (math.pi / 8.0 * density_kg_per_mm3 * mean_diameter_mm ** 4 * (1.0 - q ** 4)
            / base_diameter_mm ** 2)


# ---- the dynamic factor --------------------------------------------------------------------

#: the ranges of the resonance ratio N (ISO 6336-1:2006, 6.5.1)
KV_RANGES = ("subcritical", "main_resonance", "intermediate", "supercritical")


def dynamic_factor_coefficients(eps_gamma: float) -> dict[str, float]:
    """ISO 6336-1:2006, Table 8: C_v1 ... C_v7 for the total contact ratio eps_gamma > 1.

    1 < eps_gamma <= 2: C_v1 = 0.32, C_v2 = 0.34, C_v3 = 0.23, C_v4 = 0.90, C_v5 = 0.47,
    C_v6 = 0.47; eps_gamma > 2: C_v2 = 0.57/(eps_gamma - 0.3), C_v3 = 0.096/(eps_gamma - 1.56),
    C_v4 = (0.57 - 0.05 eps_gamma)/(eps_gamma - 1.44), C_v6 = 0.12/(eps_gamma - 1.74) (C_v1,
    C_v5 as before); C_v7 = 0.75 for eps_gamma <= 1.5, 0.125 sin(pi (eps_gamma - 2)) + 0.875 for
    1.5 < eps_gamma <= 2.5, 1.0 above.
    """
    e = float(eps_gamma)
    if not e > 1.0:
        raise ValueError(f"the total contact ratio eps_gamma = {e:g} must exceed 1 for the "
                         "ISO 6336-1 dynamic factor")
    c = {"C_v1": 0.32, "C_v5": 0.47}
    if e <= 2.0:
        c.update(C_v2=0.34, C_v3=0.23, C_v4=0.90, C_v6=0.47)
    else:
        c.update(C_v2=0.57 / (e - 0.3), C_v3=0.096 / (e - 1.56),
                 C_v4=(0.57 - 0.05 * e) / (e - 1.44), C_v6=0.12 / (e - 1.74))
    c["C_v7"] = 0.75 if e <= 1.5 else (0.125 * math.sin(math.pi * (e - 2.0)) + 0.875
                                       if e <= 2.5 else 1.0)
    return {k: c[k] for k in ("C_v1", "C_v2", "C_v3", "C_v4", "C_v5", "C_v6", "C_v7")}


@dataclass(frozen=True)
class IsoDynamicFactor:
    """ISO 6336-1:2006 method B dynamic factor K_v of a gear pair, with every factor.

    ``dynamic_factor(speed_rpm)`` gives K_v at driving-gear speeds [rpm] (vectorised);
    ``factors(speed_rpm)`` every speed-dependent factor; ``as_dict()`` a JSON-ready summary.
    The deviations may be missing (``missing`` says which keys would give them): then the
    resonance speed and the coefficients are known, K_v is not.
    """

    teeth_1: int                       # z of the driving gear (n_E1 and N are its speeds)
    reduced_mass_kg_per_mm: float      # m_red per face width
    equivalent_masses_kg_per_mm: tuple  # (m1*, m2*); m2* = inf for an internal gear
    c_prime_N_per_mm_um: float
    c_gamma_alpha_N_per_mm_um: float
    resonance_speed_rpm: float         # n_E1
    specific_load_N_per_mm: float      # F_t K_A K_gamma / b
    application_factor: float
    mesh_load_factor: float
    N_S: float
    eps_gamma: float
    C_v: dict
    tip_relief_um: float               # C_a
    running_in_tip_relief_um: float    # C_ay, for information
    heat_treatments: tuple             # of gear 1, gear 2
    contact_fatigue_limits_MPa: tuple  # of gear 1, gear 2
    pitch_line_speed_per_rpm: float    # v [m/s] of the reference circle per rpm of gear 1
    pitch_deviation_um: float | None = None    # f_pb of the pair (the larger)
    profile_deviation_um: float | None = None  # f_f_alpha of the pair (the larger)
    deviation_source: str = ""
    missing: str = ""
    notes: tuple = field(default=())

    # ---- speed -> N --------------------------------------------------------------------------
    def resonance_ratio(self, speed_rpm):
        """N = n1/n_E1 [-] (ISO 6336-1:2006, 6.5.2)."""
        return np.asarray(speed_rpm, dtype=float) / self.resonance_speed_rpm

    def range_of(self, N) -> np.ndarray:
        """The range of each resonance ratio: one of :data:`KV_RANGES` (6.5.1)."""
        N = np.asarray(N, dtype=float)
        return np.where(N <= self.N_S, KV_RANGES[0],
                        np.where(N <= 1.15, KV_RANGES[1],
                                 np.where(N < 1.5, KV_RANGES[2], KV_RANGES[3])))

    # ---- running-in and the B factors ----------------------------------------------------
    def _need_deviations(self):
        if self.pitch_deviation_um is None or self.profile_deviation_um is None:
            raise ValueError(self.missing or "the pitch and profile deviations are not given")

    def running_in(self, speed_rpm=0.0):
        """(y_p, y_f) [um] at driving-gear speeds [rpm]: the mean of the two gears'
        :func:`running_in_allowance` for the pair's f_pb and f_f_alpha."""
        self._need_deviations()
        v = np.asarray(speed_rpm, dtype=float) * self.pitch_line_speed_per_rpm
        yp = sum(running_in_allowance(self.pitch_deviation_um, h, s, v) for h, s in
                 zip(self.heat_treatments, self.contact_fatigue_limits_MPa)) / 2.0
        yf = sum(running_in_allowance(self.profile_deviation_um, h, s, v) for h, s in
                 zip(self.heat_treatments, self.contact_fatigue_limits_MPa)) / 2.0
        return yp, yf

    def factors(self, speed_rpm) -> dict:
        """Every speed-dependent factor at driving-gear speeds [rpm], as arrays: N, range,
        y_p_um, y_f_um, f_pb_eff_um, f_f_eff_um, B_p, B_f, B_k, K_v_subcritical (N K + 1),
        K_v_main_resonance, K_v_supercritical, K_v."""
        speed = np.asarray(speed_rpm, dtype=float)
        N = self.resonance_ratio(speed)
        yp, yf = self.running_in(speed)
        c, w, cv = self.c_prime_N_per_mm_um, self.specific_load_N_per_mm, self.C_v
        # ISO 6336-1:2006, 6.5.4: effective deviations after running-in and B_p, B_f, B_k
        fpb_eff = np.maximum(self.pitch_deviation_um - yp, 0.0)
        ff_eff = np.maximum(self.profile_deviation_um - yf, 0.0)
        B_p = c * fpb_eff / w
        B_f = c * ff_eff / w
        B_k = abs(1.0 - c * self.tip_relief_um / w) + 0.0 * N
        # subcritical (6.5.4), main resonance (6.5.5), supercritical (6.5.6)
        K = cv["C_v1"] * B_p + cv["C_v2"] * B_f + cv["C_v3"] * B_k
        kv_sub = N * K + 1.0
        kv_main = cv["C_v1"] * B_p + cv["C_v2"] * B_f + cv["C_v4"] * B_k + 1.0
        kv_super = cv["C_v5"] * B_p + cv["C_v6"] * B_f + cv["C_v7"]
        # intermediate (6.5.7): linear in N between K_v(1.15) (main) and K_v(1.5) (super)
        kv_mid = kv_super + (kv_main - kv_super) * (1.5 - N) / 0.35
        rng = self.range_of(N)
        kv = np.select([rng == KV_RANGES[0], rng == KV_RANGES[1], rng == KV_RANGES[2]],
                       [kv_sub, kv_main, kv_mid], kv_super)
        return {"N": N, "range": rng, "y_p_um": yp, "y_f_um": yf, "f_pb_eff_um": fpb_eff,
                "f_f_eff_um": ff_eff, "B_p": B_p, "B_f": B_f, "B_k": B_k,
                "K_v_subcritical": kv_sub, "K_v_main_resonance": kv_main,
                "K_v_supercritical": kv_super, "K_v": kv}

    def dynamic_factor(self, speed_rpm):
        """K_v [-] at driving-gear speeds [rpm] (an array like ``speed_rpm``; a float for a
        number)."""
        kv = self.factors(speed_rpm)["K_v"]
        return float(kv) if np.ndim(kv) == 0 else kv

    def as_dict(self, speed_rpm: float | None = None) -> dict:
        """JSON-ready summary: n_E1, m_red, the load, N_S, C_v1 ... C_v7, the deviations and
        running-in (at low speed, v <= 5 m/s), B_p, B_f, B_k and the K_v of the main resonance
        and supercritical ranges; with ``speed_rpm`` also N, the range and K_v there."""
        m1, m2 = self.equivalent_masses_kg_per_mm
        out = {
            "method": "ISO 6336-1:2006, 6.5 (method B)",
            "speeds": "of the driving gear (gear 1)",
            "resonance_speed_n_E1_rpm": self.resonance_speed_rpm,
            "teeth_driving_gear_z1": self.teeth_1,
            "reduced_mass_m_red_kg_per_mm": self.reduced_mass_kg_per_mm,
            "equivalent_mass_gear_1_kg_per_mm": m1,
            "equivalent_mass_gear_2_kg_per_mm": None if math.isinf(m2) else m2,
            "single_tooth_stiffness_c_prime_N_per_mm_um": self.c_prime_N_per_mm_um,
            "mesh_stiffness_c_gamma_alpha_N_per_mm_um": self.c_gamma_alpha_N_per_mm_um,
            "specific_load_Ft_KA_Kgamma_over_b_N_per_mm": self.specific_load_N_per_mm,
            "application_factor_K_A": self.application_factor,
            "mesh_load_factor_K_gamma": self.mesh_load_factor,
            "N_S": self.N_S, "eps_gamma": self.eps_gamma, **self.C_v,
            "tip_relief_C_a_um": self.tip_relief_um,
            "running_in_tip_relief_C_ay_um": self.running_in_tip_relief_um,
            "heat_treatment": list(self.heat_treatments),
            "contact_fatigue_limit_sigma_Hlim_MPa": list(self.contact_fatigue_limits_MPa),
            "notes": list(self.notes),
        }
        if self.missing:
            out["missing"] = self.missing
            return out
        f = self.factors(0.0)
        out.update({
            "deviations": self.deviation_source,
            "pitch_deviation_f_pb_um": self.pitch_deviation_um,
            "profile_deviation_f_falpha_um": self.profile_deviation_um,
            "running_in_y_p_um": float(f["y_p_um"]), "running_in_y_f_um": float(f["y_f_um"]),
            "f_pb_eff_um": float(f["f_pb_eff_um"]), "f_f_eff_um": float(f["f_f_eff_um"]),
            "B_p": float(f["B_p"]), "B_f": float(f["B_f"]), "B_k": float(f["B_k"]),
            "K_v_main_resonance": float(f["K_v_main_resonance"]),
            "K_v_supercritical": float(f["K_v_supercritical"]),
            "running_in_note": "y_p, y_f and the B factors at v <= 5 m/s (the speed limits of "
                               "y_alpha apply above it for through-hardened and cast-iron gears)",
        })
        if speed_rpm is not None:
            g = self.factors(float(speed_rpm))
            out["at_reference_speed"] = {
                "speed_rpm": float(speed_rpm), "N": float(g["N"]), "range": str(g["range"]),
                "pitch_line_velocity_m_per_s": float(speed_rpm) * self.pitch_line_speed_per_rpm,
                "running_in_y_p_um": float(g["y_p_um"]),
                "running_in_y_f_um": float(g["y_f_um"]),
                "B_p": float(g["B_p"]), "B_f": float(g["B_f"]), "B_k": float(g["B_k"]),
                "K_v": float(g["K_v"])}
        return out


def iso6336_dynamic_factor(*, teeth_1: int, c_prime: float, c_gamma_alpha: float,
                           equivalent_masses_kg_per_mm: tuple, eps_gamma: float,
                           specific_load: float, pitch_deviation_um: float | None = None,
                           profile_deviation_um: float | None = None, tip_relief_um: float = 0.0,
                           heat_treatments=("case_hardened", "case_hardened"),
                           contact_fatigue_limits_MPa=(1500.0, 1500.0),
                           pitch_line_speed_per_rpm: float = 0.0,
                           application_factor: float = 1.0, mesh_load_factor: float = 1.0,
                           deviation_source: str = "", missing: str = "") -> IsoDynamicFactor:
    """ISO 6336-1:2006 method B (6.5): the dynamic factor of a pair from its ISO quantities.

    Parameters
    ----------
    teeth_1 : int
        Teeth of the driving gear; n_E1 and N refer to its speed (ISO writes them with the
        pinion's, the same ratio N).
    c_prime, c_gamma_alpha : float
        Single and mesh stiffness [N/(mm um)] (:func:`iso6336_stiffness`).
    equivalent_masses_kg_per_mm : (float, float)
        m1*, m2* [kg/mm] (:func:`equivalent_mass_per_width`); ``inf`` for a gear of infinite
        mass (the internal gear of a pair, 6.5.8).
    eps_gamma : float
        Total contact ratio [-] (eps_alpha for spur gears).
    specific_load : float
        F_t K_A K_gamma / b [N/mm].
    pitch_deviation_um, profile_deviation_um : float or None
        f_pb and f_f_alpha of the pair [um] (the larger of the two gears'); None: unknown
        (``missing`` says what would give them).
    tip_relief_um : float
        Design tip relief C_a [um] of B_k (0: none).
    heat_treatments, contact_fatigue_limits_MPa : pairs
        Material classes and sigma_Hlim [N/mm^2] of the two gears (running-in,
        :func:`running_in_allowance`; C_ay is the mean of :func:`running_in_tip_relief`).
    pitch_line_speed_per_rpm : float
        Reference-circle velocity [m/s] per rpm of gear 1 (for the speed limits of y_alpha).

    Returns
    -------
    IsoDynamicFactor
        m_red = m1* m2*/(m1* + m2*) (6.5.2; m1* when m2* is infinite); n_E1 = 30 000/(pi z1)
        sqrt(c_gamma_alpha/m_red) [rpm] (6.5.2); N_S = 0.5 + 0.35 sqrt(F_t K_A/(100 b)) below
        100 N/mm, else 0.85 (6.5.3); C_v1 ... C_v7 (Table 8).
    """
    m1, m2 = (float(m) for m in equivalent_masses_kg_per_mm)
    m_red = m1 if math.isinf(m2) else (m2 if math.isinf(m1) else m1 * m2 / (m1 + m2))
    n_E1 = 30000.0 / (math.pi * teeth_1) * math.sqrt(c_gamma_alpha / m_red)
    w = float(specific_load)
    N_S = 0.5 + 0.35 * math.sqrt(w / 100.0) if w < 100.0 else 0.85
    notes = []
    if w < 100.0:
        notes.append(f"specific load {w:.4g} N/mm < 100 N/mm: N_S = 0.5 + 0.35 "
                     f"sqrt(F_t K_A K_gamma/(100 b)) = {N_S:.4g}")
    notes.append("ISO 6336-1 advises against running in the main resonance range "
                 f"{N_S:.3g} < N <= 1.15 (n1 = {N_S * n_E1:.5g} ... {1.15 * n_E1:.5g} rpm)")
    C_ay = 0.5 * sum(running_in_tip_relief(s) for s in contact_fatigue_limits_MPa)
    return IsoDynamicFactor(
        teeth_1=int(teeth_1), reduced_mass_kg_per_mm=m_red, equivalent_masses_kg_per_mm=(m1, m2),
        c_prime_N_per_mm_um=float(c_prime), c_gamma_alpha_N_per_mm_um=float(c_gamma_alpha),
        resonance_speed_rpm=n_E1, specific_load_N_per_mm=w,
        application_factor=float(application_factor), mesh_load_factor=float(mesh_load_factor),
        N_S=N_S, eps_gamma=float(eps_gamma), C_v=dynamic_factor_coefficients(eps_gamma),
        tip_relief_um=float(tip_relief_um), running_in_tip_relief_um=C_ay,
        heat_treatments=tuple(heat_treatments),
        contact_fatigue_limits_MPa=tuple(float(s) for s in contact_fatigue_limits_MPa),
        pitch_line_speed_per_rpm=float(pitch_line_speed_per_rpm),
        pitch_deviation_um=None if pitch_deviation_um is None else float(pitch_deviation_um),
        profile_deviation_um=None if profile_deviation_um is None
        else float(profile_deviation_um),
        deviation_source=deviation_source, missing=missing, notes=tuple(notes))


def pair_equivalent_masses(pair) -> tuple[float, float]:
    """(m1*, m2*) [kg/mm] of a :class:`~.gears.GearPair` (:func:`equivalent_mass_per_width`,
    bored discs of the mean tooth diameter (d_a + d_f)/2 with the bore as d_i); the internal
    gear of a pair is taken as of infinite mass (``inf``), as ISO 6336-1 (6.5.8) takes the ring
    gear of a planetary stage."""
    out = []
    for g in (pair.gear1, pair.gear2):
        if g.internal:
            out.append(math.inf)
            continue
        out.append(equivalent_mass_per_width(
            (g.tip_radius + g.root_radius) * 1e3, 2e3 * g.base_radius, g.bore_diameter * 1e3,
            g.material.density * 1e-9))
    return out[0], out[1]


def pair_iso_dynamic_factor(pair, tangential_load: float, application_factor: float = 1.0,
                            mesh_load_factor: float = 1.0, accuracy_grade: int | None = None,
                            pitch_deviation: float | None = None,
                            profile_deviation: float | None = None, tip_relief: float = 0.0,
                            missing: str = "") -> IsoDynamicFactor:
    """ISO 6336-1 method B dynamic factor of a :class:`~.gears.GearPair` (eps_gamma = eps_alpha
    + eps_beta; spur: eps_alpha) under a tangential load F_t [N] at the reference circle.

    The deviations: ``accuracy_grade`` (ISO 1328-1:1995, :func:`iso1328_tolerances` of each gear,
    the larger f_pb = f_pt cos(alpha) and f_f_alpha of the two), or ``pitch_deviation`` f_pb and
    ``profile_deviation`` f_f_alpha [m]; neither: K_v unknown (``missing`` says why).
    ``tip_relief`` C_a [m]. Materials (running-in) from each gear's
    :class:`~.material.Material`.
    """
    g1, g2 = pair.gear1, pair.gear2
    b_mm = min(g1.face_width, g2.face_width) * 1e3
    iso = pair_iso_stiffness(pair, tangential_load, application_factor, mesh_load_factor)
    fpb = ffa = None
    source = ""
    if accuracy_grade is not None:
        tol = [iso1328_tolerances(accuracy_grade, g.normal_module * 1e3, 2e3 * g.reference_radius,
                                  math.degrees(g.pressure_angle)) for g in (g1, g2)]
        fpb = max(t.base_pitch_um for t in tol)
        ffa = max(t.profile_form_um for t in tol)
        source = (f"accuracy grade {int(accuracy_grade)} (ISO 1328-1:1995): f_pt "
                  f"{tol[0].single_pitch_um:g}/{tol[1].single_pitch_um:g} um, f_f_alpha "
                  f"{tol[0].profile_form_um:g}/{tol[1].profile_form_um:g} um (gear 1/2)")
    elif pitch_deviation is not None and profile_deviation is not None:
        fpb, ffa = pitch_deviation * 1e6, profile_deviation * 1e6
        source = "pitch_deviation and profile_deviation"
    return iso6336_dynamic_factor(
        teeth_1=g1.z, c_prime=iso.c_prime, c_gamma_alpha=iso.c_gamma_alpha,
        equivalent_masses_kg_per_mm=pair_equivalent_masses(pair),
        eps_gamma=pair.total_contact_ratio,
        specific_load=tangential_load * application_factor * mesh_load_factor / b_mm,
        pitch_deviation_um=fpb, profile_deviation_um=ffa, tip_relief_um=tip_relief * 1e6,
        heat_treatments=(g1.material.heat_treatment, g2.material.heat_treatment),
        contact_fatigue_limits_MPa=(g1.material.contact_fatigue_limit * 1e-6,
                                    g2.material.contact_fatigue_limit * 1e-6),
        pitch_line_speed_per_rpm=math.pi * 2 * g1.reference_radius / 60.0,
        application_factor=application_factor, mesh_load_factor=mesh_load_factor,
        deviation_source=source, missing="" if fpb is not None else (missing or
        "the pitch and profile deviations are not given"))
