"""Adaptive Dormand-Prince 5(4) with every gap crossing located (the ``adaptive`` method).

Error control on the physical states, dense output of order 4, every crossing of |y_m| = 1 of
every mesh located on the dense output (Illinois) and the step redone to it in the old contact
mode, steps stopped at period ends and friction switches; tangent vectors follow the same steps
with the exact piecewise Jacobian (Lyapunov exponents, monodromy matrices). The steps run in
compiled slices of about :data:`geardyn.settings.SLICE_SECONDS` each (a step budget per call,
so a slice may end inside a period T: a train's T may hold 10^5 mesh cycles) that continue
exactly where the last stopped (step size, modes and the first-same-as-last stage are
carried), so a run answers Ctrl-C within a slice and a run in slices gives the numbers of
one run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ... import settings
from ...errors import ConfigError
from .. import stats_layout as SL
from ..compiled import before_first_call, kernels
from ..result import BLOWUP, OK, PAIR_STAT_KEYS, TOO_MANY_STEPS, RunResult, mesh_stats
from .base import Capabilities, Integrator, Options, check_common, initial_state


#: the statistics of the adaptive and scipy methods are taken on at least this many samples per
#: period, whatever the sampling of the stored series
STATS_SAMPLES = 64


#: steps of the first compiled slice; the later ones are sized to take about
#: :data:`geardyn.settings.SLICE_SECONDS` each
FIRST_SLICE_STEPS = 2000


def stats_samples(M: int) -> int:
    """Samples per period for the statistics: the smallest multiple of M that is >= 64."""
    return M * -(-STATS_SAMPLES // M)


def check_tolerances(rtol, atol):
    for name, v in (("rtol", rtol), ("atol", atol)):
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be a number > 0, got {v!r}")
    if rtol < 1e-14:
        raise ConfigError(f"rtol must be >= 1e-14 (double precision), got {rtol!r}")


@dataclass(frozen=True)
class AdaptiveOptions(Options):
    """rtol, atol: local error tolerances (atol in units of b); samples_per_period: dense-output
    samples per shortest excitation period (the mesh period of a pair) of the stored time
    series (the statistics are taken on a multiple of it of at least :data:`STATS_SAMPLES` per
    period, of which the series is a decimation, so they do not depend on it); max_steps: a
    bound on the steps (default 200000 per period and excitation cycle + 1e6)."""

    rtol: float = settings.SIMULATE["rtol"]
    atol: float = settings.SIMULATE["atol"]
    samples_per_period: int = settings.SIMULATE["samples_per_period"]
    max_steps: int | None = None

    def validate(self):
        check_tolerances(self.rtol, self.atol)
        M = self.samples_per_period
        if isinstance(M, bool) or not (isinstance(M, (int, np.integer)) and M >= 1):
            raise ConfigError(f"samples_per_period must be a whole number >= 1, got {M!r}")


class Adaptive(Integrator):
    name = "adaptive"
    description = ("Dormand-Prince 5(4) with error control; every gap crossing located as an "
                   "event and restarted there")
    capabilities = Capabilities(lanes=False, events=True, tangents=True, lyapunov=True,
                                sweeps=True, sections=True)
    options_class = AdaptiveOptions

    def kernel_entries(self, lanes: int = 1, lyapunov: bool = False) -> tuple[str, ...]:
        return ("dp45_run",)

    def run(self, system, omega, *, periods, transient, options, initial=None, store=True,
            lyapunov=False, tangents=None, n_poincare=None, progress=None,
            series_periods=None, section_cycles: int = 1) -> RunResult:
        """One run; see the module docstring. ``tangents`` (n_state, k): vectors carried along
        without renormalisation (e.g. the identity, for the monodromy matrix), returned in
        ``result.monodromy``; ``lyapunov``: one renormalised vector, the largest exponent;
        ``series_periods``: store the last that many kept periods (default all).

        ``section_cycles`` = c > 1: the period of the run is T / c (one cycle of an excitation
        with c cycles per T, e.g. one mesh of a train): ``periods``, ``transient``, the Poincare
        samples, the Lyapunov renormalisation and ``period_time`` count T / c; the other
        excitations run on in absolute time (the kernel samples at t_bar = k T_s, T_s = 2 pi
        p[REFC] / w_bar, so only p[REFC] changes)."""
        check_common(omega, periods, transient)
        c_s = int(section_cycles)
        if isinstance(section_cycles, bool) or c_s != section_cycles or c_s < 1:
            raise ConfigError(f"section_cycles must be a whole number >= 1, got "
                              f"{section_cycles!r}")
        # samples per period T (or T / c_s): per shortest excitation period (a train's T spans
        # many)
        rtol, atol = options.rtol, options.atol
        M = -(-int(options.samples_per_period) * system.max_cycles // c_s)
        q0 = initial_state(system, initial)
        ns = system.n_state
        if tangents is not None and lyapunov:
            raise ConfigError("give either lyapunov or tangents, not both")
        if lyapunov:
            V = np.full((ns, 1), 1.0 / math.sqrt(float(ns)))
        elif tangents is not None:
            V = np.asarray(tangents, dtype=float).reshape(ns, -1)
        else:
            V = np.zeros((ns, 0))
        z = np.concatenate([q0, V.T.ravel()])
        mod, lay = kernels(system)
        before_first_call(system, self.kernel_entries())
        p = lay.pack(system, float(omega))
        if c_s != 1:  # the kernel's period T_s = 2 pi p[REFC] / w_bar
            p[lay.REFC] = system.ref_cycles / c_s
        Ms = stats_samples(M)
        K = int(periods if series_periods is None else series_periods)
        store_from = int(periods) - K
        grid = np.zeros((K * Ms + 1 if store else 0, ns))
        poinc = np.zeros((periods, ns))
        stats = SL.empty(len(system.meshes))
        counters = np.zeros(6, dtype=np.int64)
        trace = np.zeros(periods if lyapunov else 0)
        carry = np.zeros(mod.carry_size(z.size))
        max_steps = options.max_steps
        if max_steps is None:  # per excitation cycle, as the steps needed grow with them
            max_steps = 200_000 * (periods + transient) * -(-system.max_cycles // c_s) \
                + 1_000_000
        total = int(transient) + int(periods)
        t0 = time.perf_counter()
        T = system.period(float(omega)) / c_s  # the kernel's period: T, or one section cycle
        budget = FIRST_SLICE_STEPS
        tfail = 0.0
        while True:
            ts = time.perf_counter()
            tfail = mod.dp45_run(z, p, int(transient), int(periods), Ms, bool(store), float(rtol),
                                 float(atol), bool(lyapunov), int(max_steps), poinc, grid, stats,
                                 counters, trace, carry, total, store_from, budget)
            dt = time.perf_counter() - ts
            if counters[4] != 0:
                break
            if carry[mod.C_DONE] != 0.0:
                if progress is not None:
                    progress(total, total)
                break
            if progress is not None:
                progress(min(float(carry[mod.C_T]) / T, total), total)
            # steps per slice: about SLICE_SECONDS of work, at most four times the last
            budget = max(1, min(4 * budget, int(budget / max(dt, 1e-9) * settings.SLICE_SECONDS)))
        wall = time.perf_counter() - t0
        status = int(counters[4])
        message = ""
        if status == BLOWUP:
            message = (f"the solution blew up (|state| > 1e8 b or step size collapsed) at t_bar = "
                       f"{tfail:.6g} (period {tfail / T:.0f}) at w_bar = {omega:g}")
        elif status == TOO_MANY_STEPS:
            message = (f"more than {max_steps} steps by t_bar = {tfail:.6g}: the tolerances "
                       f"rtol={rtol:g}, atol={atol:g} may be too tight")
        tgrid = (transient + store_from + np.arange(K * M + 1) / M) * T if store else None
        cdict = {"accepted_steps": int(counters[0]), "rejected_steps": int(counters[1]),
                 "rhs_evaluations": int(counters[2]), "events": int(counters[3])}
        if status != OK:
            cdict["fail_time"] = float(tfail)
        ms = []
        if status == OK:
            ms = [mesh_stats(stats[m], float(counters[5]), periods * T, gap_is_time=True)
                  for m in range(len(system.meshes))]
        mono = z[ns:].reshape(-1, ns).T.copy() if tangents is not None else None
        npc = periods if n_poincare is None else int(min(n_poincare, periods))
        return RunResult(
            status=status, message=message, omega=float(omega), method=self.name,
            periods=int(periods), transient=int(transient), poincare=poinc[periods - npc:],
            time=tgrid, series=grid[::Ms // M] if store else None, final_state=z[:ns].copy(),
            stats={k: ms[0][k] for k in PAIR_STAT_KEYS} if ms else {}, mesh_stats=ms,
            options={"rtol": rtol, "atol": atol,
                     "samples_per_period": int(options.samples_per_period)}, counters=cdict,
            lyapunov=float(trace[-1]) if (lyapunov and status == OK) else None,
            lyapunov_trace=trace if lyapunov else None, monodromy=mono, wall_time_s=wall,
            period_time=T)
