"""The mesh stiffness of a ``[geometry]`` case over the mesh cycle, as ``geardyn mesh-stiffness``
writes it, and the case's ISO 6336-1 dynamic factor.

:func:`mesh_stiffness_of_case` samples the potential-energy mesh stiffness k of a loaded
``[geometry]`` case (:func:`geardyn.load`) over one mesh cycle (:mod:`.energy`), scaled as the
case's model is (``stiffness_model``, :mod:`.table`), with the truncated Fourier series the
model uses, the tooth pairs in contact and the static transmission deflection F_n/k; the
result (:class:`MeshStiffnessResult`) carries the ISO 6336-1 values (:mod:`.iso6336`) and every
derived quantity of the case. It gives the data as an ``xarray.Dataset``
(:meth:`~MeshStiffnessResult.to_xarray`), writes it (:meth:`~MeshStiffnessResult.save`:
``mesh_stiffness.nc`` or ``mesh_stiffness.csv`` and ``mesh_stiffness_harmonics.csv``,
``mesh_stiffness.json`` and the figure ``mesh_stiffness.png``) and draws it
(:meth:`~MeshStiffnessResult.plot`). The method is described in ``docs/geometry.md``, section 4.

:func:`iso_dynamic_factor_of_case` gives the ISO 6336-1 method B dynamic factor of a loaded
``[geometry]`` case with every factor (:class:`~.iso6336.IsoDynamicFactor`, from
:func:`.table.dynamic_factor_from_table`), :func:`iso_dynamic_factor` its K_v at driving-gear
speeds [rpm] (vectorised), for sweeps to set beside the model's own dynamic factor.

SI units: phase [rad] (0 = a tooth pair enters contact), stiffness [N/m], deflection [m];
speeds [rpm] of the driving gear.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ConfigError
from .table import dynamic_factor_from_table, model_stiffness_cycle, pair_from_table

#: peak bytes per sample of the mesh cycle: the potential-energy integrals (measured
#: 4.66 kB per point at 1e5 and 4e5 points), the figure and the files
BYTES_PER_POINT = 5000

#: fewest samples per mesh cycle
MIN_POINTS = 16


def memory_estimate(points: int) -> int:
    """Bytes :func:`mesh_stiffness_of_case` and writing its files take, about, for ``points``
    samples per mesh cycle (the caller checks them against the machine's memory)."""
    return points * BYTES_PER_POINT + 50 * 2 ** 20


@dataclass(frozen=True)
class MeshStiffnessResult:
    """The mesh stiffness of a ``[geometry]`` case over one mesh cycle (SI units).

    Attributes
    ----------
    case, source : str
        The case's name and where it was read from.
    geometry : dict
        The case's ``[geometry]`` table.
    phase : ndarray
        Mesh phase [rad] in [0, 2 pi); 0 = a tooth pair enters contact.
    stiffness : ndarray
        Mesh stiffness k [N/m] (potential energy, scaled as the model's: ``stiffness_model``).
    fourier : ndarray
        The truncated Fourier series of k the model uses [N/m].
    n_pairs : ndarray of int
        Tooth pairs in contact.
    deflection : ndarray
        Static transmission deflection F_n/k [m].
    harmonics : list of (order, amplitude [N/m], phase [rad])
        k = km + sum a cos(n theta + phi).
    n_harmonics_used : int
        How many of ``harmonics`` the model uses.
    km, iso_mesh, iso_single : float
        Mean mesh stiffness, ISO 6336 c_gamma_alpha b and c' b [N/m].
    zone_boundaries : list of float
        Mesh phases [rad] where the number of pairs in contact changes.
    pitch_phase : float
        Mesh phase of the pitch point [rad].
    contact_ratio : float
        Transverse contact ratio [-].
    extra : dict
        Every derived quantity of the case (as ``geardyn params --json`` prints it).
    """

    case: str
    source: str
    geometry: dict
    phase: np.ndarray
    stiffness: np.ndarray
    fourier: np.ndarray
    n_pairs: np.ndarray
    deflection: np.ndarray
    harmonics: list
    n_harmonics_used: int
    km: float
    iso_mesh: float
    iso_single: float
    zone_boundaries: list
    pitch_phase: float
    contact_ratio: float
    extra: dict

    def to_xarray(self):
        """The data as an ``xarray.Dataset``: stiffness, its Fourier series, the pairs in
        contact and the deflection over ``phase``, the harmonics over ``order``, the scalars as
        attributes."""
        import xarray as xr

        from ..._version import __version__
        h = np.array(self.harmonics, dtype=float).reshape(-1, 3)
        return xr.Dataset(
            {"stiffness": ("phase", self.stiffness, {"units": "N/m",
                                                     "long_name": "mesh stiffness k"}),
             "stiffness_fourier": ("phase", self.fourier,
                                   {"units": "N/m", "long_name": "truncated Fourier series of k "
                                    f"({self.n_harmonics_used} harmonics)"}),
             "n_pairs": ("phase", self.n_pairs.astype(np.int32),
                         {"units": "1", "long_name": "tooth pairs in contact"}),
             "deflection": ("phase", self.deflection,
                            {"units": "m", "long_name": "static transmission deflection F_n/k"}),
             "harmonic_amplitude": ("order", h[:, 1], {"units": "N/m"}),
             "harmonic_phase": ("order", h[:, 2], {"units": "rad"})},
            coords={"phase": ("phase", self.phase, {"units": "rad", "long_name": "mesh phase, "
                                                    "0 = a tooth pair enters contact"}),
                    "order": ("order", h[:, 0].astype(np.int32), {"units": "1"})},
            attrs={"title": f"geardyn mesh stiffness of case '{self.case}'",
                   "geardyn_version": __version__, "source": self.source,
                   "mesh_stiffness_mean_N_per_m": self.km,
                   "mesh_stiffness_iso_N_per_m": self.iso_mesh,
                   "single_tooth_stiffness_iso_N_per_m": self.iso_single,
                   "contact_ratio": self.contact_ratio, "pitch_point_phase_rad":
                   self.pitch_phase, "n_harmonics_used": self.n_harmonics_used,
                   "geometry_config": json.dumps(self.geometry)})

    def write_csv(self, folder: str | Path) -> None:
        """mesh_stiffness.csv (phase_rad, stiffness_N_per_m, stiffness_fourier_N_per_m,
        n_pairs, deflection_m) and mesh_stiffness_harmonics.csv (order, amplitude_N_per_m,
        phase_rad, used_in_model) in ``folder``."""
        folder = Path(folder)
        with open(folder / "mesh_stiffness.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["phase_rad", "stiffness_N_per_m", "stiffness_fourier_N_per_m",
                        "n_pairs", "deflection_m"])
            for row in zip(self.phase, self.stiffness, self.fourier, self.n_pairs,
                           self.deflection):
                w.writerow([f"{row[0]:.10g}", f"{row[1]:.10g}", f"{row[2]:.10g}", int(row[3]),
                            f"{row[4]:.10g}"])
        with open(folder / "mesh_stiffness_harmonics.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["order", "amplitude_N_per_m", "phase_rad", "used_in_model"])
            for n, a, p in self.harmonics:
                w.writerow([int(n), f"{a:.10g}", f"{p:.10g}", int(n <= self.n_harmonics_used)])

    def plot(self, ax=None, cycles: int = 2):
        """k over ``cycles`` mesh cycles with the multi-pair zones shaded, the Fourier series,
        the mean, the ISO c_gamma_alpha b and the pitch point; returns the axes (on a new
        Figure when ``ax`` is None)."""
        from ...plots.mesh_stiffness import plot_mesh_stiffness
        return plot_mesh_stiffness(self, ax=ax, cycles=cycles)

    def save(self, out_dir: str | Path, fmt: str = "netcdf", plot: bool = True) -> list[Path]:
        """Write mesh_stiffness.png, the data (``fmt`` "netcdf": mesh_stiffness.nc; "csv":
        mesh_stiffness.csv and mesh_stiffness_harmonics.csv) and mesh_stiffness.json (the
        derived quantities) into ``out_dir``, all or nothing. Returns the paths written."""
        from ...io import dumps, staged_outputs
        if fmt not in ("netcdf", "csv"):
            raise ConfigError(f"format must be 'netcdf' or 'csv', got {fmt!r}")
        names = []
        with staged_outputs(out_dir) as stage:
            if plot:
                self.plot().figure.savefig(stage / "mesh_stiffness.png", dpi=120)
                names.append("mesh_stiffness.png")
            if fmt == "netcdf":
                self.to_xarray().to_netcdf(stage / "mesh_stiffness.nc", engine="h5netcdf")
                names.append("mesh_stiffness.nc")
            else:
                self.write_csv(stage)
                names += ["mesh_stiffness.csv", "mesh_stiffness_harmonics.csv"]
            (stage / "mesh_stiffness.json").write_text(dumps(self.extra))
            names.append("mesh_stiffness.json")
        return [Path(out_dir) / n for n in names]


def mesh_stiffness_of_case(model, points: int = 720) -> MeshStiffnessResult:
    """The mesh stiffness of a ``[geometry]`` case over one mesh cycle.

    Parameters
    ----------
    model : Model
        A case loaded from a config with a ``[geometry]`` table (:func:`geardyn.load`).
    points : int
        Samples per mesh cycle (>= 16). The memory it takes: :func:`memory_estimate`.

    Returns
    -------
    MeshStiffnessResult
        k, its Fourier series as the model uses it, the pairs in contact and the static
        deflection over the cycle, with the case's derived quantities.
    """
    if "geometry" not in model.config:
        raise ConfigError(f"mesh-stiffness needs a config with a [geometry] table; case "
                          f"'{model.name}' has none")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) \
            or points < MIN_POINTS:
        raise ConfigError(f"points must be a whole number >= {MIN_POINTS}, got {points!r}")
    extra = model.extra
    pair = pair_from_table(dict(model.config["geometry"]))
    cycle, _ = model_stiffness_cycle(
        pair, extra["stiffness_model"], extra["mesh_stiffness_iso"]["N/m"],
        n_harmonics=len(extra["mesh_stiffness_harmonics"]["values"]), n_points=int(points))
    scale = extra["potential_energy_scale"]["value"]
    k = cycle.stiffness * scale
    n_used = extra["mesh_stiffness_harmonics"]["used_in_model"]
    harmonics = [tuple(h) for h in extra["mesh_stiffness_harmonics"]["values"]]
    km = extra["mesh_stiffness_mean"]["N/m"]
    fourier = np.full_like(cycle.phase, km)
    for n, a, ph in harmonics[:n_used]:
        fourier += a * np.cos(n * cycle.phase + ph)
    Fn = extra["normal_load"]["value"]
    return MeshStiffnessResult(
        case=model.name, source=model.source, geometry=model.config["geometry"],
        phase=cycle.phase, stiffness=k, fourier=fourier, n_pairs=cycle.n_pairs,
        deflection=Fn / k, harmonics=harmonics, n_harmonics_used=n_used, km=km,
        iso_mesh=extra["mesh_stiffness_iso"]["N/m"],
        iso_single=extra["single_tooth_stiffness_iso"]["N/m"],
        zone_boundaries=list(cycle.zone_boundaries),
        pitch_phase=extra["pitch_point_phase"]["value"],
        contact_ratio=extra["contact_ratio"]["value"], extra=extra)


def _geometry_table(model, what: str) -> dict:
    config = getattr(model, "config", None) or {}
    if "geometry" not in config:
        have = [t for t in ("physical", "nondimensional", "train") if t in config]
        if getattr(model, "train", None) is not None and "train" not in have:
            have.append("train")
        name = getattr(model, "name", "case")
        raise ConfigError(f"{what} needs a config with a [geometry] table (the gear teeth, "
                          f"module, materials and load); case '{name}' has "
                          + (", ".join(f"[{t}]" for t in have) if have else "none") + " instead")
    return dict(config["geometry"])


def iso_dynamic_factor_of_case(model):
    """The ISO 6336-1 method B dynamic factor of a ``[geometry]`` case, with every factor
    (:class:`~.iso6336.IsoDynamicFactor`); its ``missing`` names the keys that would give the
    deviations when the config has none. Raises ConfigError for a case without ``[geometry]``."""
    return dynamic_factor_from_table(_geometry_table(model, "the ISO 6336-1 dynamic factor"))


def iso_dynamic_factor(model, speed_rpm):
    """ISO 6336-1 method B K_v [-] of a ``[geometry]`` case at driving-gear speeds
    ``speed_rpm`` [rpm] (a number or an array; the result is alike).

    Raises ConfigError naming what is missing: a ``[geometry]`` table, or its deviations
    (``accuracy_grade``, or ``pitch_deviation`` and ``profile_deviation``); and for speeds that
    are not finite and > 0.
    """
    speeds = np.asarray(speed_rpm, dtype=float)
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or not np.all(speeds > 0):
        raise ConfigError(f"speed_rpm must be finite and > 0 [rpm], got {speed_rpm!r}")
    kv = iso_dynamic_factor_of_case(model)
    if kv.missing:
        raise ConfigError(kv.missing)
    return kv.dynamic_factor(speed_rpm)
