"""Figures of sweeps and studies (:mod:`geardyn.sweep`): bifurcation diagrams, frequency
responses, phase portraits."""

from __future__ import annotations

import numpy as np

from .attractors import plot_bifurcation as plot_attractors_bifurcation
from .attractors import plot_frequency_response as plot_attractors_response
from .common import axis_label, new_figure, sweep_title as _title, value_texts  # noqa: F401

STYLE = {"independent": {"color": "k", "marker": ".", "ls": "-"},
         "up": {"color": "C0", "marker": ".", "ls": "-"},
         "down": {"color": "C3", "marker": "x", "ls": "--"}}


def _variant_texts(ds) -> list[str]:
    """A study's values of its varied key, each with the key's unit (``20 um``)."""
    return value_texts(ds["variant"].values, ds["variant"].attrs.get("units"))


def plot_bifurcation(ds, fig=None, ax=None):
    """Poincare samples of y against the swept value, the directions told apart (one panel per
    variant of a study, one per mesh of a train; a multi-start sweep: every attractor,
    :mod:`geardyn.plots.attractors`). Returns the Figure."""
    if "attractor" in ds.dims and "variant" not in ds.dims and ax is None:
        return plot_attractors_bifurcation(ds, fig=fig)
    if "variant" in ds.dims:
        fig = new_figure(fig, figsize=(9, 2.6 * ds.sizes["variant"] + 1))
        axs = fig.subplots(ds.sizes["variant"], 1, sharex=True, squeeze=False)[:, 0]
        vname = ds["variant"].attrs.get("name", "variant")
        for i, ax_ in enumerate(axs):
            sub = ds.isel(variant=i)
            plot_bifurcation(sub, fig=fig, ax=ax_)
            ax_.set_title(f"{vname} = {_variant_texts(ds)[i]}", fontsize=10)
            if i < len(axs) - 1:
                ax_.set_xlabel("")  # the panels share x: one label, under the last
        return fig
    meshes = _meshes(ds)
    if ax is None and meshes:  # a train: a panel per mesh
        fig = new_figure(fig, figsize=(9, 2.4 * len(meshes) + 1.4))
        axs = fig.subplots(len(meshes), 1, sharex=True, squeeze=False)[:, 0]
        fig.suptitle(_title(ds, ", bifurcation diagram (Poincare y of each mesh)"),
                     fontsize=11)
        for i, (ax_, mesh) in enumerate(zip(axs, meshes)):
            _bifurcation_panel(ds, ax_, f"poincare_y_{mesh}", f"Poincare y_{mesh} / b")
            ax_.set_title(f"mesh '{mesh}'" + (" (the reference mesh)" if i == 0 else ""),
                          fontsize=10)
            if i < len(axs) - 1:
                ax_.set_xlabel("")
        return fig
    if ax is None:
        fig = new_figure(fig, figsize=(9, 5.5))
        ax = fig.subplots()
        fig.suptitle(_title(ds, ", bifurcation diagram (Poincare y)"), fontsize=11)
    _bifurcation_panel(ds, ax, "poincare_y", "Poincare y / b")
    return fig if fig is not None else ax.figure


def _meshes(ds) -> list[str]:
    from ..sweep.schema import train_meshes
    return train_meshes(ds)


def _bifurcation_panel(ds, ax, var: str, ylabel: str) -> None:
    x = ds["value"].values
    several = ds.sizes["direction"] > 1
    for di, d in enumerate(ds["direction"].values):
        Y = ds[var].values[di]
        st = STYLE.get(str(d), STYLE["independent"])
        X = np.broadcast_to(x[:, None], Y.shape)
        # with two directions the first is drawn larger and behind: where both sweeps agree its
        # colour rims the second's points, where they differ (hysteresis) each shows alone
        ms, alpha = (5.0, 0.4) if several and di == 0 else (2.2, 0.9)
        ax.plot(X.ravel(), Y.ravel(), ls="none", marker="o", ms=ms,
                mew=0, color=st["color"], alpha=alpha)
        ax.plot([], [], ls="none", marker="o", ms=5, color=st["color"], label=str(d))
    for v in (-1, 1):
        ax.axhline(v, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel(axis_label(ds))
    ax.set_ylabel(ylabel)
    if ds.sizes["direction"] > 1:
        ax.legend(loc="best", fontsize=8)


def plot_frequency_response(ds, fig=None, quantity: str | None = None):
    """rms and peak-to-peak of y against the swept value: up and down (hysteresis), one curve
    per variant of a study (the seed paper's Figs. 7 and 8), or one per mesh of a train. With
    ``quantity`` (a variable of the dataset: ``dte_ptp_um``, ``force_max_N``,
    ``dynamic_factor``, ...) that one instead, a curve per mesh for a train (a multi-start
    sweep: every attractor, :mod:`geardyn.plots.attractors`). Returns the Figure."""
    if quantity is not None and quantity not in ("y_rms", "y_ptp"):
        return _plot_quantity(ds, quantity, fig)
    if "attractor" in ds.dims and "variant" not in ds.dims:
        return plot_attractors_response(ds, fig=fig)
    fig = new_figure(fig, figsize=(9, 6.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    x = ds["value"].values
    if "variant" in ds.dims:
        vname = ds["variant"].attrs.get("name", "variant")
        for i, v in enumerate(_variant_texts(ds)):
            sub = ds.isel(variant=i)
            for di, d in enumerate(sub["direction"].values):
                ls = STYLE.get(str(d), STYLE["independent"])["ls"]
                lab = f"{vname} = {v}" + (f" ({d})" if sub.sizes["direction"] > 1 else "")
                ax1.plot(x, sub["y_rms"].values[di], ls=ls, color=f"C{i}", lw=1.2, label=lab)
                ax2.plot(x, sub["y_ptp"].values[di], ls=ls, color=f"C{i}", lw=1.2)
    elif _meshes(ds):  # a train: a curve per mesh (and direction)
        several = ds.sizes["direction"] > 1
        for mi, mesh in enumerate(_meshes(ds)):
            for di, d in enumerate(ds["direction"].values):
                st = STYLE.get(str(d), STYLE["independent"])
                lab = f"mesh {mesh}" + (f" ({d})" if several else "")
                ax1.plot(x, ds[f"y_rms_{mesh}"].values[di], color=f"C{mi}", ls=st["ls"],
                         marker=st["marker"], ms=3, lw=1.0, label=lab)
                ax2.plot(x, ds[f"y_ptp_{mesh}"].values[di], color=f"C{mi}", ls=st["ls"],
                         marker=st["marker"], ms=3, lw=1.0)
    else:
        for di, d in enumerate(ds["direction"].values):
            st = STYLE.get(str(d), STYLE["independent"])
            ax1.plot(x, ds["y_rms"].values[di], color=st["color"], ls=st["ls"], marker=st["marker"],
                     ms=3, lw=1.0, label=str(d))
            ax2.plot(x, ds["y_ptp"].values[di], color=st["color"], ls=st["ls"],
                     marker=st["marker"], ms=3, lw=1.0)
    ax1.set_ylabel("rms of y / b")
    ax2.set_ylabel("peak-to-peak of y / b")
    ax2.set_xlabel(axis_label(ds))
    ax1.legend(loc="best", fontsize=8)
    fig.suptitle(_title(ds, ", frequency response"), fontsize=11)
    return fig


def _plot_quantity(ds, q: str, fig=None):
    fig = new_figure(fig, figsize=(9, 4.8))
    ax = fig.subplots()
    x = ds["value"].values
    var = ds[q]
    meshes = list(ds["mesh"].values) if "mesh" in var.dims else [None]
    variants = _variant_texts(ds) if "variant" in ds.dims else [None]
    vname = ds["variant"].attrs.get("name", "variant") if "variant" in ds.dims else None
    c = 0
    for vi, v in enumerate(variants):
        sub = var.isel(variant=vi) if v is not None else var
        for mesh in meshes:
            sm = sub.sel(mesh=mesh) if mesh is not None else sub
            for di, d in enumerate(ds["direction"].values):
                st = STYLE.get(str(d), STYLE["independent"])
                parts = ([f"{vname} = {v}"] if v is not None else []) + \
                    ([f"mesh {mesh}"] if mesh is not None else []) + \
                    ([str(d)] if ds.sizes["direction"] > 1 or (v is None and mesh is None)
                     else [])
                ax.plot(x, sm.values[di], ls=st["ls"], marker=st["marker"], ms=3, lw=1.0,
                        color=f"C{c}" if (v is not None or mesh is not None) else st["color"],
                        label=", ".join(parts))
            c += 1
    units = var.attrs.get("units", "")
    ax.set_ylabel(f"{var.attrs.get('long_name', q)}" + (f" [{units}]" if units not in ("", "1")
                                                         else ""), fontsize=9)
    ax.set_xlabel(axis_label(ds))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(_title(ds, f", {q}"), fontsize=11)
    return fig


def plot_dynamic_factor_of_sweep(ds, fig=None):
    """``dynamic_factor.png`` of a speed sweep of a ``[geometry]`` case: the computed K_v of
    each direction beside ISO 6336-1 method B's (``dynamic_factor_iso6336``), with ISO's
    resonance speed n_E1 and main resonance range. Returns the Figure."""
    from .dynamic_factor import plot_dynamic_factor
    fig = new_figure(fig, figsize=(9, 5))
    ax = fig.add_subplot()
    iso = ds["dynamic_factor_iso6336"]
    kv = {f"model (computed, {d})": ds["dynamic_factor"].values[i]
          for i, d in enumerate(ds["direction"].values)}
    rng = iso.attrs.get("main_resonance_range_rpm")
    plot_dynamic_factor(ds["speed_rpm"].values, kv, iso.values, ax=ax,
                        resonance_speed_rpm=iso.attrs.get("resonance_speed_n_E1_rpm"),
                        main_resonance_rpm=None if rng is None else tuple(rng))
    ax.set_title(f"{ds.attrs.get('case', '')}: dynamic factor, the model and ISO 6336-1 "
                 f"method B\n(deviations: {iso.attrs.get('deviations', '')})", fontsize=9)
    return fig


def plot_phase_portraits(responses, name: str, values, fig=None, last_periods: int = 50,
                         unit: str | None = None):
    """One phase portrait (y, y') per value (the seed paper's Fig. 9, one per backlash), with the
    Poincare samples; each panel titled with its value and unit (``unit``: that of the config
    key ``name``, by default the case's). ``responses``: :class:`geardyn.Response` objects.
    Returns the Figure."""
    if unit is None:
        from ..model.operating_point import param_units
        unit = param_units(responses[0].model, name)
    texts = value_texts(values, unit)
    n = len(responses)
    ncol = min(n, 3)
    nrow = -(-n // ncol)
    fig = new_figure(fig, figsize=(4.2 * ncol, 3.8 * nrow))
    axs = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    for ax, r, v in zip(axs, responses, texts):
        M = r.samples_per_period
        k = min(last_periods, r.periods) * M + 1
        ax.plot(r.y[-k:], r.y_dot[-k:], lw=0.5, color="C2")
        ax.plot(r.poincare[:, 8], r.poincare[:, 9], ".", ms=3, color="C3")
        for b in (-1, 1):
            ax.axvline(b, color="0.6", lw=0.6, ls=":")
        K = r.diagnostics.get("zero_one_K")
        ks = f", K = {K:.2f}" if K is not None and np.isfinite(K) else ""
        ax.set_title(f"{name} = {v}: {r.classification}{ks}", fontsize=9)
        ax.set_xlabel("y / b")
        ax.set_ylabel("dy/dt_bar")
    for ax in axs[n:]:
        ax.set_visible(False)
    r0 = responses[0]
    where = f"w_bar = {r0.omega:.5g}" + (f", n1 = {r0.speed_rpm:.6g} rpm"
                                         if r0.speed_rpm is not None else "")
    fig.suptitle(f"{r0.model.name}: phase portraits at {where}", fontsize=11)
    return fig
