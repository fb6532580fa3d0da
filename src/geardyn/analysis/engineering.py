"""Results in the units engineers use (analysis layer): the dynamic transmission error and the
mesh deflection in um, the tooth compression in um, the dynamic mesh force and the tooth contact
force in N, the dynamic factor, the impacts.

From a mesh's statistics over the kept window (:func:`geardyn.numerics.result.mesh_stats`):

* the dynamic transmission error is the seed's y_d = y + e (Eq. 1-2, the deflection with the
  static error added back);
* the mesh deflection y b is measured from the middle of the backlash (the flanks centred in
  the gap, y = 0): on the drive flank it holds the half backlash b and the tooth compression;
  the **tooth compression** is the deflection beyond the first touch of a flank,
  y - clip(y, -1, 1) in units of b ((y - 1) b on the drive flank, (y + 1) b on the back flank,
  zero in the gap), and its static value that of the static equilibrium (F_static / k_m
  without a stiffness inside the gap);
* the **mesh force** is the model's total force k(t) f(y) + c y' (Eq. 3): in the gap it is the
  damping term c y' (and the gap stiffness), and where a flank separates fast the damping term
  pulls; the **tooth contact force** is that force where a flank touches and pushes
  (max(F, 0) for y > 1, min(F, 0) for y < -1: positive on the drive flank, negative on the back
  flank), zero in the gap: what a tooth carries;
* the contact force's statistics are those of its signed series: ``contact_force_max`` is the
  drive flank's largest (negative only in permanent back-flank contact), ``contact_force_min``
  the back flank's largest as a negative number (positive in permanent drive-flank contact);
* the dynamic factor ``K_v = F_max / F_static`` compares the largest contact force on the flank
  that carries the load with the mesh force of the mean load at rest (the static equilibrium
  of the assembled system): the drive flank's largest for F_static > 0, the back flank's for a
  coast drive (F_static < 0, both negative); it is undefined (NaN, ``null`` in JSON) for a mesh
  that carries no mean load (:attr:`geardyn.model.system.MeshLaw.loaded` False or F_static = 0:
  an unloaded branch of a train);
* the impacts are the re-contacts from the gap onto the drive or the back flank (where the
  contact force switches on), per mesh cycle, with the largest |y'| at re-contact.

Physical cases (whose meshes know b and k_m) give um, N and m/s; nondimensional ones keep units
of b and k_m b and still get the dynamic factor, the contact force and the impacts.
"""

from __future__ import annotations

import math

import numpy as np

#: the quantities of a physical mesh, with their units and long names
PHYSICAL_QUANTITIES = {
    "dte_mean_um": ("um", "mean dynamic transmission error y_d = y + e"),
    "dte_rms_um": ("um", "rms dynamic transmission error"),
    "dte_ptp_um": ("um", "peak-to-peak dynamic transmission error"),
    "deflection_mean_um": ("um", "mean mesh deflection y (minus the static error), from the "
                           "middle of the backlash: the half backlash and the tooth compression "
                           "on the drive flank"),
    "deflection_ptp_um": ("um", "peak-to-peak mesh deflection"),
    "compression_mean_um": ("um", "mean tooth compression: the deflection beyond the first "
                            "touch of a flank ((y - 1) b on the drive flank, (y + 1) b on the "
                            "back flank, zero in the gap)"),
    "compression_max_um": ("um", "largest tooth compression on the drive flank"),
    "compression_static_um": ("um", "tooth compression at the static equilibrium under the mean "
                              "load (F_static / k_m)"),
    "force_max_N": ("N", "largest dynamic mesh force k(t) f(y) + c y' (the model's total force, "
                    "c y' included in the gap)"),
    "force_min_N": ("N", "smallest dynamic mesh force k(t) f(y) + c y'"),
    "force_mean_N": ("N", "mean dynamic mesh force k(t) f(y) + c y'"),
    "force_rms_N": ("N", "rms dynamic mesh force k(t) f(y) + c y'"),
    "contact_force_max_N": ("N", "largest tooth contact force (the mesh force where a flank "
                            "touches and pushes, zero in the gap; positive on the drive flank)"),
    "contact_force_min_N": ("N", "smallest tooth contact force (negative: the back flank's "
                            "largest; >= 0 where the back flank never carries)"),
    "contact_force_mean_N": ("N", "mean tooth contact force"),
    "contact_force_rms_N": ("N", "rms tooth contact force"),
    "dynamic_factor": ("1", "dynamic factor K_v = F_max / F_static of the contact force on the "
                       "loaded flank (NaN: the mesh carries no mean load)"),
    "impacts_drive_per_cycle": ("1/mesh cycle", "re-contacts on the drive flank per mesh cycle"),
    "impacts_back_per_cycle": ("1/mesh cycle", "impacts on the back flank per mesh cycle"),
    "impact_velocity_max_m_s": ("m/s", "largest re-contact velocity |y'|"),
}
#: those of a nondimensional mesh (units of b, k_m b and b wn)
NONDIMENSIONAL_QUANTITIES = {
    "dynamic_factor": ("1", "dynamic factor K_v = F_max / F_static of the contact force on the "
                       "loaded flank (NaN: the mesh carries no mean load)"),
    "contact_force_max": ("k_m b", "largest tooth contact force (positive: the drive flank)"),
    "contact_force_min": ("k_m b", "smallest tooth contact force (negative: the back flank)"),
    "impacts_drive_per_cycle": ("1/mesh cycle", "re-contacts on the drive flank per mesh cycle"),
    "impacts_back_per_cycle": ("1/mesh cycle", "impacts on the back flank per mesh cycle"),
    "impact_velocity_max": ("b wn", "largest re-contact velocity |y'| (nondimensional)"),
}


def quantity_names(system) -> dict:
    """{name: (units, long name)} of the quantities a system's meshes report."""
    physical = all(m.force_scale is not None for m in system.meshes)
    return PHYSICAL_QUANTITIES if physical else NONDIMENSIONAL_QUANTITIES


#: a static mesh force [k_m b] at most this large is no load (round-off of a zero force)
STATIC_FORCE_TOL = 1e-12
#: why a mesh without a mean load has no dynamic factor
UNLOADED_NOTE = ("undefined: the mesh carries no mean load (no body beyond it carries a torque: "
                 "an unloaded branch), so K_v = F_max / F_static has no F_static")


def static_forces(system):
    """Each mesh's force at rest under the mean load, in its own unit k_m b (one per mesh)."""
    F = system.static_forces()
    return [float(F[system.edge_position(m.dof)]) for m in system.meshes]


def is_loaded(law, F_static: float) -> bool:
    """Whether a mesh carries a mean load (its dynamic factor is defined)."""
    return bool(law.loaded) and math.isfinite(F_static) and abs(F_static) > STATIC_FORCE_TOL


def dynamic_factor(law, st: dict, F_static: float) -> float:
    """K_v of one mesh: the largest contact force on the loaded flank over F_static (the drive
    flank's for F_static > 0, the back flank's for a coast drive), NaN without a mean load."""
    if not is_loaded(law, F_static):
        return math.nan
    if F_static > 0:  # the drive flank's largest (0 if it never carries)
        return float(max(st["contact_force_max"], 0.0) / F_static)
    return float(min(st["contact_force_min"], 0.0) / F_static)


def dynamic_factor_note(system, m: int, F_static: float | None = None) -> str | None:
    """Why mesh ``m`` has no dynamic factor (None where it has one)."""
    law = system.meshes[m]
    if F_static is None:
        F_static = static_forces(system)[m]
    return None if is_loaded(law, F_static) else UNLOADED_NOTE


def static_compression(law, F_static: float) -> float:
    """The tooth compression [b] at the static equilibrium under the static force F_static
    [k_m b]: the deflection of the dead zone that gives F_static, beyond the flank."""
    from ..model.system import inverse_dead_zone
    y = inverse_dead_zone(F_static, law.gap_ratio)
    return float(y - min(max(y, -1.0), 1.0))


def mesh_quantities(system, m: int, st: dict, periods: int, F_static: float | None = None
                    ) -> dict:
    """The quantities of mesh ``m`` from its statistics ``st`` over ``periods`` kept periods T."""
    law = system.meshes[m]
    if F_static is None:
        F_static = static_forces(system)[m]
    cycles = periods * law.cycles
    kv = dynamic_factor(law, st, F_static)
    dte_ptp = st["dte_max"] - st["dte_min"]
    out = {"dynamic_factor": float(kv),
           "impacts_drive_per_cycle": float(st["impacts_drive"] / cycles),
           "impacts_back_per_cycle": float(st["impacts_back"] / cycles)}
    if law.force_scale is None or system.omega_n is None:
        out["impact_velocity_max"] = float(st["impact_velocity_max"])
        out["contact_force_max"] = float(st["contact_force_max"])
        out["contact_force_min"] = float(st["contact_force_min"])
        return out
    um = law.b * 1e6
    N = law.force_scale
    out.update({"dte_mean_um": st["dte_mean"] * um, "dte_rms_um": st["dte_rms"] * um,
                "dte_ptp_um": dte_ptp * um, "deflection_mean_um": st["y_mean"] * um,
                "deflection_ptp_um": st["y_ptp"] * um,
                "compression_mean_um": st["compression_mean"] * um,
                "compression_max_um": max(st["y_max"] - 1.0, 0.0) * um,
                "compression_static_um": static_compression(law, F_static) * um,
                "force_max_N": st["force_max"] * N,
                "force_min_N": st["force_min"] * N, "force_mean_N": st["force_mean"] * N,
                "force_rms_N": st["force_rms"] * N,
                "contact_force_max_N": st["contact_force_max"] * N,
                "contact_force_min_N": st["contact_force_min"] * N,
                "contact_force_mean_N": st["contact_force_mean"] * N,
                "contact_force_rms_N": st["contact_force_rms"] * N,
                "impact_velocity_max_m_s": st["impact_velocity_max"] * law.b * system.omega_n})
    return {k: float(v) for k, v in out.items()}


def scales(system) -> np.ndarray:
    """Per mesh (n_mesh, 6): cycles per period T, F_static [k_m b] (NaN where the mesh carries
    no mean load), b [um], k_m b [N], b wn [m/s] (NaN where the case is nondimensional) and the
    static tooth compression [b]."""
    F = static_forces(system)
    out = np.full((len(system.meshes), 6), np.nan)
    for m, law in enumerate(system.meshes):
        out[m, 0] = law.cycles
        out[m, 1] = F[m] if is_loaded(law, F[m]) else np.nan
        out[m, 5] = static_compression(law, F[m])
        if law.force_scale is not None and system.omega_n is not None:
            out[m, 2:5] = (law.b * 1e6, law.force_scale, law.b * system.omega_n)
    return out


def quantity_arrays(systems, stats: np.ndarray, stat_names, periods: int) -> dict:
    """The quantities of every point at once: ``stats`` (..., n_points, n_mesh, n_stat) with
    columns ``stat_names``, ``systems`` the point's systems (one per point). Returns
    {name: array (..., n_points, n_mesh)} for the names of :func:`quantity_names`."""
    cache = {}
    sc = np.empty((len(systems),) + (stats.shape[-2], 6))
    for i, s in enumerate(systems):
        key = id(s)
        if key not in cache:
            cache[key] = scales(s)
        sc[i] = cache[key]
    col = {n: i for i, n in enumerate(stat_names)}

    def S(name):
        return stats[..., col[name]]
    cycles, Fs, um, N, vs, c0 = (sc[..., j] for j in range(6))
    with np.errstate(invalid="ignore", divide="ignore"):
        kv = np.where(Fs > 0, np.maximum(S("contact_force_max"), 0.0) / Fs,
                      np.where(Fs < 0, np.minimum(S("contact_force_min"), 0.0) / Fs, np.nan))
        out = {"dynamic_factor": kv,
               "impacts_drive_per_cycle": S("impacts_drive") / (periods * cycles),
               "impacts_back_per_cycle": S("impacts_back") / (periods * cycles)}
    if np.all(np.isnan(um)):
        out["impact_velocity_max"] = S("impact_velocity_max")
        out["contact_force_max"] = S("contact_force_max")
        out["contact_force_min"] = S("contact_force_min")
        return out
    out.update({"dte_mean_um": S("dte_mean") * um, "dte_rms_um": S("dte_rms") * um,
                "dte_ptp_um": (S("dte_max") - S("dte_min")) * um,
                "deflection_mean_um": S("y_mean") * um, "deflection_ptp_um": S("y_ptp") * um,
                "compression_mean_um": S("compression_mean") * um,
                "compression_max_um": np.maximum(S("y_max") - 1.0, 0.0) * um,
                "compression_static_um": np.broadcast_to(c0 * um, S("y_max").shape).copy(),
                "force_max_N": S("force_max") * N, "force_min_N": S("force_min") * N,
                "force_mean_N": S("force_mean") * N, "force_rms_N": S("force_rms") * N,
                "contact_force_max_N": S("contact_force_max") * N,
                "contact_force_min_N": S("contact_force_min") * N,
                "contact_force_mean_N": S("contact_force_mean") * N,
                "contact_force_rms_N": S("contact_force_rms") * N,
                "impact_velocity_max_m_s": S("impact_velocity_max") * vs})
    return out
