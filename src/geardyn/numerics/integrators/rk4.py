"""Fixed-step RK4 over lanes (the ``rk4`` method).

A whole number of steps per common period T, so Poincare samples fall on step ends; the
excitations are tabulated at the half steps. Steps that cross |y| = 1 are split at the crossing
(located on the step's cubic Hermite interpolant) and each part is taken in its contact mode,
which keeps fourth order through the kinks. Lanes run in blocks whose inner loop the compiler
vectorises across lanes (:mod:`geardyn.numerics.codegen`), the blocks in parallel over the
cores, and the steps in slices of about :data:`geardyn.settings.SLICE_SECONDS` (a slice may
end inside a period T), so a run answers Ctrl-C and SIGTERM within a slice and reports
progress, and a run in slices takes the steps of one run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ... import settings
from ...errors import ConfigError
from .. import stats_layout as SL
from ..codegen import BLOCK, Generator
from ..compiled import before_first_call, kernels
from ..result import LaneRun
from .base import Capabilities, Integrator, Options, check_common, initial_state

_ROWS: dict = {}


@dataclass(frozen=True)
class RK4Options(Options):
    """steps_per_period: RK4 steps per shortest excitation period (the reference mesh's period
    for a pair); split: split the steps that cross |y| = 1 at the crossing."""

    steps_per_period: int = settings.SIMULATE["steps_per_period"]
    split: bool = True

    def validate(self):
        n = self.steps_per_period
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 4:
            raise ConfigError(f"steps_per_period must be a whole number >= 4, got {n!r}")
        if not isinstance(self.split, bool):
            raise ConfigError(f"split must be True or False, got {self.split!r}")


def steps_per_T(system, steps_per_period: int) -> int:
    """Steps per common period T: at least ``steps_per_period`` per shortest excitation period,
    and a multiple of every excitation's cycles per T (so each table repeats on whole steps)."""
    need = steps_per_period * system.max_cycles
    lcm = system.lcm_cycles
    return int(math.ceil(need / lcm) * lcm)


def check_steps(system, omega: float, steps_per_period: int, speed_rpm: float | None = None
                ) -> None:
    """Refuse too few RK4 steps per period for the stiffest mode (naming it, and the speed
    [rpm] of the operating point where it is known)."""
    from ..linear import required_steps_per_period
    if isinstance(steps_per_period, bool) or not (
            isinstance(steps_per_period, (int, np.integer)) and steps_per_period >= 4):
        raise ConfigError(f"steps_per_period must be a whole number >= 4, got {steps_per_period!r}")
    need, name, rate = required_steps_per_period(system, omega)
    if steps_per_period < need:
        at = f"w_bar = {omega:g}"
        if speed_rpm is not None and math.isfinite(speed_rpm):
            at += f" ({speed_rpm:.6g} rpm)"
        raise ConfigError(
            f"steps_per_period = {steps_per_period} is too few for the stiffest mode, {name} "
            f"(|lambda| = {rate:.3g} wn): at {at} RK4 needs at least {need} steps "
            "per period", keywords=("steps_per_period",))


def check_steps_once(systems, omegas, steps_per_period: int, speeds_rpm=None) -> None:
    """:func:`check_steps` once per distinct parameter set, at its lowest w_bar (the steps
    needed grow with the period); ``speeds_rpm``, where given, the points' speeds [rpm] for
    the message."""
    speeds = [None] * len(omegas) if speeds_rpm is None else [float(v) for v in speeds_rpm]
    lowest: dict = {}
    for s, w, v in zip(systems, omegas, speeds):
        k = id(s)
        if k not in lowest or w < lowest[k][1]:
            lowest[k] = (s, float(w), v)
    seen = {}
    for s, w, v in lowest.values():
        key = (s, w) if _hashable(s) else (id(s), w)
        if key in seen:
            continue
        seen[key] = True
        check_steps(s, w, steps_per_period, v)


def _hashable(s) -> bool:
    try:
        hash(s)
        return True
    except TypeError:
        return False


class RK4(Integrator):
    name = "rk4"
    description = ("classical fixed-step Runge-Kutta, a whole number of steps per period, steps "
                   "split at the gap crossings; many lanes vectorised")
    capabilities = Capabilities(lanes=True, events=False, tangents=False, lyapunov=True,
                                sweeps=True)
    options_class = RK4Options

    def kernel_entries(self, lanes: int = 1, lyapunov: bool = False) -> tuple[str, ...]:
        return (f"rk4_run_w{BLOCK if lanes >= 4 else 1}{'t' if lyapunov else ''}",)

    def run(self, system, omega, *, periods, transient, options, initial=None, store=True,
            lyapunov=False, tangents=None, n_poincare=None, progress=None, series_periods=None):
        if tangents is not None:
            raise ConfigError("the rk4 method carries no tangent vectors (use the adaptive "
                              "method for monodromy matrices)")
        lanes = self.run_lanes([system], [omega], periods=periods, transient=transient,
                               options=options, initial=None if initial is None else [initial],
                               n_poincare=n_poincare, store=store, lyapunov=lyapunov,
                               progress=progress, series_periods=series_periods)
        return lanes.result(0)

    def run_lanes(self, systems, omegas, *, periods, transient, options, initial=None,
                  n_poincare=None, store=False, lyapunov=False, check=True,
                  progress=None, series_periods=None) -> LaneRun:
        """Many lanes at once (each its own system and w_bar; all of one structure).

        ``initial``: (L, n_state) states (default: each system's static equilibrium);
        ``n_poincare``: how many of the last kept Poincare samples to return (default all);
        ``store``: keep the time series (memory grows with the periods: a few lanes only), of
        the last ``series_periods`` kept periods (default all);
        ``lyapunov``: the largest Lyapunov exponent of each lane (tangent map);
        ``progress``: called with (periods done, periods in all) after each slice."""
        omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
        L = omegas.size
        systems = list(systems)
        if len(systems) == 1 and L > 1:
            systems = systems * L
        if len(systems) != L:
            raise ConfigError(f"{len(systems)} systems for {L} frequencies")
        for w in omegas:
            check_common(float(w), periods, transient)
        s0 = systems[0]
        key = s0.structure_key()
        for s in systems[1:]:
            if s is not s0 and s.structure_key() != key:
                raise ConfigError("the lanes of one RK4 call must share one system structure")
        N = int(options.steps_per_period)
        if check:
            check_steps_once(systems, omegas, N)
        NT = steps_per_T(s0, N)
        mod, lay = kernels(s0)
        tangent = bool(lyapunov)
        W = BLOCK if L >= 4 else 1
        suffix = f"w{W}{'t' if tangent else ''}"
        nblocks = (L + W - 1) // W
        Lp = nblocks * W
        packed = []
        seen: dict = {}  # many lanes of one system at one w_bar (basins): pack it once
        for s, w in zip(systems, omegas):
            k = (id(s), float(w))
            if k not in seen:
                seen[k] = lay.pack(s, float(w))
            packed.append(seen[k])
        width = max(len(v) for v in packed)
        P = np.zeros((Lp, width))
        for i, v in enumerate(packed):
            P[i, :len(v)] = v
        if L < Lp:
            P[L:] = P[L - 1]
        if initial is None:
            Q = np.array([s.static_equilibrium() for s in systems], dtype=float)
        else:
            Q = np.array([initial_state(s, q) for s, q in zip(systems, initial)], dtype=float)
        Qp = np.zeros((Lp, s0.n_state))
        Qp[:L] = Q
        if L < Lp:
            Qp[L:] = Q[L - 1]
        rows, NR = _rows(s0, tangent)
        srcs = Generator(s0).sources() if key not in _SRC else _SRC[key]
        _SRC[key] = srcs
        toff = np.zeros(max(len(srcs), 1), dtype=np.int64)
        off = 0
        for i, (_, _, cyc, nrow) in enumerate(srcs):
            toff[i] = off
            off += (2 * (NT // cyc) + 1) * nrow * W
        WKs = np.zeros((nblocks, NR * W))
        TBs = np.zeros((nblocks, max(off, 1)))
        npc = periods if n_poincare is None else int(min(n_poincare, periods))
        ns = s0.n_state
        K = int(periods if series_periods is None else series_periods)
        series = np.zeros((L if store else 0, K * NT + 1 if store else 1, ns))
        store_from = int(periods) - K
        poinc = np.zeros((L, npc, ns))
        trace = np.zeros((L, periods) if tangent else (0, 0))
        run = getattr(mod, f"rk4_run_{suffix}")
        before_first_call(s0, (f"rk4_run_{suffix}",))
        split = bool(options.split)
        t0 = time.perf_counter()
        run(WKs, TBs, toff, P, Qp, NT, 0, 0, int(transient), int(periods), npc, bool(store),
            series, poinc, trace, split, True, store_from)
        total = int(transient) + int(periods)
        slices = _slices(total * NT, FIRST_SLICE_STEPS)
        for s_from, s_to in slices:
            run(WKs, TBs, toff, P, Qp, NT, s_from, s_to, int(transient), int(periods), npc,
                bool(store), series, poinc, trace, split, False, store_from)
            if progress is not None:
                progress(s_to // NT if s_to % NT == 0 else s_to / NT, total)
        wall = time.perf_counter() - t0
        WK = WKs.reshape(nblocks, NR, W).transpose(0, 2, 1).reshape(Lp, NR)[:L]
        alive = WK[:, rows["alive"]] != 0.0
        cur = WK[:, rows["cur"]]  # which of the two state buffers holds the state
        S = np.where((cur == 0)[:, None], WK[:, rows["S0"]:rows["S0"] + ns],
                     WK[:, rows["S1"]:rows["S1"] + ns])
        final = np.where(alive[:, None], S, Qp[:L])
        nm = len(s0.meshes)
        raw = WK[:, rows["acc"]:rows["acc"] + SL.NSTAT_MESH * nm].reshape(L, nm, SL.NSTAT_MESH)
        status = WK[:, rows["status"]].astype(np.int64)
        Ts = WK[:, rows["T"]]
        lyap = None
        if tangent:
            lyap = WK[:, rows["lsum"]] / (periods * Ts)
        return LaneRun(
            method=self.name, omegas=omegas, periods=int(periods), transient=int(transient),
            final=final, poincare=poinc, raw_stats=raw.copy(), samples=float(periods * NT),
            status=status, fail_time=WK[:, rows["tfail"]].copy(), lyapunov=lyap,
            lyapunov_trace=trace if tangent else None, series=series if store else None,
            split_steps=WK[:, rows["split"]].astype(np.int64),
            options={"steps_per_period": N, "split_at_crossings": split,
                     "steps_per_period_T": NT, "series_from": store_from},
            period_times=Ts.copy(), wall_time_s=wall)


_SRC: dict = {}

#: steps of the first slice: the later ones are sized from the time it took
FIRST_SLICE_STEPS = 256


def _slices(n_steps: int, first: int):
    """(from, to) step ranges covering 0..n_steps, each taking about
    :data:`geardyn.settings.SLICE_SECONDS` (sized from the time the one before took, at most
    four times its steps), so a run answers Ctrl-C within a slice however long its period T
    (a train's T may hold 10^5 mesh cycles). A slice may end inside a period: the kernels go
    on from there, every step the one of an unsliced run."""
    pos = 0
    chunk = max(1, int(first))
    while pos < n_steps:
        stop = min(n_steps, pos + chunk)
        ts = time.perf_counter()
        yield pos, stop
        dt = time.perf_counter() - ts
        done = stop - pos
        pos = stop
        chunk = max(1, min(4 * done, int(done / max(dt, 1e-9) * settings.SLICE_SECONDS)))


def _rows(system, tangent):
    key = (system.structure_key(), tangent)
    got = _ROWS.get(key)
    if got is None:
        got = Generator(system).block_rows(tangent)
        _ROWS[key] = got
    return got
