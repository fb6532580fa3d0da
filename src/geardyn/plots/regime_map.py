"""The figure of a regime map (:func:`geardyn.sweep.regime_map`): the impact regime of every
grid point as a colour, hatched where the response is not periodic, with contour lines of one
quantity (``map.png``)."""

from __future__ import annotations

import numpy as np

from ..analysis.classify import IMPACT_REGIMES
from .common import fit_title, new_figure

#: impact regimes in the order of their colour codes (classify's order of severity, then
#: failed points), with their colours
REGIMES = tuple(zip(IMPACT_REGIMES + ("failed",),
                    ("#cfe3f3", "#b9dfb0", "#f6c667", "#e0605a", "#9a9a9a"), strict=True))
HATCH = "///"
NOT_PERIODIC = "not periodic (quasi-periodic, chaotic or non-periodic)"


def _edges(c) -> np.ndarray:
    """Cell edges around the centres ``c`` (midway between neighbours, the end cells
    symmetric about their centre)."""
    c = np.asarray(c, dtype=float)
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _unit(units: str) -> str:
    return "-" if units in ("", "1", "-") else units


def axis_label(coord) -> str:
    """``w_bar = w / wn [-]``, ``driving-gear speed n1 [rpm]`` or ``KEY [units]``."""
    a = coord.attrs
    name = a.get("name", coord.name)
    if name == "omega":
        return "w_bar = w / wn [-]"
    if name == "speed_rpm":
        return f"{a.get('long_name', 'speed')} [rpm]"
    return f"{name} [{_unit(a.get('units', ''))}]"


def regime_codes(ds) -> np.ndarray:
    """(value, param) index into :data:`REGIMES` of every point; for a train the worst regime
    over its meshes (the codes are in the order of severity)."""
    names = [r for r, _ in REGIMES]

    def codes(var):
        reg = np.asarray(var.values, dtype=object)
        return np.vectorize(lambda r: names.index(str(r)) if str(r) in names else len(names) - 1,
                            otypes=[float])(reg)
    meshes = mesh_regimes(ds)
    if meshes:
        return np.max([codes(ds[v]) for v in meshes], axis=0)
    return codes(ds["impact_regime"])


def mesh_regimes(ds) -> list[str]:
    """The impact-regime variables of a train's meshes (``impact_regime_<mesh>``); empty for a
    pair."""
    from ..sweep.schema import train_meshes
    return [f"impact_regime_{m}" for m in train_meshes(ds, "impact_regime")]


def not_periodic(ds) -> np.ndarray:
    """(value, param) True where the point's classification is not period-n (and it did not
    fail)."""
    k = np.asarray(ds["classification"].values, dtype=object).astype(str)
    return ~np.char.startswith(k, "period-") & (k != "failed")


def plot_regime_map(ds, quantity: str | None = None, fig=None, ax=None):
    """The impact regime over the grid (no-contact / no-impact / single-sided / double-sided,
    grey where a point failed; for a train the worst of its meshes), hatched where the response is not
    periodic, and labelled contour lines of
    ``quantity`` (default: ``dynamic_factor`` for a physical case, ``y_rms`` otherwise; for a
    train its largest value over the meshes). Returns the Figure."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.collections import PatchCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    from ..sweep.schema import default_quantity
    q = quantity or default_quantity(ds)
    if ax is None:
        fig = new_figure(fig, figsize=(8.5, 6.5))
        ax = fig.subplots()
    fig = ax.figure
    x, y = ds["value"].values, ds["param"].values
    xe, ye = _edges(x), _edges(y)
    codes = regime_codes(ds)
    cmap = ListedColormap([c for _, c in REGIMES])
    norm = BoundaryNorm(np.arange(len(REGIMES) + 1) - 0.5, len(REGIMES))
    ax.pcolormesh(xe, ye, codes.T, cmap=cmap, norm=norm, shading="flat")
    hatched = np.argwhere(not_periodic(ds))
    if hatched.size:
        rects = [Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j])
                 for i, j in hatched]
        ax.add_collection(PatchCollection(rects, facecolor="none", edgecolor="0.2",
                                          hatch=HATCH, linewidth=0))
    var = ds[q]
    units = _unit(var.attrs.get("units", ""))
    values = var.values
    over = ""
    if "mesh" in var.dims:
        values = np.nanmax(var.transpose("value", "param", "mesh").values, axis=-1)
        over = ", largest over the meshes"
    Z = np.ma.masked_invalid(np.asarray(values, dtype=float))
    # the three regimes of a loaded mesh always; no-contact (an unloaded mesh that never
    # touches) where it occurs
    handles = [Patch(facecolor=c, edgecolor="0.4", label=r) for r, c in REGIMES[1:4]]
    if np.any(codes == 0):
        handles.insert(0, Patch(facecolor=REGIMES[0][1], edgecolor="0.4", label=REGIMES[0][0]))
    if np.any(codes == len(REGIMES) - 1):
        handles.append(Patch(facecolor=REGIMES[-1][1], edgecolor="0.4", label="failed"))
    handles.append(Patch(facecolor="white", edgecolor="0.2", hatch=HATCH, label=NOT_PERIODIC))
    qlabel = f"{q} [{units}]{over}"
    if Z.count() >= 4 and float(Z.max() - Z.min()) > 0:
        cs = ax.contour(x, y, Z.T, levels=8, colors="k", linewidths=0.8)
        u = "" if units == "-" else f" {units}"
        ax.clabel(cs, fmt=lambda v: f"{v:.3g}{u}", fontsize=7, inline=True)
        handles.append(Line2D([], [], color="k", lw=0.8, label=f"contours of {qlabel}"))
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_xlabel(axis_label(ds["value"]))
    ax.set_ylabel(axis_label(ds["param"]))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    a = ds.attrs
    first = {"omega": "w_bar", "speed_rpm": "speed"}.get(ds["value"].attrs.get("name"), "value")
    worst = " (the worst of its meshes)" if mesh_regimes(ds) else ""
    title = (f"{a.get('case', '')}: impact regime{worst} over {first} x "
             f"{ds['param'].attrs.get('name', 'param')} ({a.get('direction', '')}, "
             f"{a.get('method', '')}, {a.get('periods', '')} periods); contours: {qlabel}")
    fig.suptitle(fit_title(title, fig, 10), fontsize=10)
    return fig
