"""Planetary gear sets: description, kinematics and the linear lateral-torsional model
(model layer). This module is the foundation; the train assembly and the kernels do not use it
yet (see "Next" at the end of this docstring).

The set
-------
A sun (external teeth z_s, base radius r_bs), a ring (internal teeth z_r, base radius r_br), a
carrier (radius of the planet centres r_c) and N planets (teeth z_p, base radius r_bp) at the
angles psi_n on the carrier (planet 1 at psi_1, default 0 and equally spaced). One central member
is **held**: rigidly (``fixed = true``: its rotation is no coordinate) or elastically
(``k_theta > 0``). The operating pressure angles follow from the radii (Lin & Parker 1999)::

    cos a_s = (r_bs + r_bp) / r_c          (sun-planet)
    cos a_r = (r_br - r_bp) / r_c          (ring-planet)

and both must lie in (0, 1) for the meshes to exist.

What is checked (:meth:`PlanetarySet.check`), each as one :class:`~geardyn.errors.ConfigError`
naming the key and the value:

* teeth whole numbers >= 1 (sun, planet) and the ring's ``teeth >= sun + 2 planet``: with
  z_r = z_s + 2 z_p the standard (unshifted) geometry; a larger ring needs profile shift, which
  the pressure angles above then carry. A smaller ring cannot hold the planets;
* the base pitches 2 pi r_b / z of the sun, the planet and the ring agree (gears mesh only with
  equal base pitches): a difference above 2 % is refused, one above 1e-4 (relative) is warned
  about (the speeds follow the teeth, the forces the radii);
* cos a_s and cos a_r in (0, 1);
* neighbouring planets do not overlap: the distance of their centres 2 r_c sin(dpsi / 2) must
  exceed the sum of their tip radii, ``planet.tip_radius`` when given, otherwise the estimate
  r_tip = r_wp (z_p + 2) / z_p from the operating pitch radius r_wp = r_bp / cos a_s (one
  module of addendum on the operating pitch circle);
* exactly one held member; ``planet_angles_deg`` and ``pin_errors`` of length N; angles
  increasing in [0, 360); masses, inertias, radii > 0, stiffnesses and dampings >= 0;
* equal spacing is checked against the assembly condition (z_s + z_r) / N whole: a
  ``warnings.warn`` where it is not (the planets cannot then be assembled equally spaced).

Kinematics (:func:`speeds`): Willis' relation (w_s - w_c) / (w_r - w_c) = -z_r / z_s, the
planet's spin relative to the carrier w_p - w_c = -(z_s / z_p)(w_s - w_c), and the mesh frequency
f_m = z_s |w_s - w_c| / 2 pi = z_r |w_r - w_c| / 2 pi (ring fixed: w_c = w_s z_s / (z_s + z_r)).

Mesh phases (:func:`mesh_phases`; Parker & Lin, J. Mech. Des. 126, 2004): in fractions of a
mesh cycle, sun-planet mesh n lags planet 1's by gamma_sn = z_s (psi_n - psi_1) / 2 pi mod 1 and
ring-planet mesh n lags ring-planet mesh 1 by gamma_rn = z_r (psi_n - psi_1) / 2 pi mod 1. The
phase of ring-planet mesh 1 relative to sun-planet mesh 1 (gamma_rs) depends on the planet's
tooth thickness and the parity of z_p (Parker & Lin 2004, Eq. 9); it is a parameter,
``sun_ring_phase`` [cycles], default 0 (not derived from the geometry here).

The linear model (:func:`linear_model`; Lin & Parker, J. Vib. Acoust. 121, 1999; Cooley &
Parker, J. Vib. Acoust. 134, 2012)
------------------------------------------------------------------------------------------
Coordinates, all in the frame rotating with the carrier at its nominal speed Omega (its basis
e1, e2; every rotation counter-clockwise positive, whatever the member's direction of rotation):

* central member h in (sun, ring, carrier): ``<set>.<h>.x``, ``<set>.<h>.y`` [m] (only where
  the member has a translational support: ``mass``, ``kx``, ``ky``) and ``<set>.<h>.u`` =
  r_h theta_h [m] (r_h the base radius; the carrier's r_c), omitted for a rigidly held member;
* planet n: ``<set>.planet<n>.x`` = zeta_n (radial), ``<set>.planet<n>.y`` = eta_n
  (tangential) [m] (the planet centre's displacement along e_r = (cos psi_n, sin psi_n) and
  e_t = (-sin psi_n, cos psi_n), not relative to the carrier) and ``<set>.planet<n>.u`` =
  r_bp theta_n [m]. theta = u / r: :attr:`LinearPlanetary.radius` gives r for each coordinate
  (1 for translations).

Springs (each a deflection d = b . q + d0, energy k d^2 / 2)::

    sun-planet n:   d = -x_s sin psi_sn + y_s cos psi_sn - zeta_n sin a_s - eta_n cos a_s
                        + u_s + u_n,                            psi_sn = psi_n - a_s
    ring-planet n:  d = -x_r sin psi_rn + y_r cos psi_rn + zeta_n sin a_r - eta_n cos a_r
                        + u_r - u_n,                            psi_rn = psi_n + a_r
    bearing n, radial:      x_c cos psi_n + y_c sin psi_n - zeta_n + e_rn
    bearing n, tangential: -x_c sin psi_n + y_c cos psi_n + u_c - eta_n + e_tn
    support of h:   x_h (k_hx), y_h (k_hy), u_h (k_theta / r_h^2)

(Lin & Parker 1999, Eqs. 1-3; e_rn, e_tn: the pin position error of planet n, radial and
tangential [m], which moves the pin and so loads the bearing). The meshes carry their mean
stiffness km [N/m] and damping c [N s/m] of ``sun_mesh`` and ``ring_mesh`` (every planet's
alike); the bearings ``bearing_k``, ``bearing_c`` radially and tangentially.

Equations of motion (the translations in the rotating frame: a = s'' + 2 Omega J s' - Omega^2 s,
J = [[0, -1], [1, 0]])::

    M q'' + (C + Omega G) q' + (K - Omega^2 (K_Omega - K_pre)) q = f

* M: m_h on x_h, y_h; I_h / r_h^2 on u_h (planets alike);
* K = sum k b b^T over the springs; C = sum c b b^T;
* G: 2 m_h J on each (x_h, y_h) and (zeta_n, eta_n) pair (skew-symmetric; Cooley & Parker 2012);
* K_Omega: m_h on every translation (the centripetal softening; Cooley & Parker 2012);
* K_pre: m_p per planet on u_c. The centrifugal force m_p Omega^2 r_c of each planet preloads
  its bearing; to second order a carrier rotation u_c moves the pin by -u_c^2 / (2 r_c) radially,
  so the preload adds the energy m_p Omega^2 u_c^2 / 2. It cancels the centripetal term of the
  planets' tangential motion in a rigid rotation (eta_n = u_c), which then stays a zero mode at
  every speed, as it must (to O(m_p Omega^2 / k_p): the planet's static radial offset
  m_p Omega^2 r_c / k_p is left out of the linearisation); ``preload=False`` in
  :func:`modes_at_speed` leaves it out (the matrices of Cooley & Parker 2012 without it; the
  rigid rotation then diverges at speed).

The supports of the sun, ring and carrier are stationary: with kx != ky they are time-varying in
the rotating frame, so :func:`modes_at_speed` refuses anisotropic supports at Omega != 0.

``lateral = false`` is the purely torsional model: the central members do not translate and the
planets ride rigidly on their (displaced) pins, zeta_n = e_rn, eta_n = u_c + e_tn; the
coordinates are the u's only, the matrices T^T M T ... of the lateral ones (the bearings rigid),
and G, K_Omega, K_pre vanish (they act on translations only).

Modes (:func:`natural_modes`): the generalised eigenproblem K phi = w^2 M phi. With
equally spaced planets and isotropic supports the set has cyclic symmetry and (Lin & Parker
1999) every mode is **rotational** (central members only rotate; every planet moves alike),
**translational** (central members only translate; degenerate pairs) or a **planet** mode
(central members still; N-3 fold, for N >= 4; the theorem needs N >= 3, with fewer planets
modes come out ``mixed``). Counting the cyclic harmonics: with n_u central
rotations and n_t translating central members, n_u + 3 rotational modes, n_t + 3 translational
pairs and 3 (N - 3) planet modes; all members free: 6 + 2 x 6 + 3 (N - 3) = 3 N + 9. The
rigid-body rotation (one central member held, the other two free) is the rotational mode at
0 Hz. :func:`classify` tells the kind by the shape's kinetic energy in the central rotations,
central translations and planets, with a tolerance.

Statics (:func:`static_load_sharing`): K q = f with the input torque on the input member, the
output member's rotation held (it carries the load that balances the input), the pin errors as
the forces -k_p b d0 of the bearings. The sun-planet mesh forces F_n = km d_n give the load
sharing factor N max F_n / sum F_n. ISO 6336-1 does not tabulate a planetary K_gamma (it asks
for it from measurement or analysis; tables for it are in other standards), so none is given
here.

Next (not done here)
--------------------
To put a set into a train, the elements refactor must: make the set's bodies ``<set>.sun`` ...
``<set>.planetN`` with these coordinates (absolute coordinates: the loop of a set has more
edges than bodies - 1); give each of the 2N meshes the whole nonlinear law of its
``sun_mesh``/``ring_mesh`` table (the same b vectors as here: deflection ``b . q``, force along
b^T), with the mesh phase of :func:`mesh_phases` as its ``phase`` and the cycles of
:func:`speeds`; add the Omega G and Omega^2 (K_Omega - K_pre) terms of the carrier's nominal
speed; and remove the rigid-body mode (one central member held, the other free).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, unknown_key_message
from .checks import config_table as _table
from .checks import config_value as _value
from .train_config import MESH_KEYS

CENTRAL = ("sun", "ring", "carrier")

#: keys of ``[[planetary]]`` and its sub-tables (types as in the rest of the train config)
SET_KEYS = {"name": str, "planets": int, "planet_angles_deg": list, "pin_errors": list,
            "lateral": bool, "sun_ring_phase": float, "sun": dict, "ring": dict,
            "carrier": dict, "planet": dict, "sun_mesh": dict, "ring_mesh": dict}
SET_REQUIRED = ("name", "planets", "sun", "ring", "carrier", "planet", "sun_mesh", "ring_mesh")
_SUPPORT = {"mass": float, "kx": float, "ky": float, "cx": float, "cy": float,
            "k_theta": float, "c_theta": float, "fixed": bool}
GEAR_MEMBER_KEYS = {"teeth": int, "base_radius": float, "inertia": float, **_SUPPORT}
CARRIER_KEYS = {"radius": float, "inertia": float, **_SUPPORT}
PLANET_KEYS = {"teeth": int, "base_radius": float, "inertia": float, "mass": float,
               "bearing_k": float, "bearing_c": float, "tip_radius": float}
#: a set's mesh tables take every key of a [[mesh]] but those the set decides
SET_MESH_KEYS = {k: v for k, v in MESH_KEYS.items()
                 if k not in ("name", "driving", "driven", "line_of_action_deg")}
SET_MESH_REQUIRED = ("km", "c", "b")

#: base pitches of meshing members differing by more than this (relative) are refused ...
BASE_PITCH_REFUSE = 0.02
#: ... and by more than this warned about
BASE_PITCH_WARN = 1e-4


# ---- the description -----------------------------------------------------------------------
@dataclass(frozen=True)
class CentralMember:
    """Sun, ring or carrier. ``radius``: the base radius [m] (carrier: the radius of the planet
    centres); ``teeth`` None for the carrier; ``mass`` None: the centre does not move (no
    translational support); kx, ky [N/m], cx, cy [N s/m]; k_theta [N m/rad], c_theta
    [N m s/rad] to ground; ``fixed``: rigidly held (no rotation coordinate)."""

    name: str
    radius: float
    inertia: float
    teeth: int | None = None
    mass: float | None = None
    kx: float = 0.0
    ky: float = 0.0
    cx: float = 0.0
    cy: float = 0.0
    k_theta: float = 0.0
    c_theta: float = 0.0
    fixed: bool = False

    @property
    def held(self) -> bool:
        return self.fixed or self.k_theta > 0

    @property
    def translates(self) -> bool:
        return self.mass is not None


@dataclass(frozen=True)
class PlanetGear:
    """Every planet alike: teeth, base_radius [m], inertia [kg m^2], mass [kg], the bearing's
    bearing_k [N/m], bearing_c [N s/m] (radial and tangential), tip_radius [m] or None."""

    teeth: int
    base_radius: float
    inertia: float
    mass: float | None = None
    bearing_k: float = 0.0
    bearing_c: float = 0.0
    tip_radius: float | None = None


@dataclass(frozen=True)
class SetMesh:
    """The law of the N sun-planet (or ring-planet) meshes: km [N/m], c [N s/m], b [m] and the
    other keys of a [[mesh]] as (key, value) pairs (the nonlinear law, for the kernels)."""

    km: float
    c: float
    b: float
    law: tuple = ()

    def get(self, key, default=None):
        return dict(self.law).get(key, default)


@dataclass(frozen=True)
class PlanetarySet:
    """One planetary set (module docstring); ``psi``: planet angles [rad], ``pin_errors``:
    (radial, tangential) [m] per planet; ``sun_ring_phase`` [cycles]."""

    name: str
    sun: CentralMember
    ring: CentralMember
    carrier: CentralMember
    planet: PlanetGear
    n_planets: int
    sun_mesh: SetMesh
    ring_mesh: SetMesh
    psi: tuple[float, ...] = ()
    pin_errors: tuple[tuple[float, float], ...] = ()
    lateral: bool = True
    sun_ring_phase: float = 0.0
    notes: dict = field(default_factory=dict, compare=False, hash=False, repr=False)

    def __post_init__(self):
        n = self.n_planets
        if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
            raise ConfigError(f"[[planetary]] '{self.name}': 'planets' must be a whole number "
                              f">= 1, got {n!r}")
        if not self.psi:
            object.__setattr__(self, "psi", tuple(2 * math.pi * i / n for i in range(n)))
            object.__setattr__(self, "notes", {**self.notes, "equally_spaced": True})
        if not self.pin_errors:
            object.__setattr__(self, "pin_errors", tuple((0.0, 0.0) for _ in range(n)))
        self.check()

    # ---- geometry ------------------------------------------------------------------------
    @property
    def where(self) -> str:
        return f"[[planetary]] '{self.name}'"

    @property
    def cos_alpha_sun(self) -> float:
        return (self.sun.radius + self.planet.base_radius) / self.carrier.radius

    @property
    def cos_alpha_ring(self) -> float:
        return (self.ring.radius - self.planet.base_radius) / self.carrier.radius

    @property
    def alpha_sun(self) -> float:
        """Operating pressure angle of the sun-planet meshes [rad]."""
        return math.acos(self.cos_alpha_sun)

    @property
    def alpha_ring(self) -> float:
        """Operating pressure angle of the ring-planet meshes [rad]."""
        return math.acos(self.cos_alpha_ring)

    @property
    def planet_tip_radius(self) -> float:
        """``planet.tip_radius``, or r_bp / cos a_s (z_p + 2) / z_p (the rule of the module)."""
        if self.planet.tip_radius is not None:
            return self.planet.tip_radius
        z = self.planet.teeth
        return self.planet.base_radius / self.cos_alpha_sun * (z + 2) / z

    @property
    def held(self) -> str:
        return next(h for h in CENTRAL if getattr(self, h).held)

    @property
    def equally_spaced(self) -> bool:
        n = self.n_planets
        return all(abs(((p - 2 * math.pi * i / n - self.psi[0] + math.pi) % (2 * math.pi))
                       - math.pi) < 1e-9 for i, p in enumerate(self.psi))

    def member(self, name: str) -> CentralMember:
        if name not in CENTRAL:
            raise ConfigError(unknown_key_message(name, CENTRAL, f"{self.where}'s members"))
        return getattr(self, name)

    # ---- checks --------------------------------------------------------------------------
    def check(self) -> None:
        w = self.where
        n = self.n_planets
        for h in CENTRAL:
            m = getattr(self, h)
            for key in ("radius", "inertia"):
                if not getattr(m, key) > 0:
                    k = "base_radius" if key == "radius" and h != "carrier" else key
                    raise ConfigError(f"{w}: '{h}.{k}' must be > 0, got {getattr(m, key)!r}")
            if m.mass is not None and not m.mass > 0:
                raise ConfigError(f"{w}: '{h}.mass' must be > 0, got {m.mass!r}")
            for key in ("kx", "ky", "cx", "cy", "k_theta", "c_theta"):
                if not getattr(m, key) >= 0:
                    raise ConfigError(f"{w}: '{h}.{key}' must be >= 0, got {getattr(m, key)!r}")
            if m.fixed and m.k_theta > 0:
                raise ConfigError(f"{w}: '{h}' is fixed (rigidly held) and has k_theta = "
                                  f"{m.k_theta!r}; give one or the other")
        p = self.planet
        for key in ("base_radius", "inertia"):
            if not getattr(p, key) > 0:
                raise ConfigError(f"{w}: 'planet.{key}' must be > 0, got {getattr(p, key)!r}")
        if p.mass is not None and not p.mass > 0:
            raise ConfigError(f"{w}: 'planet.mass' must be > 0, got {p.mass!r}")
        for key in ("bearing_k", "bearing_c"):
            if not getattr(p, key) >= 0:
                raise ConfigError(f"{w}: 'planet.{key}' must be >= 0, got {getattr(p, key)!r}")
        if p.tip_radius is not None and not p.tip_radius > p.base_radius:
            raise ConfigError(f"{w}: 'planet.tip_radius' must exceed the base radius "
                              f"{p.base_radius!r} m, got {p.tip_radius!r}")
        for mname in ("sun_mesh", "ring_mesh"):
            m = getattr(self, mname)
            for key in ("km", "c"):
                if not getattr(m, key) >= 0:
                    raise ConfigError(f"{w}: '{mname}.{key}' must be >= 0, got "
                                      f"{getattr(m, key)!r}")
            if not m.b > 0:
                raise ConfigError(f"{w}: '{mname}.b' must be > 0, got {m.b!r}")
        zs, zr, zp = self.sun.teeth, self.ring.teeth, self.planet.teeth
        for key, z in (("sun.teeth", zs), ("ring.teeth", zr), ("planet.teeth", zp)):
            if not (isinstance(z, int) and not isinstance(z, bool) and z >= 1):
                raise ConfigError(f"{w}: '{key}' must be a whole number >= 1, got {z!r}")
        if zr < zs + 2 * zp:
            raise ConfigError(f"{w}: 'ring.teeth' = {zr} is fewer than sun + 2 planets = "
                              f"{zs} + 2 x {zp} = {zs + 2 * zp}: the planets do not fit")
        # base pitch 2 pi r_b / z: equal for gears that mesh
        pb = {k: 2 * math.pi * r / z for k, r, z in (("sun", self.sun.radius, zs),
                                                      ("planet", p.base_radius, zp),
                                                      ("ring", self.ring.radius, zr))}
        for k in ("sun", "ring"):
            rel = pb[k] / pb["planet"] - 1.0
            msg = (f"{w}: the base pitch of the {k} (2 pi {k}.base_radius / {k}.teeth = "
                   f"{pb[k] * 1e3:.6g} mm) and the planet's ({pb['planet'] * 1e3:.6g} mm) differ "
                   f"by {rel:+.2e} relative")
            if abs(rel) > BASE_PITCH_REFUSE:
                raise ConfigError(msg + f": the teeth cannot mesh (more than "
                                  f"{BASE_PITCH_REFUSE:.0%})")
            if abs(rel) > BASE_PITCH_WARN:
                warnings.warn(msg + "; the speeds follow the teeth, the forces the radii",
                              stacklevel=3)
        for key, c in (("sun", self.cos_alpha_sun), ("ring", self.cos_alpha_ring)):
            if not 0 < c < 1:
                formula = ("(sun.base_radius + planet.base_radius) / carrier.radius"
                           if key == "sun" else
                           "(ring.base_radius - planet.base_radius) / carrier.radius")
                raise ConfigError(f"{w}: the {key}-planet meshes cannot exist: cos of the "
                                  f"operating pressure angle {formula} = {c:.6g}, not in (0, 1)")
        held = [h for h in CENTRAL if getattr(self, h).held]
        if len(held) != 1:
            raise ConfigError(f"{w}: exactly one of sun, ring, carrier must be held "
                              f"('fixed = true' or 'k_theta > 0'), got "
                              f"{', '.join(held) if held else 'none'}")
        if len(self.psi) != n:
            raise ConfigError(f"{w}: 'planet_angles_deg' has {len(self.psi)} angles for "
                              f"planets = {n}")
        if len(self.pin_errors) != n:
            raise ConfigError(f"{w}: 'pin_errors' has {len(self.pin_errors)} entries for "
                              f"planets = {n}")
        deg = [math.degrees(a) for a in self.psi]
        if any(not 0 <= d < 360 for d in deg) or any(b <= a for a, b in zip(deg, deg[1:])):
            raise ConfigError(f"{w}: 'planet_angles_deg' must increase within [0, 360), got "
                              f"{[round(d, 6) for d in deg]}")
        if n > 1:
            tip = self.planet_tip_radius
            gaps = [b - a for a, b in zip(self.psi, self.psi[1:])] + \
                [2 * math.pi - self.psi[-1] + self.psi[0]]
            for i, g in enumerate(gaps):
                dist = 2 * self.carrier.radius * math.sin(g / 2)
                if dist <= 2 * tip:
                    j = (i + 1) % n
                    raise ConfigError(
                        f"{w}: planets {i + 1} and {j + 1} overlap: their centres are "
                        f"{dist * 1e3:.6g} mm apart ({math.degrees(g):.6g} deg on "
                        f"carrier.radius = {self.carrier.radius!r} m), their tip circles need "
                        f"{2 * tip * 1e3:.6g} mm (tip radius {tip * 1e3:.6g} mm"
                        + ("" if self.planet.tip_radius is not None else
                           ", estimated as r_bp / cos a_s (z_p + 2) / z_p") + ")")
        if self.equally_spaced and (zs + zr) % n != 0:
            warnings.warn(f"{w}: the planets are equally spaced but (sun.teeth + ring.teeth) / "
                          f"planets = ({zs} + {zr}) / {n} = {(zs + zr) / n:.6g} is not whole: "
                          "they cannot be assembled so", stacklevel=3)


# ---- the config ----------------------------------------------------------------------------
def _member(where, name, table, lateral) -> CentralMember:
    keys = CARRIER_KEYS if name == "carrier" else GEAR_MEMBER_KEYS
    req = ("radius", "inertia") if name == "carrier" else ("teeth", "base_radius", "inertia")
    d = _table(f"{where} [planetary.{name}]", table, keys, req)
    given = [k for k in ("mass", "kx", "ky", "cx", "cy") if k in d]
    if given and lateral:
        missing = [k for k in ("mass", "kx", "ky") if k not in d]
        if missing:
            raise ConfigError(f"{where}: a translational support of the {name} needs 'mass', "
                              f"'kx' and 'ky' (missing '{name}.{missing[0]}'); without them its "
                              "centre is fixed")
    sup = {k: d[k] for k in ("kx", "ky", "cx", "cy") if k in d} if (given and lateral) else {}
    return CentralMember(name=name, radius=d["radius" if name == "carrier" else "base_radius"],
                         inertia=d["inertia"], teeth=d.get("teeth"),
                         mass=d.get("mass") if (given and lateral) else None,
                         k_theta=d.get("k_theta", 0.0), c_theta=d.get("c_theta", 0.0),
                         fixed=d.get("fixed", False), **sup)


def planetary_from_config(table: dict) -> PlanetarySet:
    """A :class:`PlanetarySet` from one ``[[planetary]]`` table (a parsed TOML dict). Every key
    is checked; an unknown one names the nearest valid one."""
    where = "[[planetary]]" if not isinstance(table, dict) or "name" not in table \
        else f"[[planetary]] '{table['name']}'"
    d = _table(where, table, SET_KEYS, SET_REQUIRED)
    n = d["planets"]
    if n < 1:
        raise ConfigError(f"{where}: 'planets' must be a whole number >= 1, got {n!r}")
    lateral = d.get("lateral", True)
    members = {h: _member(where, h, d[h], lateral) for h in CENTRAL}
    pd = _table(f"{where} [planetary.planet]", d["planet"], PLANET_KEYS,
                ("teeth", "base_radius", "inertia"))
    if lateral:
        missing = [k for k in ("mass", "bearing_k") if k not in pd]
        if missing:
            raise ConfigError(f"{where}: missing key 'planet.{missing[0]}' (lateral = true: the "
                              "planets move on their bearings; lateral = false rides them "
                              "rigidly on the carrier)")
    planet = PlanetGear(teeth=pd["teeth"], base_radius=pd["base_radius"], inertia=pd["inertia"],
                        mass=pd.get("mass"), bearing_k=pd.get("bearing_k", 0.0),
                        bearing_c=pd.get("bearing_c", 0.0), tip_radius=pd.get("tip_radius"))
    meshes = {}
    for mname in ("sun_mesh", "ring_mesh"):
        md = _table(f"{where} [planetary.{mname}]", d[mname], SET_MESH_KEYS, SET_MESH_REQUIRED)
        law = tuple(sorted((k, _frozen(v)) for k, v in md.items() if k not in ("km", "c", "b")))
        meshes[mname] = SetMesh(km=md["km"], c=md["c"], b=md["b"], law=law)
    psi = ()
    if "planet_angles_deg" in d:
        ang = d["planet_angles_deg"]
        if len(ang) != n:
            raise ConfigError(f"{where}: 'planet_angles_deg' has {len(ang)} angles for "
                              f"planets = {n}, got {ang!r}")
        psi = tuple(math.radians(_value(where, f"planet_angles_deg[{i}]", a, float))
                    for i, a in enumerate(ang))
    errs = ()
    if "pin_errors" in d:
        pe = d["pin_errors"]
        if len(pe) != n:
            raise ConfigError(f"{where}: 'pin_errors' has {len(pe)} entries for planets = {n}, "
                              f"got {pe!r}")
        out = []
        for i, e in enumerate(pe):
            if not (isinstance(e, list) and len(e) == 2):
                raise ConfigError(f"{where}: 'pin_errors[{i}]' must be [radial, tangential] "
                                  f"[m], got {e!r}")
            out.append(tuple(_value(where, f"pin_errors[{i}][{j}]", v, float)
                             for j, v in enumerate(e)))
        errs = tuple(out)
    return PlanetarySet(name=d["name"], sun=members["sun"], ring=members["ring"],
                        carrier=members["carrier"], planet=planet, n_planets=n,
                        sun_mesh=meshes["sun_mesh"], ring_mesh=meshes["ring_mesh"], psi=psi,
                        pin_errors=errs, lateral=lateral,
                        sun_ring_phase=d.get("sun_ring_phase", 0.0))


def _frozen(v):
    if isinstance(v, list):
        return tuple(_frozen(x) for x in v)
    return v


# ---- kinematics ------------------------------------------------------------------------------
def speeds(pset: PlanetarySet, input_member: str = "sun", input_speed: float = 1.0) -> dict:
    """Nominal speeds (any unit: rad/s, rpm) of every member with the held member at rest and
    ``input_member`` at ``input_speed``: ``sun``, ``ring``, ``carrier``, ``planet`` (absolute),
    ``planet_relative`` (relative to the carrier), and ``mesh_frequency`` in cycles per unit of
    angle (2 pi rad or one revolution) per unit time: z_s |w_s - w_c| (rpm in: cycles/min)."""
    pset.member(input_member)
    held = pset.held
    if input_member == held:
        raise ConfigError(f"{pset.where}: the input '{input_member}' is the held member")
    zs, zr, zp = pset.sun.teeth, pset.ring.teeth, pset.planet.teeth
    # w_s zs + w_r zr = w_c (zs + zr) (Willis); held member at 0
    w = {held: 0.0, input_member: float(input_speed)}
    other = next(h for h in CENTRAL if h not in w)
    if other == "carrier":
        w["carrier"] = (w["sun"] * zs + w["ring"] * zr) / (zs + zr)
    elif other == "sun":
        w["sun"] = (w["carrier"] * (zs + zr) - w["ring"] * zr) / zs
    else:
        w["ring"] = (w["carrier"] * (zs + zr) - w["sun"] * zs) / zr
    rel = -(zs / zp) * (w["sun"] - w["carrier"])
    return {"sun": w["sun"], "ring": w["ring"], "carrier": w["carrier"],
            "planet": w["carrier"] + rel, "planet_relative": rel,
            "mesh_frequency": zs * abs(w["sun"] - w["carrier"])}


def mesh_frequency_hz(pset: PlanetarySet, input_member: str = "sun",
                      input_rpm: float = 1000.0) -> float:
    """The tooth-passing frequency of every mesh of the set [Hz] at ``input_rpm`` of the input."""
    return speeds(pset, input_member, input_rpm)["mesh_frequency"] / 60.0


def mesh_phases(pset: PlanetarySet) -> dict:
    """Mesh phases in fractions of a mesh cycle (Parker & Lin 2004): ``sun`` gamma_sn,
    ``ring`` gamma_rn (each relative to planet 1's mesh of its kind, mod 1) and
    ``ring_absolute`` gamma_rn + gamma_rs (relative to sun-planet mesh 1; gamma_rs =
    ``sun_ring_phase``, default 0)."""
    zs, zr = pset.sun.teeth, pset.ring.teeth
    p0 = pset.psi[0]
    sun = tuple((zs * (p - p0) / (2 * math.pi)) % 1.0 for p in pset.psi)
    ring = tuple((zr * (p - p0) / (2 * math.pi)) % 1.0 for p in pset.psi)
    sun = tuple(0.0 if abs(v - 1.0) < 1e-9 or v < 1e-9 else v for v in sun)
    ring = tuple(0.0 if abs(v - 1.0) < 1e-9 or v < 1e-9 else v for v in ring)
    return {"sun": sun, "ring": ring,
            "ring_absolute": tuple((v + pset.sun_ring_phase) % 1.0 for v in ring),
            "sun_ring": pset.sun_ring_phase}


# ---- the linear model ----------------------------------------------------------------------
@dataclass(frozen=True)
class Spring:
    name: str
    kind: str            # "sun_mesh", "ring_mesh", "bearing", "support"
    k: float
    c: float
    b: np.ndarray
    d0: float = 0.0


@dataclass(frozen=True)
class LinearPlanetary:
    """The matrices of the set's linear model (module docstring), in ``names`` order.

    ``radius[i]``: r of coordinate i (theta = u / r; 1 for translations); ``kinds[i]``:
    ``rotation``/``translation``; ``member[i]``: sun, ring, carrier or planet<n>;
    ``springs``: the springs in the reduced coordinates (deflection b . q + d0);
    ``f_error``: the forces of the pin errors."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    member: tuple[str, ...]
    radius: np.ndarray
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    K_omega: np.ndarray
    K_pre: np.ndarray
    f_error: np.ndarray
    springs: tuple = ()

    def index(self, name: str) -> int:
        return self.names.index(name)

    def groups(self):
        """Boolean masks: central rotations, central translations, planets."""
        central = np.array([not m.startswith("planet") for m in self.member])
        rot = np.array([k == "rotation" for k in self.kinds])
        return central & rot, central & ~rot, ~central


def _full_coordinates(pset: PlanetarySet):
    """The lateral-torsional coordinates before any reduction: (name, kind, member, radius)."""
    out = []
    for h in CENTRAL:
        m = pset.member(h)
        if m.translates:
            out += [(f"{pset.name}.{h}.x", "translation", h, 1.0),
                    (f"{pset.name}.{h}.y", "translation", h, 1.0)]
        out.append((f"{pset.name}.{h}.u", "rotation", h, m.radius))
    for n in range(pset.n_planets):
        p = f"planet{n + 1}"
        out += [(f"{pset.name}.{p}.x", "translation", p, 1.0),
                (f"{pset.name}.{p}.y", "translation", p, 1.0),
                (f"{pset.name}.{p}.u", "rotation", p, pset.planet.base_radius)]
    return out


def linear_model(pset: PlanetarySet) -> LinearPlanetary:
    """M, K, C, G, K_Omega, K_pre and the pin-error forces of the set (module docstring)."""
    coords = _full_coordinates(pset)
    idx = {c[0]: i for i, c in enumerate(coords)}
    nf = len(coords)
    s = pset.name

    def vec(**terms):
        b = np.zeros(nf)
        for key, v in terms.items():
            name = f"{s}.{key.replace('__', '.')}"
            if name in idx:
                b[idx[name]] += v
        return b

    springs = []
    a_s, a_r = pset.alpha_sun, pset.alpha_ring
    p = pset.planet
    for n, psi in enumerate(pset.psi):
        pl = f"planet{n + 1}"
        ps, pr = psi - a_s, psi + a_r
        springs.append(Spring(f"{s}.sp{n + 1}", "sun_mesh", pset.sun_mesh.km, pset.sun_mesh.c,
                              vec(sun__x=-math.sin(ps), sun__y=math.cos(ps), sun__u=1.0,
                                  **{f"{pl}__x": -math.sin(a_s), f"{pl}__y": -math.cos(a_s),
                                     f"{pl}__u": 1.0})))
        springs.append(Spring(f"{s}.rp{n + 1}", "ring_mesh", pset.ring_mesh.km,
                              pset.ring_mesh.c,
                              vec(ring__x=-math.sin(pr), ring__y=math.cos(pr), ring__u=1.0,
                                  **{f"{pl}__x": math.sin(a_r), f"{pl}__y": -math.cos(a_r),
                                     f"{pl}__u": -1.0})))
        er, et = pset.pin_errors[n]
        springs.append(Spring(f"{s}.{pl}.bearing_r", "bearing", p.bearing_k, p.bearing_c,
                              vec(carrier__x=math.cos(psi), carrier__y=math.sin(psi),
                                  **{f"{pl}__x": -1.0}), er))
        springs.append(Spring(f"{s}.{pl}.bearing_t", "bearing", p.bearing_k, p.bearing_c,
                              vec(carrier__x=-math.sin(psi), carrier__y=math.cos(psi),
                                  carrier__u=1.0, **{f"{pl}__y": -1.0}), et))
    for h in CENTRAL:
        m = pset.member(h)
        if m.translates:
            springs.append(Spring(f"{s}.{h}.support_x", "support", m.kx, m.cx,
                                  vec(**{f"{h}__x": 1.0})))
            springs.append(Spring(f"{s}.{h}.support_y", "support", m.ky, m.cy,
                                  vec(**{f"{h}__y": 1.0})))
        if m.k_theta > 0 or m.c_theta > 0:
            r2 = m.radius ** 2
            springs.append(Spring(f"{s}.{h}.support_theta", "support", m.k_theta / r2,
                                  m.c_theta / r2, vec(**{f"{h}__u": 1.0})))
    # masses, gyroscopic and centripetal matrices in the full coordinates
    M = np.zeros((nf, nf))
    G = np.zeros((nf, nf))
    KO = np.zeros((nf, nf))
    KP = np.zeros((nf, nf))
    for h in CENTRAL:
        m = pset.member(h)
        M[idx[f"{s}.{h}.u"], idx[f"{s}.{h}.u"]] = m.inertia / m.radius ** 2
        if m.translates:
            ix, iy = idx[f"{s}.{h}.x"], idx[f"{s}.{h}.y"]
            _translation(M, G, KO, ix, iy, m.mass)
    mp = p.mass if p.mass is not None else 0.0
    uc = idx[f"{s}.carrier.u"]
    for n in range(pset.n_planets):
        pl = f"{s}.planet{n + 1}"
        iu = idx[f"{pl}.u"]
        M[iu, iu] = p.inertia / p.base_radius ** 2
        _translation(M, G, KO, idx[f"{pl}.x"], idx[f"{pl}.y"], mp)
        KP[uc, uc] += mp        # -Omega^2 (K_Omega - K_pre): +m_p Omega^2 on u_c
    # the reduction q_full = T q + q0: held member rigid, torsional model
    keep = []
    T_cols = []
    q0 = np.zeros(nf)
    rigid_springs = set()
    if pset.lateral:
        for i, (name, kind, mem, _) in enumerate(coords):
            if kind == "rotation" and mem in CENTRAL and pset.member(mem).fixed:
                continue
            keep.append(coords[i])
            col = np.zeros(nf)
            col[i] = 1.0
            T_cols.append(col)
    else:
        for h in CENTRAL:
            if pset.member(h).fixed:
                continue
            i = idx[f"{s}.{h}.u"]
            col = np.zeros(nf)
            col[i] = 1.0
            if h == "carrier":
                for n in range(pset.n_planets):
                    col[idx[f"{s}.planet{n + 1}.y"]] = 1.0
            keep.append(coords[i])
            T_cols.append(col)
        for n in range(pset.n_planets):
            i = idx[f"{s}.planet{n + 1}.u"]
            col = np.zeros(nf)
            col[i] = 1.0
            keep.append(coords[i])
            T_cols.append(col)
            er, et = pset.pin_errors[n]
            q0[idx[f"{s}.planet{n + 1}.x"]] = er
            q0[idx[f"{s}.planet{n + 1}.y"]] = et
        rigid_springs = {sp.name for sp in springs if sp.kind == "bearing"}
        G[:] = 0.0
        KO[:] = 0.0
        KP[:] = 0.0
    T = np.array(T_cols).T
    red = []
    K = np.zeros((len(keep), len(keep)))
    C = np.zeros_like(K)
    f = np.zeros(len(keep))
    for sp in springs:
        if sp.name in rigid_springs:
            continue
        b = T.T @ sp.b
        d0 = sp.d0 + float(sp.b @ q0)
        red.append(Spring(sp.name, sp.kind, sp.k, sp.c, b, d0))
        K += sp.k * np.outer(b, b)
        C += sp.c * np.outer(b, b)
        f -= sp.k * d0 * b
    return LinearPlanetary(names=tuple(c[0] for c in keep), kinds=tuple(c[1] for c in keep),
                           member=tuple(c[2] for c in keep),
                           radius=np.array([c[3] for c in keep]), M=T.T @ M @ T, K=K, C=C,
                           G=T.T @ G @ T, K_omega=T.T @ KO @ T, K_pre=T.T @ KP @ T, f_error=f,
                           springs=tuple(red))


def _translation(M, G, KO, ix, iy, m):
    M[ix, ix] = M[iy, iy] = m
    G[ix, iy] = -2.0 * m
    G[iy, ix] = 2.0 * m
    KO[ix, ix] = KO[iy, iy] = m


# ---- modes -----------------------------------------------------------------------------------
KINDS = ("rotational", "translational", "planet", "mixed")


@dataclass(frozen=True)
class PlanetaryModes:
    """``frequency_hz`` ascending, ``shapes[:, i]`` the mode of frequency i (mass-normalised;
    complex at speed), ``kinds[i]`` its kind (:func:`classify`), ``names`` the coordinates."""

    frequency_hz: np.ndarray
    shapes: np.ndarray
    kinds: tuple[str, ...]
    names: tuple[str, ...]
    omega: float = 0.0

    def count(self, kind: str) -> int:
        return sum(k == kind for k in self.kinds)


def classify(model: LinearPlanetary, shape, tol: float = 1e-6) -> str:
    """Lin & Parker's kind of a mode by the shares of its kinetic energy |phi|^T M |phi| (per
    coordinate) in the central rotations, central translations and planets: ``planet`` where the
    central members' share is below ``tol``; ``rotational`` where the central translations' is
    (and the planets move alike); ``translational`` where the central rotations' is; else
    ``mixed``."""
    phi = np.asarray(shape)
    e = np.abs(phi) ** 2 * np.diag(model.M)
    total = e.sum()
    if total == 0:
        return "mixed"
    rot, trans, _ = model.groups()
    sr, st = e[rot].sum() / total, e[trans].sum() / total
    if sr + st < tol:
        return "planet"
    if st < tol:
        # every planet alike
        per = {}
        for i, m in enumerate(model.member):
            if m.startswith("planet"):
                per.setdefault(m, []).append(phi[i])
        rows = np.array(list(per.values()))
        scale = np.sqrt(total)
        if len(rows) < 2 or np.max(np.abs(rows - rows[0])) <= math.sqrt(tol) * scale:
            return "rotational"
        return "mixed"
    if sr < tol:
        return "translational"
    return "mixed"


def natural_modes(pset: PlanetarySet, tol: float = 1e-6) -> PlanetaryModes:
    """Natural frequencies [Hz] and shapes of (M, K) at rest (no speed terms, no damping); a
    zero-stiffness direction (the rigid-body rotation) gives 0 Hz."""
    from scipy.linalg import eigh
    model = linear_model(pset)
    lam, vec = eigh(model.K, model.M)
    w = np.sqrt(np.clip(lam, 0.0, None))
    # round-off of the rigid-body mode
    w[lam < 1e-9 * max(abs(lam).max(), 1.0)] = 0.0
    kinds = tuple(classify(model, vec[:, i], tol) for i in range(len(w)))
    return PlanetaryModes(w / (2 * math.pi), vec, kinds, model.names)


def modes_at_speed(pset: PlanetarySet, omega: float, tol: float = 1e-6,
                   preload: bool = True) -> PlanetaryModes:
    """The modes at the carrier's nominal speed ``omega`` [rad/s]: the eigenvalues lambda = i w
    of M q'' + Omega G q' + (K - Omega^2 (K_Omega - K_pre)) q = 0 (no damping), the w >= 0 half
    sorted ascending, their complex shapes (the displacement part) and kinds. ``preload``:
    include the centrifugal bearing preload K_pre (module docstring). A divergence (real
    lambda) is reported with its growth rate as a negative frequency."""
    from scipy.linalg import cholesky, eig, solve_triangular
    if omega != 0:
        for h in CENTRAL:
            m = pset.member(h)
            if m.translates and m.kx != m.ky:
                raise ConfigError(f"{pset.where}: the {h}'s support is anisotropic (kx = "
                                  f"{m.kx!r}, ky = {m.ky!r} N/m): it varies in the rotating "
                                  "frame, so the modes at speed need kx = ky")
    model = linear_model(pset)
    n = len(model.names)
    Ks = model.K - omega ** 2 * (model.K_omega - (model.K_pre if preload else 0.0))
    # mass-normalised (p = L^T q, M = L L^T) and scaled (v = p' / w0) first-order form: the
    # eigenvalues lambda of [[0, w0 I], [-Kt / w0, -Omega Gt]] are those of the system
    L = cholesky(model.M, lower=True)

    def sandwich(A):
        X = solve_triangular(L, A, lower=True)
        return solve_triangular(L, X.T, lower=True).T

    Kt, Gt = sandwich(Ks), sandwich(model.G)
    w2 = np.abs(np.linalg.eigvalsh(sandwich(model.K)))
    scale = max(math.sqrt(w2.max()), 1.0)
    w0 = math.sqrt(scale * max(math.sqrt(np.median(w2)), 1.0))
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = w0 * np.eye(n)
    A[n:, :n] = -Kt / w0
    A[n:, n:] = -omega * Gt
    lam, vec = eig(A)
    vec = np.vstack([solve_triangular(L.T, vec[:n], lower=False), vec[n:]])
    pick = []
    for i, z in enumerate(lam):
        if abs(z.imag) > 1e-6 * scale and z.imag > 0:
            pick.append((z.imag, i))
        elif abs(z.imag) <= 1e-6 * scale and z.real >= -1e-6 * scale:
            # zero (rigid-body) or divergent: once each
            pick.append((-z.real if z.real > 1e-6 * scale else 0.0, i))
    # the zero eigenvalue of a rigid mode comes as a double root: keep one per pair
    zeros = [p for p in pick if p[0] == 0.0]
    pick = [p for p in pick if p[0] != 0.0] + zeros[: max(len(zeros) // 2, 1 if zeros else 0)]
    pick.sort(key=lambda p: p[0])
    w = np.array([p[0] for p in pick])
    shapes = np.array([vec[:n, p[1]] for p in pick]).T
    kinds = tuple(classify(model, shapes[:, i], tol) for i in range(len(pick)))
    return PlanetaryModes(w / (2 * math.pi), shapes, kinds, model.names, omega)


# ---- statics ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class LoadSharing:
    """The static solution: ``q`` [m] in ``names`` order, the sun-planet and ring-planet mesh
    forces [N] per planet, the load sharing factor N max F_sp / sum F_sp, and notes."""

    names: tuple[str, ...]
    q: np.ndarray
    sun_mesh_forces: np.ndarray
    ring_mesh_forces: np.ndarray
    load_sharing_factor: float
    notes: tuple[str, ...] = ()


def static_load_sharing(pset: PlanetarySet, input_torque: float, input_member: str = "sun",
                        output_member: str | None = None) -> LoadSharing:
    """K q = f: ``input_torque`` [N m] on ``input_member``, the output member's rotation held
    (it carries the balancing load; default the member neither held nor input), the pin errors
    of the set; the meshes linear (always in contact: a negative force is noted, the linear
    answer then wrong)."""
    pset.member(input_member)
    held = pset.held
    if output_member is None:
        output_member = next(h for h in CENTRAL if h not in (held, input_member))
    pset.member(output_member)
    if len({input_member, output_member, held}) != 3:
        raise ConfigError(f"{pset.where}: the input '{input_member}', the output "
                          f"'{output_member}' and the held member '{held}' must differ")
    model = linear_model(pset)
    K = model.K.copy()
    f = model.f_error.copy()
    iu = model.index(f"{pset.name}.{input_member}.u")
    f[iu] += input_torque / pset.member(input_member).radius
    out = f"{pset.name}.{output_member}.u"
    keep = [i for i, nm in enumerate(model.names) if nm != out]
    q = np.zeros(len(model.names))
    q[keep] = np.linalg.solve(K[np.ix_(keep, keep)], f[keep])
    Fs, Fr = [], []
    for sp in model.springs:
        if sp.kind in ("sun_mesh", "ring_mesh"):
            (Fs if sp.kind == "sun_mesh" else Fr).append(sp.k * (float(sp.b @ q) + sp.d0))
    Fs, Fr = np.array(Fs), np.array(Fr)
    notes = []
    if (Fs < 0).any() or (Fr < 0).any():
        notes.append("a mesh force is negative: that mesh has lost contact and the linear "
                     "solution does not hold")
    total = Fs.sum()
    lsf = pset.n_planets * Fs.max() / total if total > 0 else math.nan
    return LoadSharing(model.names, q, Fs, Fr, float(lsf), tuple(notes))
