"""From chunk results to the labelled sweep Dataset, and the files a sweep writes."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..analysis.classify import (
    DETECT_WINDOW,
    ZERO_ONE_MIN_SAMPLES,
    MAX_PERIOD,
    classify,
    impact_regime,
    is_settled,
    lyapunov_tolerance,
    zero_one_note,
)
from ..analysis.engineering import (
    NONDIMENSIONAL_QUANTITIES,
    PHYSICAL_QUANTITIES,
    quantity_arrays,
    quantity_names,
)
from ..analysis.periodicity import detect_period
from ..analysis.zero_one import zero_one_many
from ..errors import ConfigError
from .engine import STAT_NAMES
from .schema import train_meshes  # noqa: F401  (dataset.train_meshes: kept as a name here)

PERIOD_DOC = ("period n of the Poincare sequence (y, y'); -1: none found (quasi-periodic, "
              "chaotic, non-periodic, or a failed point)")
CLASSIFICATION_DOC = ("period-n | quasi-periodic | chaotic | non-periodic | failed; see "
                      "geardyn.analysis.classify")
SETTLED_DOC = ("1: periodic and steady over the kept Poincare samples; 0: the last samples "
               "repeat with a period but the kept window still drifts (a transient not over: "
               "classified non-periodic); -1: no period found or a failed point (the test does "
               "not apply)")
#: (variable, long name, units) of the per-point statistics written to the Dataset
STAT_VARS = (("y_rms", "rms of y over the kept periods", "b"),
             ("y_ptp", "peak-to-peak of y over the kept periods", "b"),
             ("y_max", "largest y over the kept periods", "b"),
             ("y_min", "smallest y over the kept periods", "b"),
             ("y_mean", "mean of y over the kept periods", "b"),
             ("contact_loss_fraction", "fraction of the kept time with |y| <= b (teeth apart)",
              "1"),
             ("back_contact_fraction", "fraction of the kept time with y < -b (back flank)",
              "1"))


def assemble(axis: dict, directions: list[str], settings: dict, results: dict, meta: dict):
    """Build the sweep Dataset.

    ``axis``: name, units, long_name, values, omegas, speeds; ``results``: chunk results by key,
    each carrying its direction in ``meta["chunk_direction"][key]``.
    """
    import xarray as xr

    n = len(axis["values"])
    D = len(directions)
    S = settings["samples"]
    first = next(iter(results.values()))
    nm = first["stats"].shape[1]
    P = np.full((D, n, S, 2 * nm), np.nan)
    stats = np.full((D, n, nm, len(STAT_NAMES)), np.nan)
    lyap = np.full((D, n), np.nan)
    failed = np.zeros((D, n), dtype=bool)
    reason = np.full((D, n), "", dtype=object)
    done = np.zeros((D, n), dtype=bool)
    for key, res in results.items():
        d = directions.index(meta["chunk_direction"][key])
        idx = np.asarray(res["indices"], dtype=np.int64)
        P[d, idx] = res["poincare"]
        stats[d, idx] = res["stats"]
        lyap[d, idx] = res["lyapunov"]
        failed[d, idx] = res["failed"]
        reason[d, idx] = [str(r) for r in res["reason"]]
        done[d, idx] = True
    if not done.all():  # a bug, not a user error: never hand back a partial dataset silently
        raise RuntimeError(f"{int((~done).sum())} sweep points missing from the results")
    py, pyd = P[..., 0], P[..., 1]
    col = {name: i for i, name in enumerate(STAT_NAMES)}
    period = np.full((D, n), -1, dtype=np.int64)
    klass = np.full((D, n), "failed", dtype=object)
    settled = np.full((D, n), -1, dtype=np.int8)
    K01 = np.full((D, n), np.nan)
    omegas = np.asarray(axis["omegas"], dtype=float)
    # a mesh section: the periods are T / section_cycles
    c_s = int(settings.get("section_cycles", 1))
    ref_cycles = float(settings.get("ref_cycles", 1)) / c_s
    # the 0-1 test of every point at once (threads share the points); NaN for failed points
    if S >= ZERO_ONE_MIN_SAMPLES:
        K01 = zero_one_many(py.reshape(D * n, S)).reshape(D, n)
        K01[failed] = np.nan
    for d in range(D):
        for i in range(n):
            if failed[d, i]:
                continue
            st = stats[d, i]
            y_ptp = st[:, col["y_ptp"]]
            y_dot_ptp = st[:, col["y_dot_max"]] - st[:, col["y_dot_min"]]
            # every mesh's (y, y'), the tolerance relative to the largest amplitude
            scale = float(max(np.max(y_ptp), np.max(y_dot_ptp)))
            per = detect_period(P[d, i][-DETECT_WINDOW:], scale=scale, max_period=MAX_PERIOD)
            ok = None
            if per is not None:
                ok = all(is_settled(P[d, i, :, 2 * m], P[d, i, :, 2 * m + 1], per, y_ptp[m],
                                    y_dot_ptp[m]) for m in range(nm))
                settled[d, i] = int(ok)
                if not ok:
                    per = None
            k = K01[d, i]
            kept = settings["periods"] * 2 * math.pi * ref_cycles / omegas[i]
            lam = float(lyap[d, i]) if settings["lyapunov"] else None
            klass[d, i] = classify(per, lam, k, kept_time=kept, samples=py.shape[-1],
                                   settled=ok)
            period[d, i] = -1 if per is None else per
    dims2 = ("direction", "value")
    dims3 = ("direction", "value", "sample")
    data = {
        "poincare_y": (dims3, py, {"units": "b", "long_name": "y at the Poincare section t = k T"}),
        "poincare_y_dot": (dims3, pyd, {"units": "b wn (d/dt_bar)",
                                        "long_name": "dy/dt_bar at the Poincare section"}),
        "classification": (dims2, klass, {"long_name": "response type",
                                          "description": CLASSIFICATION_DOC}),
        "period": (dims2, period, {"units": "mesh periods", "long_name": PERIOD_DOC}),
        "settled": (dims2, settled, {"long_name": "steady over the kept samples",
                                     "description": SETTLED_DOC}),
    }
    for name, long_name, units in STAT_VARS:
        data[name] = (dims2, stats[:, :, 0, col[name]], {"units": units,
                                                         "long_name": long_name})
    names = quantity_names(axis["models"][0].system)
    systems = [m.system for m in axis["models"]]
    q = quantity_arrays(systems, stats, STAT_NAMES,
                        settings["periods"] if c_s == 1 else settings["periods"] / c_s)
    mesh_names = list(systems[0].mesh_names)
    regimes = [_impact_regimes(stats, col, failed, m) for m in range(nm)]
    if nm > 1:
        data.update(_per_mesh_variables(mesh_names, P, stats, col, regimes, dims2, dims3))
        data["period"][2]["units"] = "periods T (the common period of the excitations)"
    if c_s != 1:
        data["period"][2]["units"] = f"cycles of mesh '{settings['section'][5:]}'"
    for qname, (units, long_name) in names.items():
        if nm == 1:
            data[qname] = (dims2, q[qname][..., 0], {"units": units, "long_name": long_name})
        else:
            data[qname] = (dims2 + ("mesh",), q[qname], {"units": units,
                                                         "long_name": long_name + " (per mesh)"})
    iso = _iso_dynamic_factor(axis)
    if iso is not None:
        data["dynamic_factor_iso6336"] = iso
    data["impact_regime"] = (dims2, regimes[0], {"long_name": REGIME_DOC})
    if nm > 1:  # the variables of one mesh: the reference mesh's, and they say so
        for name in ("poincare_y", "poincare_y_dot", *(v for v, _, _ in STAT_VARS),
                     "impact_regime"):
            attrs = data[name][2]
            attrs["mesh"] = mesh_names[0]
            attrs["long_name"] += (f", of mesh '{mesh_names[0]}' (the reference mesh; every "
                                   f"mesh: {name}_<mesh>)")
    data["zero_one_K"] = (dims2, K01, {"units": "1", "long_name": "0-1 test for chaos statistic "
                                       "K of the Poincare samples of y (~0 regular, ~1 chaotic)",
                                       "note": zero_one_note(S) or f"from {S} Poincare samples"})
    if settings["lyapunov"]:
        tol = np.array([lyapunov_tolerance(settings["periods"] * 2 * math.pi * ref_cycles / w)
                        for w in omegas])
        data["lyapunov"] = (dims2, lyap, {
            "units": "1/t_bar", "long_name": "largest Lyapunov exponent (variational equation)"})
        data["lyapunov_tolerance"] = (("value",), tol, {
            "units": "1/t_bar", "long_name": "|exponent| below this counts as zero"})
    data["failed"] = (dims2, failed, {"long_name": "integration failed (blow-up)"})
    data["failure_reason"] = (dims2, reason, {"long_name": "why the point failed"})
    coords = {
        "direction": ("direction", np.array(directions, dtype=object),
                      {"long_name": "sweep direction: independent (same initial state), up / "
                                    "down (continuation from the neighbour's final state)"}),
        "value": ("value", np.asarray(axis["values"], dtype=float),
                  {"name": axis["name"], "units": axis["units"], "long_name": axis["long_name"]}),
        "omega": ("value", omegas, {"units": "1", "long_name": "nondimensional mesh frequency "
                                                              "w_bar = w/wn"}),
        "speed_rpm": ("value", np.asarray(axis["speeds"], dtype=float),
                      {"units": "rpm", "long_name": (
                          "speed of the train's input body" if axis["models"][0].is_train
                          else "driving-gear speed") + " (NaN: nondimensional case)"}),
        **({"mesh": ("mesh", np.array(mesh_names, dtype=object),
                     {"long_name": "mesh of the train"})} if nm > 1 else {}),
        "sample": ("sample", np.arange(S), {"long_name": f"Poincare sample: the last {S} of "
                                            f"{settings['periods']} kept periods, in time order"}),
    }
    return xr.Dataset(data, coords=coords, attrs=meta["attrs"])


REGIME_DOC = ("no-contact (teeth never touch: an unloaded mesh) | no-impact (teeth never "
              "separate) | single-sided (separate, no back-flank contact) | double-sided "
              "(back-flank impacts)")


def _impact_regimes(stats, col, failed, m: int) -> np.ndarray:
    """(direction, value) impact regime of mesh m at every point, ``failed`` where the point
    failed."""
    regime = np.vectorize(impact_regime, otypes=[object])(
        stats[:, :, m, col["contact_loss_fraction"]], stats[:, :, m, col["back_contact_fraction"]])
    regime[failed] = "failed"
    return regime


def _per_mesh_variables(mesh_names, P, stats, col, regimes, dims2, dims3) -> dict:
    """A train's variables of each mesh, named as a train's other outputs name them
    (``<name>_<mesh>``, as ``y_<mesh>`` in simulate's poincare.csv): its Poincare samples, the
    statistics of its y and its impact regime (``regimes``, one array per mesh)."""
    out = {}
    for m, mesh in enumerate(mesh_names):
        of = f" of mesh '{mesh}'"
        out[f"poincare_y_{mesh}"] = (dims3, P[..., 2 * m], {
            "units": "b", "mesh": mesh, "long_name": "y at the Poincare section t = k T" + of})
        out[f"poincare_y_dot_{mesh}"] = (dims3, P[..., 2 * m + 1], {
            "units": "b wn (d/dt_bar)", "mesh": mesh,
            "long_name": "dy/dt_bar at the Poincare section" + of})
        for name, long_name, units in STAT_VARS:
            out[f"{name}_{mesh}"] = (dims2, stats[:, :, m, col[name]], {
                "units": units, "mesh": mesh, "long_name": long_name + of})
        out[f"impact_regime_{mesh}"] = (dims2, regimes[m], {"mesh": mesh,
                                                        "long_name": REGIME_DOC + of})
    return out


def _iso_dynamic_factor(axis: dict):
    """ISO 6336-1 method B K_v [-] at each driving-gear speed of a speed (or w_bar) sweep of a
    ``[geometry]`` pair whose deviations are known (``accuracy_grade`` or ``pitch_deviation`` +
    ``profile_deviation``), as a Dataset variable; None for every other sweep (a swept key
    changes the case, a nondimensional case has no speed, a train no ``[geometry]``)."""
    model = axis["models"][0]
    speeds = np.asarray(axis["speeds"], dtype=float)
    if (axis["name"] not in ("omega", "speed_rpm") or model.is_train
            or "geometry" not in model.config
            or not np.all(np.isfinite(speeds) & (speeds > 0))):
        return None
    from ..model.geometry import iso_dynamic_factor_of_case
    kv = iso_dynamic_factor_of_case(model)
    if kv.missing:
        return None
    n_e1 = kv.resonance_speed_rpm
    return (("value",), np.asarray(kv.dynamic_factor(speeds), dtype=float), {
        "units": "1", "long_name": "dynamic factor K_v of ISO 6336-1:2006 method B at the "
                                   "driving-gear speed",
        "resonance_speed_n_E1_rpm": n_e1,
        "main_resonance_range_rpm": [kv.N_S * n_e1, 1.15 * n_e1],
        "deviations": kv.deviation_source})


# ---- writing ------------------------------------------------------------------------------
SCALAR_COLUMNS = ("classification", "period", "settled", "y_rms", "y_ptp", "y_max", "y_min", "y_mean",
                  "contact_loss_fraction", "back_contact_fraction", "impact_regime",
                  "zero_one_K", "lyapunov", "failed", "failure_reason", "n_attractors")


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(v) else repr(float(v))
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (np.integer,)):
        return str(int(v))
    return str(v)


def _fmt_column(a: np.ndarray) -> list[str]:
    """:func:`_fmt` of every element of a 1-D array, at the speed of a list comprehension."""
    if a.dtype.kind == "f":
        return [repr(x) if math.isfinite(x) else "" for x in a.tolist()]
    if a.dtype.kind == "b":
        return ["true" if x else "false" for x in a.tolist()]
    return [str(x) for x in a.tolist()]


def _flat(ds, var, template) -> list[str]:
    """The formatted values of ``var`` broadcast to ``template``'s dims, in its order."""
    import xarray as xr
    a = xr.broadcast(var, template)[0].transpose(*template.dims)
    return _fmt_column(np.asarray(a.values).ravel())


def csv_columns(ds) -> list[str]:
    """The per-point columns of ``sweep.csv`` after the swept value and the direction: the
    scalar results (a train: of its reference mesh, then ``<name>_<mesh>`` of every mesh), then
    the engineering quantities (``<name>_<mesh>`` for a train's meshes)."""
    cols = [c for c in SCALAR_COLUMNS if c in ds]
    for mesh in (ds["mesh"].values if "mesh" in ds.dims else ()):  # a train: every mesh's
        cols += [f"{name}_{mesh}" for name, _, _ in (*STAT_VARS, ("impact_regime", "", ""))
                 if f"{name}_{mesh}" in ds]
    for name in dict.fromkeys((*PHYSICAL_QUANTITIES, *NONDIMENSIONAL_QUANTITIES,
                               "dynamic_factor_iso6336")):
        if name in ds and name not in cols:
            if "mesh" in ds[name].dims:
                cols += [f"{name}_{m}" for m in ds["mesh"].values]
            else:
                cols.append(name)
    return cols


def write_csv(ds, folder: str | Path, prefix: str = "sweep") -> list[Path]:
    """``<prefix>.csv`` (a row per point and direction, and variant for a study) and
    ``poincare.csv`` (long format: [variant,] swept value, direction, sample, y, y_dot, and for
    a train y_<mesh>, y_dot_<mesh> of every mesh)."""
    folder = Path(folder)
    name = ds["value"].attrs.get("name", "value")
    has_variant = "variant" in ds.dims
    vname = ds["variant"].attrs.get("name", "variant") if has_variant else None
    cols = csv_columns(ds)
    # the omega / speed_rpm columns, unless they are the swept value itself
    extra = [c for c in ("omega", "speed_rpm") if c != name]
    head = ([vname] if has_variant else []) + [name, "direction", *extra] + cols
    # rows in the order variant, direction, value
    order = (["variant"] if has_variant else []) + ["direction", "value"]
    t1 = ds["classification"].transpose(*order)
    lead = (["variant"] if has_variant else []) + ["value", "direction"]
    columns = [_flat(ds, ds[c], t1) for c in (lead + extra)]
    for c in cols:
        if c in ds:
            columns.append(_flat(ds, ds[c], t1))
        else:  # <quantity>_<mesh>
            base, mesh = next((q, c[len(q) + 1:]) for q in ds.data_vars
                              if "mesh" in ds[q].dims and c.startswith(q + "_")
                              and c[len(q) + 1:] in list(ds["mesh"].values))
            columns.append(_flat(ds, ds[base].sel(mesh=mesh), t1))
    t2 = ds["poincare_y"].transpose(*order, "sample")
    pcols = [_flat(ds, ds[c], t2) for c in
             ((["variant"] if has_variant else []) + ["value", "direction", "sample"])]
    pcols += [_flat(ds, ds["poincare_y"], t2), _flat(ds, ds["poincare_y_dot"], t2)]
    # a train: y and y' of every mesh (y, y_dot are the reference mesh's)
    pmesh = [(m, f"poincare_y_{m}", f"poincare_y_dot_{m}") for m in train_meshes(ds)]
    for _, vy, vyd in pmesh:
        pcols += [_flat(ds, ds[vy], t2), _flat(ds, ds[vyd], t2)]
    p1, p2 = folder / f"{prefix}.csv", folder / "poincare.csv"
    with open(p1, "w", newline="") as f1:
        w1 = csv.writer(f1)
        w1.writerow(head)
        w1.writerows(zip(*columns))
    with open(p2, "w", newline="") as f2:
        w2 = csv.writer(f2)
        w2.writerow(([vname] if has_variant else []) + [name, "direction", "sample", "y",
                                                        "y_dot"]
                    + [c for m, _, _ in pmesh for c in (f"y_{m}", f"y_dot_{m}")])
        w2.writerows(zip(*pcols))
    return [p1, p2]


def quantities_of(model, lyapunov: bool = False) -> list[str]:
    """The per-point variables a sweep of ``model`` has that ``frequency_response.png`` can
    show against the swept value (``quantity`` of :func:`save`)."""
    names = [n for n, _, _ in STAT_VARS] + ["zero_one_K"] + (["lyapunov"] if lyapunov else [])
    meshes = model.system.mesh_names
    per_mesh = [f"{n}_{m}" for m in meshes for n, _, _ in STAT_VARS] if len(meshes) > 1 else []
    return names + per_mesh + list(quantity_names(model.system))


def check_quantity(model, quantity: str | None, lyapunov: bool = False) -> None:
    """A ConfigError naming ``quantity`` and those available, unless a sweep of ``model`` has
    it (call before the sweep: the error comes before any long work)."""
    avail = quantities_of(model, lyapunov)
    if quantity is None or quantity in avail:
        return
    import difflib
    near = difflib.get_close_matches(quantity, avail, n=1)
    raise ConfigError(f"unknown quantity {quantity!r}" + (f" (did you mean {near[0]!r}?)"
                                                           if near else "")
                      + f"; a sweep of '{model.name}' has: {', '.join(avail)}")


def save(ds, out_dir: str | Path, fmt: str = "netcdf", plots: bool = True,
         prefix: str | None = None, quantity: str | None = None) -> list[Path]:
    """Write a sweep (or study) Dataset into ``out_dir``, all or nothing.

    ``sweep.nc`` (``study.nc`` for a study), or with ``fmt="csv"`` ``sweep.csv`` +
    ``poincare.csv``; and with ``plots`` ``bifurcation.png`` and ``frequency_response.png``
    (of ``quantity``, default the rms and peak-to-peak of y), and ``dynamic_factor.png`` (the
    computed K_v beside ISO 6336-1's) for a speed sweep of a ``[geometry]`` case. Returns the
    paths written.
    """
    from ..io import staged_outputs
    from ..plots import sweep as P
    if fmt not in ("netcdf", "csv"):
        raise ConfigError(f"--format must be 'netcdf' or 'csv', got {fmt!r}")
    if quantity is not None and quantity not in ds:
        raise ConfigError(f"unknown quantity {quantity!r}; this sweep has: "
                          + ", ".join(v for v in ds.data_vars
                                      if ds[v].dims[:2] == ("direction", "value")))
    prefix = prefix or ("study" if "variant" in ds.dims else "sweep")
    names = []
    with staged_outputs(out_dir) as stage:
        if fmt == "netcdf":
            ds.to_netcdf(stage / f"{prefix}.nc", engine="h5netcdf")
            names.append(f"{prefix}.nc")
        else:
            names += [p.name for p in write_csv(ds, stage, prefix)]
            if "attractor" in ds.dims:  # a multi-start sweep
                names.append(write_attractors_csv(ds, stage).name)
        if plots:
            for fname, fn in (("bifurcation.png", P.plot_bifurcation),
                              ("frequency_response.png",
                               lambda d: P.plot_frequency_response(d, quantity=quantity))):
                fig = fn(ds)
                fig.savefig(stage / fname, dpi=120)
                names.append(fname)
            if "dynamic_factor_iso6336" in ds and "variant" not in ds.dims:
                P.plot_dynamic_factor_of_sweep(ds).savefig(stage / "dynamic_factor.png",
                                                            dpi=120)
                names.append("dynamic_factor.png")
    return [Path(out_dir) / n for n in names]


def config_of(ds) -> dict:
    """The config the sweep was made with (from ``attrs["config_json"]``)."""
    return json.loads(ds.attrs["config_json"])


def write_attractors_csv(ds, folder) -> Path:
    """``attractors.csv``: a row per point and attractor (swept value, attractor, track,
    classification, period, share, y_max, y_min, y_rms, impact regime)."""
    path = Path(folder) / "attractors.csv"
    name = ds["value"].attrs.get("name", "value")
    cols = ("attractor_track", "attractor_classification", "attractor_period",
            "attractor_share", "attractor_y_max", "attractor_y_min", "attractor_y_rms",
            "attractor_impact_regime")
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([name, "attractor", "track", "classification", "period", "share", "y_max",
                    "y_min", "y_rms", "impact_regime"])
        for di in range(ds.sizes["direction"]):
            for i, v in enumerate(ds["value"].values):
                for a in range(int(ds["n_attractors"].values[di, i])):
                    row = [ds[c].values[di, i, a] for c in cols]
                    w.writerow([repr(float(v)), a] + [
                        repr(float(x)) if isinstance(x, (float, np.floating)) else str(x)
                        for x in row])
    return path
