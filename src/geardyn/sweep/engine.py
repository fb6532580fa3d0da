"""Sweep chunks: what one unit of work computes, and the executors that run them.

A *chunk* is a group of sweep points computed together:

* an ``independent`` chunk is a block of up to ``CHUNK_LANES`` points, every one started from
  the same initial state; with RK4 they run as lanes of one compiled call (both cores);
* a ``chain`` chunk is a block of ``CHAIN_POINTS`` consecutive points of an ``up`` or ``down``
  continuation, integrated one after the other, each from the final state of the one before; its
  first point starts from the last final state of the previous chunk of the chain.

:func:`compute_chunk` is a pure function of its :class:`ChunkSpec` (and the start state), so a
chunk gives bit-identical numbers wherever it runs: in this process, in a local process pool or
on a dask.distributed worker. The time histories are reduced as they are computed (statistics,
the last ``samples`` Poincare samples): memory does not grow with the number of periods.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from ..numerics import integrators
from ..numerics.result import OK

#: lanes per independent RK4 chunk (one compiled call, split over the cores: eight blocks of
#: geardyn.numerics.codegen.BLOCK = 16 lanes, so a chunk fills the cores with vector loops)
CHUNK_LANES = 128
#: points per independent chunk with the adaptive method (one point at a time inside)
ADAPTIVE_CHUNK_POINTS = 8
#: consecutive points per chunk of an up/down continuation
CHAIN_POINTS = 16

#: per-point, per-mesh statistics carried in a chunk result, in this column order (y in units of
#: each mesh's b, the force in units of its k_m b; see geardyn.numerics.result.mesh_stats)
STAT_NAMES = ("y_mean", "y_rms", "y_std", "y_max", "y_min", "y_ptp", "y_dot_max", "y_dot_min",
              "contact_loss_fraction", "back_contact_fraction", "force_mean", "force_rms",
              "force_max", "force_min", "dte_mean", "dte_rms", "dte_max", "dte_min",
              "impacts_drive", "impacts_back", "impact_velocity_max", "contact_force_mean",
              "contact_force_rms", "contact_force_max", "contact_force_min", "compression_mean")

# the compiled parallel kernels are not meant to be entered by two threads of one process at
# once (a dask worker may run several tasks in threads): serialise them per process
_KERNEL_LOCK = threading.Lock()


@dataclass(frozen=True)
class ChunkSpec:
    """One unit of sweep work (picklable; everything it needs travels with it).

    Attributes
    ----------
    key : str
        Unique name in the sweep, e.g. ``independent-0003`` or ``up-0001``; also the chunk's
        file name for resume.
    direction : str
        ``independent``, ``up`` or ``down``.
    indices : tuple of int
        Indices of the points into the sweep's value axis, in the order they are integrated.
    systems : tuple of GearSystem
        The assembled system of each point (one structure per chunk).
    omegas : tuple of float
        w_bar of each point.
    chained : bool
        Points run in sequence, each from the previous final state (``up``/``down``).
    initial : tuple of float or None
        Initial state of independent points and of the first point of a chain (None: each
        point's static equilibrium).
    method, periods, transient, samples, steps_per_period, rtol, atol, lyapunov
        Integration settings (see :func:`geardyn.sweep`).
    initials : tuple of tuples, optional
        One initial state per point of an independent chunk (multi-start sweeps and basins of
        attraction: the same system from many states); None: every point from ``initial``.
    """

    key: str
    direction: str
    indices: tuple
    systems: tuple
    omegas: tuple
    chained: bool
    initial: tuple | None
    method: str
    periods: int
    transient: int
    samples: int
    steps_per_period: int
    rtol: float
    atol: float
    lyapunov: bool
    initials: tuple | None = None
    #: the Poincare section once per T / section_cycles (a mesh section, adaptive only)
    section_cycles: int = 1


def lane_initials(spec: ChunkSpec) -> list | None:
    """Each point's initial state (``initials``, else ``initial`` for all; None: the static
    equilibrium of each)."""
    if spec.initials is not None:
        return [list(q) for q in spec.initials]
    if spec.initial is None:
        return None
    return [list(spec.initial)] * len(spec.indices)


def _empty_result(spec: ChunkSpec) -> dict:
    L = len(spec.indices)
    s0 = spec.systems[0]
    nm = len(s0.meshes)
    return {"key": spec.key, "indices": np.asarray(spec.indices, dtype=np.int64),
            "poincare": np.full((L, spec.samples, 2 * nm), np.nan),
            "final": np.full((L, s0.n_state), np.nan),
            "stats": np.full((L, nm, len(STAT_NAMES)), np.nan),
            "lyapunov": np.full(L, np.nan),
            "failed": np.zeros(L, dtype=bool),
            "reason": np.array([""] * L, dtype="<U200")}


def _columns(system) -> list[int]:
    """State indices of every mesh's (y, y') (the Poincare samples a chunk keeps)."""
    out = []
    for m in range(len(system.meshes)):
        i = system.mesh_state_index(m)
        out += [i, i + 1]
    return out


def _stat_rows(mesh_stats) -> list[list[float]]:
    return [[st[k] for k in STAT_NAMES] for st in mesh_stats]


def _rk4(spec: ChunkSpec, systems, omegas, initial):
    """The chunk's lane method (RK4) on its lanes; returns per-lane (poincare (S, 2 nmesh),
    final, stats (nmesh, nstat), lyap, failed, reason)."""
    rk4 = integrators.get(spec.method)
    r = rk4.run_lanes(list(systems), list(omegas), periods=spec.periods,
                      transient=spec.transient,
                      options=rk4.options(steps_per_period=spec.steps_per_period),
                      initial=initial, n_poincare=spec.samples, store=False,
                      lyapunov=spec.lyapunov, check=False)
    cols = _columns(systems[0])
    out = []
    for i, w in enumerate(omegas):
        if r.status[i] != OK:
            out.append((None, None, None, math.nan, True, r.message(i)))
            continue
        out.append((r.poincare[i][:, cols], r.final[i], _stat_rows(r.mesh_stats(i)),
                    float(r.lyapunov[i]) if spec.lyapunov else math.nan, False, ""))
    return out


def _adaptive_one(spec: ChunkSpec, system, omega, initial):
    """One point with the chunk's point-by-point method (adaptive, tolerances rtol/atol)."""
    ad = integrators.get(spec.method)
    extra = {"section_cycles": spec.section_cycles} if spec.section_cycles != 1 else {}
    r = ad.run(system, float(omega), periods=spec.periods, transient=spec.transient,
               options=ad.options(rtol=spec.rtol, atol=spec.atol), initial=initial,
               store=False, lyapunov=spec.lyapunov, **extra)
    if r.status != OK:
        return (None, None, None, math.nan, True, r.message[:200])
    return (r.poincare[-spec.samples:][:, _columns(system)], r.final_state,
            _stat_rows(r.mesh_stats), float(r.lyapunov) if spec.lyapunov else math.nan,
            False, "")


def _fill(res: dict, i: int, item) -> None:
    P, final, stats, lyap, failed, reason = item
    if failed:
        res["failed"][i] = True
        res["reason"][i] = reason
        return
    res["poincare"][i] = P
    res["final"][i] = final
    res["stats"][i] = stats
    res["lyapunov"][i] = lyap


def chain_start(prev) -> np.ndarray | None:
    """Start state for the next chunk of a chain from the previous chunk's result (None: the
    static equilibrium, also after a failed point)."""
    if prev is None:
        return None
    if isinstance(prev, dict):
        if prev["failed"][-1]:
            return None
        return np.asarray(prev["final"][-1], dtype=float)
    return np.asarray(prev, dtype=float)


def compute_chunks(specs, starts=None) -> list[dict]:
    """Compute several chunks in one go: independent ones as one set of lanes, chains of the
    same length in lock step (e.g. the up and down chains of ``both``, two lanes at a time).

    Lanes do not interact, so each chunk's numbers are the same as from :func:`compute_chunk`.
    """
    specs = list(specs)
    starts = [None] * len(specs) if starts is None else list(starts)
    results = [_empty_result(s) for s in specs]
    s0 = specs[0]
    with _KERNEL_LOCK:
        if not s0.chained:
            if integrators.runs_lanes(s0.method):
                sys_ = [sy for s in specs for sy in s.systems]
                oms = [w for s in specs for w in s.omegas]
                if all(s.initials is None for s in specs):
                    init = None if s0.initial is None else [list(s0.initial)] * len(oms)
                else:
                    init = [q for s in specs for q in (
                        lane_initials(s) or [list(sy.static_equilibrium()) for sy in s.systems])]
                items = _rk4(s0, sys_, oms, init)
                k = 0
                for res, s in zip(results, specs):
                    for i in range(len(s.indices)):
                        _fill(res, i, items[k])
                        k += 1
            else:
                for res, s in zip(results, specs):
                    init = lane_initials(s) or [None] * len(s.indices)
                    for i, (sy, w) in enumerate(zip(s.systems, s.omegas)):
                        _fill(res, i, _adaptive_one(s, sy, w, init[i]))
            return results
        # chains in lock step
        state = []
        for s, st in zip(specs, starts):
            q = chain_start(st)
            state.append(q if q is not None else
                         (None if s.initial is None else np.asarray(s.initial, float)))
        n = len(s0.indices)
        for j in range(n):
            if integrators.runs_lanes(s0.method):
                sys_ = [s.systems[j] for s in specs]
                oms = [s.omegas[j] for s in specs]
                init = [q if q is not None else np.asarray(sy.static_equilibrium(), float)
                        for q, sy in zip(state, sys_)]
                items = _rk4(s0, sys_, oms, init)
            else:
                items = [_adaptive_one(s, s.systems[j], s.omegas[j], q)
                         for s, q in zip(specs, state)]
            for c, (res, s, item) in enumerate(zip(results, specs, items)):
                _fill(res, j, item)
                # after a failure the chain restarts from the static equilibrium
                state[c] = (None if s.initial is None else np.asarray(s.initial, float)) \
                    if item[4] else np.asarray(item[1], float)
    return results


def compute_chunk(spec: ChunkSpec, start=None) -> dict:
    """Compute one chunk (the function shipped to dask workers).

    ``start``: for a chain chunk, the previous chunk's result (or a state, or None).
    """
    return compute_chunks([spec], [start])[0]


def column_ptp(stats) -> np.ndarray:
    """(L, 2 nmesh): each mesh's y and y' peak-to-peak over the kept periods."""
    c = {n: i for i, n in enumerate(STAT_NAMES)}
    y = stats[:, :, c["y_ptp"]]
    yd = stats[:, :, c["y_dot_max"]] - stats[:, :, c["y_dot_min"]]
    return np.stack([y, yd], axis=2).reshape(stats.shape[0], -1)
