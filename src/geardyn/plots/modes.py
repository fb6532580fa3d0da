"""The Campbell (interference) diagram of :class:`geardyn.modes.Modes` (interface layer)."""

from __future__ import annotations

import numpy as np


def plot_campbell(modes, ax=None):
    """Natural frequencies [Hz] (horizontal lines) against the input speed [rpm], the
    excitation orders as rays through the origin (one ray for the orders at one frequency), the
    resonances (crossings, once each) marked. Returns the Axes."""
    if ax is None:
        from matplotlib.figure import Figure
        fig = Figure(figsize=(9, 6), layout="constrained")
        ax = fig.subplots()
    lo, hi = modes.speed_range
    n = np.linspace(lo, hi, 2)
    fmax = float(np.max(modes.frequency_hz)) * 1.15
    for i, f in enumerate(modes.frequency_hz):
        ax.axhline(f, color="C0", lw=1.0)
        ax.text(lo + 0.99 * (hi - lo), f, f"{i + 1}: {f:.0f} Hz", va="bottom", ha="right",
                fontsize=7, color="C0")
    for k, o in enumerate(modes.rays):       # orders at one frequency: one ray, all named
        ax.plot(n, o["cycles_per_rev"] * n / 60.0, color=f"C{1 + k % 8}", lw=0.9, ls="--",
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
