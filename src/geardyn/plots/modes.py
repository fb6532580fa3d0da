"""The Campbell (interference) diagram of :class:`geardyn.modes.Modes` (interface layer)."""

from __future__ import annotations

import re

import numpy as np

#: font size [pt] of the mode labels at the right end of the natural-frequency lines
LABEL_FONTSIZE = 7
#: the lines of a mesh's harmonics 1, 2, 3, ... (and of a torque order: ``TORQUE_STYLE``)
HARMONIC_STYLES = ("--", "-.", ":", (0, (8, 3)))
TORQUE_STYLE = (0, (3, 1, 1, 1, 1, 1))


def ray_colors(n: int) -> list:
    """``n`` distinct colours for the excitation rays, none the blue (``C0``) of the mode lines:
    the other nine of the default cycle while they suffice, else the 18 of ``tab20`` that are
    not blue, else ``n`` evenly spaced hues of ``hsv`` (all distinct, less easy to tell apart:
    the rays' line styles then help)."""
    from matplotlib import colormaps
    from matplotlib.colors import to_rgba
    if n <= 9:
        return [to_rgba(f"C{i}") for i in range(1, n + 1)]
    if n <= 18:
        tab = colormaps["tab20"].colors
        return [to_rgba(c) for c in tab[2:2 + n]]
    return [to_rgba(c) for c in colormaps["hsv"](np.arange(n) / n)]


def ray_style(ray: dict):
    """The line style of a ray: by the mesh harmonic of its first order (``h x mesh ...``:
    :data:`HARMONIC_STYLES`), a torque order dash-dot-dot (:data:`TORQUE_STYLE`)."""
    m = re.match(r"(\d+) x mesh", ray["orders"][0] if ray.get("orders") else ray["name"])
    if m is None:
        return TORQUE_STYLE
    h = int(m.group(1))
    return HARMONIC_STYLES[(h - 1) % len(HARMONIC_STYLES)]


def spread_positions(values, gap: float, lo: float, hi: float) -> np.ndarray:
    """Positions as near ``values`` as the rule allows that are at least ``gap`` apart, in the
    values' order, within ``[lo, hi]`` where there is room (labels of close lines moved apart:
    each group of too-close labels is centred on its lines). Returns them in the input order."""
    v = np.asarray(values, dtype=float)
    order = np.argsort(v, kind="stable")
    # clusters of labels closer than the gap, each spread about its centre, merged until none
    # overlaps the next
    groups = [[float(v[i])] for i in order]
    pos = [g[0] for g in groups]
    merged = True
    while merged:
        merged = False
        i = 0
        while i < len(groups) - 1:
            top_i = pos[i] + gap * (len(groups[i]) - 1)
            if pos[i + 1] - top_i < gap * (1 - 1e-9):
                groups[i] += groups.pop(i + 1)
                pos.pop(i + 1)
                pos[i] = float(np.mean(groups[i])) - gap * (len(groups[i]) - 1) / 2
                merged = True
            else:
                i += 1
    out = np.concatenate([p + gap * np.arange(len(g)) for p, g in zip(pos, groups)])
    # within [lo, hi] where the whole stack fits: shift it as one
    if out.size and out[-1] > hi:
        out -= out[-1] - hi
    if out.size and out[0] < lo and out[-1] + (lo - out[0]) <= hi:
        out += lo - out[0]
    result = np.empty_like(out)
    result[order] = out
    return result


def _label_gap(ax, fmax: float) -> float:
    """The height of a mode label (1.3 lines of :data:`LABEL_FONTSIZE`) in data units of
    frequency on ``ax`` (y from 0 to ``fmax``), from the axes' height in the figure; the
    constrained layout later shrinks the axes a little, hence the margin of 1/0.85."""
    fig = ax.figure
    height_pt = ax.get_position().height * fig.get_figheight() * 72.0 * 0.85
    return 1.3 * LABEL_FONTSIZE / max(height_pt, 1.0) * fmax


def plot_campbell(modes, ax=None):
    """Natural frequencies [Hz] (horizontal lines) against the input speed [rpm], the
    excitation orders as rays through the origin (one ray for the orders at one frequency), the
    resonances (crossings, once each) marked. Each ray has its own colour (:func:`ray_colors`),
    its line style tells the mesh harmonic; the labels of close modes are moved apart, with a
    leader to their line. Returns the Axes."""
    if ax is None:
        from matplotlib.figure import Figure
        fig = Figure(figsize=(9, 6), layout="constrained")
        ax = fig.subplots()
    lo, hi = modes.speed_range
    n = np.linspace(lo, hi, 2)
    freqs = np.asarray(modes.frequency_hz, dtype=float)
    fmax = float(np.max(freqs)) * 1.15
    gap = _label_gap(ax, fmax)
    ys = spread_positions(freqs, gap, 0.0, fmax - gap)
    trans = ax.get_yaxis_transform()  # x in axes fraction, y in Hz
    for i, (f, y) in enumerate(zip(freqs, ys)):
        ax.axhline(f, color="C0", lw=1.0)
        moved = abs(y - f) > 0.05 * gap
        ax.annotate(f"{i + 1}: {f:.0f} Hz", xy=(0.99, f), xycoords=trans, xytext=(0.99, y),
                    textcoords=trans, va="bottom", ha="right", fontsize=LABEL_FONTSIZE,
                    color="C0", gid=f"mode-label-{i + 1}",
                    arrowprops=dict(arrowstyle="-", color="C0", lw=0.5) if moved else None)
    colors = ray_colors(len(modes.rays))
    for k, o in enumerate(modes.rays):       # orders at one frequency: one ray, all named
        ax.plot(n, o["cycles_per_rev"] * n / 60.0, color=colors[k], lw=0.9, ls=ray_style(o),
                label=o["name"])
    for r in modes.crossings:
        ax.plot(r["speed_rpm"], r["frequency_hz"], "o", ms=4, color="k")
    if modes.operating_speed_rpm is not None:
        ax.axvline(modes.operating_speed_rpm, color="k", lw=1.2, ls=":",
                   label=f"operating speed {modes.operating_speed_rpm:g} rpm")
    ax.set_xlim(lo, hi)
    ax.set_ylim(0, fmax)
    ax.set_xlabel("input speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"{modes.model.name}: Campbell diagram ({len(modes.crossings)} resonance "
                 "speeds marked)")
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    return ax
