"""The data of the explorer's four diagrams, from a :class:`geardyn.Response` (no web framework
here): the same quantities as :func:`geardyn.plots.response.plot_response` draws (the seed
paper's Figs. 2-6), for one mesh."""

from __future__ import annotations

import math

import numpy as np

from ..analysis.classify import impact_regime
from ..analysis.spectrum import amplitude_spectrum

#: periods of the time history shown, and the spectrum's range in mesh orders
LAST_PERIODS = 10
MAX_ORDER = 4.0
#: a train's time history spans whole periods T (its Poincare section's period, many mesh
#: cycles), so that a period-n response shows as repeating: TRAIN_PERIODS of them while they
#: hold at most MAX_TIME_CYCLES cycles of the mesh shown, else one; a T longer than that: the
#: last LAST_PERIODS mesh cycles (a part of T, said in the title)
TRAIN_PERIODS = 2
MAX_TIME_CYCLES = 200
#: the label of a response whose apparent period still drifts (simulate's ``settled: false``)
NOT_SETTLED = "not settled"
#: points of the phase portrait sent to the page (every k-th sample beyond that)
MAX_PORTRAIT_POINTS = 20000


def time_window(system, mesh: int = 0, last_periods: int = LAST_PERIODS) -> tuple[int, int]:
    """(periods T, cycles of mesh ``mesh``) of the time history shown: a pair's last
    ``last_periods`` periods (one cycle each); a train's last :data:`TRAIN_PERIODS` periods T
    (or one) within :data:`MAX_TIME_CYCLES` cycles, else (0, ``last_periods``) cycles."""
    cycles = int(system.meshes[mesh].cycles)
    if cycles == 1:
        return last_periods, last_periods
    for n in (TRAIN_PERIODS, 1):
        if n * cycles <= MAX_TIME_CYCLES:
            return n, n * cycles
    return 0, last_periods


def time_title(system, mesh: int = 0, last_periods: int = LAST_PERIODS) -> str:
    """The time history's title: what its window spans (the samples at t = k T are dotted)."""
    n, shown = time_window(system, mesh, last_periods)
    cycles = int(system.meshes[mesh].cycles)
    if cycles == 1:
        return f"(a) time history, last {n} periods"
    name = system.meshes[mesh].name
    if n:
        return f"(a) time history, last {n} period{'s' if n > 1 else ''} T = {shown} cycles of {name}"
    return f"(a) time history, last {shown} cycles of {name} (T = {cycles} cycles)"


def label(resp) -> str:
    """The result's label: its classification, and :data:`NOT_SETTLED` where the apparent
    period of its Poincare samples still drifts (simulate's settling check: classified
    non-periodic, ``settled: false``)."""
    if resp.diagnostics.get("settled") is False:
        return f"{resp.classification} ({NOT_SETTLED})"
    return resp.classification


def diagram_data(resp, mesh: int = 0, last_periods: int = LAST_PERIODS,
                 max_order: float = MAX_ORDER) -> dict:
    """``{"time": {x, y}, "spectrum": {x, y}, "phase": {x, y}, "poincare": {x, y}}`` of mesh
    ``mesh`` (an index): (a) y/b over the window of :func:`time_window` (a pair's last
    ``last_periods`` periods, a train's last periods T; x in cycles of the mesh from the start
    of the window), with ``"section"`` {x, y}: its samples at t = k T (the Poincare samples in
    the window), (b) the amplitude spectrum of y/b (mean removed) against frequency / mesh
    frequency up to ``max_order``, (c) the phase portrait y/b, dy/dt_bar over the stored series,
    (d) the Poincare samples (y/b, dy/dt_bar) at t = k T, and
    ``"poincare_window"``: the Poincare map's axis limits ((x0, x1), (y0, y1)), a window around
    a single point as :func:`geardyn.plots.response.poincare_window` draws it."""
    system = resp.model.system
    iy, iv = resp.mesh_columns(mesh)
    T = resp.mesh_period
    M = resp.samples_per_period
    stored = resp.series_periods or resp.periods
    cycles = system.meshes[mesh].cycles
    n_T, shown = time_window(system, mesh, last_periods)
    n_last = min(n_T * M if n_T else shown * M // cycles, stored * M) + 1
    t = resp.time[-n_last:]
    Y, YD = resp.states[:, iy], resp.states[:, iv]
    P = resp.poincare
    tp = np.asarray(resp.poincare_time, dtype=float)
    eps = 1e-9 * T
    in_window = (tp >= t[0] - eps) & (tp <= t[-1] + eps)
    order, amp = amplitude_spectrum(Y[:-1], M)
    order = order / cycles
    sel = order <= max_order
    step = max(1, math.ceil(Y.size / MAX_PORTRAIT_POINTS))
    from ..plots.response import poincare_window
    window = poincare_window(P[:, iy], P[:, iv], Y, YD)
    if window is None:
        window = (_padded(P[:, iy]), _padded(P[:, iv]))
    return {
        "time": {"x": (t - t[0]) / (T / cycles), "y": Y[-n_last:]},
        "section": {"x": (tp[in_window] - t[0]) / (T / cycles), "y": P[in_window, iy]},
        "spectrum": {"x": order[sel], "y": amp[sel]},
        "phase": {"x": Y[::step], "y": YD[::step]},
        "poincare": {"x": P[:, iy], "y": P[:, iv]},
        "poincare_window": window,
    }


def _padded(v, pad: float = 0.05) -> tuple[float, float] | None:
    """(low, high) of the finite values of ``v`` widened by ``pad`` of their range."""
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    d = pad * (hi - lo) or max(1e-3, 1e-3 * abs(lo))
    return lo - d, hi + d


def point_summary(resp, mesh: int = 0) -> dict:
    """What the page says about a run: classification (and ``label``: :func:`label`), period,
    largest Lyapunov exponent [1/t_bar] and per period T, the impact regime, rms and
    peak-to-peak of y [b], contact-loss fraction, the operating point (w_bar, rpm), and
    ``engineering``: the mesh's quantities of :meth:`geardyn.Response.mesh_quantities`
    (dynamic factor K_v; DTE [um] and mesh force [N] of a physical case)."""
    st = resp.mesh_stats[mesh] if resp.mesh_stats else resp.stats
    lyap = resp.lyapunov
    return {
        "classification": resp.classification,
        "label": label(resp),
        "period": resp.period,
        "lyapunov": lyap,
        "lyapunov_per_period": None if lyap is None else lyap * resp.mesh_period,
        "impact_regime": impact_regime(st["contact_loss_fraction"], st["back_contact_fraction"]),
        "y_rms": st["y_rms"], "y_ptp": st["y_ptp"],
        "contact_loss_fraction": st["contact_loss_fraction"],
        "back_contact_fraction": st["back_contact_fraction"],
        "omega": resp.omega, "speed_rpm": resp.speed_rpm,
        "settled": resp.diagnostics.get("settled"),
        "transient_needed": resp.diagnostics.get("transient_needed"),
        "transient": resp.transient,
        "engineering": resp.mesh_quantities(mesh),
    }
