"""Involute geometry of a spur gear and of a spur gear pair.

* the involute function inv(alpha) = tan(alpha) - alpha and its inverse (Newton);
* :class:`GearGeometry`, one gear cut by a standard rack (or an internal gear): reference,
  base, tip and root radii (the tip diameter may be given, for tip shortening), base pitch, the
  half tooth angle psi(r) on the involute, the tip thickness, the rack's straight-flank depth
  h_FfP* = h_fP* - rho_fP* (1 - sin alpha), the undercut limit x_min and the form circle, the
  mass and polar inertia of the (bored) disc blank, and the web and rim of a webbed blank (for
  the ISO 6336-1 gear blank factor C_R);
* :class:`GearPair` at the zero-backlash centre distance: the working pressure angle from
  inv(alpha_w) = inv(alpha) + 2 tan(alpha) (x1 + x2)/(z1 + z2) (z2 negative for an internal
  gear, ISO 21771), the centre distance a' = a cos(alpha)/cos(alpha_w), the line of action, the
  roll lengths at the start A, the pitch point C and the end E of contact, the path of contact
  and the transverse contact ratio (:func:`transverse_contact_ratio`), the mesh phase of the
  pitch point and of the contact zones, and the checks of geometry the model cannot represent
  (undercut, pointed teeth, tip clearance, interference below the form circle, eps_alpha < 1,
  bores).

The formulas for profile-shifted spur gears are those of the KHK Gear Technical Reference
(its worked example is a test), those of internal gears ISO 21771 (a KISSsoft report of a
planetary stage is a test); ``docs/geometry.md``, sections 1 and 2, lists them with their
validation.

Internal gears (``GearGeometry(internal=True)``, gear 2 of a pair; gear 1 is the external
pinion) follow the sign convention of ISO 21771 for the profile shift: the tip radius is
r - m (h_a* + x), the root radius r + m (h_f* - x), the tooth thickness on the reference circle
m (pi/2 + 2 x tan(alpha)). Their tooth compliance (:mod:`.energy`) and blank are not modelled.

The tooth compliances and the mesh stiffness of the potential-energy method are computed in
:mod:`.energy`, the ISO 6336-1 stiffness in :mod:`.iso6336`; :meth:`GearGeometry.tooth_compliance`
and the :class:`GearPair` stiffness methods are the pair's interface to them. (They import
:mod:`.energy` when called, as it imports the involute function from here.)

Conventions: SI units (m, rad, kg). The mesh phase theta [rad] is 0 when a new tooth pair
enters contact at A, where the tip circle of the driven gear cuts the line of action. Gear 1
drives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import ConfigError
from .involute import inverse_involute, involute  # noqa: F401  (gears.involute: public name)
from .material import Material


def transverse_contact_ratio(ra1: float, rb1: float, ra2: float, rb2: float,
                             centre_distance: float, working_pressure_angle: float,
                             base_pitch: float) -> float:
    """eps_alpha = [sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a' sin(alpha_w)] / p_b [-]."""
    g = (math.sqrt(ra1 ** 2 - rb1 ** 2) + math.sqrt(ra2 ** 2 - rb2 ** 2)
         - centre_distance * math.sin(working_pressure_angle))
    return g / base_pitch


@dataclass(frozen=True)
class GearGeometry:
    """One spur gear cut by a standard rack, or an internal gear.

    Parameters
    ----------
    z : int
        Number of teeth [-].
    module : float
        Module m [m].
    pressure_angle : float
        Reference (tool) pressure angle alpha [rad].
    face_width : float
        Face width b [m].
    x : float
        Profile shift coefficient [-].
    addendum_coeff : float
        Addendum h_a/m of the gear (= the tool's straight-flank dedendum) [-].
    dedendum_coeff : float
        Dedendum h_f/m of the gear (= the tool's addendum, h_fP/m in ISO 6336) [-].
    bore_diameter : float
        Bore (shaft) diameter [m]; also the inner radius r_int of the fillet-foundation model.
    material : Material
    blank_diameter : {"reference", "tip"}
        Outer diameter of the disc used for the mass and inertia.
    tool_tip_radius_coeff : float
        Tip radius of the generating rack rho_fP/m [-] (0.38: ISO 53 profile A); with the
        dedendum it fixes how deep the rack's straight flank cuts, hence the undercut limit
        and the form circle.
    tip_diameter : float or None
        Tip diameter d_a [m] when it differs from d + 2 m (h_a* + x) (tip shortening);
        everything that depends on the tip (path of contact, contact ratio, mesh stiffness,
        tip thickness, tip clearance) uses it.
    internal : bool
        An internal gear (ISO 21771 sign convention for ``x``: tip radius r - m (h_a* + x)).
    web_thickness, rim_thickness : float or None
        Web thickness b_s and rim thickness s_R [m] of a webbed blank (ISO 6336-1 gear blank
        factor C_R); None: a solid (or plain bored) disc.
    helix_angle : float
        Helix angle beta at the reference circle [rad] (0: a spur gear). A helical gear is
        represented by its transverse section (:func:`.helical.transverse_section`): then
        ``module``, ``pressure_angle``, ``x``, ``addendum_coeff``, ``dedendum_coeff`` and
        ``tool_tip_radius_coeff`` are the transverse ones (m_t = m_n/cos(beta), tan(alpha_t) =
        tan(alpha_n)/cos(beta), and the coefficients times cos(beta), so that they times m_t
        give the normal-module heights); ``normal_module`` etc. give the normal values back.
    """

    z: int
    module: float
    pressure_angle: float
    face_width: float
    x: float = 0.0
    addendum_coeff: float = 1.0
    dedendum_coeff: float = 1.25
    bore_diameter: float = 0.0
    material: Material = field(default_factory=Material)
    blank_diameter: str = "reference"
    tool_tip_radius_coeff: float = 0.38
    tip_diameter: float | None = None
    internal: bool = False
    web_thickness: float | None = None
    rim_thickness: float | None = None
    helix_angle: float = 0.0

    # ---- helical gears: the normal-section values of the transverse section ----------------
    @property
    def normal_module(self) -> float:
        """m_n = m_t cos(beta) [m] (= ``module`` for a spur gear)."""
        return self.module if self.helix_angle == 0 else self.module * math.cos(self.helix_angle)

    @property
    def normal_pressure_angle(self) -> float:
        """alpha_n [rad]: tan(alpha_n) = tan(alpha_t) cos(beta) (= ``pressure_angle`` for a spur
        gear)."""
        if self.helix_angle == 0:
            return self.pressure_angle
        return math.atan(math.tan(self.pressure_angle) * math.cos(self.helix_angle))

    def _normal_coeff(self, c: float) -> float:
        return c if self.helix_angle == 0 else c / math.cos(self.helix_angle)

    @property
    def normal_x(self) -> float:
        """Profile shift coefficient x_n of the normal section [-] (x_n m_n = x m_t)."""
        return self._normal_coeff(self.x)

    @property
    def normal_dedendum_coeff(self) -> float:
        """h_fP/m_n [-]."""
        return self._normal_coeff(self.dedendum_coeff)

    @property
    def base_helix_angle(self) -> float:
        """beta_b [rad]: sin(beta_b) = sin(beta) cos(alpha_n)."""
        if self.helix_angle == 0:
            return 0.0
        return math.asin(math.sin(self.helix_angle) * math.cos(self.normal_pressure_angle))

    # ---- radii ---------------------------------------------------------------------------
    @property
    def reference_radius(self) -> float:
        """r = m z / 2 [m]."""
        return self.module * self.z / 2.0

    @property
    def base_radius(self) -> float:
        """r_b = r cos(alpha) [m]."""
        return self.reference_radius * math.cos(self.pressure_angle)

    @property
    def sign(self) -> int:
        """+1 for an external gear, -1 for an internal gear (the sign of z in ISO 21771)."""
        return -1 if self.internal else 1

    @property
    def tip_radius(self) -> float:
        """r_a = r + m (h_a* + x) [m] (internal: r - m (h_a* + x)), or ``tip_diameter``/2."""
        if self.tip_diameter is not None:
            return self.tip_diameter / 2.0
        return self.reference_radius + self.sign * self.module * (self.addendum_coeff + self.x)

    @property
    def standard_tip_radius(self) -> float:
        """r + m (h_a* + x) [m] (internal: r - m (h_a* + x)), the tip without shortening."""
        return self.reference_radius + self.sign * self.module * (self.addendum_coeff + self.x)

    @property
    def root_radius(self) -> float:
        """r_f = r - m (h_f* - x) [m] (internal: r + m (h_f* - x))."""
        return self.reference_radius - self.sign * self.module * (self.dedendum_coeff - self.x)

    @property
    def base_pitch(self) -> float:
        """p_b = pi m cos(alpha) [m]."""
        return math.pi * self.module * math.cos(self.pressure_angle)

    @property
    def base_half_angle(self) -> float:
        """Half the angular tooth thickness on the base circle, alpha_2 [rad].

        alpha_2 = pi/(2 z) + 2 x tan(alpha)/z + inv(alpha) (internal: - inv(alpha)).
        """
        a = self.pressure_angle
        return (math.pi / (2 * self.z) + 2 * self.x * math.tan(a) / self.z
                + self.sign * float(involute(a)))

    def half_angle(self, r):
        """Half the angular tooth thickness psi(r) [rad] on the involute at radius r [m]
        (an internal tooth thickens outwards: psi = alpha_2 + inv(alpha_r))."""
        alpha_r = np.arccos(np.clip(self.base_radius / np.asarray(r, dtype=float), -1, 1))
        return self.base_half_angle - self.sign * involute(alpha_r)

    @property
    def tip_thickness(self) -> float:
        """Tooth thickness on the tip circle s_a = 2 r_a psi(r_a) [m] (arc)."""
        return 2 * self.tip_radius * float(self.half_angle(self.tip_radius))

    @property
    def tool_flank_depth_coeff(self) -> float:
        """Depth of the rack's straight flank below its reference line, h_FfP/m [-].

        h_FfP* = h_fP* - rho_fP* (1 - sin(alpha)) (= 1.0 for ISO 53 profile A).
        """
        return self.dedendum_coeff - self.tool_tip_radius_coeff * (
            1 - math.sin(self.pressure_angle))

    @property
    def min_profile_shift(self) -> float:
        """Smallest profile shift without undercut, x_min = h_FfP* - z sin^2(alpha)/2 [-]."""
        return self.tool_flank_depth_coeff - self.z * math.sin(self.pressure_angle) ** 2 / 2.0

    @property
    def form_roll_length(self) -> float:
        """Roll length rho_F [m] of the lowest involute point cut by the rack's straight flank.

        rho_F = r sin(alpha) - m (h_FfP* - x)/sin(alpha); 0 at the limit of undercut.
        """
        a = self.pressure_angle
        return max(self.reference_radius * math.sin(a)
                   - self.module * (self.tool_flank_depth_coeff - self.x) / math.sin(a), 0.0)

    @property
    def form_radius(self) -> float:
        """Radius of the form circle, where the generated involute begins [m]."""
        return math.hypot(self.base_radius, self.form_roll_length)

    @property
    def root_inside_base(self) -> bool:
        """True if the root circle of an external gear lies inside the base circle."""
        return not self.internal and self.root_radius < self.base_radius

    @property
    def webbed(self) -> bool:
        """True for a webbed blank (``web_thickness`` and ``rim_thickness`` given)."""
        return self.web_thickness is not None

    # ---- blank ---------------------------------------------------------------------------
    @property
    def blank_outer_radius(self) -> float:
        """Outer radius of the blank disc used for mass and inertia [m]."""
        if self.internal:
            raise ConfigError("the blank of an internal gear (its rim and housing) is not "
                              "modelled: no mass or inertia")
        return self.tip_radius if self.blank_diameter == "tip" else self.reference_radius

    @property
    def mass(self) -> float:
        """m = rho pi b (r_o^2 - r_i^2) [kg] of the (bored) disc blank."""
        ro, ri = self.blank_outer_radius, self.bore_diameter / 2
        return self.material.density * math.pi * self.face_width * (ro ** 2 - ri ** 2)

    @property
    def polar_inertia(self) -> float:
        """I = m (r_o^2 + r_i^2)/2 [kg m^2] of the (bored) disc blank."""
        ro, ri = self.blank_outer_radius, self.bore_diameter / 2
        return self.mass * (ro ** 2 + ri ** 2) / 2.0

    # ---- potential-energy tooth model (computed in .energy) ------------------------------
    def tooth_compliance(self, rho, beam_modulus: float | None = None,
                         below_base: str = "parallel") -> dict[str, np.ndarray]:
        """Compliances [m/N] of one tooth loaded along the line of action at roll lengths
        ``rho`` [m]: :func:`geardyn.model.geometry.energy.tooth_compliance`."""
        from .energy import tooth_compliance
        return tooth_compliance(self, rho, beam_modulus, below_base)


@dataclass(frozen=True)
class GearPair:
    """A spur gear pair at the zero-backlash centre distance. Gear 1 drives.

    Parameters
    ----------
    gear1, gear2 : GearGeometry
        Gear 2 may be an internal gear (``internal=True``); gear 1 is external.
    plane_strain : bool
        Use E/(1-nu^2) for the tooth beams (wide faces); default plane stress (E), as in the
        cited potential-energy papers.
    below_base : {"parallel", "radial"}
        Flank shape below the base circle (root circle inside the base circle).
    """

    gear1: GearGeometry
    gear2: GearGeometry
    plane_strain: bool = False
    below_base: str = "parallel"

    # ---- mesh geometry -------------------------------------------------------------------
    @property
    def internal(self) -> bool:
        """True for an internal pair (gear 2 is an internal gear)."""
        return self.gear2.internal

    @property
    def working_involute(self) -> float:
        """inv(alpha_w) = inv(alpha) + 2 tan(alpha) (x1 + x2)/(z1 + z2) [rad], with z2 < 0 for
        an internal gear (ISO 21771)."""
        g1, g2 = self.gear1, self.gear2
        a = g1.pressure_angle
        return float(involute(a)) + 2 * math.tan(a) * (g1.x + g2.x) / (g1.z + g2.sign * g2.z)

    @property
    def working_pressure_angle(self) -> float:
        """alpha_w [rad] from :attr:`working_involute`."""
        return inverse_involute(self.working_involute)

    @property
    def reference_centre_distance(self) -> float:
        """a = m |z1 + z2|/2 [m] (z2 < 0 for an internal gear: r2 - r1)."""
        return abs(self.gear1.reference_radius + self.gear2.sign * self.gear2.reference_radius)

    @property
    def centre_distance(self) -> float:
        """Working centre distance a' = a cos(alpha)/cos(alpha_w) [m] (zero backlash)."""
        return (self.reference_centre_distance * math.cos(self.gear1.pressure_angle)
                / math.cos(self.working_pressure_angle))

    @property
    def base_pitch(self) -> float:
        """Transverse base pitch p_bt [m] (p_b of a spur pair)."""
        return self.gear1.base_pitch

    # ---- helical pairs -------------------------------------------------------------------
    @property
    def helix_angle(self) -> float:
        """|beta| [rad] at the reference circle (0: a spur pair)."""
        return abs(self.gear1.helix_angle)

    @property
    def base_helix_angle(self) -> float:
        """|beta_b| [rad]: sin(beta_b) = sin(beta) cos(alpha_n)."""
        return abs(self.gear1.base_helix_angle)

    @property
    def face_width(self) -> float:
        """The common (narrower) face width b [m]."""
        return min(self.gear1.face_width, self.gear2.face_width)

    @property
    def overlap_ratio(self) -> float:
        """eps_beta = b sin(beta)/(pi m_n) [-] (0 for a spur pair)."""
        if self.helix_angle == 0:
            return 0.0
        return self.face_width * math.sin(self.helix_angle) / (math.pi
                                                               * self.gear1.normal_module)

    @property
    def total_contact_ratio(self) -> float:
        """eps_gamma = eps_alpha + eps_beta [-] (= eps_alpha for a spur pair)."""
        if self.helix_angle == 0:
            return self.contact_ratio
        return self.contact_ratio + self.overlap_ratio

    @property
    def line_of_action_length(self) -> float:
        """T1T2 = a' sin(alpha_w) [m], between the base-circle tangent points."""
        return self.centre_distance * math.sin(self.working_pressure_angle)

    def roll_length_2(self, roll1):
        """Roll length of gear 2 [m] at roll lengths ``roll1`` of gear 1: T1T2 - rho1
        (internal: rho1 + T1T2, both tangent points on the same side of the contact)."""
        if self.internal:
            return np.asarray(roll1) + self.line_of_action_length
        return self.line_of_action_length - np.asarray(roll1)

    @property
    def roll_start(self) -> float:
        """Roll length of gear 1 at the start of contact A [m]: T1T2 - sqrt(ra2^2 - rb2^2)
        (internal: sqrt(ra2^2 - rb2^2) - T1T2), where the driven gear's tip cuts the line of
        action."""
        g2 = self.gear2
        tip2 = math.sqrt(g2.tip_radius ** 2 - g2.base_radius ** 2)
        return tip2 - self.line_of_action_length if self.internal \
            else self.line_of_action_length - tip2

    @property
    def roll_end(self) -> float:
        """Roll length of gear 1 at the end of contact E [m]: sqrt(ra1^2 - rb1^2)."""
        g1 = self.gear1
        return math.sqrt(g1.tip_radius ** 2 - g1.base_radius ** 2)

    @property
    def roll_pitch(self) -> float:
        """Roll length of gear 1 at the pitch point C [m]: r_b1 tan(alpha_w)."""
        return self.gear1.base_radius * math.tan(self.working_pressure_angle)

    @property
    def path_of_contact(self) -> float:
        """g_alpha = AE [m]."""
        return self.roll_end - self.roll_start

    @property
    def contact_ratio(self) -> float:
        """Transverse contact ratio eps_alpha = g_alpha / p_b [-]."""
        if self.internal:
            return self.path_of_contact / self.base_pitch
        g1, g2 = self.gear1, self.gear2
        return transverse_contact_ratio(g1.tip_radius, g1.base_radius, g2.tip_radius,
                                        g2.base_radius, self.centre_distance,
                                        self.working_pressure_angle, self.base_pitch)

    @property
    def pitch_point_phase(self) -> float:
        """Mesh phase [rad] in [0, 2 pi) at which a tooth pair passes the pitch point."""
        s = (self.roll_pitch - self.roll_start) / self.base_pitch
        return 2 * math.pi * (s - math.floor(s))

    @property
    def tip_clearances(self) -> tuple[float, float]:
        """(a' - r_a1 - r_f2, a' - r_a2 - r_f1) [m] (internal: (r_f2 - a' - r_a1,
        r_a2 - a' - r_f1))."""
        a, g1, g2 = self.centre_distance, self.gear1, self.gear2
        if self.internal:
            return g2.root_radius - a - g1.tip_radius, g2.tip_radius - a - g1.root_radius
        return a - g1.tip_radius - g2.root_radius, a - g2.tip_radius - g1.root_radius

    # ---- checks --------------------------------------------------------------------------
    def check(self, where: str = "[geometry]") -> list[str]:
        """Raise ConfigError for geometry the model cannot represent; return warnings."""
        warns: list[str] = []
        g1, g2 = self.gear1, self.gear2
        if g1.internal:
            raise ConfigError(f"{where}: gear 1 (the driving gear) must be external; an "
                              "internal pair has the internal gear as gear 2")
        if self.internal:
            warns.extend(self._check_internal(where))
        for i, g in ((1, g1), (2, g2)):
            if g.tip_diameter is not None and not g.tip_radius > g.base_radius:
                raise ConfigError(f"{where}: 'tip_diameter_{i}' = {g.tip_diameter:g} m is not "
                                  f"outside the base circle (diameter {2 * g.base_radius:g} m)")
            if g.internal:
                continue
            if g.tip_diameter is not None and not g.tip_radius > g.root_radius:
                raise ConfigError(f"{where}: 'tip_diameter_{i}' = {g.tip_diameter:g} m is not "
                                  f"outside the root circle (diameter {2 * g.root_radius:g} m)")
            if g.x < g.min_profile_shift - 1e-12:
                raise ConfigError(
                    f"{where}: gear {i} is undercut: 'x{i}' = {g.x:g} is below x_min = "
                    f"h_FfP* - z sin^2(alpha)/2 = {g.min_profile_shift:.4f} for z{i} = {g.z}; "
                    f"raise 'x{i}' or 'z{i}' (the tooth model assumes an uncut involute)")
            if g.tip_thickness <= 0:
                raise ConfigError(f"{where}: gear {i} has pointed teeth (tip thickness "
                                  f"{g.tip_thickness * 1e3:.4g} mm); reduce 'x{i}' or "
                                  "'addendum_coeff'")
            if g.tip_thickness < 0.2 * g.normal_module:
                warns.append(f"gear {i}: tip thickness {g.tip_thickness * 1e3:.3g} mm is below "
                             "0.2 m (a usual minimum)")
            if not g.bore_diameter / 2 < g.root_radius:
                raise ConfigError(f"{where}: 'bore_diameter_{i}' = {g.bore_diameter:g} m is "
                                  f"not inside the root circle (diameter "
                                  f"{2 * g.root_radius:g} m)")
            rim = g.root_radius - g.bore_diameter / 2
            if rim < g.normal_module:
                warns.append(f"gear {i}: rim below the teeth is {rim / g.normal_module:.3g} modules "
                             "thick (< 1 m): thin rims are outside the ISO C_R and the "
                             "Sainsot full-body model")
        c1, c2 = self.tip_clearances
        for i, c in ((1, c1), (2, c2)):
            if c <= 0:
                raise ConfigError(f"{where}: the tip of gear {i} reaches the root circle of the "
                                  f"other gear (tip clearance {c * 1e3:.4g} mm); reduce "
                                  "'addendum_coeff' or the profile shifts")
        if self.roll_start < self.gear1.form_roll_length - 1e-12:
            raise ConfigError(
                f"{where}: interference: the tip of gear 2 meets gear 1 below its involute "
                f"(contact starts {self.roll_start * 1e3:.4g} mm from T1, the involute of gear 1 "
                f"begins at {self.gear1.form_roll_length * 1e3:.4g} mm); change 'x1'/'x2' or "
                "reduce 'addendum_coeff'")
        rho2_end = float(self.roll_length_2(self.roll_end))
        if not self.internal and rho2_end < self.gear2.form_roll_length - 1e-12:
            raise ConfigError(
                f"{where}: interference: the tip of gear 1 meets gear 2 below its involute "
                f"(contact ends {rho2_end * 1e3:.4g} mm from T2, the involute of gear 2 begins "
                f"at {self.gear2.form_roll_length * 1e3:.4g} mm); change 'x1'/'x2' or "
                "reduce 'addendum_coeff'")
        eps = self.contact_ratio
        if eps < 1.0:
            raise ConfigError(f"{where}: transverse contact ratio {eps:.4f} < 1: the teeth lose "
                              "contact once per mesh cycle; raise 'addendum_coeff' or the "
                              "number of teeth")
        if not self.internal:
            from .energy import check_fillet_fit
            check_fillet_fit(self, where)
        return warns

    def _check_internal(self, where: str) -> list[str]:
        """The checks of an internal pair that come before its line of action exists."""
        g1, g2 = self.gear1, self.gear2
        if not g2.z > g1.z:
            raise ConfigError(f"{where}: the internal gear needs more teeth than the pinion "
                              f"('z2' = {g2.z} <= 'z1' = {g1.z})")
        if not self.working_involute > 0:
            raise ConfigError(f"{where}: inv(alpha_w) = {self.working_involute:.4g} <= 0: "
                              f"the profile shifts 'x1' + 'x2' = {g1.x + g2.x:g} are too large "
                              "for this internal pair")
        if not g2.tip_radius > g2.base_radius:
            raise ConfigError(
                f"{where}: the tip circle of the internal gear (diameter "
                f"{2 * g2.tip_radius:g} m) lies inside its base circle (diameter "
                f"{2 * g2.base_radius:g} m): raise 'x2' or give 'tip_diameter_2'")
        warns = []
        if g2.z - g1.z < 10:
            warns.append(f"internal pair with z2 - z1 = {g2.z - g1.z} < 10: tip interference "
                         "(fouling) is likely; geardyn does not check it")
        return warns

    @property
    def zone_boundaries(self) -> tuple[float, ...]:
        """Mesh phases [rad] where the number of pairs in contact changes."""
        frac = self.contact_ratio - math.floor(self.contact_ratio)
        return (0.0,) if frac < 1e-12 else (0.0, 2 * math.pi * frac)

    # ---- potential-energy mesh stiffness (computed in .energy) ---------------------------
    def hertz_stiffness(self) -> float:
        """Hertzian contact stiffness k_h [N/m]: :func:`.energy.hertz_stiffness`."""
        from .energy import hertz_stiffness
        return hertz_stiffness(self)

    def pair_stiffness(self, roll1) -> np.ndarray:
        """Stiffness [N/m] of one tooth pair at roll lengths ``roll1`` [m] of gear 1:
        :func:`.energy.pair_stiffness`. The mesh stiffness sums this method over the pairs in
        contact, so a pair with another stiffness law may override it."""
        from .energy import pair_stiffness
        return pair_stiffness(self, roll1)

    def mesh_stiffness(self, phase) -> tuple[np.ndarray, np.ndarray]:
        """Mesh stiffness k(theta) [N/m] and pairs in contact at mesh phases [rad]:
        :func:`.energy.mesh_stiffness`."""
        from .energy import mesh_stiffness
        return mesh_stiffness(self, phase)

    def stiffness_cycle(self, n_harmonics: int = 10, n_points: int = 720):
        """k over one mesh cycle, its exact mean and first ``n_harmonics`` Fourier terms
        (a :class:`~.energy.MeshStiffnessCycle`): :func:`.energy.stiffness_cycle`."""
        from .energy import stiffness_cycle
        return stiffness_cycle(self, n_harmonics=n_harmonics, n_points=n_points)
