"""The one result type of every integrator (numerics layer).

:class:`RunResult` is one integration of one system at one operating point;
:class:`LaneRun` is a batch of lanes (the RK4 lanes of a sweep chunk), from which
:meth:`LaneRun.result` gives each lane's :class:`RunResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import stats_layout as SL

#: status codes
OK, BLOWUP, TOO_MANY_STEPS, TANGENT_FAILED = 0, 1, 2, 3
STATUS_TEXT = {OK: "ok", BLOWUP: "blew up", TOO_MANY_STEPS: "too many steps",
               TANGENT_FAILED: "tangent vector failed"}


def mesh_stats(raw: np.ndarray, samples: float, span_time: float | None = None,
               gap_is_time: bool = False) -> dict:
    """The statistics of one mesh from its raw accumulator row (see :mod:`stats_layout`).

    ``samples``: number of samples behind the sums; with ``gap_is_time`` the gap/back entries
    are times, divided by ``span_time`` (the kept time) to give fractions."""
    cnt = samples
    mean = raw[SL.S_SUM] / cnt
    var = max(raw[SL.S_SUM2] / cnt - mean * mean, 0.0)
    if gap_is_time:
        gap = raw[SL.S_GAP] / span_time if span_time > 0 else 0.0
        back = raw[SL.S_BACK] / span_time if span_time > 0 else 0.0
    else:
        gap, back = raw[SL.S_GAP] / cnt, raw[SL.S_BACK] / cnt
    fmean = raw[SL.S_FSUM] / cnt
    dmean = raw[SL.S_DSUM] / cnt
    return {"y_mean": float(mean), "y_rms": float(math.sqrt(raw[SL.S_SUM2] / cnt)),
            "y_std": float(math.sqrt(var)), "y_max": float(raw[SL.S_MAX]),
            "y_min": float(raw[SL.S_MIN]), "y_ptp": float(raw[SL.S_MAX] - raw[SL.S_MIN]),
            "y_dot_max": float(raw[SL.S_YDMAX]), "y_dot_min": float(raw[SL.S_YDMIN]),
            "contact_loss_fraction": float(gap), "back_contact_fraction": float(back),
            "force_mean": float(fmean),
            "force_rms": float(math.sqrt(max(raw[SL.S_FSUM2] / cnt, 0.0))),
            "force_max": float(raw[SL.S_FMAX]), "force_min": float(raw[SL.S_FMIN]),
            "dte_mean": float(dmean),
            "dte_rms": float(math.sqrt(max(raw[SL.S_DSUM2] / cnt, 0.0))),
            "dte_max": float(raw[SL.S_DMAX]), "dte_min": float(raw[SL.S_DMIN]),
            "impacts_drive": float(raw[SL.S_IMP_DRIVE]),
            "impacts_back": float(raw[SL.S_IMP_BACK]),
            "impact_velocity_max": float(raw[SL.S_IMP_VMAX]),
            "contact_force_mean": float(raw[SL.S_CSUM] / cnt),
            "contact_force_rms": float(math.sqrt(max(raw[SL.S_CSUM2] / cnt, 0.0))),
            "contact_force_max": float(raw[SL.S_CMAX]),
            "contact_force_min": float(raw[SL.S_CMIN]),
            "compression_mean": float(raw[SL.S_PSUM] / cnt)}


def series_mesh_stats(system, omega: float, time: np.ndarray, states: np.ndarray) -> list[dict]:
    """The statistics of :func:`mesh_stats` computed from a sampled series instead of the
    kernels' accumulators: ``time`` (n,) and ``states`` (n, n_state) over the kept window,
    each sample weighted equally. The reference integrator uses it, and the tests compare the
    kernels' running sums against it. Impacts are the samples where a mesh leaves the gap
    (|y| <= 1) onto a flank, with |y'| at that sample."""
    out = []
    for m, law in enumerate(system.meshes):
        iy = system.mesh_state_index(m)
        wm = system.mesh_omega(m, omega)
        y, yd = states[:, iy], states[:, iy + 1]
        F = law.force(time, y, yd, wm)
        C = law.contact_force(y, F)
        P = law.compression(y)
        d = y + law.error_value(time, wm)
        mode = np.where(y > 1.0, 1, np.where(y < -1.0, -1, 0))
        left = (mode[:-1] == 0) & (mode[1:] != 0)
        drive = left & (mode[1:] > 0)
        back = left & (mode[1:] < 0)
        v = np.abs(yd[1:][left])
        out.append({"y_mean": float(y.mean()), "y_rms": float(np.sqrt(np.mean(y * y))),
                    "y_std": float(y.std()), "y_max": float(y.max()), "y_min": float(y.min()),
                    "y_ptp": float(np.ptp(y)), "y_dot_max": float(yd.max()),
                    "y_dot_min": float(yd.min()),
                    "contact_loss_fraction": float(np.mean(np.abs(y) <= 1.0)),
                    "back_contact_fraction": float(np.mean(y < -1.0)),
                    "force_mean": float(F.mean()), "force_rms": float(np.sqrt(np.mean(F * F))),
                    "force_max": float(F.max()), "force_min": float(F.min()),
                    "dte_mean": float(d.mean()), "dte_rms": float(np.sqrt(np.mean(d * d))),
                    "dte_max": float(d.max()), "dte_min": float(d.min()),
                    "impacts_drive": float(drive.sum()), "impacts_back": float(back.sum()),
                    "impact_velocity_max": float(v.max()) if v.size else 0.0,
                    "contact_force_mean": float(C.mean()),
                    "contact_force_rms": float(np.sqrt(np.mean(C * C))),
                    "contact_force_max": float(C.max()), "contact_force_min": float(C.min()),
                    "compression_mean": float(P.mean())})
    return out


#: the statistics of the first mesh that a one-mesh result reports at its top level
PAIR_STAT_KEYS = ("y_mean", "y_rms", "y_std", "y_max", "y_min", "y_ptp", "y_dot_max",
                  "y_dot_min", "contact_loss_fraction", "back_contact_fraction")


@dataclass
class RunResult:
    """One integration of a system over ``transient + periods`` common periods T.

    Attributes
    ----------
    status : int
        0 ok, 1 blew up, 2 too many steps, 3 the tangent vector failed.
    message : str
        What went wrong (empty when ok).
    omega : float
        w_bar of the reference mesh [-].
    method : str
        The integrator's registry name.
    periods, transient : int
        Periods T kept and discarded.
    poincare : (K, n_state) array
        States at t = (transient + k) T (the last K of the kept periods).
    time, series : arrays or None
        The kept time series (times [t_bar], states) when stored.
    final_state : (n_state,) array
    stats : dict
        The first mesh's statistics (y_rms, y_ptp, contact_loss_fraction, ...), units of b.
    mesh_stats : list of dict
        Every mesh's statistics, including the mesh force (units of k_m b), the dynamic
        transmission error (units of b) and the impacts.
    options : dict
        The integrator's settings.
    counters : dict
        Steps, rejected steps, right-hand-side evaluations, events, ...
    lyapunov : float or None
        Largest Lyapunov exponent [1/t_bar].
    lyapunov_trace : array or None
        Its running estimate after each kept period.
    monodromy : (n_state, k) array or None
        Tangent vectors carried without renormalisation (e.g. the monodromy matrix).
    wall_time_s : float
    period_time : float
        The common period T [t_bar].
    """

    status: int
    message: str
    omega: float
    method: str
    periods: int
    transient: int
    poincare: np.ndarray
    time: np.ndarray | None
    series: np.ndarray | None
    final_state: np.ndarray
    stats: dict
    mesh_stats: list
    options: dict
    counters: dict = field(default_factory=dict)
    lyapunov: float | None = None
    lyapunov_trace: np.ndarray | None = None
    monodromy: np.ndarray | None = None
    wall_time_s: float = 0.0
    period_time: float = math.nan

    @property
    def ok(self) -> bool:
        return self.status == OK

    @property
    def poincare_time(self) -> np.ndarray:
        n = self.poincare.shape[0]
        return (self.transient + self.periods - n + np.arange(1, n + 1)) * self.period_time


@dataclass
class LaneRun:
    """Many lanes integrated together (arrays with a leading lane axis)."""

    method: str
    omegas: np.ndarray
    periods: int
    transient: int
    final: np.ndarray            # (L, n_state)
    poincare: np.ndarray         # (L, K, n_state)
    raw_stats: np.ndarray        # (L, n_mesh, NSTAT_MESH)
    samples: float               # samples behind the sums
    status: np.ndarray           # (L,)
    fail_time: np.ndarray        # (L,) [t_bar]
    lyapunov: np.ndarray | None  # (L,)
    lyapunov_trace: np.ndarray | None
    series: np.ndarray | None
    split_steps: np.ndarray      # (L,)
    options: dict
    period_times: np.ndarray     # (L,) T of each lane
    wall_time_s: float = 0.0

    def __len__(self) -> int:
        return self.final.shape[0]

    def public_options(self) -> dict:
        """The settings a result reports: the steps per period T only where they differ from
        the steps per shortest period (trains whose T spans several excitation cycles)."""
        out = {k: v for k, v in self.options.items() if k != "series_from"}
        if out.get("steps_per_period_T") == out.get("steps_per_period"):
            out.pop("steps_per_period_T", None)
        return out

    def mesh_stats(self, i: int) -> list[dict] | None:
        if self.status[i] != OK:
            return None
        return [mesh_stats(self.raw_stats[i, m], self.samples)
                for m in range(self.raw_stats.shape[1])]

    def message(self, i: int) -> str:
        if self.status[i] == OK:
            return ""
        tf = float(self.fail_time[i])
        T = float(self.period_times[i])
        if self.status[i] == BLOWUP:
            return (f"blew up (|state| > 1e8 b) by t_bar = {tf:.6g}, period "
                    f"{tf / T:.0f}")
        return f"the tangent vector failed by t_bar = {tf:.6g} (period {tf / T:.0f})"

    def result(self, i: int) -> RunResult:
        ms = self.mesh_stats(i)
        N = self.options.get("steps_per_period_T", 0)
        T = float(self.period_times[i])
        t = None
        if self.series is not None:
            t0 = self.transient + self.options.get("series_from", 0)
            t = (t0 + np.arange(self.series.shape[1]) / N) * T
        return RunResult(
            status=int(self.status[i]), message=self.message(i), omega=float(self.omegas[i]),
            method=self.method, periods=self.periods, transient=self.transient,
            poincare=self.poincare[i], time=t,
            series=None if self.series is None else self.series[i], final_state=self.final[i],
            stats={} if ms is None else {k: ms[0][k] for k in PAIR_STAT_KEYS},
            mesh_stats=[] if ms is None else ms, options=self.public_options(),
            counters={"steps": (self.periods + self.transient) * N,
                      "split_steps_kept": int(self.split_steps[i])},
            lyapunov=None if self.lyapunov is None else float(self.lyapunov[i]),
            lyapunov_trace=None if self.lyapunov_trace is None else self.lyapunov_trace[i],
            wall_time_s=self.wall_time_s, period_time=T)
