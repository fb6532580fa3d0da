"""Figures of multi-start sweeps (``geardyn.sweep(..., starts=K)``): the bifurcation diagram
and the frequency response with every attractor in its own colour (one colour per track: the
same attractor followed along the sweep), and a strip with the number of coexisting attractors
per point."""

from __future__ import annotations

import numpy as np

from .basins import attractor_colour
from .common import new_figure
from .common import axis_label
from .common import sweep_title as _title


def _tracks(ds):
    """(track ids (n, A), n_attractors (n,)) of the sweep's one direction."""
    tr = ds["attractor_track"].values[0]
    n_att = ds["n_attractors"].values[0]
    return tr, n_att


def _strip(ax, ds):
    x = ds["value"].values
    n_att = ds["n_attractors"].values[0]
    ax.step(x, n_att, where="mid", color="k", lw=1.0)
    ax.fill_between(x, 0, n_att, step="mid", color="0.75")
    div = ds["diverged_share"].values[0] if "diverged_share" in ds else None
    if div is not None and np.any(div > 0):
        ax.plot(x[div > 0], np.full(int((div > 0).sum()), 0.5), "x", color="C3", ms=4,
                label="some starts diverged")
        ax.legend(loc="upper left", fontsize=7)
    ax.set_ylim(0, max(1, int(n_att.max())) + 0.5)
    ax.set_yticks(range(0, int(max(1, n_att.max())) + 1))
    ax.set_ylabel("attractors", fontsize=9)
    ax.grid(alpha=0.3, axis="y")


def _legend_tracks(ax, tracks, max_entries: int = 12):
    from matplotlib.lines import Line2D
    ids = sorted({int(t) for t in np.ravel(tracks) if t >= 0})
    handles = [Line2D([], [], ls="none", marker="o", ms=5, color=attractor_colour(t),
                      label=f"attractor {t}") for t in ids[:max_entries]]
    if handles:
        ax.legend(handles=handles, loc="best", fontsize=7, ncol=2 if len(handles) > 6 else 1)


def plot_bifurcation(ds, fig=None):
    """Poincare y of each attractor's representative start against the swept value, one
    colour per attractor track, and the coexistence strip. Returns the Figure."""
    fig = new_figure(fig, figsize=(9, 6.5))
    ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(4, 1))
    x = ds["value"].values
    tr, n_att = _tracks(ds)
    Y = ds["attractor_poincare_y"].values[0]            # (n, A, S)
    share = ds["attractor_share"].values[0]
    for i in range(len(x)):
        for a in range(int(n_att[i])):
            ys = Y[i, a][np.isfinite(Y[i, a])]
            ms = 1.5 + 3.0 * float(share[i, a])
            ax.plot(np.full(ys.size, x[i]), ys, ls="none", marker="o", ms=ms, mew=0,
                    alpha=0.85, color=attractor_colour(int(tr[i, a])))
    for v in (-1, 1):
        ax.axhline(v, color="0.6", lw=0.6, ls=":")
    ax.set_ylabel("Poincare y / b")
    _legend_tracks(ax, tr)
    _strip(ax2, ds)
    ax2.set_xlabel(axis_label(ds))
    fig.suptitle(_title(ds, f", bifurcation diagram of every attractor ({ds.sizes['start']} "
                        "starts per point; marker size: basin share)"), fontsize=11)
    return fig


def plot_frequency_response(ds, fig=None):
    """rms and peak-to-peak of y of every attractor (one colour per track, marker size its
    basin share), and the coexistence strip. Returns the Figure."""
    fig = new_figure(fig, figsize=(9, 7.5))
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True, height_ratios=(3, 3, 1))
    x = ds["value"].values
    tr, n_att = _tracks(ds)
    rms = ds["attractor_y_rms"].values[0]
    ptp = ds["attractor_y_ptp"].values[0]
    share = ds["attractor_share"].values[0]
    for t in sorted({int(v) for v in np.ravel(tr) if v >= 0}):
        m = tr == t
        idx = np.nonzero(m.any(axis=1))[0]
        cols = np.argmax(m[idx], axis=1)
        c = attractor_colour(t)
        for ax, q in ((ax1, rms), (ax2, ptp)):
            line = np.full(len(x), np.nan)    # the line breaks where the track is absent
            line[idx] = q[idx, cols]
            ax.plot(x, line, color=c, lw=0.8, alpha=0.7)
            ax.scatter(x[idx], q[idx, cols], s=8 + 40 * share[idx, cols], color=c, zorder=3)
    ax1.set_ylabel("rms of y / b")
    ax2.set_ylabel("peak-to-peak of y / b")
    _legend_tracks(ax1, tr)
    _strip(ax3, ds)
    ax3.set_xlabel(axis_label(ds))
    fig.suptitle(_title(ds, ", frequency response of every attractor (marker size: basin "
                        "share)"), fontsize=11)
    return fig
