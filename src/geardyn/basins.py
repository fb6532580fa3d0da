"""Basins of attraction at one operating point: :func:`basins` and its result :class:`Basins`
(analysis layer).

A grid of initial states -- two state components varied over a rectangle of the *basin plane*,
every other component at the static equilibrium -- is integrated in parallel lanes (the sweep
engine's chunks: RK4 lanes of one compiled call, local threads or a dask.distributed cluster;
each start keeps only its last ``samples`` Poincare samples, so memory does not grow with the
periods). :func:`geardyn.analysis.attractors.identify` then tells which attractor each start
reaches, and each attractor's representative start is integrated once more with its Lyapunov
exponent and more Poincare samples to classify it (period-n, quasi-periodic, chaotic) and to
give its Poincare points in every state. See ``docs/basins.md``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from . import settings
from .analysis import attractors as AT
from .analysis.classify import (
    DETECT_WINDOW,
    MAX_PERIOD,
    classify,
    impact_regime,
    is_settled,
    zero_one_K,
)
from .analysis.periodicity import detect_period
from .errors import ConfigError
from .model.operating_point import resolve
from .numerics import integrators
from .numerics.memory import check_memory
from .sweep import engine as E
from .sweep.api import method_settings
from .sweep.runner import Progress, run_dask, run_local

D = settings.BASINS
DEFAULT_PERIODS = D["periods"]
DEFAULT_TRANSIENT = D["transient"]
DEFAULT_SAMPLES = D["samples"]
DEFAULT_GRID = D["grid"]
#: starts per chunk (one compiled call: 16 blocks of 16 lanes); fixed, so that the chunks and
#: with them every number are the same whatever runs them
CHUNK_STARTS = 256
BASIN_METHODS = ("rk4", "adaptive")


# ---- arguments -------------------------------------------------------------------------------
def _whole(label, v, lo):
    if isinstance(v, bool) or not isinstance(v, Integral) or v < lo:
        raise ConfigError(f"{label} must be a whole number >= {lo}, got {v!r}")
    return int(v)


def plane_indices(system, plane, case: str = "") -> tuple[int, int]:
    """State indices of the two names in ``plane`` (a pair of ``system.state_names``, or one
    string ``"a,b"``)."""
    names = list(system.state_names)
    if plane is None:  # the first mesh's deflection and its velocity
        i = system.mesh_state_index(0)
        return i, i + 1
    if isinstance(plane, str):
        plane = [p.strip() for p in plane.split(",")]
    try:
        a, b = plane
    except (TypeError, ValueError):
        raise ConfigError(f"plane must name two states, got {plane!r} (the states"
                          f"{' of ' + repr(case) if case else ''}: {', '.join(names)})") from None
    for p in (a, b):
        if p not in names:
            raise ConfigError(f"unknown state {p!r} in plane ({a}, {b}); the states"
                              f"{' of ' + repr(case) if case else ''} are: {', '.join(names)}")
    if a == b:
        raise ConfigError(f"plane names the state {a!r} twice; give two different states")
    return names.index(a), names.index(b)


def default_range(system, omega: float, ia: int, ib: int) -> tuple[float, float, float, float]:
    """The static equilibrium +- ``position_half_width`` [b] along a position and
    +- ``velocity_half_width`` x w_bar [b wn] along a velocity (settings.BASINS)."""
    q0 = np.asarray(system.static_equilibrium(), dtype=float)
    out = []
    for i in (ia, ib):
        h = D["velocity_half_width"] * omega if i % 2 else D["position_half_width"]
        out += [float(q0[i] - h), float(q0[i] + h)]
    return tuple(out)


def check_range(rng, names) -> tuple[float, float, float, float]:
    try:
        vals = [v for v in rng]
    except TypeError:
        vals = None
    if vals is None or len(vals) != 4:
        raise ConfigError(f"range must be (Y0, Y1, V0, V1), got {rng!r}")
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v):
            raise ConfigError(f"range values must be finite numbers, got {rng!r}")
    y0, y1, v0, v1 = (float(v) for v in vals)
    for (lo, hi), name in (((y0, y1), names[0]), ((v0, v1), names[1])):
        if not lo < hi:
            raise ConfigError(f"range of {name}: {lo:g} .. {hi:g} is empty (give START < STOP)")
    return y0, y1, v0, v1


def check_grid(grid) -> tuple[int, int]:
    g = (grid, grid) if isinstance(grid, Integral) and not isinstance(grid, bool) else grid
    try:
        n, m = g
    except (TypeError, ValueError):
        raise ConfigError(f"grid must be N or (N, M) starts per axis, got {grid!r}") from None
    for v in (n, m):
        if isinstance(v, bool) or not isinstance(v, Integral) or v < 2:
            raise ConfigError(f"grid must have at least 2 starts along each axis, got {grid!r}")
    return int(n), int(m)


def lane_settings(method, periods, transient, samples, steps_per_period, rtol, atol) -> dict:
    """The integration settings of many starts, checked (shared with the multi-start sweeps)."""
    if method not in BASIN_METHODS:
        raise ConfigError(f"unknown method {method!r} (methods for many starts: "
                          f"{', '.join(BASIN_METHODS)})")
    periods = _whole("periods", periods, 1)
    transient = _whole("transient", transient, 0)
    samples = _whole("samples", min(DEFAULT_SAMPLES, periods) if samples is None else samples, 2)
    if samples > periods:
        raise ConfigError(f"samples ({samples}) must be <= periods ({periods})")
    N, rtol, atol = method_settings(method, steps_per_period, rtol, atol)
    return {"method": method, "periods": periods, "transient": transient, "samples": samples,
            "steps_per_period": N, "rtol": rtol, "atol": atol}


def memory_estimate(n_starts: int, system, samples: int) -> int:
    """Bytes the starts' results take, about: per start its Poincare samples of every mesh's
    (y, y') (16 bytes x meshes x samples), its statistics, final state and label (~0.4 kB per
    mesh), twice (chunks and the assembled arrays), and 50 MB."""
    nm = len(system.meshes)
    return int(2 * n_starts * (16 * nm * samples + 400 * nm + 8 * system.n_state) + 50 * 2 ** 20)


# ---- running many starts -----------------------------------------------------------------
def plan_starts(system, omega, initial, st, key: str = "basin", chunk: int = CHUNK_STARTS):
    """Chunks of ``chunk`` starts (one :class:`~geardyn.sweep.engine.ChunkSpec` each, every
    lane the same system from its own initial state)."""
    groups = []
    n = len(initial)
    for c, a in enumerate(range(0, n, chunk)):
        idx = tuple(range(a, min(n, a + chunk)))
        groups.append([E.ChunkSpec(
            key=f"{key}-{c:05d}", direction="independent", indices=idx,
            systems=(system,) * len(idx), omegas=(float(omega),) * len(idx), chained=False,
            initial=None, initials=tuple(tuple(float(v) for v in initial[i]) for i in idx),
            method=st["method"], periods=st["periods"], transient=st["transient"],
            samples=st["samples"], steps_per_period=st["steps_per_period"], rtol=st["rtol"],
            atol=st["atol"], lyapunov=False)])
    return groups


def run_chunks(groups, n_lanes: int, workers=None, scheduler=None, progress=None, *,
               meta=None, out_dir=None, resume=False) -> dict:
    """Run the chunks (locally in threads / processes, or on a dask.distributed scheduler, by
    the sweep's executors) and gather their lanes in index order: ``poincare`` (L, S, 2 nmesh),
    ``stats`` (L, nmesh, nstat), ``final`` (L, n_state), ``failed``, ``reason``. With
    ``out_dir`` (and ``meta``: the plan's ``hash`` and ``summary``) each finished chunk is kept
    in ``out_dir/chunks`` as the sweeps keep theirs, and with ``resume`` the chunks already
    there are loaded instead of run (:func:`geardyn.sweep.api.run_plan`)."""
    from .sweep.api import run_plan
    results: dict = {}
    if out_dir is not None:
        results = run_plan(groups, meta, groups[0][0].method, n_lanes, progress=progress,
                           out_dir=out_dir, resume=resume, scheduler=scheduler,
                           workers=workers)
    elif scheduler is not None:
        run_dask(groups, results, None, Progress(progress, n_lanes), scheduler)
    else:
        run_local(groups, results, None, Progress(progress, n_lanes), workers,
                   groups[0][0].method)
    first = next(iter(results.values()))
    out = {k: np.empty((n_lanes,) + first[k].shape[1:], dtype=first[k].dtype)
           for k in ("poincare", "stats", "final", "failed", "reason")}
    for res in results.values():
        idx = np.asarray(res["indices"], dtype=np.int64)
        for k in out:
            out[k][idx] = res[k]
    return out


def plan_meta(model, omega, plane, rng, grid, st, groups) -> dict:
    """The ``hash`` (of everything that changes a number: the case, the operating point, the
    plane, range and grid, the integration settings, the chunks, the version) and ``summary``
    of a basins run, which tag its finished chunks for ``resume``."""
    import hashlib

    from ._version import __version__
    from .model.config import model_to_config
    desc = {"analysis": "basins",
            "config": json.dumps(model_to_config(model), sort_keys=True, default=str),
            "omega": float(omega), "plane": list(plane), "range": [float(v) for v in rng],
            "grid": list(grid), "settings": {k: (None if isinstance(v, float) and math.isnan(v)
                                                 else v) for k, v in st.items()},
            "chunks": [[c.key for c in g] for g in groups], "version": __version__}
    h = hashlib.sha256(json.dumps(desc, sort_keys=True).encode()).hexdigest()
    summary = (f"{model.name}: basins at w_bar = {omega:g} in ({plane[0]}, {plane[1]}), "
               f"{grid[0]} x {grid[1]} starts, {st['method']}, {st['periods']} periods")
    return {"hash": h, "summary": summary}


def grid_starts(system, ia, ib, rng, n, m):
    """(m * n, n_state) initial states: row-major over (second plane axis, first)."""
    y0, y1, v0, v1 = rng
    ys = np.linspace(y0, y1, n)
    vs = np.linspace(v0, v1, m)
    Q = np.tile(np.asarray(system.static_equilibrium(), dtype=float), (m * n, 1))
    Q[:, ia] = np.tile(ys, m)
    Q[:, ib] = np.repeat(vs, n)
    return ys, vs, Q


# ---- classification of each attractor --------------------------------------------------------
def _classification_run(model, omega, q, st):
    """The representative continued from its final state (already on the attractor) for
    max(periods, classify_periods) periods T, with its Lyapunov exponent."""
    integ = integrators.get(st["method"])
    if integrators.runs_lanes(st["method"]):
        opts = integ.options(steps_per_period=st["steps_per_period"])
    else:
        opts = integ.options(rtol=st["rtol"], atol=st["atol"])
    periods = max(st["periods"], D["classify_periods"])
    ns = min(periods, max(D["classify_samples"], st["samples"]))
    return integ.run(model.system, float(omega), periods=periods, transient=0, options=opts,
                     initial=q, store=False, lyapunov=True, n_poincare=ns)


def _settled_period(system, r, cols):
    """(period or None, settled or None, Pm): the classification helpers' period of a run's
    Poincare samples in the mesh columns ``cols``, as the sweeps find it."""
    Pm = r.poincare[:, cols]
    ms = r.mesh_stats
    y_ptp = [s["y_ptp"] for s in ms]
    yd_ptp = [s["y_dot_max"] - s["y_dot_min"] for s in ms]
    scale = float(max(max(y_ptp), max(yd_ptp)))
    per = detect_period(Pm[-DETECT_WINDOW:], scale=scale, max_period=MAX_PERIOD)
    ok = None
    if per is not None:
        ok = all(is_settled(Pm[:, 2 * m], Pm[:, 2 * m + 1], per, y_ptp[m], yd_ptp[m])
                 for m in range(len(ms)))
        if not ok:
            per = None
    return per, ok, Pm


def confirm_clouds(ident, runs, system, cols):
    """A cloud whose representative, continued (``runs``: its classification run by
    representative start), settles onto a periodic attractor already found (same period, its
    points within the capture tolerance) was a long transient: its starts go to that
    attractor."""
    changed = True
    while changed:
        changed = False
        for a in ident.attractors:
            r = runs.get(a.representative)
            if a.kind != "cloud" or r is None or not r.ok:
                continue
            per, ok, Pm = _settled_period(system, r, cols)
            if per is None:
                continue
            X = Pm[-per:]
            for b in ident.attractors:
                if b.kind == "periodic" and b.period == per and \
                        AT.hausdorff(X, b.points) <= AT.CAPTURE_RTOL * b.scale:
                    ident = ident.merged(a.id, b.id)
                    changed = True
                    break
            if changed:
                break
    return ident


def describe(model, omega, st, att, q, r, stats_row, cols) -> dict:
    """Classification, statistics and Poincare points of one attractor: ``q`` its
    representative's initial state, ``r`` its classification run (:func:`_classification_run`)
    and ``stats_row`` its statistics per mesh (from the grid run)."""
    system = model.system
    names = list(system.state_names)
    col = {n: i for i, n in enumerate(E.STAT_NAMES)}
    lam = math.nan
    K = math.nan
    poinc = np.zeros((0, system.n_state))
    if r.ok:
        lam = float(r.lyapunov) if r.lyapunov is not None else math.nan
        per, ok, Pm = _settled_period(system, r, cols)
        K = zero_one_K(Pm[:, 0])
        kept = r.periods * system.period(float(omega))
        klass = classify(per, lam, K, kept_time=kept, samples=Pm.shape[0], settled=ok)
        poinc = r.poincare
    else:
        klass = "non-periodic"
    if att.kind == "periodic":
        # identified by its settled period: the classification is that period, and its
        # Poincare points are the n distinct states of the orbit
        klass = f"period-{att.period}"
    if klass.startswith("period-"):
        n = int(klass.split("-")[1])
        if poinc.shape[0] >= n:
            poinc = poinc[-n:]
    s0 = stats_row[0]
    d = {"id": att.id, "classification": klass, "kind": att.kind,
         "period": int(klass.split("-")[1]) if klass.startswith("period-") else None,
         "fraction": att.fraction, "starts": att.members,
         "y_max": float(s0[col["y_max"]]), "y_min": float(s0[col["y_min"]]),
         "y_rms": float(s0[col["y_rms"]]), "y_ptp": float(s0[col["y_ptp"]]),
         "impact_regime": impact_regime(float(s0[col["contact_loss_fraction"]]),
                                        float(s0[col["back_contact_fraction"]])),
         "contact_loss_fraction": float(s0[col["contact_loss_fraction"]]),
         "back_contact_fraction": float(s0[col["back_contact_fraction"]]),
         "lyapunov": lam, "zero_one_K": K,
         "initial_state": dict(zip(names, (float(v) for v in q))),
         "poincare": {n: poinc[:, i].tolist() for i, n in enumerate(names)}}
    if len(system.meshes) > 1:
        d["meshes"] = [{"mesh": name,
                        **{k: float(stats_row[m][col[k]]) for k in ("y_max", "y_min", "y_rms")},
                        "impact_regime": impact_regime(
                            float(stats_row[m][col["contact_loss_fraction"]]),
                            float(stats_row[m][col["back_contact_fraction"]]))}
                       for m, name in enumerate(system.mesh_names)]
    return d


def diverged_entry(labels, Q, names) -> dict | None:
    bad = np.flatnonzero(labels == AT.DIVERGED)
    if not bad.size:
        return None
    return {"id": AT.DIVERGED, "classification": "diverged", "kind": "diverged",
            "period": None, "fraction": bad.size / labels.size, "starts": int(bad.size),
            "y_max": math.nan, "y_min": math.nan, "y_rms": math.nan, "y_ptp": math.nan,
            "impact_regime": "failed", "contact_loss_fraction": math.nan,
            "back_contact_fraction": math.nan, "lyapunov": math.nan, "zero_one_K": math.nan,
            "initial_state": dict(zip(names, (float(v) for v in Q[bad[0]]))),
            "poincare": {n: [] for n in names}}


# ---- the result ---------------------------------------------------------------------------
@dataclass
class Basins:
    """The basins of attraction at one operating point.

    Attributes
    ----------
    model : Model
    omega : float
        w_bar [-].
    speed_rpm : float or None
        Input speed [rpm] (physical cases).
    plane : (str, str)
        The two varied states (the first along ``x``, the second along ``v``).
    x, v : arrays
        Their grid values (N and M).
    labels : (M, N) int array
        The attractor each start reaches (its ``id``), -1: diverged.
    start_period : (M, N) int array
        The settled period of each start's Poincare sequence (-1: none).
    y_rms, y_ptp : (M, N) arrays
        Each start's rms and peak-to-peak of y (the first mesh) over its kept periods [b].
    last_section : (M, N, 2) array
        Each start's (y, y') of the first mesh at its last Poincare section (which phase of
        its attractor it ended on).
    attractors : list of dict
        Each attractor (``id``, ``classification``, ``period``, ``fraction``, ``y_max``, ...;
        see ``docs/basins.md``), the largest basin first, then the diverged starts (``id``
        -1) if any.
    settings : dict
        Integration settings.
    wall_time_s : float
    extra : dict
        Timings [s] of the integration, the identification and the classification runs, and
        the RK4 steps of the grid.
    """

    model: object
    omega: float
    speed_rpm: float | None
    plane: tuple
    x: np.ndarray
    v: np.ndarray
    labels: np.ndarray
    start_period: np.ndarray
    attractors: list
    settings: dict
    y_rms: np.ndarray | None = None
    y_ptp: np.ndarray | None = None
    last_section: np.ndarray | None = None
    wall_time_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def found(self) -> list:
        """The attractors without the diverged class."""
        return [a for a in self.attractors if a["id"] >= 0]

    @property
    def shares(self) -> dict:
        """Basin share of each id (-1: diverged); they sum to 1."""
        return {a["id"]: a["fraction"] for a in self.attractors}

    def summary_lines(self) -> list[str]:
        where = f"w_bar = {self.omega:.6g}" + (
            f" ({self.speed_rpm:.6g} rpm)" if self.speed_rpm is not None else "")
        M, N = self.labels.shape
        out = [f"{self.model.name} at {where}: {len(self.found)} attractor(s) over {N} x {M} "
               f"starts in ({self.plane[0]}, {self.plane[1]})"]
        def amplitude(d):
            return f"y {d['y_min']:.4g} .. {d['y_max']:.4g} b, {d['impact_regime']}"

        for a in self.attractors:
            ident = "diverged" if a["id"] < 0 else f"{a['id']}: {a['classification']}"
            if a["id"] < 0:
                amp = ""
            elif "meshes" in a:      # a train: each mesh's amplitude, named
                amp = ", " + "; ".join(f"mesh {mm['mesh']}: {amplitude(mm)}"
                                       for mm in a["meshes"])
            else:
                amp = ", " + amplitude(a)
            out.append(f"  {ident}: {a['fraction']:.1%} of the starts{amp}")
        return out

    def to_xarray(self):
        """The grid (``attractor`` label per start, its period, y_rms and y_ptp) and the
        attractors (dimension ``attractor_id``, with their Poincare points, NaN-padded)."""
        import xarray as xr
        from ._version import __version__
        from .model.config import model_to_config
        pa, pb = self.plane
        da, db = f"start_{pa}", f"start_{pb}"
        names = list(self.model.system.state_names)
        found = self.found
        A = len(found)
        K = max([len(a["poincare"][names[0]]) for a in found] + [1])
        Pt = np.full((A, K, len(names)), np.nan)
        for i, a in enumerate(found):
            for j, n in enumerate(names):
                vals = a["poincare"][n]
                Pt[i, :len(vals), j] = vals
        rep = np.array([[a["initial_state"][n] for n in names] for a in found]).reshape(A, -1)

        def col(key, dtype=float):
            return np.array([np.nan if a[key] is None and dtype is float else
                             (-1 if a[key] is None else a[key]) for a in found], dtype=dtype)
        data = {
            "attractor": ((db, da), self.labels, {
                "long_name": "attractor each start reaches (its attractor_id); -1: diverged"}),
            "start_period": ((db, da), self.start_period, {
                "units": "periods T", "long_name": "settled period of the start's Poincare "
                                                   "sequence (-1: none)"}),
        }
        if self.y_rms is not None:
            data["start_y_rms"] = ((db, da), self.y_rms, {
                "units": "b", "long_name": "rms of y over the kept periods (first mesh)"})
            data["start_y_ptp"] = ((db, da), self.y_ptp, {
                "units": "b", "long_name": "peak-to-peak of y over the kept periods (first "
                                           "mesh)"})
        if self.last_section is not None:
            data["start_last_y"] = ((db, da), self.last_section[..., 0], {
                "units": "b", "long_name": "y at the start's last Poincare section"})
            data["start_last_y_dot"] = ((db, da), self.last_section[..., 1], {
                "units": "b wn", "long_name": "y' at the start's last Poincare section"})
        dims_a = ("attractor_id",)
        data.update({
            "classification": (dims_a, np.array([a["classification"] for a in found],
                                                dtype=object), {"long_name": "response type"}),
            "period": (dims_a, col("period", np.int64), {"units": "periods T",
                                                         "long_name": "-1: not periodic"}),
            "fraction": (dims_a, col("fraction"), {"units": "1",
                                                   "long_name": "basin share of the grid"}),
            "y_max": (dims_a, col("y_max"), {"units": "b", "long_name": "largest y"}),
            "y_min": (dims_a, col("y_min"), {"units": "b", "long_name": "smallest y"}),
            "y_rms": (dims_a, col("y_rms"), {"units": "b", "long_name": "rms of y"}),
            "impact_regime": (dims_a, np.array([a["impact_regime"] for a in found],
                                               dtype=object), {}),
            "lyapunov": (dims_a, col("lyapunov"), {"units": "1/t_bar", "long_name":
                                                   "largest Lyapunov exponent"}),
            "representative": (dims_a + ("state",), rep, {
                "units": "b (velocities b wn)", "long_name": "initial state of a start that "
                                                            "reaches it"}),
            "poincare": (dims_a + ("sample", "state"), Pt, {
                "units": "b (velocities b wn)", "long_name": "its Poincare points (NaN-padded)"}),
        })
        div = next((a["fraction"] for a in self.attractors if a["id"] < 0), 0.0)
        units = "b wn" if "_dot" in pa else "b"
        unitsb = "b wn" if "_dot" in pb else "b"
        coords = {da: (da, self.x, {"units": units, "long_name": f"initial {pa}"}),
                  db: (db, self.v, {"units": unitsb, "long_name": f"initial {pb}"}),
                  "attractor_id": ("attractor_id", np.arange(A)),
                  "state": ("state", np.array(names, dtype=object))}
        attrs = {"geardyn_version": __version__, "case": self.model.name,
                 "config_json": json.dumps(model_to_config(self.model), sort_keys=True,
                                           default=str),
                 "omega": self.omega,
                 "speed_rpm": math.nan if self.speed_rpm is None else self.speed_rpm,
                 "plane": f"{pa},{pb}", "diverged_fraction": div,
                 "other_states": "static equilibrium",
                 **{k: (v if not (isinstance(v, float) and math.isnan(v)) else "")
                    for k, v in self.settings.items()}}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def plot(self, fig=None):
        """The basins (one colour per attractor, the legend with its classification and share,
        the attractors' Poincare points on top). Returns the matplotlib Figure."""
        from .plots.basins import plot_basins
        return plot_basins(self, fig=fig)

    def save(self, out_dir, fmt: str = "netcdf", plots: bool = True) -> list[Path]:
        """Write ``basins.nc`` (or ``basins.csv``), ``attractors.json`` and ``basins.png`` into
        ``out_dir``, all or nothing. Returns the paths."""
        from .io import dumps, staged_outputs
        if fmt not in ("netcdf", "csv"):
            raise ConfigError(f"format must be 'netcdf' or 'csv', got {fmt!r}")
        names = []
        with staged_outputs(out_dir) as stage:
            if fmt == "netcdf":
                self.to_xarray().to_netcdf(stage / "basins.nc", engine="h5netcdf")
                names.append("basins.nc")
            else:
                self._write_csv(stage / "basins.csv")
                names.append("basins.csv")
            (stage / "attractors.json").write_text(dumps(self.attractors))
            names.append("attractors.json")
            if plots:
                fig = self.plot()
                fig.savefig(stage / "basins.png", dpi=120)
                names.append("basins.png")
        return [Path(out_dir) / n for n in names]

    def _write_csv(self, path):
        import csv
        klass = {a["id"]: a["classification"] for a in self.attractors}
        M, N = self.labels.shape
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow([self.plane[0], self.plane[1], "attractor", "classification",
                         "start_period"])
            for j in range(M):
                for i in range(N):
                    lab = int(self.labels[j, i])
                    w.writerow([repr(float(self.x[i])), repr(float(self.v[j])), lab,
                                klass.get(lab, ""), int(self.start_period[j, i])])


# ---- public API ---------------------------------------------------------------------------
def basins(model, *, omega=None, speed=None, plane=None, range=None,  # noqa: A002
           grid=DEFAULT_GRID, periods=DEFAULT_PERIODS, transient=DEFAULT_TRANSIENT,
           samples=None, method="rk4", steps_per_period=D["steps_per_period"], rtol=None,
           atol=None, workers=None, scheduler=None, progress=None, out_dir=None,
           resume=False) -> Basins:
    """Basins of attraction: which attractor each start of a grid of initial states reaches.

    Parameters
    ----------
    model : Model, path, preset name or dict
    omega, speed : float
        The operating point: w_bar, or the input speed [rpm] (default: the config's
        ``[simulation]``).
    plane : (str, str) or "a,b", optional
        The two varied states, any of ``model.system.state_names`` (default: the first mesh's
        deflection and velocity: ``y``, ``y_dot`` of a pair, e.g. ``y_stage1``,
        ``y_dot_stage1`` of a train). Every other state starts at the static equilibrium.
    range : (Y0, Y1, V0, V1), optional
        The rectangle of the plane [b; velocities b wn] (default: the static equilibrium +- 3 b
        along a position, +- 3 w_bar b wn along a velocity).
    grid : int or (N, M)
        Starts along the first and the second state (at least 2 each).
    periods, transient : int
        Periods T kept and discarded per start.
    samples : int
        Poincare samples kept per start (its last ones; default min(64, periods)).
    method : {"rk4", "adaptive"}
        RK4 lanes (``steps_per_period``) or Dormand-Prince with the gap crossings located
        (``rtol``, ``atol``).
    workers : int, optional
        Local threads (rk4) or processes (adaptive); default all cores.
    scheduler : str or distributed.Client, optional
        Run the chunks on a dask.distributed cluster (bit-identical to a local run).
    progress : callable(done, total), optional
        Called with the number of finished starts.
    out_dir : path, optional
        Keep each finished chunk of starts in ``out_dir/chunks`` as it finishes (as a sweep
        does; the folder locked meanwhile), so that a stopped run can be resumed.
    resume : bool
        Load the finished chunks of the same basins (same case, operating point, plane, range,
        grid and settings) from ``out_dir/chunks`` and compute only the rest: the same basins
        as an uninterrupted run.

    Returns
    -------
    Basins
    """
    import time
    t0 = time.perf_counter()
    model, op = resolve(model, omega, speed)
    system = model.system
    ia, ib = plane_indices(system, plane, model.name)
    names = list(system.state_names)
    pl = (names[ia], names[ib])
    n, m = check_grid(grid)
    rng = default_range(system, op.omega, ia, ib) if range is None else check_range(range, pl)
    st = lane_settings(method, periods, transient, samples, steps_per_period, rtol, atol)
    if workers is not None:
        _whole("workers", workers, 1)
    if progress is not None and not callable(progress):
        raise ConfigError("progress must be a callable(done, total) or None")
    if resume and out_dir is None:
        raise ConfigError("resume needs out_dir (the folder with the finished chunks)")
    total = n * m
    check_memory(memory_estimate(total, system, st["samples"]),
                 f"these basins ({n} x {m} starts, {st['samples']} Poincare samples each)",
                 "lower the grid or the samples")
    if progress is not None:
        progress(0, total)
    if integrators.runs_lanes(st["method"]):
        from .numerics.integrators.rk4 import check_steps
        check_steps(system, op.omega, st["steps_per_period"], op.speed_rpm)
    xs, vs, Q = grid_starts(system, ia, ib, rng, n, m)
    t1 = time.perf_counter()
    groups = plan_starts(system, op.omega, Q, st)
    meta = plan_meta(model, op.omega, pl, rng, (n, m), st, groups) if out_dir is not None \
        else None
    lanes = run_chunks(groups, total, workers, scheduler, progress, meta=meta, out_dir=out_dir,
                       resume=resume)
    t2 = time.perf_counter()
    ident = AT.identify(lanes["poincare"], E.column_ptp(lanes["stats"]), lanes["failed"])
    t3 = time.perf_counter()
    cols = E._columns(system)
    runs = {a.representative: _classification_run(model, op.omega,
                                                   lanes["final"][a.representative], st)
            for a in ident.attractors}
    ident = confirm_clouds(ident, runs, system, cols)
    atts = [describe(model, op.omega, st, a, Q[a.representative], runs[a.representative],
                     lanes["stats"][a.representative], cols) for a in ident.attractors]
    div = diverged_entry(ident.labels, Q, names)
    if div is not None:
        atts.append(div)
    c = {k: i for i, k in enumerate(E.STAT_NAMES)}
    settings_out = {k: v for k, v in st.items()}
    settings_out.update({"range": list(rng), "grid": [n, m]})
    return Basins(model=model, omega=op.omega, speed_rpm=op.speed_rpm, plane=pl, x=xs, v=vs,
                  labels=ident.labels.reshape(m, n),
                  start_period=ident.periods.reshape(m, n), attractors=atts,
                  settings=settings_out,
                  y_rms=lanes["stats"][:, 0, c["y_rms"]].reshape(m, n),
                  y_ptp=lanes["stats"][:, 0, c["y_ptp"]].reshape(m, n),
                  last_section=lanes["poincare"][:, -1, :2].reshape(m, n, 2),
                  wall_time_s=time.perf_counter() - t0,
                  extra={"integrate_s": t2 - t1, "identify_s": t3 - t2,
                         "classify_s": time.perf_counter() - t3,
                         "steps": total * (st["periods"] + st["transient"]) * (
                             st["steps_per_period"] * system.max_cycles
                             if integrators.runs_lanes(st["method"]) else 0)})
