"""The reference: ``scipy.integrate.solve_ivp`` restarted at every gap crossing (``scipy``).

Slow, and independent of geardyn's integrators: it uses the same compiled right-hand side in
fixed contact modes per segment, with ``events`` on the boundaries |y_m| = 1 of every mesh; each
segment ends at a crossing, a friction switch or a period end.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ... import settings
from ...errors import ConfigError
from ..compiled import kernels
from ..result import BLOWUP, OK, RunResult, series_mesh_stats
from .base import Capabilities, Integrator, Options, check_common, initial_state
from .adaptive import check_tolerances, stats_samples


@dataclass(frozen=True)
class ScipyOptions(Options):
    """rtol, atol: solve_ivp's tolerances; samples_per_period: output samples per period T;
    scipy_method: the solve_ivp method (DOP853 by default)."""

    rtol: float = settings.SCIPY["rtol"]
    atol: float = settings.SCIPY["atol"]
    samples_per_period: int = settings.SIMULATE["samples_per_period"]
    scipy_method: str = settings.SCIPY["scipy_method"]

    def validate(self):
        check_tolerances(self.rtol, self.atol)
        M = self.samples_per_period
        if isinstance(M, bool) or not (isinstance(M, (int, np.integer)) and M >= 1):
            raise ConfigError(f"samples_per_period must be a whole number >= 1, got {M!r}")
        if self.scipy_method not in ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"):
            raise ConfigError(f"scipy_method must be a solve_ivp method, got {self.scipy_method!r}")


class Scipy(Integrator):
    name = "scipy"
    description = "scipy's solve_ivp (DOP853) restarted at every crossing: a slow reference"
    capabilities = Capabilities(lanes=False, events=True, tangents=False, lyapunov=False,
                                sweeps=False)
    options_class = ScipyOptions

    def kernel_entries(self, lanes: int = 1, lyapunov: bool = False) -> tuple[str, ...]:
        return ("rhs_mode",)

    def run(self, system, omega, *, periods, transient, options, initial=None, store=True,
            lyapunov=False, tangents=None, n_poincare=None, progress=None,
            series_periods=None) -> RunResult:
        from scipy.integrate import solve_ivp

        if lyapunov:
            raise ConfigError("the scipy method does not compute Lyapunov exponents")
        if tangents is not None:
            raise ConfigError("the scipy method carries no tangent vectors")
        if series_periods is not None and series_periods != periods:
            raise ConfigError("the scipy method keeps the whole series (its statistics come from "
                              "it): series_periods does not apply")
        check_common(omega, periods, transient)
        t_start = time.perf_counter()
        mod, lay = kernels(system)
        q = initial_state(system, initial).copy()
        p = lay.pack(system, float(omega))
        T = system.period(float(omega))
        M = int(options.samples_per_period) * system.max_cycles  # per period T
        Ms = stats_samples(M)  # samples per period for the statistics (series: every k-th)
        ns = system.n_state
        nm = len(system.meshes)
        ys = [2 * m.dof for m in system.meshes]
        modes = np.array([mod.natural_mode(q[i]) for i in ys], dtype=np.int64)
        sgns = np.ones(nm)
        out = np.zeros(ns)

        def f(t, z):
            mod.rhs_mode(t, z, p, modes, sgns, 0, out)
            return out.copy()

        def make_event(m, bound):
            def ev(t, z):
                return z[ys[m]] - bound
            ev.terminal = True
            return ev

        poinc = np.zeros((periods, ns))
        times, states = [], []
        nfev = 0
        nev = 0
        t = 0.0
        total = periods + transient
        status, message = OK, ""
        for k in range(total):
            t_end = (k + 1) * T
            keep = k >= transient
            t_eval_all = (k + np.arange(1, Ms + 1) / Ms) * T if (keep and store) else None
            if keep and store and k == transient:
                times.append(t)
                states.append(q.copy())
            while True:
                # friction signs constant over the segment up to the next switch
                mod.friction_signs(t + 1e-9 * T, p, sgns)
                t_seg_end = min(t_end, mod.next_friction_switch(t, p))
                te = None
                if t_eval_all is not None:
                    te = t_eval_all[(t_eval_all > t) & (t_eval_all <= t_seg_end * (1 + 1e-15))]
                    te = np.clip(te, t, t_seg_end)
                # only arm the events that leave each mesh's current mode
                evs, owners = [], []
                for m in range(nm):
                    if modes[m] == 1:
                        e = make_event(m, 1.0)
                        e.direction = -1.0
                        evs.append(e)
                        owners.append(m)
                    elif modes[m] == -1:
                        e = make_event(m, -1.0)
                        e.direction = 1.0
                        evs.append(e)
                        owners.append(m)
                    else:
                        e1 = make_event(m, 1.0)
                        e1.direction = 1.0
                        e2 = make_event(m, -1.0)
                        e2.direction = -1.0
                        evs += [e1, e2]
                        owners += [m, m]
                sol = solve_ivp(f, (t, t_seg_end), q, method=options.scipy_method,
                                rtol=options.rtol, atol=options.atol, t_eval=te, events=evs,
                                dense_output=False)
                nfev += sol.nfev
                if te is not None and sol.t.size:
                    times.extend(sol.t.tolist())
                    states.extend(sol.y.T.tolist())
                if sol.status == 1:  # an event: the first that fired
                    first, fm = None, -1
                    for i, e in enumerate(evs):
                        if sol.t_events[i].size and (first is None or sol.t_events[i][0] < first):
                            first = float(sol.t_events[i][0])
                            fm = i
                    t = first
                    q = sol.y_events[fm][0].copy()
                    nev += 1
                    m = owners[fm]
                    modes[m] = (1 if q[ys[m]] > 0 else -1) if modes[m] == 0 else 0
                    if t >= t_end * (1 - 1e-15):
                        t = t_end
                        break
                    continue
                if sol.status != 0:
                    status, message = BLOWUP, f"solve_ivp failed at t_bar = {t:g}: {sol.message}"
                    break
                q = sol.y[:, -1].copy()
                t = t_seg_end
                if t >= t_end * (1 - 1e-15):
                    t = t_end
                    break
            if status != OK:
                break
            if not np.all(np.abs(q) < 1e8):
                status, message = BLOWUP, f"the solution blew up by t_bar = {t:.6g}"
                break
            if keep:
                poinc[k - transient] = q
            if progress is not None:
                progress(k + 1, total)
        tt = np.array(times) if store else None
        ss = np.array(states) if store else None
        stats, ms = {}, []
        if store and status == OK:
            ms = series_mesh_stats(system, omega, tt[1:], ss[1:])
            stats = dict(ms[0])
        if store:  # the series at M samples per period
            tt, ss = tt[::Ms // M], ss[::Ms // M]
        npc = periods if n_poincare is None else int(min(n_poincare, periods))
        return RunResult(
            status=status, message=message, omega=float(omega), method=self.name,
            periods=int(periods), transient=int(transient), poincare=poinc[periods - npc:],
            time=tt, series=ss, final_state=q, stats=stats, mesh_stats=ms,
            options={"rtol": options.rtol, "atol": options.atol,
                     "scipy_method": options.scipy_method,
                     "samples_per_period": int(options.samples_per_period)},
            counters={"rhs_evaluations": int(nfev), "events": nev},
            wall_time_s=time.perf_counter() - t_start, period_time=T)
