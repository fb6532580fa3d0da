"""Regime maps: the steady response on a 2-D grid, operating point x a numeric config key.

:func:`regime_map` runs the N x M grid through the sweep engine (:mod:`geardyn.sweep.engine`):
the same chunks, per-point systems, chunk store (resume), local lanes or dask scheduler, failure
marking and classification (:func:`geardyn.sweep.dataset.assemble`) as :func:`geardyn.sweep`.

* ``independent``: every grid point from the same initial state; all N x M points are lanes of
  compiled calls (128 a chunk), whatever their value of the key.
* ``up`` / ``down``: one continuation along the first axis per value of the key, each point from
  the final state of its neighbour (exactly the 1-D ``geardyn.sweep(..., direction="up")`` of
  that value); the M chains run in lock step, as M lanes of one compiled call per step.

The result has dimensions ``(value, param, sample)`` (and ``mesh`` for a train): ``value`` the
operating point (w_bar or the input speed [rpm]), ``param`` the config key. :func:`save_map`
writes ``map.nc`` (or ``map.csv`` + ``poincare.csv``) and ``map.png``. See ``docs/maps.md``.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import warnings
from numbers import Real
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..model import operating_point as OP
from ..model.config import load, model_with_param, parameter_table
from ..model.params import Model
from ..numerics import integrators
from ..numerics.integrators.rk4 import check_steps_once
from ..numerics.memory import check_memory
from . import api
from . import engine as E
from .dataset import assemble
from .schema import default_quantity, is_physical  # noqa: F401  (kept as names here)

DIRECTIONS = ("independent", "up", "down")
#: the values of the key a map may take at least, and of the operating point
MIN_POINTS = 2


# ---- arguments -----------------------------------------------------------------------------
def _count(label: str, r, pos: int) -> int | None:
    """The N (M) of a range, None when malformed (the range check says why later)."""
    try:
        n = tuple(r)[pos]
    except (TypeError, IndexError):
        return None
    if isinstance(n, bool) or not isinstance(n, Real) or not math.isfinite(n) \
            or float(n) != int(n):
        return None
    n = int(n)
    if n < MIN_POINTS:
        raise ConfigError(f"{label}: a map needs N >= {MIN_POINTS} values on each axis, got "
                          f"{n}" + (" (for one value use geardyn.sweep)" if n == 1 else ""))
    return n


def _key(model, param):
    """(KEY, (START, STOP, M)) of ``param``, the key checked against the case's table."""
    try:
        key, *r = param
    except (TypeError, ValueError):
        raise ConfigError(f"param must be (KEY, START, STOP, M), got {param!r}") from None
    if not isinstance(key, str):
        raise ConfigError(f"param: KEY must be a config key (a string), got {key!r}")
    if len(r) != 3:
        raise ConfigError(f"param {key} must be (KEY, START, STOP, M), got {param!r}")
    if key in ("omega", *OP.SPEED_NAMES):
        raise ConfigError(f"param: '{key}' is the operating point, the first axis of the map "
                          "(omega or speed); the second axis is a numeric config key, e.g. "
                          + ("T1 or b" if parameter_table(model) == "physical" else "Fm or ea"))
    return key, tuple(r)


def _grid_memory(N: int, M: int, st: dict, workers, scheduler) -> int:
    """Bytes the map takes, about: the sweep estimate of N M points held twice (the flat
    dataset and the grid), plus the M chains computed in lock step (RK4 lanes)."""
    need = api.memory_estimate(2 * N * M, st, workers, scheduler)
    if st["direction"] != "independent" and scheduler is None and integrators.runs_lanes(st["method"]):
        need += M * (80 * st["samples"] + (8 * st["periods"] if st["lyapunov"] else 0))
    return need


# ---- plan ---------------------------------------------------------------------------------------
def _plan(flat: dict, N: int, M: int, st: dict) -> list[list[E.ChunkSpec]]:
    """Chunks of the flat grid (point p = j N + i: value i of the operating point, value j of
    the key), as groups computed together: independent chunks of up to ``CHUNK_LANES`` points,
    or for up/down chunk c of every chain (the M chains in lock step). Lanes of one compiled
    call share one system structure, so points are grouped by structure first."""
    systems = [m.system for m in flat["models"]]
    oms = [float(w) for w in flat["omegas"]]
    common = api.chunk_settings(st)
    keys = {}
    for s in systems:
        if id(s) not in keys:
            keys[id(s)] = s.structure_key()
    kinds = list(dict.fromkeys(keys[id(s)] for s in systems))
    d = st["direction"]
    groups = []
    if d == "independent":
        size = E.CHUNK_LANES if integrators.runs_lanes(st["method"]) else E.ADAPTIVE_CHUNK_POINTS
        c = 0
        for kind in kinds:
            pts = [p for p, s in enumerate(systems) if keys[id(s)] == kind]
            for a in range(0, len(pts), size):
                idx = tuple(pts[a:a + size])
                groups.append([E.ChunkSpec(key=f"independent-{c:04d}", direction=d,
                                           indices=idx, systems=tuple(systems[i] for i in idx),
                                           omegas=tuple(oms[i] for i in idx), chained=False,
                                           **common)])
                c += 1
        return groups
    order = list(range(N)) if d == "up" else list(range(N - 1, -1, -1))
    chain_kind = [keys[id(systems[j * N])] for j in range(M)]
    for c, a in enumerate(range(0, N, E.CHAIN_POINTS)):
        for kind in kinds:
            g = []
            for j in range(M):
                if chain_kind[j] != kind:
                    continue
                idx = tuple(j * N + i for i in order[a:a + E.CHAIN_POINTS])
                # key "<direction>-p<chain>-<chunk>": the engine finds a chunk's predecessor
                # in its chain by the part before the last "-"
                g.append(E.ChunkSpec(key=f"{d}-p{j:04d}-{c:04d}", direction=d, indices=idx,
                                     systems=tuple(systems[i] for i in idx),
                                     omegas=tuple(oms[i] for i in idx), chained=True,
                                     **common))
            if g:
                groups.append(g)
    return groups


def _meta(model, key: str, pvals, flat: dict, N: int, M: int, st: dict, groups) -> dict:
    meta = api._meta(model, flat, st, groups)
    desc = {"sweep": meta["hash"], "map_param": key, "map_values": [float(v) for v in pvals],
            "shape": [N, M]}
    meta["hash"] = hashlib.sha256(json.dumps(desc, sort_keys=True).encode()).hexdigest()
    v = flat["values"]
    meta["summary"] = (f"{model.name}: map of {flat['name']} {v[0]:g}..{v[N - 1]:g} ({N}) x "
                       f"{key} {pvals[0]:g}..{pvals[-1]:g} ({M}), {st['direction']}, "
                       f"{st['method']}, {st['periods']} periods")
    meta["attrs"].update({"map_param": key, "map_param_units": OP.param_units(model, key),
                          "direction": st["direction"]})
    if st["direction"] != "independent":
        meta["attrs"]["continuation"] = (
            f"{st['direction']}: one continuation along {flat['name']} per value of {key}, "
            "each point from the final state of the previous one; after a failed point from "
            "the static equilibrium")
    return meta


def _check_transient(flat: dict, N: int, M: int, st: dict) -> None:
    """The sweep's warning on a short transient, at the points that start from rest: all of an
    independent map, the first point of each chain of an up/down map."""
    if st["direction"] == "independent":
        idx = range(N * M)
    else:
        first = 0 if st["direction"] == "up" else N - 1
        idx = [j * N + first for j in range(M)]
    idx = list(idx)
    sub = {k: ([flat[k][i] for i in idx] if k == "models" else np.asarray(flat[k])[idx])
           for k in ("values", "models", "omegas")}
    sub["name"] = flat["name"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api._check_transient(sub, dict(st, direction="independent"))
    for w in caught:  # shown at the caller of regime_map
        warnings.warn(w.message, w.category, stacklevel=3)


# ---- the grid Dataset -----------------------------------------------------------------------
def _grid(flat_ds, flat: dict, N: int, M: int, model, key: str, pvals):
    """The flat sweep Dataset (direction, value = N M points, ...) as (value, param, ...)."""
    import xarray as xr

    def grid(a):
        a = np.asarray(a)
        return a.reshape((M, N) + a.shape[1:]).swapaxes(0, 1)

    data = {}
    for name, var in flat_ds.data_vars.items():
        dims, a = var.dims, var.values
        if dims[0] == "direction":
            dims, a = dims[1:], a[0]
        data[name] = (("value", "param") + dims[1:], grid(a), dict(var.attrs))
    fc = flat_ds.coords
    coords = {
        "value": ("value", np.asarray(flat["values"][:N], dtype=float), dict(fc["value"].attrs)),
        "param": ("param", np.asarray(pvals, dtype=float),
                  {"name": key, "units": OP.param_units(model, key),
                   "long_name": OP.param_long_name(model, key)}),
        "omega": (("value", "param"), grid(fc["omega"].values), dict(fc["omega"].attrs)),
        "speed_rpm": (("value", "param"), grid(fc["speed_rpm"].values),
                      dict(fc["speed_rpm"].attrs)),
        "sample": ("sample", fc["sample"].values, dict(fc["sample"].attrs)),
    }
    if "mesh" in fc:
        coords["mesh"] = ("mesh", fc["mesh"].values, dict(fc["mesh"].attrs))
    return xr.Dataset(data, coords=coords, attrs=dict(flat_ds.attrs))


# ---- public API ---------------------------------------------------------------------------
def regime_map(model, *, omega=None, speed=None, param=None, direction="independent",
               periods=None, transient=None, samples=None, method="rk4", steps_per_period=128,
               rtol=None, atol=None, workers=None, scheduler=None, lyapunov=False,
               out_dir=None, resume=False, progress=None, section=None):
    """The steady response on a grid: operating point (first axis) x a numeric config key.

    Parameters
    ----------
    model : Model, path, preset name or dict
        The case (see :func:`geardyn.load`).
    omega : (start, stop, N), optional
        The first axis: w_bar = w/wn [-] over ``numpy.linspace(start, stop, N)``, held at every
        value of the key.
    speed : (start, stop, N), optional
        The first axis: the input speed [rpm] (the driving gear of a pair, the train's input
        body), held at every value of the key (physical, geometry and train cases).
    param : (key, start, stop, M)
        The second axis: a numeric config key of the case's own table, resolved as by
        ``geardyn.sweep(param=...)`` (``[physical]`` keys in SI, e.g. ``("T1", 20, 200, 10)``
        [N m]; ``[nondimensional]`` keys are the paper's groups; ``mesh.m1.km`` for a train).
    direction : {"independent", "up", "down"}
        ``independent``: every point from the same initial state. ``up``/``down``: for each
        value of the key a continuation along the first axis (the 1-D ``geardyn.sweep`` of
        that value, bit for bit).
    periods, transient, samples, method, steps_per_period, rtol, atol
        As in :func:`geardyn.sweep` (periods T; a train's defaults count cycles of its fastest
        excitation: :func:`geardyn.sweep.api.default_periods`).
    workers, scheduler, lyapunov, out_dir, resume, progress, section
        As in :func:`geardyn.sweep` (``progress(done, total)`` counts the N M points;
        ``section="mesh:NAME"``: the Poincare section once per cycle of that mesh, with the
        adaptive method).

    Returns
    -------
    xarray.Dataset
        Dimensions ``(value, param, sample)`` (``mesh`` for a train): every per-point variable
        of a sweep Dataset (``classification``, ``period``, ``impact_regime``, ``y_rms``,
        ``y_max``, ``y_min``, the engineering quantities ``dte_*_um``, ``force_*_N``,
        ``dynamic_factor``, ``impacts_*``; ``poincare_y``, ``poincare_y_dot``), coordinates
        ``value`` (attrs ``name``: ``omega`` or ``speed_rpm``, ``units``), ``param`` (attrs
        ``name``: the key, ``units``), ``omega`` and ``speed_rpm`` at every point.
    """
    if not isinstance(model, Model):
        model = load(model)
    if resume and out_dir is None:
        raise ConfigError("resume needs out_dir (the folder with the finished chunks)")
    if progress is not None and not callable(progress):
        raise ConfigError("progress must be a callable(done, total) or None")
    if direction not in DIRECTIONS:
        raise ConfigError(f"direction must be one of {', '.join(DIRECTIONS)} for a map, got "
                          f"{direction!r}" + (" (run up and down as two maps)"
                                              if direction == "both" else ""))
    if (omega is None) == (speed is None):
        raise ConfigError("a map's first axis is the operating point: give exactly one of "
                          "omega=(START, STOP, N) [w_bar] or speed=(START, STOP, N) [rpm]")
    if param is None:
        raise ConfigError("a map's second axis is a config key: give param=(KEY, START, STOP, "
                          "M)")
    st = api._settings(model, direction, periods, transient, samples, method, steps_per_period,
                       rtol, atol, lyapunov, workers, section)
    key, prange = _key(model, param)
    first = "omega" if omega is not None else "speed"
    N = _count(first, omega if omega is not None else speed, 2)
    M = _count(f"param {key}", prange, 2)
    if N is not None and M is not None:  # before the grid and its models are built
        check_memory(_grid_memory(N, M, st, workers, scheduler),
                     f"this map ({N} x {M} = {N * M} points, {st['samples']} Poincare samples "
                     "each" + (f", Lyapunov traces of {st['periods']} periods"
                               if st["lyapunov"] else "") + ")",
                     "lower N or M, or the samples (--samples)"
                     + (" or periods (--periods) with lyapunov" if st["lyapunov"] else ""))
    OP.value_range(first, omega if omega is not None else speed)  # checked before any build
    pvals = OP.value_range(f"param {key}", prange)
    variants = []
    for v in pvals:
        try:
            variants.append(model_with_param(model, key, float(v)))
        except ConfigError as e:
            raise ConfigError(f"param {key} = {v:g}: {e}") from None
    axes = [OP.axis(m, omega=omega, speed=speed) for m in variants]
    N, M = len(axes[0].values), len(variants)
    flat = {"name": axes[0].name, "units": axes[0].units, "long_name": axes[0].long_name,
            "values": np.concatenate([a.values for a in axes]),
            "models": [m for a in axes for m in a.models],
            "omegas": np.concatenate([a.omegas for a in axes]),
            "speeds": np.concatenate([a.speeds for a in axes])}
    total = N * M
    if progress is not None:
        progress(0, total)  # at once: a progress bar shows before the steps check and the plan
    if integrators.runs_lanes(st["method"]):
        check_steps_once([m.system for m in flat["models"]],
                         [float(w) for w in flat["omegas"]], st["steps_per_period"],
                         flat["speeds"])
    groups = _plan(flat, N, M, st)
    meta = _meta(model, key, pvals, flat, N, M, st, groups)
    _check_transient(flat, N, M, st)
    results = api.run_plan(groups, meta, st["method"], total, progress=progress,
                           out_dir=out_dir, resume=resume, scheduler=scheduler,
                           workers=workers)
    flat_ds = assemble(flat, [st["direction"]], st, results, meta)
    return _grid(flat_ds, flat, N, M, model, key, pvals)


# ---- files ----------------------------------------------------------------------------------
def quantities(ds) -> list[str]:
    """The per-point numeric variables of a map (what ``quantity`` may name)."""
    return [v for v in ds.data_vars if ds[v].dims[:2] == ("value", "param")
            and ds[v].dtype.kind in "fiu"]


def csv_head(ds) -> list[str]:
    """The leading columns of ``map.csv``: ``omega``, ``speed_rpm`` (physical cases), the
    key."""
    physical = bool(np.isfinite(ds["speed_rpm"].values).any())
    return ["omega"] + (["speed_rpm"] if physical else []) + [ds["param"].attrs["name"]]


def write_csv(ds, folder: str | Path) -> list[Path]:
    """``map.csv`` (long format: a row per grid point, operating point outer, key inner) and
    ``poincare.csv`` (the same leading columns, then sample, y, y_dot)."""
    from .dataset import _flat, csv_columns
    folder = Path(folder)
    head = csv_head(ds)
    key = ds["param"].attrs["name"]
    t1 = ds["classification"].transpose("value", "param")
    lead = {"omega": ds["omega"], "speed_rpm": ds["speed_rpm"], key: ds["param"]}
    cols = csv_columns(ds)
    columns = [_flat(ds, lead[c], t1) for c in head]
    for c in cols:
        if c in ds:
            columns.append(_flat(ds, ds[c], t1))
        else:  # <quantity>_<mesh> of a train
            base, mesh = next((q, c[len(q) + 1:]) for q in ds.data_vars
                              if "mesh" in ds[q].dims and c.startswith(q + "_")
                              and c[len(q) + 1:] in list(ds["mesh"].values))
            columns.append(_flat(ds, ds[base].sel(mesh=mesh), t1))
    t2 = ds["poincare_y"].transpose("value", "param", "sample")
    pcols = [_flat(ds, lead[c], t2) for c in head] + [
        _flat(ds, ds["sample"], t2), _flat(ds, ds["poincare_y"], t2),
        _flat(ds, ds["poincare_y_dot"], t2)]
    p1, p2 = folder / "map.csv", folder / "poincare.csv"
    with open(p1, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(head + cols)
        w.writerows(zip(*columns))
    with open(p2, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(head + ["sample", "y", "y_dot"])
        w.writerows(zip(*pcols))
    return [p1, p2]


def check_map_quantity(ds, quantity: str | None) -> None:
    if quantity is None or quantity in quantities(ds):
        return
    import difflib
    avail = quantities(ds)
    near = difflib.get_close_matches(quantity, avail, n=1)
    raise ConfigError(f"unknown quantity {quantity!r}" + (f" (did you mean {near[0]!r}?)"
                                                           if near else "")
                      + f"; this map has: {', '.join(avail)}")


def save_map(ds, out_dir: str | Path, fmt: str = "netcdf", plots: bool = True,
             quantity: str | None = None) -> list[Path]:
    """Write a map Dataset into ``out_dir``, all or nothing: ``map.nc`` (or with
    ``fmt="csv"`` ``map.csv`` + ``poincare.csv``) and with ``plots`` ``map.png`` (impact regime,
    hatched where not periodic, contours of ``quantity``: default :func:`default_quantity`).
    Returns the paths written."""
    from ..io import staged_outputs
    if fmt not in ("netcdf", "csv"):
        raise ConfigError(f"--format must be 'netcdf' or 'csv', got {fmt!r}")
    check_map_quantity(ds, quantity)
    names = []
    with staged_outputs(out_dir) as stage:
        if fmt == "netcdf":
            ds.to_netcdf(stage / "map.nc", engine="h5netcdf")
            names.append("map.nc")
        else:
            names += [p.name for p in write_csv(ds, stage)]
        if plots:
            from ..plots.regime_map import plot_regime_map
            fig = plot_regime_map(ds, quantity=quantity)
            fig.savefig(stage / "map.png", dpi=120)
            names.append("map.png")
    return [Path(out_dir) / n for n in names]
