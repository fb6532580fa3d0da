"""The files of the continuation results, behind one protocol.

Every result of :mod:`geardyn.continuation` (:class:`~.shooting.PeriodicOrbit`,
:class:`~.continuation.Branch`, :class:`~.continuation.BranchSet`, :class:`~.hb.HBSolution`,
:class:`~.hb.HBBranch`) has, like :class:`geardyn.simulate.Response`:

* ``to_xarray()``: the data as an ``xarray.Dataset`` with its provenance in ``attrs``
  (``geardyn_version``, ``case``, ``source``, ``config_json``: the config that rebuilds the case,
  ``options_json``: the method's settings);
* ``write_csv(folder)``: the same data as CSV files (returns their names);
* ``report()``: the JSON file's dictionary, with the same provenance (``geardyn_version``,
  ``case``, ``source``, ``config``);
* ``plot(ax=None)``: its figure (from :mod:`geardyn.plots.continuation`, imported there);
* ``save(out_dir, fmt="netcdf"|"csv", plot=True)``: the data (``<stem>.nc`` or the CSV files),
  the JSON file and the figure into ``out_dir``, all or nothing; files of the result's own names
  that this call did not write (the other format's, the figure with ``plot=False``) are removed,
  so that what is left in the folder belongs together. Returns the paths written.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ConfigError

CSV_FIXED = ("branch", "period", "value", "omega", "speed_rpm", "y_max", "y_min", "y_rms",
             "stable", "kind")
FORMATS = ("netcdf", "csv")


def provenance(model, options: dict | None = None, json_config: bool = True) -> dict:
    """geardyn_version, case, source and the config (``config_json`` and ``options_json`` as
    JSON text for netCDF attributes, ``json_config=True``; ``config`` and ``options`` as
    dictionaries otherwise)."""
    from .._version import __version__
    from ..model.config import model_to_config
    cfg = model_to_config(model)
    out = {"geardyn_version": __version__, "case": model.name, "source": model.source}
    if json_config:
        out["config_json"] = json.dumps(cfg, default=str)
        if options is not None:
            out["options_json"] = json.dumps(options, default=str)
    else:
        out["config"] = cfg
        if options is not None:
            out["options"] = options
    return out


class SavedResult:
    """The output protocol of the continuation results (module docstring). Subclasses define
    ``to_xarray``, ``write_csv``, ``report`` and ``plot`` and the file names below."""

    #: the data files' stem (``<stem>.nc``)
    _stem = ""
    #: the JSON file
    _json_name = ""
    #: the figure
    _png_name = ""

    def _csv_names(self) -> list[str]:
        """Every CSV file this kind of result can write."""
        return [f"{self._stem}.csv"]

    def _nc_names(self) -> list[str]:
        """Every netCDF file this kind of result can write."""
        return [f"{self._stem}.nc"]

    def _write_netcdf(self, folder: Path) -> list[str]:
        self.to_xarray().to_netcdf(folder / f"{self._stem}.nc", engine="h5netcdf")
        return [f"{self._stem}.nc"]

    def save(self, out_dir: str | Path, fmt: str = "netcdf", plot: bool = True) -> list[Path]:
        """Write the data (``fmt`` "netcdf" or "csv"), the JSON report and (``plot``) the figure
        into ``out_dir``, all or nothing. Returns the paths written."""
        from ..io import dumps, staged_outputs
        if fmt not in FORMATS:
            raise ConfigError(f"format must be 'netcdf' or 'csv', got {fmt!r}")
        with staged_outputs(out_dir) as stage:
            names = self._write_netcdf(stage) if fmt == "netcdf" else \
                list(self.write_csv(stage))
            (stage / self._json_name).write_text(dumps(self.report()))
            names.append(self._json_name)
            if plot:
                # a bare Figure renders without pyplot: no global backend state is touched
                _figure(self.plot()).savefig(stage / self._png_name, dpi=120)
                names.append(self._png_name)
        own = self._nc_names() + self._csv_names() + [self._json_name, self._png_name]
        for name in own:
            if name not in names:
                (Path(out_dir) / name).unlink(missing_ok=True)
        return [Path(out_dir) / n for n in names]


def _figure(obj):
    """The Figure of what a ``plot()`` returned (a Figure or Axes)."""
    return obj if hasattr(obj, "savefig") else obj.figure


# ---- branches of periodic orbits (shooting) -----------------------------------------------------
def branches_to_xarray(branches):
    """One ``xarray.Dataset`` with every branch along the dimension ``point`` (``branch`` says
    which), the multipliers (real, imaginary part, modulus) along ``multiplier`` and the
    section states along ``state``; provenance and the bifurcation list in ``attrs``."""
    import xarray as xr

    b0 = branches[0]
    names = list(b0.model.system.state_names)

    def cat(name):
        return np.concatenate([getattr(b, name) for b in branches])

    bid = np.concatenate([np.full(len(b), b.branch_id) for b in branches])
    per = np.concatenate([np.full(len(b), b.period) for b in branches])
    lam = cat("multipliers")
    pname = {"omega": "w_bar", "speed": "driving-gear speed"}.get(b0.parameter, b0.parameter)
    data = {
        "branch": (("point",), bid, {"long_name": "branch id (0: the continued branch)"}),
        "period": (("point",), per, {"long_name": "n of the period-n orbits"}),
        "value": (("point",), cat("values"), {"units": b0.unit, "long_name": pname}),
        "omega": (("point",), cat("omega"), {"units": "-", "long_name": "w_bar = w / wn"}),
        "speed_rpm": (("point",), cat("speed_rpm"), {"units": "rpm",
                                                     "long_name": "driving-gear speed"}),
        "y_max": (("point",), cat("y_max"), {"units": "b", "long_name": "max of y over the orbit"}),
        "y_min": (("point",), cat("y_min"), {"units": "b", "long_name": "min of y over the orbit"}),
        "y_rms": (("point",), cat("y_rms"), {"units": "b", "long_name": "rms of y over the orbit"}),
        "stable": (("point",), cat("stable").astype(np.int8),
                   {"long_name": "1: all Floquet multipliers inside the unit circle"}),
        "kind": (("point",), np.array([str(k) for k in cat("kind")], dtype=str),
                 {"long_name": "bifurcation at this point ('' for none)"}),
        "multiplier_re": (("point", "multiplier"), lam.real, {"long_name": "Re mu"}),
        "multiplier_im": (("point", "multiplier"), lam.imag, {"long_name": "Im mu"}),
        "multiplier_abs": (("point", "multiplier"), np.abs(lam), {"long_name": "|mu|"}),
        "section_state": (("point", "state"), cat("states"),
                  {"units": "b (velocities d/dt_bar)", "long_name": "state at t_bar = 0 (mod T)"}),
        "arclength": (("point",), cat("arclength"), {"long_name": "arclength in (q, s)"}),
    }
    for mesh in (b0.mesh_y or {}):  # a train: every mesh's y along the branches
        for k, what in (("y_max", "max"), ("y_min", "min"), ("y_rms", "rms")):
            data[f"{k}_{mesh}"] = (("point",), np.concatenate([b.mesh_y[mesh][k]
                                                               for b in branches]),
                                   {"units": "b", "mesh": mesh,
                                    "long_name": f"{what} of y over the orbit, mesh {mesh}"})
    p = provenance(b0.model)
    attrs = {"geardyn_version": p["geardyn_version"], "case": p["case"], "source": p["source"],
             "parameter": b0.parameter, "parameter_unit": b0.unit,
             "config_json": p["config_json"],
             "branches_json": json.dumps([b.to_dict() for b in branches], default=str)}
    ds = xr.Dataset(data, coords={"state": names,
                                  "multiplier": np.arange(lam.shape[1])}, attrs=attrs)
    return ds


def _own_value_column(parameter: str, fixed) -> bool:
    """Whether a CSV gets a column of the parameter's values of its own, named after it: not
    where a column of the same name follows anyway (``omega``: the values are that column's)."""
    return parameter not in fixed


def write_branches_csv(branches, path) -> None:
    """CSV: one row per branch point: branch, period, the parameter (named after it; none of its
    own for ``omega``, whose values are the omega column), omega, speed_rpm, y_max, y_min,
    y_rms, stable, kind, then mu{k}_re, mu{k}_im, mu{k}_abs (k = 1..n), the n states and, for a
    train, y_max_<mesh>, y_min_<mesh>, y_rms_<mesh> of every mesh."""
    b0 = branches[0]
    names = list(b0.model.system.state_names)
    own = _own_value_column(b0.parameter, CSV_FIXED)
    header = list(CSV_FIXED)
    if own:
        header[2] = b0.parameter
    else:
        del header[2]
    header += [f"mu{k}_{c}" for k in range(1, len(names) + 1) for c in ("re", "im", "abs")]
    header += names
    meshes = list(b0.mesh_y or {})  # a train: every mesh's y, after the states
    header += [f"{k}_{m}" for m in meshes for k in ("y_max", "y_min", "y_rms")]
    lines = [",".join(header)]
    for b in branches:
        for i in range(len(b)):
            lam = b.multipliers[i]
            row = [str(b.branch_id), str(b.period)]
            if own:
                row.append(f"{b.values[i]:.12g}")
            row += [f"{b.omega[i]:.12g}",
                    "" if np.isnan(b.speed_rpm[i]) else f"{b.speed_rpm[i]:.12g}",
                    f"{b.y_max[i]:.12g}", f"{b.y_min[i]:.12g}", f"{b.y_rms[i]:.12g}",
                    str(int(b.stable[i])), str(b.kind[i])]
            row += [f"{v:.12g}" for z in lam for v in (z.real, z.imag, abs(z))]
            row += [f"{v:.12g}" for v in b.states[i]]
            row += [f"{b.mesh_y[m][k][i]:.12g}" for m in meshes for k in ("y_max", "y_min",
                                                                          "y_rms")]
            lines.append(",".join(row))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def write_sweep_csv(sweep, path) -> None:
    """CSV of an up/down sweep: direction, the parameter (named after it; none of its own for
    ``omega``, whose values are the omega column), omega, y_max, y_min, y_rms, period."""
    own = _own_value_column(sweep.parameter, ("omega", "y_max", "y_min", "y_rms", "period"))
    lines = [f"direction,{sweep.parameter + ',' if own else ''}omega,y_max,y_min,y_rms,period"]
    inc = np.argsort(sweep.values, kind="stable")  # rows in the order each direction ran
    for d, name in enumerate(("up", "down")):
        for i in (inc if d == 0 else inc[::-1]):
            value = f"{sweep.values[i]:.12g}," if own else ""
            lines.append(f"{name},{value}{sweep.omega[i]:.12g},"
                         f"{sweep.y_max[d, i]:.12g},{sweep.y_min[d, i]:.12g},"
                         f"{sweep.y_rms[d, i]:.12g},{sweep.period[d, i]}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


# ---- time series of one orbit ------------------------------------------------------------------
def write_series_csv(path, t, states, state_names) -> None:
    """CSV of an orbit over its period: t (t_bar), then the states."""
    np.savetxt(path, np.column_stack([t, states]), delimiter=",",
               header=",".join(["t"] + list(state_names)), comments="", fmt="%.12g")


def series_variables(system, t, states) -> tuple[dict, dict]:
    """(data variables, coordinates) of an orbit's time series for a Dataset: each state over
    ``t``."""
    data = {}
    for i, name in enumerate(system.state_names):
        unit = "b" if "_dot" not in name else "b wn (d/dt_bar)"
        data[name] = (("t",), states[:, i], {"units": unit, "long_name": name})
    coords = {"t": ("t", np.asarray(t), {"units": "1/wn", "long_name": "nondimensional time"}),
              "state": ("state", list(system.state_names))}
    return data, coords
