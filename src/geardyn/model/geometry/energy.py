"""Time-varying mesh stiffness of a spur gear pair by the potential-energy method.

One tooth is a non-uniform cantilever along its centreline, clamped where it meets the root
circle and loaded at the contact point by the normal force along the line of action. Its
compliances (:func:`tooth_compliance`) are the energy integrals of bending, shear and axial
compression (Yang & Lin 1987; Tian 2004), evaluated by Gauss-Legendre quadrature in the
profile pressure angle, down to the root circle when it lies outside the base circle, or to
the base circle and then along a straight flank (parallel to the centreline or radial) when it
lies inside (Chaari et al. 2009; Wan et al. 2014); plus the fillet-foundation compliance of
Sainsot, Velex & Duverger (2004) (:func:`fillet_compliance`, :data:`SAINSOT_COEFFS`). One pair
adds the Hertzian contact compliance of Yang & Lin (1987) (:func:`hertz_stiffness`) and both
teeth (:func:`pair_compliances`); the mesh stiffness sums the pairs in contact over the mesh
cycle (:func:`mesh_stiffness`), and :func:`stiffness_cycle` gives its exact mean and Fourier
harmonics (Gauss-Legendre on each contact zone, no aliasing) as a
:class:`MeshStiffnessCycle`.

The functions take a :class:`~.gears.GearGeometry` or a :class:`~.gears.GearPair`; the classes'
methods of the same names call them. Formulas, references and validation: ``docs/geometry.md``,
section 4 and the references listed there.

- D.C.H. Yang, J.Y. Lin (1987), J. Mech. Trans. Autom. Des. 109, 189-196.
- X. Tian (2004), MSc thesis, University of Alberta (shear energy).
- P. Sainsot, P. Velex, O. Duverger (2004), J. Mech. Des. 126, 748-752 (Table 1).
- F. Chaari, T. Fakhfakh, M. Haddar (2009), Eur. J. Mech. A/Solids 28, 461-468.
- Z. Wan, H. Cao, Y. Zi, W. He, Z. He (2014), Eng. Fail. Anal. 42, 157-177.

Conventions: SI units (m, N, Pa, rad). The roll length rho of a gear is the distance of the
contact point from the tangent point of its base circle on the line of action; the mesh phase
theta [rad] is 0 when a new tooth pair enters contact.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from .involute import involute

#: Sainsot, Velex & Duverger (2004), Table 1: X*(h_f, theta_f) = A/theta_f^2 + B h_f^2 +
#: C h_f/theta_f + D/theta_f + E h_f + F for X* = L*, M*, P*, Q*.
SAINSOT_COEFFS = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}

_GL_INVOLUTE = np.polynomial.legendre.leggauss(40)
_GL_BASE = np.polynomial.legendre.leggauss(16)
_GL_ZONE = np.polynomial.legendre.leggauss(96)


# ---- one tooth -----------------------------------------------------------------------------

def root_section(gear, below_base: str = "parallel") -> tuple[float, float]:
    """(y_root, h_root) [m]: centreline height and half-thickness where the tooth meets
    the root circle (the clamped end of the tooth beam).

    Root circle outside the base circle: the involute meets the root circle. Inside: the
    flank below the base circle is a straight line, parallel to the centreline
    (``"parallel"``, constant half-thickness r_b sin(alpha_2), as in Chaari et al. 2009 and
    Wan et al. 2014) or radial (``"radial"``).
    """
    rb, rf, a2 = gear.base_radius, gear.root_radius, gear.base_half_angle
    if rf >= rb:
        psi = float(gear.half_angle(rf))
        return rf * math.cos(psi), rf * math.sin(psi)
    if below_base == "radial":
        return rf * math.cos(a2), rf * math.sin(a2)
    hb = rb * math.sin(a2)
    return math.sqrt(rf ** 2 - hb ** 2), hb


def tooth_compliance(gear, rho, beam_modulus: float | None = None,
                     below_base: str = "parallel") -> dict[str, np.ndarray]:
    """Compliances [m/N] of one tooth of ``gear`` loaded along the line of action.

    Parameters
    ----------
    gear : GearGeometry
    rho : array_like
        Roll length [m]: distance of the contact point from the tangent point of this
        gear's base circle on the line of action (contact radius sqrt(r_b^2 + rho^2)).
    beam_modulus : float, optional
        Modulus of the tooth beam [Pa]: E (plane stress, default) or E/(1-nu^2).
    below_base : {"parallel", "radial"}
        Flank shape between the base and the root circle (see :func:`root_section`).

    Returns
    -------
    dict
        ``bending``, ``shear``, ``axial`` (Yang & Lin 1987; Tian 2004, integrated along
        the tooth centreline from the root to the contact point) and ``fillet`` (Sainsot
        et al. 2004) compliances [m/N], each an array like ``rho``.
    """
    rho = np.atleast_1d(np.asarray(rho, dtype=float))
    E = gear.material.youngs_modulus if beam_modulus is None else beam_modulus
    G = gear.material.shear_modulus
    L = gear.face_width
    rb, rf, a2 = gear.base_radius, gear.root_radius, gear.base_half_angle
    alpha_c = np.arctan(rho / rb)                      # pressure angle at the contact
    alpha1 = rho / rb - a2                             # load angle to the section normal
    r_c = np.hypot(rb, rho)
    psi_c = a2 - involute(alpha_c)
    yc = (r_c * np.cos(psi_c))[:, None]
    hc = (r_c * np.sin(psi_c))[:, None]
    ca = np.cos(alpha1)[:, None]
    sa = np.sin(alpha1)[:, None]

    def integrands(y, h, dy):
        mom = (yc - y) * ca - hc * sa                  # bending moment / F
        fb = 3.0 * mom ** 2 / (2.0 * E * L * h ** 3)
        fs = 1.2 * ca ** 2 / (2.0 * G * L * h)
        fa = sa ** 2 / (2.0 * E * L * h)
        return (fb * dy, fs * dy, fa * dy)

    # involute part, in the profile pressure angle a from a0 to alpha_c
    a0 = 0.0 if rf <= rb else math.acos(rb / rf)
    xg, wg = _GL_INVOLUTE
    half = (alpha_c - a0)[:, None] / 2.0
    a = a0 + half * (xg[None, :] + 1.0)
    w = half * wg[None, :]
    r = rb / np.cos(a)
    psi = a2 - involute(a)
    y = r * np.cos(psi)
    h = r * np.sin(psi)
    dyda = rb * np.tan(a) / np.cos(a) * (np.cos(psi) + np.sin(psi) * np.tan(a))
    parts = [np.sum(f * w, axis=1) for f in integrands(y, h, dyda)]

    y_root, _ = root_section(gear, below_base)
    if rf < rb:                                        # straight flank below the base circle
        xb, wb = _GL_BASE
        yb = rb * math.cos(a2)
        yy = y_root + (yb - y_root) * (xb + 1.0) / 2.0
        ww = (yb - y_root) / 2.0 * wb
        hh = (np.full_like(yy, rb * math.sin(a2)) if below_base == "parallel"
              else yy * math.tan(a2))
        extra = integrands(yy[None, :], hh[None, :], 1.0)
        parts = [p + np.sum(f * ww[None, :], axis=1) for p, f in zip(parts, extra)]

    return {"bending": parts[0], "shear": parts[1], "axial": parts[2],
            "fillet": fillet_compliance(gear, rho)}


def fillet_theta(gear) -> float:
    """theta_f [rad]: half the angle the tooth root subtends on the root circle."""
    _, h_root = root_section(gear)
    return math.asin(min(h_root / gear.root_radius, 1.0))


def sainsot_coefficients(gear) -> dict[str, float]:
    """L*, M*, P*, Q* of Sainsot et al. (2004) for h_f = r_f/r_int and theta_f."""
    if not gear.bore_diameter > 0:
        raise ConfigError("the fillet-foundation model needs a bore diameter > 0")
    hf = gear.root_radius / (gear.bore_diameter / 2)
    th = fillet_theta(gear)
    out = {}
    for k, (A, B, C, D, E, F) in SAINSOT_COEFFS.items():
        out[k] = A / th ** 2 + B * hf ** 2 + C * hf / th + D / th + E * hf + F
    return out


def fillet_compliance(gear, rho) -> np.ndarray:
    """Fillet-foundation compliance 1/k_f [m/N] (Sainsot, Velex & Duverger 2004).

    1/k_f = cos^2(alpha_m)/(E L) [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2 alpha_m)]
    with alpha_m the load angle, u_f the distance from the root circle to the point where
    the line of action crosses the tooth centreline (r_b / cos(alpha_m) from the gear
    centre), and S_f = 2 r_f theta_f.
    """
    rho = np.atleast_1d(np.asarray(rho, dtype=float))
    c = sainsot_coefficients(gear)
    rb, rf = gear.base_radius, gear.root_radius
    am = rho / rb - gear.base_half_angle
    uf = rb / np.cos(am) - rf
    sf = 2.0 * rf * fillet_theta(gear)
    u = uf / sf
    E, L = gear.material.youngs_modulus, gear.face_width
    return np.cos(am) ** 2 / (E * L) * (c["L"] * u ** 2 + c["M"] * u
                                        + c["P"] * (1.0 + c["Q"] * np.tan(am) ** 2))


# ---- one tooth pair and the mesh -----------------------------------------------------------

@dataclass(frozen=True)
class MeshStiffnessCycle:
    """Mesh stiffness over one mesh cycle (potential-energy method).

    Attributes
    ----------
    phase : ndarray
        Mesh phase theta [rad] in [0, 2 pi); 0 = a new pair enters contact at point A.
    stiffness : ndarray
        k(theta) [N/m].
    n_pairs : ndarray of int
        Tooth pairs in contact.
    mean : float
        k_m [N/m] (exact mean, piecewise Gauss-Legendre over the contact zones).
    harmonics : tuple of (order, amplitude [N/m], phase [rad])
        k(theta) = k_m + sum a_n cos(n theta + phi_n).
    zone_boundaries : tuple of float
        Phases [rad] where the number of pairs changes (0 and one more for 1 < eps < 2).
    """

    phase: np.ndarray
    stiffness: np.ndarray
    n_pairs: np.ndarray
    mean: float
    harmonics: tuple[tuple[int, float, float], ...]
    zone_boundaries: tuple[float, ...]

    def fourier(self, phase, n_harmonics: int | None = None) -> np.ndarray:
        """The truncated Fourier series of k [N/m] at ``phase`` [rad]."""
        phase = np.asarray(phase, dtype=float)
        out = np.full_like(phase, self.mean)
        for n, a, p in self.harmonics[:n_harmonics]:
            out = out + a * np.cos(n * phase + p)
        return out


def hertz_stiffness(pair) -> float:
    """k_h = pi b E* / 2 [N/m], 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2 (Yang & Lin 1987;
    = pi E b / (4 (1 - nu^2)) for one material)."""
    m1, m2 = pair.gear1.material, pair.gear2.material
    inv = ((1 - m1.poisson_ratio ** 2) / m1.youngs_modulus
           + (1 - m2.poisson_ratio ** 2) / m2.youngs_modulus)
    return math.pi * min(pair.gear1.face_width, pair.gear2.face_width) / (2.0 * inv)


def tooth_beam_modulus(pair, g) -> float:
    """Modulus [Pa] of gear ``g``'s tooth beams in ``pair``: E, or E/(1 - nu^2) in plane
    strain."""
    E, nu = g.material.youngs_modulus, g.material.poisson_ratio
    return E / (1 - nu ** 2) if pair.plane_strain else E


def pair_compliances(pair, roll1) -> dict[str, np.ndarray]:
    """Compliances [m/N] of one tooth pair at roll lengths ``roll1`` [m] of gear 1.

    Keys ``hertz``, ``bending_1``, ``shear_1``, ``axial_1``, ``fillet_1``, the same with
    ``_2``, and ``total``. External gears only (the tooth of an internal gear is not
    modelled): an internal pair raises :class:`~geardyn.errors.ConfigError`.
    """
    if getattr(pair, "internal", False):
        raise ConfigError("the potential-energy tooth model is for external gears; the "
                          "internal gear's tooth is not modelled (use the ISO 6336-1 stiffness)")
    roll1 = np.atleast_1d(np.asarray(roll1, dtype=float))
    roll2 = pair.line_of_action_length - roll1
    out = {"hertz": np.full_like(roll1, 1.0 / hertz_stiffness(pair))}
    for i, g, rho in ((1, pair.gear1, roll1), (2, pair.gear2, roll2)):
        comp = tooth_compliance(g, rho, tooth_beam_modulus(pair, g), pair.below_base)
        for k, v in comp.items():
            out[f"{k}_{i}"] = v
    out["total"] = sum(out.values())
    return out


def pair_stiffness(pair, roll1) -> np.ndarray:
    """Stiffness [N/m] of one tooth pair at roll lengths ``roll1`` [m] of gear 1."""
    return 1.0 / pair_compliances(pair, roll1)["total"]


def _stiffness_at(pair, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """k [N/m] and pairs in contact at arc positions s [m] in [0, p_b) of the cycle."""
    pb, start, end = pair.base_pitch, pair.roll_start, pair.roll_end
    k = np.zeros_like(s)
    n = np.zeros(s.shape, dtype=int)
    for j in range(math.ceil(pair.contact_ratio) + 1):
        roll = start + s + j * pb
        on = roll <= end * (1 + 1e-12)
        if np.any(on):  # through the pair's method: a pair may bring its own stiffness law
            k[on] += pair.pair_stiffness(roll[on])
            n[on] += 1
    return k, n


def mesh_stiffness(pair, phase) -> tuple[np.ndarray, np.ndarray]:
    """Mesh stiffness k(theta) [N/m] and pairs in contact at mesh phases [rad]."""
    phase = np.asarray(phase, dtype=float)
    s = np.mod(phase, 2 * math.pi) / (2 * math.pi) * pair.base_pitch
    k, n = _stiffness_at(pair, s.ravel())
    return k.reshape(phase.shape), n.reshape(phase.shape)


def stiffness_cycle(pair, n_harmonics: int = 10, n_points: int = 720) -> MeshStiffnessCycle:
    """k over one mesh cycle, its exact mean and first ``n_harmonics`` Fourier terms."""
    bounds = list(pair.zone_boundaries) + [2 * math.pi]
    xg, wg = _GL_ZONE
    th_all, w_all = [], []
    for lo, hi in itertools.pairwise(bounds):
        th_all.append(lo + (hi - lo) * (xg + 1) / 2)
        w_all.append((hi - lo) / 2 * wg)
    th = np.concatenate(th_all)
    w = np.concatenate(w_all)
    k, _ = mesh_stiffness(pair, th)
    mean = float(np.sum(w * k) / (2 * math.pi))
    harm = []
    for n in range(1, n_harmonics + 1):
        cn = np.sum(w * k * np.exp(-1j * n * th)) / (2 * math.pi)
        harm.append((n, float(2 * abs(cn)), float(np.angle(cn))))
    phase = np.linspace(0.0, 2 * math.pi, n_points, endpoint=False)
    kk, nn = mesh_stiffness(pair, phase)
    return MeshStiffnessCycle(phase=phase, stiffness=kk, n_pairs=nn, mean=mean,
                              harmonics=tuple(harm), zone_boundaries=tuple(bounds[:-1]))


def check_fillet_fit(pair, where: str = "[geometry]") -> None:
    """Refuse a pair whose Sainsot fillet-foundation fit gives a non-positive coefficient."""
    for i, g in ((1, pair.gear1), (2, pair.gear2)):
        c = sainsot_coefficients(g)
        if min(c.values()) <= 0:
            raise ConfigError(f"{where}: the Sainsot fillet-foundation fit gives a "
                              f"non-positive coefficient for gear {i} ({c}); check "
                              f"'bore_diameter_{i}'")
