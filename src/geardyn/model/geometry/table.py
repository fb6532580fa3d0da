"""The ``[geometry]`` config table: its keys, their checks, and the route to the physical
parameters of the model.

:data:`GEOMETRY_KEYS` lists every key with its default, unit and meaning (documented in
``examples/geometry.toml``), :data:`GEOMETRY_CHOICES` the keys that take one of a few words.
:func:`pair_from_table` checks the keys and values of a table and builds its
:class:`~.gears.GearPair`; :func:`model_tables_from_geometry` derives from it every parameter of
the seed paper's model (:class:`geardyn.model.params.PhysicalParams`, Eq. 6-7): the blanks'
masses and inertias and the base radii (:mod:`.gears`), the mean mesh stiffness and its Fourier
harmonics by the potential-energy method (:mod:`.energy`) or scaled to the ISO 6336-1 method B
mean c_gamma_alpha b (:mod:`.iso6336`), the loads, the mesh damping c = 2 zeta sqrt(k_m m) with
m the equivalent mass of Eq. (7), the meshing angle and the pitch-point phase; and, for
reports, every derived quantity with its unit (the static transmission deflection F_n/k among
them). :func:`physical_from_geometry` builds the ``PhysicalParams`` and names the
``[geometry]`` keys a derived value that leaves the range of double precision comes from
(:data:`PHYSICAL_SOURCES`). :func:`dynamic_factor_from_table` gives the ISO 6336-1 method B
dynamic factor of the table's pair (:class:`~.iso6336.IsoDynamicFactor`) from its deviations
(``accuracy_grade``, or ``pitch_deviation`` and ``profile_deviation``) and materials.

An internal pair (``internal = true``) has its geometry and ISO values
(:func:`pair_from_table`, :func:`dynamic_factor_from_table`) but no dynamic model: the
potential-energy tooth model and the blanks are for external gears.

Errors are :class:`~geardyn.errors.ConfigError` naming the key and the reason; where the
standard allows a case but flags it, a warning (``warnings.warn``). The derivation is described
in ``docs/geometry.md``.
"""

from __future__ import annotations

import math
import sys
import warnings
from typing import Any

import numpy as np

from ...errors import ConfigError, unknown_key_message
from .energy import sainsot_coefficients
from .gears import GearGeometry, GearPair
from .helical import (
    HELICAL_NOTE,
    HELIX_LIMIT_DEG,
    contact_line_cycle,
    contact_line_extremes,
    contact_line_mean,
    helical_stiffness_cycle,
    transverse_section,
)
from .iso6336 import (
    ISO_E_STEEL,
    IsoDynamicFactor,
    iso1328_tolerances,
    pair_blank_factor,
    pair_iso_dynamic_factor,
    pair_iso_stiffness,
)
from .material import Material

#: key -> (default, unit, meaning); default None = required (see examples/geometry.toml).
GEOMETRY_KEYS: dict[str, tuple[Any, str, str]] = {
    "z1": (None, "-", "teeth of the driving gear"),
    "z2": (None, "-", "teeth of the driven gear"),
    "module": (None, "m", "module m (the normal module m_n of a helical pair, ISO 21771)"),
    "pressure_angle_deg": (20.0, "deg", ("reference (tool) pressure angle alpha (the normal "
                           "pressure angle alpha_n of a helical pair)")),
    "helix_angle_deg": (0.0, "deg", ("helix angle beta at the reference circle, inside (-45, "
                        "45) deg (0: spur; the sign is the hand of gear 1); x1, x2 and the "
                        "tooth coefficients are then those of the normal section")),
    "face_width": (None, "m", "face width b (both gears)"),
    "x1": (0.0, "-", "profile shift coefficient, gear 1"),
    "x2": (0.0, "-", "profile shift coefficient, gear 2"),
    "addendum_coeff": (1.0, "-", "addendum h_a/m of both gears"),
    "addendum_coeff_1": ("addendum_coeff", "-", "addendum h_a/m, gear 1"),
    "addendum_coeff_2": ("addendum_coeff", "-", "addendum h_a/m, gear 2"),
    "tip_diameter_1": ("d1 + 2 m (h_a + x1)", "m", ("tip diameter d_a of gear 1 (tip "
                       "shortening); instead of addendum_coeff_1")),
    "tip_diameter_2": ("d2 + 2 m (h_a + x2)", "m", ("tip diameter of gear 2 (internal: "
                       "d2 - 2 m (h_a + x2)); instead of addendum_coeff_2")),
    "internal": (False, "-", ("gear 2 is an internal gear (x2 in the sign convention of ISO "
                 "21771): its geometry and ISO values, no dynamic model")),
    "dedendum_coeff": (1.25, "-", "dedendum h_f/m of both gears (tool addendum h_fP/m)"),
    "bore_diameter_1": ("0.5 d1", "m", ("bore diameter, gear 1 (default half the reference "
                        "diameter)")),
    "bore_diameter_2": ("0.5 d2", "m", "bore diameter, gear 2"),
    "web_thickness_1": ("solid disc", "m", ("web thickness b_s of a webbed blank, gear 1 "
                        "(ISO 6336-1 gear blank factor C_R; with rim_thickness_1)")),
    "web_thickness_2": ("solid disc", "m", "web thickness b_s of a webbed blank, gear 2"),
    "rim_thickness_1": ("solid disc", "m", ("rim thickness s_R under the root circle of a "
                        "webbed blank, gear 1")),
    "rim_thickness_2": ("solid disc", "m", "rim thickness s_R of a webbed blank, gear 2"),
    "tool_tip_radius_coeff": (0.38, "-", "tip radius of the generating rack rho_fP/m"),
    "blank_diameter": ("reference", "-", "disc for mass and inertia: 'reference' or 'tip'"),
    "youngs_modulus": (ISO_E_STEEL, "Pa", "Young's modulus, both gears"),
    "youngs_modulus_1": ("youngs_modulus", "Pa", "Young's modulus, gear 1"),
    "youngs_modulus_2": ("youngs_modulus", "Pa", "Young's modulus, gear 2"),
    "poisson_ratio": (0.3, "-", "Poisson's ratio, both gears"),
    "poisson_ratio_1": ("poisson_ratio", "-", "Poisson's ratio, gear 1"),
    "poisson_ratio_2": ("poisson_ratio", "-", "Poisson's ratio, gear 2"),
    "density": (7850.0, "kg/m^3", "density, both gears"),
    "density_1": ("density", "kg/m^3", "density, gear 1"),
    "density_2": ("density", "kg/m^3", "density, gear 2"),
    "heat_treatment": ("case_hardened", "-", ("ISO 6336-1 running-in class, both gears: "
                       "'case_hardened', 'through_hardened' or 'cast_iron'")),
    "heat_treatment_1": ("as heat_treatment", "-", "running-in class, gear 1"),
    "heat_treatment_2": ("as heat_treatment", "-", "running-in class, gear 2"),
    "contact_fatigue_limit": (1500.0e6, "Pa", ("sigma_Hlim, both gears (running-in "
                              "allowances of the ISO dynamic factor)")),
    "contact_fatigue_limit_1": ("contact_fatigue_limit", "Pa", "sigma_Hlim, gear 1"),
    "contact_fatigue_limit_2": ("contact_fatigue_limit", "Pa", "sigma_Hlim, gear 2"),
    "normal_load_per_width": (None, "N/m", "normal tooth load per face width (or torque_1)"),
    "torque_1": (None, "N m", "torque on the driving gear (or normal_load_per_width)"),
    "application_factor": (1.0, "-", "K_A for the ISO specific load F_t K_A K_gamma/b"),
    "mesh_load_factor": (1.0, "-", ("K_gamma, the mesh load factor of multi-path trains, in "
                         "the ISO specific load F_t K_A K_gamma/b")),
    "accuracy_grade": (None, "-", ("ISO 1328-1:1995 accuracy grade 0..12 of both gears: the "
                       "deviations of the ISO dynamic factor")),
    "pitch_deviation": (None, "m", ("base pitch deviation f_pb of the pair (the larger), for "
                        "the ISO dynamic factor (instead of accuracy_grade)")),
    "profile_deviation": (None, "m", ("profile form deviation f_f_alpha of the pair (the "
                          "larger), for the ISO dynamic factor")),
    "tip_relief": (0.0, "m", "design tip relief C_a of the ISO dynamic factor (B_k)"),
    "k1x": (None, "N/m", "support stiffness, gear 1, x"),
    "k1y": (None, "N/m", "support stiffness, gear 1, y (line of action)"),
    "k2x": (None, "N/m", "support stiffness, gear 2, x"),
    "k2y": (None, "N/m", "support stiffness, gear 2, y"),
    "c1x": (0.0, "N s/m", "support damping, gear 1, x"),
    "c1y": (0.0, "N s/m", "support damping, gear 1, y"),
    "c2x": (0.0, "N s/m", "support damping, gear 2, x"),
    "c2y": (0.0, "N s/m", "support damping, gear 2, y"),
    "b": (None, "m", "half backlash (the gap is 2b)"),
    "mesh_damping_ratio": (0.05, "-", "zeta: c = 2 zeta sqrt(k_m m) (or mesh_damping)"),
    "mesh_damping": (None, "N s/m", "mesh damping c (instead of mesh_damping_ratio)"),
    "mu": (0.0, "-", "friction coefficient"),
    "friction": ("constant", "-", "'constant' or 'reversing' (sign flips at the pitch point)"),
    "beta_deg": ("alpha_w", "deg", ("meshing angle beta of Eq. (7) (default: working pressure "
                 "angle)")),
    "H": (0.0, "m", "distance meshing point - pitch point of Eq. (7)"),
    "n_harmonics": (5, "-", "harmonics of k(t) passed to the model (1 = the paper's)"),
    "stiffness_model": ("potential_energy", "-", ("'potential_energy', 'iso_scaled' (the "
                        "potential-energy shape scaled to the ISO mean c_gamma_alpha b) or "
                        "'contact_lines' (c_gamma_alpha b times the contact-line length over "
                        "its mean)")),
    "plane_strain": (False, "-", "tooth beams with E/(1-nu^2) instead of E"),
    "below_base_profile": ("parallel", "-", ("flank below the base circle: 'parallel' or "
                           "'radial'")),
    "ea": (0.0, "m", "first static transmission error amplitude"),
    "eb": (0.0, "m", "second static transmission error amplitude"),
    "phia": (0.0, "rad", "phase of ea (mesh phase origin: a pair enters contact)"),
    "phib": (0.0, "rad", "phase of eb"),
    "gap_stiffness_ratio": (0.0, "-", "stiffness inside the gap / outside"),
}


def _num(table, key, where, default=None, positive=False, nonneg=False, lo=None, hi=None):
    if key not in table:
        if default is None:
            raise ConfigError(f"{where}: missing key '{key}' ({GEOMETRY_KEYS[key][2]}, "
                              f"[{GEOMETRY_KEYS[key][1]}])")
        return float(default)
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"{where}: '{key}' must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ConfigError(f"{where}: '{key}' must be finite, got {v!r}")
    if positive and not v > 0:
        raise ConfigError(f"{where}: '{key}' must be > 0, got {v!r}")
    if nonneg and not v >= 0:
        raise ConfigError(f"{where}: '{key}' must be >= 0, got {v!r}")
    if lo is not None and not v >= lo:
        raise ConfigError(f"{where}: '{key}' = {v!r} is below {lo!r}, the range of the formulas")
    if hi is not None and not v <= hi:
        raise ConfigError(f"{where}: '{key}' = {v!r} is above {hi!r}, the range of the formulas")
    return v


def _teeth(table, key, where) -> int:
    if key not in table:
        raise ConfigError(f"{where}: missing key '{key}' ({GEOMETRY_KEYS[key][2]})")
    z = table[key]
    if isinstance(z, bool) or not (isinstance(z, int) or (isinstance(z, float) and z.is_integer())):
        raise ConfigError(f"{where}: '{key}' must be a whole number of teeth, got {z!r}")
    if int(z) < 6:
        raise ConfigError(f"{where}: '{key}' = {z!r}: at least 6 teeth")
    return int(z)


#: the keys of a ``[geometry]`` table that take one of a few words
GEOMETRY_CHOICES = {"blank_diameter": ("reference", "tip"),
                    "heat_treatment": ("case_hardened", "through_hardened", "cast_iron"),
                    "heat_treatment_1": ("case_hardened", "through_hardened", "cast_iron"),
                    "heat_treatment_2": ("case_hardened", "through_hardened", "cast_iron"),
                    "below_base_profile": ("parallel", "radial"),
                    "stiffness_model": ("potential_energy", "iso_scaled", "contact_lines"),
                    "friction": ("constant", "reversing")}


def _choice(table, key, where, options=None, default=None):
    options = GEOMETRY_CHOICES[key] if options is None else options
    v = table.get(key, GEOMETRY_KEYS[key][0] if default is None else default)
    if v not in options:
        raise ConfigError(f"{where}: '{key}' must be one of {', '.join(map(repr, options))}, "
                          f"got {v!r}")
    return v


def pair_from_table(table: dict, where: str = "[geometry]") -> GearPair:
    """The :class:`GearPair` of a ``[geometry]`` table (keys as :data:`GEOMETRY_KEYS`)."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} must be a table")
    for key in table:
        if key not in GEOMETRY_KEYS:
            raise ConfigError(unknown_key_message(key, GEOMETRY_KEYS, where))
    z1, z2 = _teeth(table, "z1", where), _teeth(table, "z2", where)
    internal = table.get("internal", False)
    if not isinstance(internal, bool):
        raise ConfigError(f"{where}: 'internal' must be true or false, got {internal!r}")
    if internal and "bore_diameter_2" in table:
        raise ConfigError(f"{where}: 'bore_diameter_2' is given, but gear 2 is internal "
                          "(internal = true): an internal gear has no bore")
    m = _num(table, "module", where, positive=True)
    alpha_deg = _num(table, "pressure_angle_deg", where, 20.0, lo=10.0, hi=35.0)
    beta_deg = _num(table, "helix_angle_deg", where, 0.0)
    if not abs(beta_deg) < HELIX_LIMIT_DEG:
        raise ConfigError(f"{where}: 'helix_angle_deg' = {beta_deg:g} deg is outside "
                          f"(-{HELIX_LIMIT_DEG:g}, {HELIX_LIMIT_DEG:g}) deg")
    bw = _num(table, "face_width", where, positive=True)
    x1 = _num(table, "x1", where, 0.0, lo=-1.0, hi=2.0)
    x2 = _num(table, "x2", where, 0.0, lo=-1.0, hi=2.0)
    ha = _num(table, "addendum_coeff", where, 1.0, positive=True)
    hf = _num(table, "dedendum_coeff", where, 1.25, positive=True)
    if not hf > ha:
        raise ConfigError(f"{where}: 'dedendum_coeff' = {hf:g} must exceed 'addendum_coeff' = "
                          f"{ha:g} (no tip clearance)")
    rho_t = _num(table, "tool_tip_radius_coeff", where, 0.38, nonneg=True)
    if not hf - rho_t * (1 - math.sin(math.radians(alpha_deg))) > 0:
        raise ConfigError(f"{where}: 'tool_tip_radius_coeff' = {rho_t:g} leaves no straight "
                          f"flank on the rack (dedendum_coeff = {hf:g})")
    blank = _choice(table, "blank_diameter", where)
    below = _choice(table, "below_base_profile", where)
    ps = table.get("plane_strain", False)
    if not isinstance(ps, bool):
        raise ConfigError(f"{where}: 'plane_strain' must be true or false, got {ps!r}")
    E = _num(table, "youngs_modulus", where, ISO_E_STEEL, positive=True)
    nu = _num(table, "poisson_ratio", where, 0.3, lo=0.0, hi=0.49)
    rho = _num(table, "density", where, 7850.0, positive=True)
    heat = _choice(table, "heat_treatment", where)
    sig = _num(table, "contact_fatigue_limit", where, 1500.0e6, positive=True)
    gears = []
    for i, z, x in ((1, z1, x1), (2, z2, x2)):
        inner = internal and i == 2
        mat = Material(_num(table, f"youngs_modulus_{i}", where, E, positive=True),
                       _num(table, f"poisson_ratio_{i}", where, nu, lo=0.0, hi=0.49),
                       _num(table, f"density_{i}", where, rho, positive=True),
                       _choice(table, f"heat_treatment_{i}", where, default=heat),
                       _num(table, f"contact_fatigue_limit_{i}", where, sig, positive=True))
        bore = 0.0 if inner else _num(table, f"bore_diameter_{i}", where, 0.5 * m * z,
                                      positive=True)
        ha_i = _num(table, f"addendum_coeff_{i}", where, ha, positive=True)
        if not hf > ha_i:
            raise ConfigError(f"{where}: 'addendum_coeff_{i}' = {ha_i:g} must be below "
                              f"'dedendum_coeff' = {hf:g} (no tip clearance)")
        tip = None
        if f"tip_diameter_{i}" in table:
            if f"addendum_coeff_{i}" in table:
                raise ConfigError(f"{where}: give 'tip_diameter_{i}' [m] or "
                                  f"'addendum_coeff_{i}' [-], not both")
            tip = _num(table, f"tip_diameter_{i}", where, positive=True)
        web, rim = _blank_web(table, i, where, bw, inner)
        # a helical gear is its transverse section (m_t, alpha_t, coefficients times cos beta)
        section = transverse_section(m, math.radians(alpha_deg), math.radians(beta_deg), x=x,
                                     addendum_coeff=ha_i, dedendum_coeff=hf,
                                     tool_tip_radius_coeff=rho_t)
        gears.append(GearGeometry(z=z, face_width=bw, bore_diameter=bore, material=mat,
                                  blank_diameter=blank, tip_diameter=tip, internal=inner,
                                  web_thickness=web, rim_thickness=rim, **section))
    for i, g in enumerate(gears, start=1):
        if g.webbed and not g.root_radius - g.rim_thickness > g.bore_diameter / 2:
            raise ConfigError(f"{where}: 'rim_thickness_{i}' = {g.rim_thickness:g} m leaves "
                              f"no web between the rim and the bore (root diameter "
                              f"{2 * g.root_radius:g} m, 'bore_diameter_{i}' = "
                              f"{g.bore_diameter:g} m)")
    return GearPair(gears[0], gears[1], plane_strain=ps, below_base=below)


def _blank_web(table, i, where, face_width, internal):
    """(web thickness b_s, rim thickness s_R) [m] of gear ``i``, or (None, None)."""
    keys = (f"web_thickness_{i}", f"rim_thickness_{i}")
    given = [k in table for k in keys]
    if not any(given):
        return None, None
    if internal:
        raise ConfigError(f"{where}: '{keys[given.index(True)]}' is given, but gear 2 is "
                          "internal: the gear blank factor C_R is for webbed external gears")
    if not all(given):
        raise ConfigError(f"{where}: give both '{keys[0]}' and '{keys[1]}' [m] (a webbed "
                          "blank) or neither (a solid disc)")
    web = _num(table, keys[0], where, positive=True)
    if web > face_width:
        raise ConfigError(f"{where}: '{keys[0]}' = {web:g} m exceeds the face width "
                          f"{face_width:g} m: a blank without a thinner web is solid (leave "
                          f"out '{keys[0]}' and '{keys[1]}')")
    return web, _num(table, keys[1], where, positive=True)


#: the [geometry] keys each derived physical parameter comes from (for error messages; the
#: physical parameters not listed here are [geometry] keys of the same name)
_GEAR_1 = ("module", "z1", "face_width", "density", "density_1", "bore_diameter_1",
           "blank_diameter")
_GEAR_2 = ("module", "z2", "face_width", "density", "density_2", "bore_diameter_2",
           "blank_diameter")
_MESH = ("module", "face_width", "youngs_modulus", "youngs_modulus_1", "youngs_modulus_2",
         "poisson_ratio", "poisson_ratio_1", "poisson_ratio_2", "stiffness_model", "n_harmonics")
PHYSICAL_SOURCES = {
    "m1": _GEAR_1, "I1": _GEAR_1, "m2": _GEAR_2, "I2": _GEAR_2,
    "r1": ("module", "z1", "pressure_angle_deg"), "r2": ("module", "z2", "pressure_angle_deg"),
    "km": _MESH, "ka": _MESH, "stiffness_harmonics": _MESH,
    "T1": ("normal_load_per_width", "torque_1", "face_width", "module", "z1"),
    "T2": ("normal_load_per_width", "torque_1", "face_width", "module", "z2"),
    "c": ("mesh_damping_ratio", "mesh_damping") + _MESH + _GEAR_1 + _GEAR_2,
    "beta": ("beta_deg",),
}


def _most_extreme(table: dict, keys) -> str | None:
    """Of the numbers the user gave for ``keys``, the one furthest from 1 (a value of 1e308
    among the usual ones), as "'key' = value unit"; None if none was given."""
    best = None
    for k in keys:
        v = table.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v == 0 \
                or not math.isfinite(v):
            continue
        score = abs(math.log10(abs(float(v))))
        if best is None or score > best[0]:
            best = (score, k, v)
    if best is None:
        return None
    unit = GEOMETRY_KEYS[best[1]][1] if best[1] in GEOMETRY_KEYS else ""
    return f"'{best[1]}' = {best[2]:g}" + (f" {unit}" if unit and unit != "-" else "")


def _blame(table: dict, key: str) -> str:
    """The [geometry] key held responsible for the derived physical parameter ``key``."""
    sources = PHYSICAL_SOURCES.get(key.split("[")[0], (key,))
    return _most_extreme(table, sources) or "the geometry (" + ", ".join(
        f"'{k}'" for k in sources[:4]) + ")"


def physical_from_geometry(phys: dict, table: dict, where: str = "[geometry]"):
    """``PhysicalParams(**phys)`` for the physical parameters derived from a ``[geometry]``
    ``table``; a derived value that overflows, underflows or makes a group leave the range of
    double precision is reported with the [geometry] keys it comes from."""
    from ..params import DerivedRangeError, PhysicalParams
    for key, v in phys.items():
        if key in ("z1", "z2") or not isinstance(v, float):
            continue
        if not math.isfinite(v) or (abs(v) < sys.float_info.min and key in PhysicalParams.POSITIVE):
            how = "overflows" if not math.isfinite(v) else f"underflows to {v:g}"
            unit = PhysicalParams.UNITS.get(key, "")
            raise ConfigError(f"{where}: {_blame(table, key)} gives the physical parameter "
                              f"'{key}' = {v:g} {unit}, which {how}")
    try:
        return PhysicalParams(**phys)
    except DerivedRangeError as e:
        if e.key in GEOMETRY_KEYS and e.key not in PHYSICAL_SOURCES:
            u = f" {e.unit}" if e.unit and e.unit != "-" else ""
            msg = f"{where}: '{e.key}' = {e.value:g}{u} makes {e.consequence}"
        else:
            msg = (f"{where}: {_blame(table, e.key)} gives the physical parameter '{e.key}' = "
                   f"{e.value:g} {e.unit}, which makes {e.consequence}")
        raise ConfigError(msg) from None


def _q(value, unit):
    return {"value": value, "unit": unit}


def model_tables_from_geometry(table: dict, where: str = "[geometry]") -> tuple[dict, dict]:
    """From a ``[geometry]`` TOML table return ``(physical, extra)``.

    Parameters
    ----------
    table : dict
        The ``[geometry]`` table; keys, defaults and units in :data:`GEOMETRY_KEYS` and
        ``examples/geometry.toml``.
    where : str
        Where the table came from, for error messages.

    Returns
    -------
    physical : dict
        Every key of :attr:`geardyn.model.params.PhysicalParams.REQUIRED` (SI) plus
        ``stiffness_harmonics`` (orders 2..n_harmonics), ``friction``, ``pitch_phase`` and
        ``gap_stiffness_ratio``: ``PhysicalParams(**physical)`` works.
    extra : dict
        Derived quantities, each ``{"value": ..., "unit": ...}`` or a nested dict, JSON-ready.

    Raises
    ------
    ConfigError
        Unknown or bad keys, and geometry the model cannot represent (undercut, pointed teeth,
        interference, contact ratio < 1, bore outside the root circle, values outside the
        formulas' range). Warnings (``warnings.warn``) where the standard allows a case but
        flags it (specific load < 100 N/mm, eps_alpha < 1.2, thin rims, thin tips).
    """
    try:
        return _model_tables(table, where)
    except (ArithmeticError, ValueError) as e:
        if isinstance(e, ConfigError):
            raise
        # a formula broke down (inf - inf, 0 / 0, nan) on values out of any gear's range
        culprit = _most_extreme(table, [k for k in table if k in GEOMETRY_KEYS])
        raise ConfigError(f"{where}: the geometry formulas give no finite result ({e})"
                          + (f"; the most extreme value given is {culprit}" if culprit else "")
                          ) from None


def _loads(table: dict, pair, where: str) -> tuple[float, float, float, float, float, float]:
    """(F_n, T1, T2, F_t, K_A, K_gamma): the normal load [N], the torques [N m], the ISO nominal
    tangential load at the reference circle [N] and the application and mesh load factors."""
    g1, g2 = pair.gear1, pair.gear2
    bw = min(g1.face_width, g2.face_width)
    has_w, has_t = "normal_load_per_width" in table, "torque_1" in table
    if has_w == has_t:
        raise ConfigError(f"{where}: give exactly one of 'normal_load_per_width' [N/m] and "
                          "'torque_1' [N m]" + (" (both given)" if has_w else ""))
    if has_w:
        Fn = _num(table, "normal_load_per_width", where, positive=True) * bw
    else:
        Fn = _num(table, "torque_1", where, positive=True) / g1.base_radius
    T1 = Fn * g1.base_radius
    T2 = Fn * g2.base_radius          # steady-state load torque on the driven gear
    Ft = T1 / g1.reference_radius     # ISO nominal tangential load at the reference circle
    KA = _num(table, "application_factor", where, 1.0, positive=True)
    Kg = _num(table, "mesh_load_factor", where, 1.0, lo=1.0)
    return Fn, T1, T2, Ft, KA, Kg


#: what gives the deviations of the ISO dynamic factor
DEVIATION_KEYS_MESSAGE = ("'accuracy_grade' (ISO 1328-1:1995) or both 'pitch_deviation' and "
                          "'profile_deviation' [m]")


def _deviations(table: dict, pair, where: str) -> dict:
    """The deviation inputs of the ISO dynamic factor (checked): keyword arguments of
    :func:`~.iso6336.pair_iso_dynamic_factor`."""
    has_grade = "accuracy_grade" in table
    dev = [k for k in ("pitch_deviation", "profile_deviation") if k in table]
    if has_grade and dev:
        raise ConfigError(f"{where}: give 'accuracy_grade' or the deviations "
                          f"({', '.join(repr(k) for k in dev)}), not both")
    if len(dev) == 1:
        other = ({"pitch_deviation", "profile_deviation"} - set(dev)).pop()
        raise ConfigError(f"{where}: '{dev[0]}' is given without '{other}' [m]; the ISO "
                          "dynamic factor needs both")
    out: dict = {"tip_relief": _num(table, "tip_relief", where, 0.0, nonneg=True)}
    if has_grade:
        q = table["accuracy_grade"]
        if isinstance(q, bool) or not isinstance(q, (int, float)) or not float(q).is_integer() \
                or not 0 <= q <= 12:
            raise ConfigError(f"{where}: 'accuracy_grade' must be a whole number 0 ... 12 "
                              f"(ISO 1328-1:1995), got {q!r}")
        for i, g in ((1, pair.gear1), (2, pair.gear2)):
            try:
                iso1328_tolerances(int(q), g.normal_module * 1e3, 2e3 * g.reference_radius)
            except ValueError as e:
                raise ConfigError(f"{where}: 'accuracy_grade': gear {i}: {e}") from None
        out["accuracy_grade"] = int(q)
    elif dev:
        out["pitch_deviation"] = _num(table, "pitch_deviation", where, nonneg=True)
        out["profile_deviation"] = _num(table, "profile_deviation", where, nonneg=True)
    return out


def dynamic_factor_from_table(table: dict, where: str = "[geometry]") -> IsoDynamicFactor:
    """The ISO 6336-1 method B dynamic factor of a ``[geometry]`` table's pair
    (:func:`~.iso6336.pair_iso_dynamic_factor`): its load, K_A, K_gamma, materials, and the
    deviations from ``accuracy_grade`` or ``pitch_deviation``/``profile_deviation`` (without
    them the result has n_E1 and the coefficients, and ``missing`` names the keys)."""
    pair = pair_from_table(table, where)
    pair.check(where)
    _, _, _, Ft, KA, Kg = _loads(table, pair, where)
    try:
        return pair_iso_dynamic_factor(
            pair, Ft, KA, Kg, missing=f"{where}: the ISO 6336-1 dynamic factor K_v needs "
            f"{DEVIATION_KEYS_MESSAGE}", **_deviations(table, pair, where))
    except ConfigError:
        raise
    except (ArithmeticError, ValueError) as e:
        raise ConfigError(f"{where}: the ISO 6336-1 dynamic factor: {e}") from None


def model_stiffness_cycle(pair, model_kind: str, iso_mesh_stiffness: float,
                          n_harmonics: int = 10, n_points: int = 720):
    """(cycle, scale): the mesh stiffness over the cycle (:class:`~.energy.MeshStiffnessCycle`)
    of ``stiffness_model`` = ``model_kind`` and the factor the model multiplies it by.
    'potential_energy': the potential-energy k of the pair (a helical pair: its slice average,
    :func:`~.helical.helical_stiffness_cycle`), scale 1; 'iso_scaled': the same, scaled to the
    mean ``iso_mesh_stiffness`` (c_gamma_alpha b [N/m]); 'contact_lines': that mean times
    L/L_mean (:func:`~.helical.contact_line_cycle`), scale 1."""
    if model_kind == "contact_lines":
        return contact_line_cycle(pair, iso_mesh_stiffness, n_harmonics, n_points), 1.0
    if pair.helix_angle == 0:
        cycle = pair.stiffness_cycle(n_harmonics=n_harmonics, n_points=n_points)
    else:
        cycle = helical_stiffness_cycle(pair, n_harmonics=n_harmonics, n_points=n_points)
    scale = 1.0
    if model_kind == "iso_scaled":
        scale = iso_mesh_stiffness / cycle.mean
    return cycle, scale


def _model_tables(table: dict, where: str) -> tuple[dict, dict]:
    pair = pair_from_table(table, where)
    warns = pair.check(where)
    if pair.internal:
        raise ConfigError(
            f"{where}: internal = true: the dynamic model needs the potential-energy mesh "
            "stiffness and the blank masses, which geardyn has for external gears only (the "
            "internal pair's geometry and ISO 6336 values: pair_from_table and "
            "dynamic_factor_from_table of geardyn.model.geometry)")
    g1, g2 = pair.gear1, pair.gear2
    bw = min(g1.face_width, g2.face_width)
    rb1, rb2 = g1.base_radius, g2.base_radius
    Fn, T1, T2, Ft, KA, Kg = _loads(table, pair, where)

    n_h = table.get("n_harmonics", 5)
    if isinstance(n_h, bool) or not (isinstance(n_h, int) or (isinstance(n_h, float)
                                                              and n_h.is_integer())) \
            or not 1 <= int(n_h) <= 50:
        raise ConfigError(f"{where}: 'n_harmonics' must be a whole number in 1..50, got {n_h!r}")
    n_h = int(n_h)
    model_kind = _choice(table, "stiffness_model", where)
    friction = _choice(table, "friction", where)

    iso = pair_iso_stiffness(pair, Ft, KA, Kg)
    _, (C_R1, C_R2), _ = pair_blank_factor(pair)
    warns.extend(iso.notes)
    cycle, scale = model_stiffness_cycle(pair, model_kind, iso.mesh_stiffness(bw),
                                         n_harmonics=max(n_h, 10))
    km = cycle.mean * scale
    harmonics = [(n, a * scale, p) for n, a, p in cycle.harmonics]
    used = harmonics[:n_h]
    total = sum(a for _, a, _ in used)
    if total >= km:
        raise ConfigError(f"{where}: the first {n_h} harmonics of k(t) sum to {total:.4g} N/m "
                          f">= k_m = {km:.4g} N/m; lower 'n_harmonics'")

    # damping, Eq. (7) mass via PhysicalParams itself (one definition of m)
    alpha_w = pair.working_pressure_angle
    beta = math.radians(_num(table, "beta_deg", where, math.degrees(alpha_w), lo=-89.0,
                             hi=89.0))
    phys: dict[str, Any] = {
        "m1": g1.mass, "m2": g2.mass, "I1": g1.polar_inertia, "I2": g2.polar_inertia,
        "r1": rb1, "r2": rb2,
        "k1x": _num(table, "k1x", where, positive=True),
        "k1y": _num(table, "k1y", where, positive=True),
        "k2x": _num(table, "k2x", where, positive=True),
        "k2y": _num(table, "k2y", where, positive=True),
        "c1x": _num(table, "c1x", where, 0.0, nonneg=True),
        "c1y": _num(table, "c1y", where, 0.0, nonneg=True),
        "c2x": _num(table, "c2x", where, 0.0, nonneg=True),
        "c2y": _num(table, "c2y", where, 0.0, nonneg=True),
        "km": km, "ka": used[0][1], "phi": used[0][2], "c": 0.0,
        "b": _num(table, "b", where, positive=True),
        "T1": T1, "T2": T2,
        "ea": _num(table, "ea", where, 0.0, nonneg=True),
        "eb": _num(table, "eb", where, 0.0, nonneg=True),
        "phia": _num(table, "phia", where, 0.0), "phib": _num(table, "phib", where, 0.0),
        "mu": _num(table, "mu", where, 0.0, nonneg=True),
        "beta": beta, "H": _num(table, "H", where, 0.0),
        "z1": g1.z, "z2": g2.z,
        "stiffness_harmonics": [list(h) for h in used[1:]],
        "friction": friction, "pitch_phase": pair.pitch_point_phase,
        "gap_stiffness_ratio": _num(table, "gap_stiffness_ratio", where, 0.0, lo=0.0, hi=0.999),
    }
    if "mesh_damping" in table and "mesh_damping_ratio" in table:
        raise ConfigError(f"{where}: give 'mesh_damping' [N s/m] or 'mesh_damping_ratio' [-], "
                          "not both")
    m_eq = physical_from_geometry(phys, table, where).m
    if "mesh_damping" in table:
        phys["c"] = _num(table, "mesh_damping", where, nonneg=True)
        zeta = phys["c"] / (2 * math.sqrt(km * m_eq))
    else:
        zeta = _num(table, "mesh_damping_ratio", where, 0.05, nonneg=True)
        phys["c"] = 2 * zeta * math.sqrt(km * m_eq)

    # the inputs of the ISO dynamic factor, checked at load (after the model's own checks)
    _deviations(table, pair, where)

    for w in warns:
        warnings.warn(f"{where}: {w}", stacklevel=2)

    # static transmission deflection F_n / k(theta)
    defl = Fn / (cycle.stiffness * scale)
    kmax_pair = float(np.max(pair.pair_stiffness(
        np.linspace(pair.roll_start, pair.roll_end, 201))))
    extra = {
        "reference_radius_1": _q(g1.reference_radius, "m"),
        "reference_radius_2": _q(g2.reference_radius, "m"),
        "base_radius_1": _q(rb1, "m"), "base_radius_2": _q(rb2, "m"),
        "tip_radius_1": _q(g1.tip_radius, "m"), "tip_radius_2": _q(g2.tip_radius, "m"),
        "root_radius_1": _q(g1.root_radius, "m"), "root_radius_2": _q(g2.root_radius, "m"),
        "root_circle_inside_base_circle": {"gear_1": g1.root_inside_base,
                                           "gear_2": g2.root_inside_base},
        "base_pitch": _q(pair.base_pitch, "m"),
        "working_pressure_angle": _q(alpha_w, "rad"),
        "centre_distance": _q(pair.centre_distance, "m"),
        "path_of_contact": _q(pair.path_of_contact, "m"),
        "contact_ratio": _q(pair.contact_ratio, "-"),
        "contact_zones": {
            "unit": "rad (mesh phase, 0 = a pair enters contact)",
            "boundaries": list(pair.zone_boundaries),
            "pairs_after_each_boundary": [math.ceil(pair.contact_ratio - 1e-12),
                                          math.floor(pair.contact_ratio)][
                :len(pair.zone_boundaries)],
        },
        "pitch_point_phase": _q(pair.pitch_point_phase, "rad"),
        "masses": {"m1": _q(g1.mass, "kg"), "m2": _q(g2.mass, "kg"),
                   "blank": f"{g1.blank_diameter} diameter x face width, bored disc"},
        "inertias": {"I1": _q(g1.polar_inertia, "kg m^2"), "I2": _q(g2.polar_inertia, "kg m^2")},
        "normal_load": _q(Fn, "N"), "tangential_load_reference_circle": _q(Ft, "N"),
        "torque_1": _q(T1, "N m"), "torque_2": _q(T2, "N m"),
        "single_tooth_stiffness_iso": {"N/m": iso.single_tooth_stiffness(bw),
                                       "N/(mm um)": iso.c_prime},
        "mesh_stiffness_iso": {"N/m": iso.mesh_stiffness(bw), "N/(mm um)": iso.c_gamma_alpha},
        "iso_factors": {
            "zn1": iso.zn1, "zn2": iso.zn2, "q_prime_mm_um_per_N": iso.q_prime,
            "c_th_N_per_mm_um": iso.c_th, "C_M": iso.C_M, "C_R": iso.C_R, "C_B": iso.C_B,
            "cos_beta": iso.cos_beta, "material_factor_E_over_E_st": iso.material_factor,
            "load_factor": iso.load_factor, "specific_load_N_per_mm": iso.specific_load,
            "application_factor": KA, "mesh_load_factor": Kg, "eps_alpha": iso.eps_alpha,
            "C_R_gear_1": C_R1, "C_R_gear_2": C_R2,
            "c_gamma_beta_N_per_mm_um": iso.c_gamma_beta, "notes": list(iso.notes),
            "pinion": "gear 1" if g1.z <= g2.z else "gear 2",
        },
        "stiffness_model": model_kind,
        "potential_energy_scale": _q(scale, "-"),
        "mesh_stiffness_mean": {"N/m": km, "N/(mm um)": km / bw / 1e9},
        "mesh_stiffness_max_single_pair": {"N/m": kmax_pair * scale,
                                           "N/(mm um)": kmax_pair * scale / bw / 1e9},
        "mesh_stiffness_harmonics": {
            "unit": "order [-], amplitude [N/m], phase [rad]; k = km + sum a cos(n w t + phi)",
            "values": [list(h) for h in harmonics],
            "used_in_model": n_h,
        },
        "mesh_stiffness_range": {"min": _q(float(np.min(cycle.stiffness)) * scale, "N/m"),
                                 "max": _q(float(np.max(cycle.stiffness)) * scale, "N/m")},
        "hertz_stiffness": _q(pair.hertz_stiffness(), "N/m"),
        "static_transmission_deflection": {
            "mean": _q(float(np.mean(defl)), "m"), "min": _q(float(np.min(defl)), "m"),
            "max": _q(float(np.max(defl)), "m"),
            "peak_to_peak": _q(float(np.max(defl) - np.min(defl)), "m"),
            "load_over_mean_stiffness": _q(Fn / km, "m"),
        },
        "mesh_damping": _q(phys["c"], "N s/m"), "mesh_damping_ratio": _q(zeta, "-"),
        "equivalent_mass": _q(m_eq, "kg"),
        "sainsot_coefficients": {"gear_1": sainsot_coefficients(g1),
                                 "gear_2": sainsot_coefficients(g2)},
        "tooth_beam": "plane strain E/(1-nu^2)" if pair.plane_strain else "plane stress E",
        "below_base_profile": pair.below_base,
        "warnings": warns,
    }
    if pair.helix_angle != 0:
        extra["helical"] = _helical_extra(pair, iso, bw)
    return phys, extra


def _helical_extra(pair, iso, bw: float) -> dict:
    """The helical quantities of ``params --json`` (``geometry.helical``)."""
    g1 = pair.gear1
    ea, eb, bb = pair.contact_ratio, pair.overlap_ratio, pair.base_helix_angle
    lmin, lmax = contact_line_extremes(ea, eb, bw, bb)
    return {
        "note": HELICAL_NOTE,
        "helix_angle": _q(pair.helix_angle, "rad"),
        "hand_of_gear_1": "right" if g1.helix_angle > 0 else "left",
        "base_helix_angle": _q(bb, "rad"),
        "normal_module": _q(g1.normal_module, "m"),
        "transverse_module": _q(g1.module, "m"),
        "normal_pressure_angle": _q(g1.normal_pressure_angle, "rad"),
        "transverse_pressure_angle": _q(g1.pressure_angle, "rad"),
        "working_transverse_pressure_angle": _q(pair.working_pressure_angle, "rad"),
        "transverse_base_pitch": _q(pair.base_pitch, "m"),
        "axial_pitch": _q(math.pi * g1.normal_module / math.sin(pair.helix_angle), "m"),
        "overlap_ratio": _q(eb, "-"),
        "total_contact_ratio": _q(pair.total_contact_ratio, "-"),
        "contact_line_length": {"mean": _q(contact_line_mean(ea, bw, bb), "m"),
                                "min": _q(lmin, "m"), "max": _q(lmax, "m")},
        "mesh_stiffness_iso_c_gamma_beta": {"N/m": iso.c_gamma_beta * 1e9 * bw,
                                            "N/(mm um)": iso.c_gamma_beta},
        "phase_origin": "transverse section at face y = 0",
    }
