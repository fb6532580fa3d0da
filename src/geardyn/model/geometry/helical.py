"""Helical gear pairs: the transverse section, the overlap ratio and the mesh stiffness over the
mesh cycle from the contact lines.

A helical gear is represented by its **transverse section**, a spur gear
(:func:`transverse_section`): transverse module m_t = m_n/cos(beta), transverse pressure angle
tan(alpha_t) = tan(alpha_n)/cos(beta), and the profile shift, addendum, dedendum and tool tip
radius coefficients times cos(beta) (so that, times m_t, they give the heights m_n x, m_n h_a*,
... of the normal section). Its involute geometry (:mod:`.gears`: radii, working transverse
pressure angle alpha_wt, centre distance, path of contact, eps_alpha) is then that of ISO
21771 for helical gears; the base helix angle is sin(beta_b) = sin(beta) cos(alpha_n), the
overlap ratio eps_beta = b sin(beta)/(pi m_n) and the total contact ratio eps_gamma = eps_alpha
+ eps_beta (:class:`~.gears.GearPair`).

**Contact lines.** In the plane of action (the transverse path of contact, length g_alpha =
eps_alpha p_bt, times the face width b) the contact lines are straight, inclined at beta_b to
the axis, one transverse base pitch p_bt apart. With tau = theta/(2 pi) the mesh phase in
cycles (0: a contact line enters the plane of action at the corner A, face y = 0), u = s/p_bt
along the path and v = y tan(beta_b)/p_bt across the face (0 <= v <= eps_beta), line j lies on
u = tau + j - v and its length in the plane of action is

    L(tau) = b/(eps_beta cos(beta_b)) sum_j |[0, eps_beta] and [tau + j - eps_alpha, tau + j]|

(:func:`contact_line_length`): piecewise linear, mean b eps_alpha/cos(beta_b), and for a spur
pair (eps_beta -> 0) b times the number of pairs in contact. It is the periodised convolution
of two boxes of widths eps_alpha and eps_beta, so its Fourier coefficients are closed forms
(:func:`contact_line_harmonics`):

    c_n / c_0 = sinc(n eps_alpha) sinc(n eps_beta) exp(-i pi n (eps_alpha + eps_beta)),

sinc(x) = sin(pi x)/(pi x): L is constant when eps_beta or eps_alpha is whole. Its extremes
(:func:`contact_line_extremes`), with n_a, n_b the fractional parts of eps_alpha, eps_beta:
L_min = b/cos(beta_b) [eps_alpha - (n_a n_b - max(0, n_a + n_b - 1))/eps_beta] (DIN 3990 /
ISO 6336-2's minimum contact line length), L_max - L_min = b/(eps_beta cos(beta_b))
[min(n_a, n_b) - max(0, n_a + n_b - 1)]; for half-whole eps_beta the peak-to-peak is
b/(eps_beta cos(beta_b)) min(n_a, 1 - n_a).

**Mesh stiffness.** Two models, both thin slices across the face width (uncoupled slices, as
the contact-line models of the literature):

* ``contact_lines``: k(theta) proportional to L(theta), with ISO 6336-1's mean
  c_gamma_alpha b (:func:`contact_line_cycle`), i.e. a constant stiffness per unit length of
  contact line;
* the potential-energy spur stiffness of the transverse section averaged over the slices
  (:func:`helical_stiffness_cycle`): k_h(tau) = (1/eps_beta) int_0^eps_beta k_spur(tau - v) dv,
  whose harmonics are the spur ones times sinc(n eps_beta), phase - pi n eps_beta
  (:func:`slice_harmonics`); a constant pair stiffness gives the contact-line model back.

The mesh phases (pitch point, the error phases) refer to the transverse section at face y = 0.
The dynamic model does not have the axial and tilting motion of a helical pair yet: the
stiffness acts in the transverse plane (:data:`HELICAL_NOTE`). Formulas: ``docs/geometry.md``,
section 4a.
"""

from __future__ import annotations

import math

import numpy as np

#: |helix angle| limit [deg]: the key is refused outside (-45, 45) deg (ISO 6336-1 method B).
HELIX_LIMIT_DEG = 45.0

#: what ``geardyn params`` says about a helical [geometry] case
HELICAL_NOTE = ("helical mesh: axial and tilting motion not modelled yet; the transverse-plane "
                "stiffness is used")

_GL8 = np.polynomial.legendre.leggauss(8)


def transverse_section(normal_module: float, normal_pressure_angle: float, helix_angle: float,
                       x: float = 0.0, addendum_coeff: float = 1.0, dedendum_coeff: float = 1.25,
                       tool_tip_radius_coeff: float = 0.38) -> dict:
    """The keyword arguments of :class:`~.gears.GearGeometry` for the transverse section of a
    helical gear (normal module m_n [m], normal pressure angle alpha_n [rad], helix angle beta
    [rad], the normal coefficients): module m_t = m_n/cos(beta), pressure angle alpha_t with
    tan(alpha_t) = tan(alpha_n)/cos(beta), and x, h_a*, h_f*, rho_fP* times cos(beta).
    beta = 0 returns the values unchanged (a spur gear)."""
    out = {"module": normal_module, "pressure_angle": normal_pressure_angle, "x": x,
           "addendum_coeff": addendum_coeff, "dedendum_coeff": dedendum_coeff,
           "tool_tip_radius_coeff": tool_tip_radius_coeff, "helix_angle": helix_angle}
    if helix_angle == 0:
        return out
    cb = math.cos(helix_angle)
    out.update(module=normal_module / cb,
               pressure_angle=math.atan(math.tan(normal_pressure_angle) / cb),
               x=x * cb, addendum_coeff=addendum_coeff * cb, dedendum_coeff=dedendum_coeff * cb,
               tool_tip_radius_coeff=tool_tip_radius_coeff * cb)
    return out


def _cycles(phase) -> np.ndarray:
    return np.mod(np.asarray(phase, dtype=float) / (2 * math.pi), 1.0)


def _overlaps(tau: np.ndarray, eps_alpha: float, eps_beta: float) -> np.ndarray:
    """|[0, eps_beta] and [tau + j - eps_alpha, tau + j]| for j = 0 .. J, shape (J+1,) + tau."""
    j = np.arange(int(math.ceil(eps_alpha + eps_beta)) + 2).reshape((-1,) + (1,) * tau.ndim)
    hi = np.minimum(eps_beta, tau + j)
    lo = np.maximum(0.0, tau + j - eps_alpha)
    return np.maximum(hi - lo, 0.0)


def contact_line_length(phase, eps_alpha: float, eps_beta: float, face_width: float,
                        base_helix_angle: float = 0.0) -> np.ndarray:
    """Total length L [m] of the contact lines in the plane of action at mesh phases [rad]
    (0: a contact line enters at A, face y = 0). eps_beta = 0: b times the pairs in contact
    (a pair at the end of the path, u = eps_alpha, still counts, as in :mod:`.energy`)."""
    tau = _cycles(phase)
    if eps_beta == 0:
        j = np.arange(int(math.ceil(eps_alpha)) + 1).reshape((-1,) + (1,) * tau.ndim)
        return face_width * np.sum(tau + j <= eps_alpha, axis=0).astype(float)
    f = np.sum(_overlaps(tau, eps_alpha, eps_beta), axis=0)
    return face_width * f / (eps_beta * math.cos(base_helix_angle))


def contact_line_count(phase, eps_alpha: float, eps_beta: float) -> np.ndarray:
    """Teeth in contact (contact lines of positive length) at mesh phases [rad]."""
    tau = _cycles(phase)
    if eps_beta == 0:
        j = np.arange(int(math.ceil(eps_alpha)) + 1).reshape((-1,) + (1,) * tau.ndim)
        return np.sum(tau + j <= eps_alpha, axis=0)
    return np.sum(_overlaps(tau, eps_alpha, eps_beta) > 0, axis=0)


def contact_line_mean(eps_alpha: float, face_width: float, base_helix_angle: float = 0.0
                      ) -> float:
    """Mean total contact-line length b eps_alpha/cos(beta_b) [m]."""
    return face_width * eps_alpha / math.cos(base_helix_angle)


def contact_line_harmonics(eps_alpha: float, eps_beta: float, n_harmonics: int,
                           mean: float = 1.0) -> tuple[tuple[int, float, float], ...]:
    """Fourier terms (order n, amplitude a_n, phase phi_n [rad]) of a quantity proportional to
    L with mean ``mean``: L/L_mean = 1 + sum (a_n/mean) cos(n theta + phi_n), from
    c_n/c_0 = sinc(n eps_alpha) sinc(n eps_beta) exp(-i pi n (eps_alpha + eps_beta))."""
    out = []
    for n in range(1, n_harmonics + 1):
        c = (np.sinc(n * eps_alpha) * np.sinc(n * eps_beta)
             * np.exp(-1j * math.pi * n * (eps_alpha + eps_beta)))
        out.append((n, float(2 * mean * abs(c)), float(np.angle(c))))
    return tuple(out)


def contact_line_extremes(eps_alpha: float, eps_beta: float, face_width: float,
                          base_helix_angle: float = 0.0) -> tuple[float, float]:
    """(L_min, L_max) [m] over the mesh cycle, closed form (n_a, n_b the fractional parts of
    eps_alpha, eps_beta): L = b/(eps_beta cos(beta_b)) [floor(eps_alpha) eps_beta
    + floor(eps_beta) n_a + o], o between max(0, n_a + n_b - 1) and min(n_a, n_b) (the overlap
    of two arcs of lengths n_a and n_b on the unit circle). eps_beta = 0: b floor(eps_alpha),
    b ceil(eps_alpha)."""
    ea, eb = eps_alpha, eps_beta
    na = ea - math.floor(ea)
    if eb == 0:
        return face_width * math.floor(ea), face_width * (math.floor(ea) + (na > 0))
    nb = eb - math.floor(eb)
    base = math.floor(ea) * eb + math.floor(eb) * na
    k = face_width / (eb * math.cos(base_helix_angle))
    return k * (base + max(0.0, na + nb - 1.0)), k * (base + min(na, nb))


def slice_harmonics(harmonics, eps_beta: float) -> tuple[tuple[int, float, float], ...]:
    """The Fourier terms of the slice average (1/eps_beta) int_0^eps_beta k(tau - v) dv of a
    curve with terms ``harmonics`` (order, amplitude, phase [rad]): a_n |sinc(n eps_beta)|,
    phase phi_n - pi n eps_beta (+ pi where the sinc is negative), wrapped to (-pi, pi]."""
    if eps_beta == 0:
        return tuple(tuple(h) for h in harmonics)
    out = []
    for n, a, p in harmonics:
        c = np.sinc(n * eps_beta) * np.exp(1j * (p - math.pi * n * eps_beta))
        out.append((int(n), float(a * abs(c)), float(np.angle(c))))
    return tuple(out)


def _slice_average(func, boundaries, phase: np.ndarray, window: float) -> np.ndarray:
    """(1/window) int_{theta - window}^{theta} func(s) ds at ``phase`` [rad] for a 2 pi
    periodic ``func`` smooth between ``boundaries`` (in [0, 2 pi)): 8-point Gauss-Legendre
    between consecutive breakpoints (the phases, the phases - window and the boundaries, all
    mod 2 pi), summed into the antiderivative."""
    two_pi = 2 * math.pi
    hi_r = np.mod(phase, two_pi)
    lo = phase - window
    lo_r = np.mod(lo, two_pi)
    brk = np.unique(np.concatenate([hi_r, lo_r, np.asarray(boundaries, float), [0.0, two_pi]]))
    brk = brk[brk <= two_pi]
    a, b = brk[:-1], brk[1:]
    xg, wg = _GL8
    nodes = a[:, None] + (b - a)[:, None] * (xg + 1) / 2
    vals = np.asarray(func(nodes.ravel()), dtype=float).reshape(nodes.shape)
    F = np.concatenate([[0.0], np.cumsum((vals * wg).sum(axis=1) * (b - a) / 2)])
    total = F[-1]

    def antiderivative(r, t):
        turns = np.round((t - r) / two_pi)
        return turns * total + F[np.searchsorted(brk, r)]

    return (antiderivative(hi_r, phase) - antiderivative(lo_r, lo)) / window


def _kinks(eps_alpha: float, eps_beta: float) -> tuple[float, ...]:
    """Mesh phases [rad] in [0, 2 pi) where L(theta) has a kink (a contact line meets a corner
    of the plane of action)."""
    taus = {round(math.fmod(1.0 - math.fmod(c, 1.0), 1.0), 15)
            for c in (0.0, eps_alpha, eps_beta, eps_alpha + eps_beta)}
    return tuple(sorted(2 * math.pi * t for t in taus))


def helical_stiffness_cycle(pair, n_harmonics: int = 10, n_points: int = 720):
    """The slice average of the potential-energy mesh stiffness of the transverse section of a
    helical ``pair`` over one mesh cycle (a :class:`~.energy.MeshStiffnessCycle`): mean the
    spur one, harmonics :func:`slice_harmonics`, samples by :func:`_slice_average`, the teeth in
    contact by :func:`contact_line_count`. A spur pair gives ``pair.stiffness_cycle``."""
    spur = pair.stiffness_cycle(n_harmonics=n_harmonics, n_points=n_points)
    eb = pair.overlap_ratio
    if eb == 0:
        return spur
    from .energy import MeshStiffnessCycle, mesh_stiffness
    k = _slice_average(lambda th: mesh_stiffness(pair, th)[0], spur.zone_boundaries,
                       spur.phase, 2 * math.pi * eb)
    return MeshStiffnessCycle(
        phase=spur.phase, stiffness=k,
        n_pairs=contact_line_count(spur.phase, pair.contact_ratio, eb), mean=spur.mean,
        harmonics=slice_harmonics(spur.harmonics, eb),
        zone_boundaries=_kinks(pair.contact_ratio, eb))


def contact_line_cycle(pair, mean_stiffness: float, n_harmonics: int = 10,
                       n_points: int = 720):
    """k(theta) = mean_stiffness L(theta)/L_mean over one mesh cycle (spur or helical
    ``pair``), a :class:`~.energy.MeshStiffnessCycle` with the closed-form harmonics."""
    from .energy import MeshStiffnessCycle
    ea, eb = pair.contact_ratio, pair.overlap_ratio
    phase = np.linspace(0.0, 2 * math.pi, n_points, endpoint=False)
    L = contact_line_length(phase, ea, eb, 1.0, pair.base_helix_angle)
    Lm = contact_line_mean(ea, 1.0, pair.base_helix_angle)
    bounds = pair.zone_boundaries if eb == 0 else _kinks(ea, eb)
    return MeshStiffnessCycle(
        phase=phase, stiffness=mean_stiffness * L / Lm,
        n_pairs=contact_line_count(phase, ea, eb), mean=float(mean_stiffness),
        harmonics=contact_line_harmonics(ea, eb, n_harmonics, mean_stiffness),
        zone_boundaries=tuple(bounds))
