"""``geardyn.sweep`` and ``geardyn.study``: validation, planning, execution, assembly."""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from numbers import Integral, Real

import numpy as np

from .. import settings
from ..model import operating_point as OP
from ..numerics import integrators
from ..numerics.integrators import initial_state
from ..numerics.integrators.adaptive import check_tolerances
from ..numerics.integrators.rk4 import check_steps_once
from ..model.config import load, model_to_config, model_with_param, parameter_table, simulation_defaults
from ..errors import ConfigError, GeardynError
from ..numerics.memory import check_memory
from ..model.params import Model
from . import engine as E
from .dataset import assemble
from .runner import Progress, run_dask, run_local
from .store import ChunkStore

DIRECTIONS = ("independent", "up", "down", "both")
#: the registry's methods that can run sweep points
SWEEP_METHODS = tuple(sorted(integrators.names("sweeps"), key=lambda m: m != "rk4"))
DEFAULT_PERIODS = settings.SWEEP["periods"]
DEFAULT_TRANSIENT = settings.SWEEP["transient"]
DEFAULT_SAMPLES = settings.SWEEP["samples"]
DEFAULT_RTOL = settings.SWEEP["rtol"]
DEFAULT_ATOL = settings.SWEEP["atol"]


# ---- argument checks (all before any work) -------------------------------------------------
def _positive(label, v):
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v) or v <= 0:
        raise ConfigError(f"{label} must be a finite number > 0, got {v!r}")
    return float(v)


def _int(label, v, lo):
    if isinstance(v, bool) or not isinstance(v, Integral) or v < lo:
        raise ConfigError(f"{label} must be a whole number >= {lo}, got {v!r}")
    return int(v)


def _axis(model, omega, speed, param, at_omega, at_speed):
    """The swept axis (see :func:`geardyn.model.operating_point.axis`)."""
    return OP.axis(model, omega=omega, speed=speed, param=param, at_omega=at_omega,
                   at_speed=at_speed)


def _check_steps(axis, steps_per_period: int) -> None:
    """Refuse too few RK4 steps per period, with one eigenvalue problem per distinct parameter
    set at its lowest w_bar (an omega or speed sweep is one set: one check for all its
    points)."""
    check_steps_once([m.system for m in axis["models"]], [float(w) for w in axis["omegas"]],
                     steps_per_period, axis["speeds"])


def _points_requested(omega, speed, param) -> int | None:
    """N of the range given (None when malformed: :func:`_axis` says why), before the axis
    and its per-point models are built, so that an impossible size is refused at once."""
    r = omega if omega is not None else speed if speed is not None else \
        (tuple(param)[1:] if isinstance(param, (tuple, list)) else None)
    try:
        n = r[2]
    except (TypeError, IndexError, KeyError):
        return None
    if isinstance(n, bool) or not isinstance(n, Real) or not math.isfinite(n) or n < 1:
        return None
    return int(n)


def method_settings(method, steps_per_period, rtol, atol) -> tuple[int, float, float]:
    """(steps per period, rtol, atol) of a many-point run (sweep, map, basins): the steps for
    the fixed-step lane method (tolerances refused, NaN), the tolerances (defaults of
    ``settings.SWEEP``) for a point-by-point one (steps 0)."""
    if integrators.runs_lanes(method):
        if rtol is not None or atol is not None:
            raise ConfigError("rtol/atol are tolerances of the adaptive method; the rk4 method "
                              "takes steps_per_period")
        return _int("steps_per_period", steps_per_period, 4), math.nan, math.nan
    rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    check_tolerances(rtol, atol)
    return 0, float(rtol), float(atol)


def default_periods(system, section_cycles: int = 1) -> tuple[int, int]:
    """The default (kept periods, transient) of a sweep, map or study point [periods T]: a
    pair's ``settings.SWEEP`` 800 and 200 mesh periods; a train whose T holds c > 1 cycles of
    its fastest excitation (a mesh or a torque order) as many of those cycles, max(100,
    ceil(800 / c)) and ceil(200 / c) periods T (``train_min_periods``: never fewer Poincare
    samples than the 0-1 test needs), as :func:`geardyn.simulate` scales its transient. The
    two-stage example (c = 67): 100 and 3 periods T instead of 800 and 200 (67,000 cycles).
    With a mesh section (``section_cycles`` of its periods per T) c is the fastest
    excitation's cycles per section period, c / section_cycles."""
    c = system.max_cycles / section_cycles
    if c <= 1:
        return int(DEFAULT_PERIODS), int(DEFAULT_TRANSIENT)
    periods = min(DEFAULT_PERIODS, max(settings.SWEEP["train_min_periods"],
                                       math.ceil(DEFAULT_PERIODS / c)))
    return int(periods), max(1, math.ceil(DEFAULT_TRANSIENT / c))


def period_word(system) -> str:
    """What a period is called in messages: "mesh periods" for a pair, "periods T" for a train
    (T the common period of its excitations)."""
    return "periods T" if system.max_cycles > 1 or system.ref_cycles > 1 else "mesh periods"


def chunk_settings(st: dict) -> dict:
    """The settings every chunk of a plan shares (the :class:`~.engine.ChunkSpec` fields)."""
    out = {k: st[k] for k in ("method", "periods", "transient", "samples", "steps_per_period",
                              "rtol", "atol", "lyapunov", "initial")}
    if st.get("section_cycles", 1) != 1:
        out["section_cycles"] = st["section_cycles"]
    return out


def _settings(model, direction, periods, transient, samples, method, steps_per_period,
              rtol, atol, lyapunov, workers, section=None):
    if direction not in DIRECTIONS:
        raise ConfigError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    if method not in SWEEP_METHODS:
        raise ConfigError(f"unknown sweep method '{method}' (sweep methods: "
                          f"{', '.join(SWEEP_METHODS)}; the scipy reference is for single points)")
    from ..simulate import section_of
    section, c_s = section_of(model.system, section)
    if section != "T" and not integrators.get(method).capabilities.sections:
        takers = [m for m in SWEEP_METHODS if integrators.get(m).capabilities.sections]
        raise ConfigError(f"section = {section!r} (once per mesh cycle) needs method "
                          f"{' or '.join(repr(m) for m in takers)}: {method} restarts its "
                          "excitation tables every period T")
    P0, T0 = default_periods(model.system, c_s)
    periods = _int("periods", P0 if periods is None else periods, 1)
    transient = _int("transient", T0 if transient is None else transient, 0)
    samples = _int("samples", min(DEFAULT_SAMPLES, periods) if samples is None else samples, 1)
    if samples > periods:
        raise ConfigError(f"samples ({samples}) must be <= periods ({periods})")
    if not isinstance(lyapunov, bool):
        raise ConfigError(f"lyapunov must be True or False, got {lyapunov!r}")
    if workers is not None:
        _int("workers", workers, 1)
    N, rtol, atol = method_settings(method, steps_per_period, rtol, atol)
    sim = simulation_defaults(model)
    initial = None
    if "initial" in sim:
        initial = tuple(float(v) for v in initial_state(model.system, sim["initial"]))
    out = {"direction": direction, "periods": periods, "transient": transient,
           "samples": samples, "method": method, "steps_per_period": N, "rtol": float(rtol),
           "ref_cycles": model.system.ref_cycles,
           "atol": float(atol), "lyapunov": lyapunov, "initial": initial}
    if section != "T":  # only then (a sweep once per T hashes as before)
        out.update(section=section, section_cycles=c_s)
    return out


def _check_transient(axis, st) -> None:
    """Warn (once) where the transient is shorter than SETTLE_DECAY_TIMES slowest decay times
    at the points that start from rest: every point of an independent sweep, the first point
    of an up or down chain (the others start from their neighbour's final state)."""
    from ..analysis.classify import SETTLE_DECAY_TIMES, transient_needed
    from ..numerics.linear import decay_time
    n = len(axis["values"])
    idx = range(n) if st["direction"] == "independent" else sorted(
        {0 if d == "up" else n - 1 for d in _directions(st["direction"])})
    taus: dict = {}
    short = []
    for i in idx:
        m, w = axis["models"][i], float(axis["omegas"][i])
        if id(m) not in taus:
            taus[id(m)] = decay_time(m.system)
        tau, mode = taus[id(m)]
        need = transient_needed(tau, w * st.get("section_cycles", 1) / m.system.ref_cycles)
        if need is not None and st["transient"] < need:
            short.append((need, i, tau, mode))
    if not short:
        return
    need, i, tau, mode = max(short)
    name = axis["name"]
    word = (f"cycles of mesh '{st['section'][5:]}'" if "section" in st
            else period_word(axis["models"][i].system))
    warnings.warn(
        f"the transient of {st['transient']} {word} is shorter than "
        f"{SETTLE_DECAY_TIMES:g} decay times of the slowest mode in y at {len(short)} of the "
        f"{len(idx)} point(s) started from rest (the longest need: {name} = "
        f"{axis['values'][i]:g}, tau = {tau:.4g} t_bar ({mode}), transient >= {need} {word}"
        "): responses there may not have settled (an apparent period that still "
        "drifts is classified non-periodic, settled = 0)", stacklevel=3)


def memory_estimate(n_points: int, st: dict, workers=None, scheduler=None) -> int:
    """Bytes a sweep of ``n_points`` values with the settings ``st`` takes, about.

    Per point and direction: the Poincare samples (y, y') in the chunk results, the Dataset,
    its file and the figures (72 bytes x samples), and the statistics, states and labels
    (1.5 kB); measured 8.4 kB per point with 100 samples (20,000 points). Locally also the
    chunks being computed: RK4 lanes hold ``samples`` states each and, with ``lyapunov``, a
    trace of ``periods`` values; an adaptive point holds ``periods`` Poincare states (and the
    trace) in each worker process.
    """
    D = len(_directions(st["direction"]))
    S, P = st["samples"], st["periods"]
    need = D * n_points * (72 * S + 1500) + 50 * 2 ** 20
    if scheduler is None:
        trace = 8 * P if st["lyapunov"] else 0
        if integrators.runs_lanes(st["method"]):
            lanes = D if st["direction"] != "independent" else min(n_points, E.CHUNK_LANES)
            need += lanes * (80 * S + trace)
        else:
            procs = min(n_points * D, workers or os.cpu_count() or 1)
            need += procs * (80 * P + trace)
    return int(need)


def _check_memory(n_points, st, workers, scheduler, what, copies=1):
    """Refuse a sweep (``copies``: its data held that many times) that would not fit."""
    check_memory(memory_estimate(copies * n_points, st, workers, scheduler),
                 f"{what} ({n_points} points x {len(_directions(st['direction']))} "
                 f"direction(s), {st['samples']} Poincare samples each"
                 + (f", Lyapunov traces of {st['periods']} periods" if st["lyapunov"] else "")
                 + ")", "lower the number of points, samples (--samples)"
                 + (" or periods (--periods) with lyapunov" if st["lyapunov"]
                    or not integrators.runs_lanes(st["method"]) else ""))


# ---- plan -------------------------------------------------------------------------------------
def _directions(direction):
    return ["up", "down"] if direction == "both" else [direction]


def _plan(axis, st) -> list[list[E.ChunkSpec]]:
    """Chunks, as groups that are computed together locally (lanes of one compiled call)."""
    n = len(axis["values"])
    systems = [m.system for m in axis["models"]]
    oms = [float(w) for w in axis["omegas"]]
    common = chunk_settings(st)
    groups = []
    if st["direction"] == "independent":
        size = E.CHUNK_LANES if integrators.runs_lanes(st["method"]) else E.ADAPTIVE_CHUNK_POINTS
        for c, a in enumerate(range(0, n, size)):
            idx = tuple(range(a, min(n, a + size)))
            groups.append([E.ChunkSpec(key=f"independent-{c:04d}", direction="independent",
                                       indices=idx, systems=tuple(systems[i] for i in idx),
                                       omegas=tuple(oms[i] for i in idx), chained=False,
                                       **common)])
        return groups
    orders = {"up": list(range(n)), "down": list(range(n - 1, -1, -1))}
    for c, a in enumerate(range(0, n, E.CHAIN_POINTS)):
        g = []
        for d in _directions(st["direction"]):
            idx = tuple(orders[d][a:a + E.CHAIN_POINTS])
            g.append(E.ChunkSpec(key=f"{d}-{c:04d}", direction=d, indices=idx,
                                 systems=tuple(systems[i] for i in idx),
                                 omegas=tuple(oms[i] for i in idx), chained=True, **common))
        groups.append(g)
    return groups


def _jsonable_settings(st):
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in st.items()}


def _meta(model, axis, st, groups):
    from .. import __version__
    cfg = json.dumps(model_to_config(model), sort_keys=True, default=str)
    desc = {"config": cfg, "axis": axis["name"], "values": [float(v) for v in axis["values"]],
            "omegas": [float(w) for w in axis["omegas"]], "settings": _jsonable_settings(st),
            "chunks": [[s.key for s in g] for g in groups], "version": __version__,
            "statistics": list(E.STAT_NAMES)}
    h = hashlib.sha256(json.dumps(desc, sort_keys=True).encode()).hexdigest()
    n = len(axis["values"])
    summary = (f"{model.name}: {axis['name']} {axis['values'][0]:g}..{axis['values'][-1]:g} "
               f"({n} points), {st['direction']}, {st['method']}, {st['periods']} periods")
    opts = ({"steps_per_period": st["steps_per_period"]} if integrators.runs_lanes(st["method"])
            else {"rtol": st["rtol"], "atol": st["atol"]})
    attrs = {"geardyn_version": __version__, "case": model.name, "source": model.source,
             "config_json": cfg, "method": st["method"], "options_json": json.dumps(opts),
             "swept": axis["name"], "direction_requested": st["direction"],
             "periods": st["periods"], "transient": st["transient"], "samples": st["samples"],
             "lyapunov_computed": int(st["lyapunov"]),
             "initial_state": "static equilibrium" if st["initial"] is None
             else json.dumps(list(st["initial"])),
             "period_convention": "period = -1: no period found (non-periodic or failed)",
             "continuation": "up/down: each point starts from the final state of the previous "
                             "one; after a failed point from the static equilibrium"}
    if "section" in st:
        attrs["section"] = (f"{st['section']}: the Poincare samples once per cycle of mesh "
                            f"'{st['section'][5:]}' ({st['section_cycles']} per T); periods, "
                            "transient and period count its cycles")
    chunk_direction = {s.key: s.direction for g in groups for s in g}
    return {"hash": h, "summary": summary, "attrs": attrs, "chunk_direction": chunk_direction}


# ---- execution ------------------------------------------------------------------------------
# ---- public API ---------------------------------------------------------------------------
def sweep(model, *, omega=None, speed=None, param=None, at_omega=None, at_speed=None,
          direction="independent", periods=None, transient=None, samples=None, method="rk4",
          steps_per_period=128, rtol=None, atol=None, workers=None, scheduler=None,
          lyapunov=False, out_dir=None, resume=False, progress=None, starts=None,
          section=None):
    """Sweep the speed, w_bar or any numeric config key; steady response at every point.

    Parameters
    ----------
    model : Model, path, preset name or dict
        The case (see :func:`geardyn.load`).
    omega : (start, stop, n), optional
        Sweep w_bar = w/wn [-] over ``numpy.linspace(start, stop, n)``.
    speed : (start, stop, n), optional
        Sweep the driving-gear speed n1 [rpm] (physical cases).
    param : (name, start, stop, n), optional
        Sweep a numeric config key of the case's own table (``[physical]`` keys in SI, e.g.
        ``("b", 20e-6, 130e-6, 23)``; ``[nondimensional]`` keys are the paper's groups), at the
        operating point ``at_omega`` [-] or ``at_speed`` [rpm] (default: the config's
        ``[simulation]`` omega or speed).
    direction : {"independent", "up", "down", "both"}
        ``independent``: every point from the same initial state (the static equilibrium, or
        ``[simulation] initial``), fully parallel. ``up``/``down``: continuation, each point from
        the final state of its neighbour (shows jumps); ``both``: up and down (hysteresis).
    periods : int
        Periods T kept per point (statistics over all of them; T the mesh period of a pair,
        the common period of a train's excitations): default 800 for a pair, max(100,
        ceil(800 / c)) for a train whose T holds c cycles of its fastest excitation
        (:func:`default_periods`).
    transient : int
        Periods T discarded first: default 200 for a pair, ceil(200 / c) for a train.
    samples : int
        Poincare samples kept per point: the last ``samples`` of the kept periods (default
        min(200, periods));
        the period detector and the 0-1 test use them.
    method : {"rk4", "adaptive"}
        Fixed-step RK4 in compiled lanes (default), or Dormand-Prince with the gap crossings
        located (``rtol``, ``atol``; defaults 1e-8, 1e-10).
    steps_per_period : int
        RK4 steps per mesh period.
    workers : int, optional
        Local parallelism: threads of the compiled RK4 lanes, processes for the adaptive
        method (default: all cores). Not used with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Address of a dask.distributed scheduler (``tcp://host:8786``) or a Client: the chunks
        run on the cluster; the numbers are bit-identical to a local run.
    lyapunov : bool
        Also compute the largest Lyapunov exponent of each point (variational equation) and
        use it to tell ``quasi-periodic`` from ``chaotic``.
    out_dir : path, optional
        Folder for the finished chunks (``out_dir/chunks``, written atomically as they finish).
        A sweep that fails before any chunk has finished leaves nothing there (and removes
        ``out_dir`` when it created it and it is empty).
    resume : bool
        Load the finished chunks of the same sweep from ``out_dir`` and compute only the
        missing ones; the result is identical to an uninterrupted run.
    progress : callable(done, total), optional
        Called with 0 as soon as the number of points is known (before the steps check and
        the plan, so that a progress bar shows at once), then with the number of finished
        points (over all directions) after each chunk. An exception raised in it stops the
        sweep (finished chunks stay on disk; when none has finished, the chunks folder is
        removed).
    starts : int, optional
        Multi-start sweep (``independent`` only): K initial states per point -- the sweep's
        own initial state and K - 1 fixed Halton points of the first mesh's (y, y') around the
        static equilibrium (see :mod:`geardyn.sweep.multistart`) -- and the distinct attractors
        of each point with their basin share (dimension ``attractor``, NaN-padded). The plain
        variables are those of start 0. Without ``starts`` nothing changes.
    section : str, optional
        ``"T"`` (default): the Poincare section once per period T; ``"mesh:NAME"``: once per
        cycle of that mesh of a train (``method="adaptive"``), the periods, transient and
        period-n counting its cycles (as :func:`geardyn.simulate`'s ``section``;
        docs/trains.md).

    Returns
    -------
    xarray.Dataset
        Dimensions ``(direction, value, sample)`` (and ``attractor``, ``start`` with
        ``starts``); see ``docs/sweeps.md`` for the variables.
        Failed points (blow-up) have ``failed = True``, their ``failure_reason``, NaN data and
        ``classification = "failed"``; the sweep goes on past them.
    """
    if not isinstance(model, Model):
        model = load(model)
    if resume and out_dir is None:
        raise ConfigError("resume needs out_dir (the folder with the finished chunks)")
    if progress is not None and not callable(progress):
        raise ConfigError("progress must be a callable(done, total) or None")
    st = _settings(model, direction, periods, transient, samples, method, steps_per_period,
                   rtol, atol, lyapunov, workers, section)
    K = 1
    if starts is not None:  # multi-start: st["starts"] only then (plain sweeps hash as before)
        K = st["starts"] = _int("starts", starts, 1)
        if "section" in st:
            raise ConfigError("starts (several initial states per point) takes the section "
                              "once per period T; give no section", keywords=("starts",))
        if st["direction"] != "independent":
            raise ConfigError(f"starts (several initial states per point) needs direction "
                              f"'independent'; {st['direction']!r} continues one state from "
                              "point to point", keywords=("starts", "direction"))
    n = _points_requested(omega, speed, param)
    if n is not None:  # before the per-point axis is built
        _check_memory(n * K, st, workers, scheduler, "this sweep")
    axis = _axis(model, omega, speed, param, at_omega, at_speed)
    total = len(axis["values"]) * len(_directions(direction))
    if progress is not None:
        progress(0, total)  # at once: a progress bar shows before the steps check and the plan
    if integrators.runs_lanes(st["method"]):
        _check_steps(axis, st["steps_per_period"])
    if starts is not None:
        from . import multistart
        groups = multistart.plan(axis, st)
        if progress is not None:  # the chunks count lanes: report whole points
            user_progress = progress

            def progress(done, _total):
                user_progress(done // K, total)
    else:
        groups = _plan(axis, st)
    meta = _meta(model, axis, st, groups)
    _check_transient(axis, st)
    results = run_plan(groups, meta, st["method"], total * K, progress=progress,
                       out_dir=out_dir, resume=resume, scheduler=scheduler, workers=workers)
    if starts is not None:
        from . import multistart
        return multistart.assemble(axis, st, results, meta)
    return assemble(axis, _directions(st["direction"]), st, results, meta)


def run_plan(groups, meta, method, total, *, progress=None, out_dir=None, resume=False,
             scheduler=None, workers=None) -> dict:
    """Run a plan's chunk groups (a sweep's, a map's): chunk key -> result. With ``out_dir``
    the finished chunks are stored as they finish (the folder locked meanwhile) and, with
    ``resume``, those already there are loaded instead of run; ``progress(done, total)``
    counts ``total`` lanes; on Dask with ``scheduler``, else on ``workers`` local threads."""
    store = None
    results: dict = {}
    if out_dir is not None:  # locks out_dir/chunks until the run ends
        store = ChunkStore(out_dir, {"hash": meta["hash"], "summary": meta["summary"]}, resume)
    ok = False
    try:
        if store is not None and resume:
            for g in groups:
                for s in g:
                    r = store.load(s.key)
                    if r is not None:
                        results[s.key] = r
        prog = Progress(progress, total)
        resumed = sum(len(r["indices"]) for r in results.values())
        if resumed:
            prog.add(resumed)
        if scheduler is not None:
            run_dask(groups, results, store, prog, scheduler)
        else:
            run_local(groups, results, store, prog, workers, method)
        ok = True
    finally:
        # the lock released; after a failure nothing left behind unless some chunk finished
        if store is not None:
            store.close(failed=not ok)
    return results


def study(model, *, vary, values, omega=None, speed=None, direction="independent",
          **sweep_kwargs):
    """A family of sweeps, one per value of the config key ``vary`` (the paper's Figs. 7, 8).

    Parameters
    ----------
    model : Model, path, preset name or dict
    vary : str
        Numeric config key (the case's own table, SI for ``[physical]``).
    values : sequence of float
        Its values, one frequency-response curve each.
    omega, speed : (start, stop, n)
        The swept w_bar or driving-gear speed [rpm], as in :func:`sweep`.
    direction : str
        As in :func:`sweep`.
    **sweep_kwargs
        Any other keyword of :func:`sweep` except ``param``, ``at_omega``, ``at_speed``;
        ``out_dir`` gets one subfolder per variant, ``progress`` counts over all variants.

    Returns
    -------
    xarray.Dataset
        The sweeps stacked along a leading dimension ``variant`` (coordinate: the values of
        ``vary``, attrs ``name``/``units``).
    """
    import xarray as xr
    if not isinstance(model, Model):
        model = load(model)
    if "starts" in sweep_kwargs:
        raise ConfigError("study() takes no 'starts': multi-start sweeps are single sweeps "
                          "(geardyn.sweep(..., starts=K))")
    for k in ("param", "at_omega", "at_speed"):
        if k in sweep_kwargs:
            raise ConfigError(f"study() takes no '{k}': it sweeps omega or speed for each value "
                              f"of '{vary}'")
    if not isinstance(vary, str):
        raise ConfigError(f"vary must be a config key (a string), got {vary!r}")
    try:
        vals = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ConfigError(f"values must be numbers, got {values!r}") from None
    if not vals:
        raise ConfigError(f"give at least one value of '{vary}'")
    if len(set(vals)) != len(vals):
        raise ConfigError(f"the values of '{vary}' must differ, got {vals}")
    variants = []
    for v in vals:
        try:
            variants.append(model_with_param(model, vary, v))
        except ConfigError as e:
            raise ConfigError(f"--vary {vary} = {v:g}: {e}") from None
    out_dir = sweep_kwargs.pop("out_dir", None)
    progress = sweep_kwargs.pop("progress", None)
    # check every variant's sweep arguments before the first one starts
    st = _settings(model, direction, sweep_kwargs.get("periods"),
                   sweep_kwargs.get("transient"), sweep_kwargs.get("samples"),
                   sweep_kwargs.get("method", "rk4"), sweep_kwargs.get("steps_per_period", 128),
                   sweep_kwargs.get("rtol"), sweep_kwargs.get("atol"),
                   sweep_kwargs.get("lyapunov", False), sweep_kwargs.get("workers"),
                   sweep_kwargs.get("section"))
    n = _points_requested(omega, speed, None)
    if n is not None:  # the variants' datasets are held together, and once more when stacked
        _check_memory(len(variants) * n, st, sweep_kwargs.get("workers"),
                      sweep_kwargs.get("scheduler"), f"this study of {len(variants)} sweeps",
                      copies=2)
    axes = [_axis(m, omega, speed, None, None, None) for m in variants]
    n_each = len(axes[0]["values"]) * len(_directions(direction))
    total = n_each * len(variants)
    if progress is not None:
        progress(0, total)  # at once, before the steps checks
    if integrators.runs_lanes(st["method"]):
        for ax in axes:
            _check_steps(ax, st["steps_per_period"])
    dss = []
    for i, m in enumerate(variants):
        cb = None
        if progress is not None:
            def cb(done, _total, _base=i * n_each):
                progress(_base + done, total)
        sub = None if out_dir is None else os.path.join(str(out_dir), f"variant-{i:03d}")
        dss.append(sweep(m, omega=omega, speed=speed, direction=direction, out_dir=sub,
                         progress=cb, **sweep_kwargs))
    ds = xr.concat(dss, dim="variant", coords="different", compat="equals",
                   combine_attrs="drop_conflicts")
    ds = ds.assign_coords(variant=("variant", np.array(vals), {
        "name": vary, "units": OP.param_units(model, vary),
        "long_name": f"config key {vary} ([{parameter_table(model)}])"}))
    from .. import __version__
    ds.attrs.update({"config_json": json.dumps(model_to_config(model), sort_keys=True,
                                               default=str),
                     "case": model.name, "varied": vary, "geardyn_version": __version__})
    return ds


def phase_portraits(model, *, vary, values, omega=None, speed=None, **simulate_kwargs):
    """One steady response per value of ``vary`` at one operating point (the paper's Fig. 9,
    one phase portrait per backlash). Returns a list of :class:`geardyn.Response`."""
    from ..simulate import simulate
    if not isinstance(model, Model):
        model = load(model)
    if (omega is None) == (speed is None):
        raise ConfigError("phase portraits need one operating point: omega (w_bar) or speed "
                          "[rpm]")
    variants = []
    for v in values:
        try:
            variants.append(model_with_param(model, vary, float(v)))
        except ConfigError as e:
            raise ConfigError(f"--vary {vary} = {v:g}: {e}") from None
    out = []
    for v, m in zip(values, variants):
        try:
            out.append(simulate(m, omega=omega, speed=speed, **simulate_kwargs))
        except GeardynError as e:
            raise GeardynError(f"{vary} = {float(v):g}: {e}") from None
    return out
