"""The figure of one operating point (:meth:`geardyn.Response.plot`): time history, spectrum,
phase portrait and Poincare map, as in the seed paper's Figs. 2-6."""

from __future__ import annotations

import math

import numpy as np

from .common import fit_title, new_figure, scaled_axis


def operating_point_label(resp) -> str:
    s = f"w_bar = {resp.omega:.5g}"
    if resp.speed_rpm is not None:
        who = (f"input '{resp.model.train.input}'" if getattr(resp.model, "is_train", False)
               else "driving gear")
        s += f", n1 = {resp.speed_rpm:.6g} rpm ({who})"
    return s


#: the most ticks on the x axes of the panels (and their um axes on top): a Poincare window's
#: labels such as "28.175" ran into each other at matplotlib's default density
MAX_X_TICKS = 5


def _few_ticks(axis) -> None:
    """At most :data:`MAX_X_TICKS` ticks on ``axis`` (an x axis or a secondary one) at round
    steps, without an offset."""
    from matplotlib.ticker import MaxNLocator, ScalarFormatter
    axis.set_major_locator(MaxNLocator(nbins=MAX_X_TICKS - 1, steps=[1, 2, 2.5, 5, 10]))
    fmt = axis.get_major_formatter()
    if isinstance(fmt, ScalarFormatter):
        fmt.set_useOffset(False)


def plot_response(resp, fig=None, ax=None, last_periods: int = 10, max_order: float = 4.0,
                  mesh=None):
    """Four panels as in the seed paper's Figs. 2-6: (a) time history of y over the last
    ``last_periods`` mesh cycles (of a pair: mesh periods, its period T; of a train: cycles of
    that mesh, several of which make one period T), (b) amplitude spectrum in multiples of the
    mesh frequency, (c) phase portrait y-y', (d) Poincare map; for a train one row of them per
    mesh (or only ``mesh``, a name or index), each mesh's y in its own b.

    ``ax``: four matplotlib Axes to draw into (any shape, e.g. from ``subplots(2, 2)``; one mesh
    only); otherwise the panels are made in ``fig`` (or a new Figure). Returns the Figure."""
    system = resp.model.system
    meshes = list(range(len(system.meshes))) if mesh is None else [resp._mesh(mesh)]
    one = len(system.meshes) == 1
    if ax is not None:
        axs = np.asarray(ax, dtype=object).ravel()
        if axs.size != 4 or len(meshes) != 1:
            raise ValueError(f"plot_response needs 4 Axes (one mesh), got {axs.size}")
        rows = [axs.reshape(2, 2)]
        fig = axs[0].figure
    else:
        if fig is None and not one:
            fig = new_figure(figsize=(16, 3.6 * len(meshes) + 1.0))
        fig = new_figure(fig)
        if one:
            rows = [fig.subplots(2, 2)]
        else:
            grid = fig.subplots(len(meshes), 4, squeeze=False)
            rows = [g.reshape(2, 2) for g in grid]
        engine = fig.get_layout_engine()
        if resp.model.physical is not None and hasattr(engine, "set") and \
                type(engine).__name__ == "ConstrainedLayoutEngine":
            engine.set(wspace=0.08)  # room between (a)'s um axis and (b)'s label
    for m, axs in zip(meshes, rows):
        _response_panels(resp, axs, m, last_periods, max_order, tag="" if one else
                         f"{system.meshes[m].name}: ")
        if not one:
            for a in np.ravel(axs):
                a.title.set_fontsize(9)
    extra = []
    if resp.lyapunov is not None:
        extra.append(f"largest Lyapunov exponent {resp.lyapunov:.3g} /t_bar")
    k01 = resp.diagnostics.get("zero_one_K")
    if k01 is not None and math.isfinite(k01):
        extra.append(f"0-1 test K = {k01:.2f}")
    opts = ", ".join(f"{k}={v:g}" for k, v in resp.options.items() if isinstance(v, (int, float)))
    fig.suptitle(fit_title(
        f"{resp.model.name}: {operating_point_label(resp)} -- {resp.classification}\n"
        + ", ".join(extra + [f"{resp.method} {opts}".strip()]), fig, 11), fontsize=11)
    return fig


def _response_panels(resp, axs, m, last_periods, max_order, tag=""):
    system = resp.model.system
    iy, iv = resp.mesh_columns(m)
    T = resp.mesh_period
    M = resp.samples_per_period
    # periods of the stored series: all kept ones, or the last ones of a long run
    stored = getattr(resp, "series_periods", None) or resp.periods
    # the last ``last_periods`` cycles of this mesh (a train's T spans several of them)
    # ... per period of the samples (T, or one cycle of a mesh with a mesh section)
    section = getattr(resp, "section_cycles", 1) or 1
    cycles = system.meshes[m].cycles / section
    train = getattr(resp.model, "is_train", False)
    n_last = min(int(last_periods * M // cycles), stored * M) + 1
    t = resp.time[-n_last:]
    Y, YD = resp.states[:, iy], resp.states[:, iv]
    y = Y[-n_last:]
    # physical cases: displacements also in um (y [b] x b [m] x 1e6) on secondary axes
    b = system.meshes[m].b
    b_um = None if b is None else b * 1e6
    ax = axs[0, 0]
    ax.plot((t - t[0]) / (T / cycles), y, lw=1.0, color="C0")
    for v in (-1, 1):
        ax.axhline(v, color="0.5", lw=0.7, ls="--")
    # the axis counts this mesh's cycles: a pair's are its periods T, a train's T has `cycles`
    ax.set_xlabel(f"time [cycles of mesh {system.meshes[m].name}]" if train else
                  "time [mesh periods]")
    ax.set_ylabel("y / b")
    if b_um is not None:
        scaled_axis(ax, "y", b_um, "y [um]")
    shown = round((n_last - 1) * cycles / M)
    per = f" ({cycles:g} per period T)" if section == 1 else ""  # a mesh section: cycles
    ax.set_title(f"{tag}(a) time history, last {shown} mesh cycles{per}"
                 if train else f"{tag}(a) time history, last {shown} periods")
    _few_ticks(ax.xaxis)
    ax = axs[0, 1]
    from ..analysis.spectrum import amplitude_spectrum
    order, amp = amplitude_spectrum(Y[:-1], M)
    # frequency over this mesh's own frequency
    order = order / cycles
    sel = order <= max_order
    ax.plot(order[sel], amp[sel], lw=1.0, color="C1")
    ax.set_xlabel("frequency / mesh frequency")
    ax.set_ylabel("amplitude of y / b")
    if b_um is not None:
        scaled_axis(ax, "y", b_um, "amplitude of y [um]")
    ax.set_title(f"{tag}(b) amplitude spectrum (mean removed)")
    ax.set_xlim(0, max_order)
    _few_ticks(ax.xaxis)
    ax = axs[1, 0]
    ax.plot(Y, YD, lw=0.5, color="C2")
    for v in (-1, 1):
        ax.axvline(v, color="0.5", lw=0.7, ls="--")
    ax.set_xlabel("y / b")
    ax.set_ylabel("dy/dt_bar")
    if b_um is not None:
        _few_ticks(scaled_axis(ax, "x", b_um, "y [um]").xaxis)
    _few_ticks(ax.xaxis)
    ax.set_title(f"{tag}(c) phase portrait, {stored} periods" + (" T" if train else ""))
    ax = axs[1, 1]
    P = resp.poincare
    ax.plot(P[:, iy], P[:, iv], ".", ms=4, color="C3")
    ax.set_xlabel("y / b")
    ax.set_ylabel("dy/dt_bar")
    if b_um is not None:
        _few_ticks(scaled_axis(ax, "x", b_um, "y [um]").xaxis)
    ax.set_title(f"{tag}(d) Poincare map, t = k T, {len(P)} samples")
    window = poincare_window(P[:, iy], P[:, iv], Y, YD)
    if window is not None:
        ax.set_xlim(*window[0])
        ax.set_ylim(*window[1])
        ax.ticklabel_format(useOffset=False)
    _few_ticks(ax.xaxis)


#: a Poincare sequence whose spread is below this fraction of the response's peak-to-peak is
#: drawn as one point (far below the size of a marker in the window below)
POINT_RTOL = 1e-3
#: half width of the window around a single Poincare point, as a fraction of the response's
#: peak-to-peak
POINT_WINDOW = 0.05


def poincare_window(py, pv, y, y_dot):
    """Axis limits ((x0, x1), (y0, y1)) for a Poincare map whose samples (``py``, ``pv``) are
    one point (a period-1 response): a window of +-``POINT_WINDOW`` times the peak-to-peak of
    the response (``y``, ``y_dot``) centred on the point. None when the samples are spread
    (the axes' own limits then fit them)."""
    py, pv = np.asarray(py, dtype=float), np.asarray(pv, dtype=float)
    if py.size == 0 or not (np.all(np.isfinite(py)) and np.all(np.isfinite(pv))):
        return None
    sy = float(np.ptp(y)) if np.size(y) else 0.0
    sv = float(np.ptp(y_dot)) if np.size(y_dot) else 0.0
    scale = max(sy, sv)
    if not np.isfinite(scale):
        return None
    tiny = 1e-12 * max(1.0, float(np.max(np.abs(py))), float(np.max(np.abs(pv))))
    if max(np.ptp(py), np.ptp(pv)) > max(POINT_RTOL * scale, tiny):
        return None
    x0, v0 = float(np.mean(py)), float(np.mean(pv))
    dx = max(POINT_WINDOW * sy, 1e-3)
    dv = max(POINT_WINDOW * sv, 1e-3)
    return (x0 - dx, x0 + dx), (v0 - dv, v0 + dv)
