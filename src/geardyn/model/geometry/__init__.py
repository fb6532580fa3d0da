"""Gear geometry -> model parameters (physics layer).

From the teeth, module, pressure angle, face width, profile shifts, tool coefficients, bores,
materials and load of a spur gear pair this package derives what the dynamic model of the seed
paper needs (:class:`geardyn.model.params.PhysicalParams`). One module per concern:

* :mod:`.gears`: involute geometry of a gear and a pair: base radii, working pressure angle and
  centre distance (profile shift by the involute function), path of contact, transverse
  contact ratio, pitch-point phase, tooth thicknesses, undercut and interference checks, and
  the masses and polar inertias of the gear blanks (solid or bored discs);
* :mod:`.material`: the gear material (E, nu, rho);
* :mod:`.iso6336`: ISO 6336-1 method B single-tooth stiffness c' and mesh stiffness
  c_gamma_alpha, with every factor listed (:func:`iso6336_stiffness`), the gear blank factor
  C_R, and the method B dynamic factor K_v (:func:`iso6336_dynamic_factor`) with the ISO
  1328-1 tolerances of an accuracy grade and the running-in allowances;
* :mod:`.energy`: the time-varying mesh stiffness over one mesh cycle by the potential-energy
  method (Yang & Lin 1987; Tian 2004; fillet-foundation flexibility of Sainsot, Velex &
  Duverger 2004; the root circle inside or outside the base circle as in Chaari et al. 2009 /
  Wan et al. 2014), its mean and Fourier harmonics;
* :mod:`.helical`: helical pairs: the transverse section of a helical gear, the contact
  lines in the plane of action (their total length over the mesh cycle, its closed-form
  harmonics and extremes) and the helical mesh stiffness (slice average, contact-line model);
* :mod:`.table`: the ``[geometry]`` config table (:data:`GEOMETRY_KEYS`) and
  :func:`model_tables_from_geometry`, which turns it into the ``[physical]`` table and the
  derived quantities for reports (the static transmission deflection under the load among
  them);
* :mod:`.case`: the mesh stiffness of a ``[geometry]`` case over the mesh cycle, as
  ``geardyn mesh-stiffness`` writes it (:func:`mesh_stiffness_of_case`), and the case's ISO
  dynamic factor (:func:`iso_dynamic_factor_of_case`, :func:`iso_dynamic_factor`).

The method, formulas and validation are described in ``docs/geometry.md``; every key is
documented in ``examples/geometry.toml``.

Conventions
-----------
SI units inside (m, N, Pa, kg, rad); the ISO formulas are evaluated in their own units
(mm, N/(mm um)) and converted at the boundary. The mesh phase ``theta = w t`` [rad] is 0 at the
instant a new tooth pair enters contact at the start of the path of contact (point A, where the
tip circle of the driven gear cuts the line of action); k(t), e(t) and the pitch-point phase all
use this origin. Gear 1 drives.
"""

from .case import (
    MeshStiffnessResult,
    iso_dynamic_factor,
    iso_dynamic_factor_of_case,
    mesh_stiffness_of_case,
)
from .energy import SAINSOT_COEFFS, MeshStiffnessCycle
from .gears import GearGeometry, GearPair, inverse_involute, involute, transverse_contact_ratio
from .iso6336 import (
    HEAT_TREATMENTS,
    ISO_C_M,
    ISO_E_STEEL,
    ISO_Q_COEFFS,
    KV_RANGES,
    Iso1328Tolerances,
    IsoDynamicFactor,
    IsoStiffness,
    dynamic_factor_coefficients,
    equivalent_mass_per_width,
    gear_blank_factor,
    iso1328_tolerances,
    iso6336_dynamic_factor,
    iso6336_stiffness,
    pair_blank_factor,
    pair_equivalent_masses,
    pair_iso_dynamic_factor,
    pair_iso_stiffness,
    running_in_allowance,
    running_in_tip_relief,
)
from .helical import (
    HELICAL_NOTE,
    contact_line_count,
    contact_line_cycle,
    contact_line_extremes,
    contact_line_harmonics,
    contact_line_length,
    contact_line_mean,
    helical_stiffness_cycle,
    slice_harmonics,
    transverse_section,
)
from .material import Material
from .table import (
    GEOMETRY_CHOICES,
    GEOMETRY_KEYS,
    PHYSICAL_SOURCES,
    dynamic_factor_from_table,
    model_tables_from_geometry,
    pair_from_table,
    physical_from_geometry,
)

__all__ = [
    "GEOMETRY_CHOICES", "GEOMETRY_KEYS", "HELICAL_NOTE", "HEAT_TREATMENTS", "ISO_C_M", "ISO_E_STEEL",
    "ISO_Q_COEFFS", "KV_RANGES", "PHYSICAL_SOURCES", "SAINSOT_COEFFS", "GearGeometry",
    "GearPair", "Iso1328Tolerances", "IsoDynamicFactor", "IsoStiffness", "Material",
    "MeshStiffnessCycle", "MeshStiffnessResult", "contact_line_count", "contact_line_cycle",
    "contact_line_extremes", "contact_line_harmonics", "contact_line_length",
    "contact_line_mean", "dynamic_factor_coefficients",
    "dynamic_factor_from_table", "equivalent_mass_per_width", "gear_blank_factor",
    "helical_stiffness_cycle", "inverse_involute", "involute", "iso1328_tolerances", "iso6336_dynamic_factor",
    "iso6336_stiffness", "iso_dynamic_factor", "iso_dynamic_factor_of_case",
    "mesh_stiffness_of_case", "model_tables_from_geometry", "pair_blank_factor",
    "pair_equivalent_masses", "pair_from_table", "pair_iso_dynamic_factor",
    "pair_iso_stiffness", "physical_from_geometry", "running_in_allowance",
    "running_in_tip_relief", "slice_harmonics", "transverse_contact_ratio",
    "transverse_section",
]
