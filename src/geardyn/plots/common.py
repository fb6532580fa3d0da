"""Helpers of every figure: a new Figure, exact secondary axes, titles that fit the figure,
values with their units."""

from __future__ import annotations

import numpy as np


def new_figure(fig=None, figsize=(11, 8)):
    """``fig`` itself, or (None) a new constrained-layout Figure of ``figsize`` [in]."""
    if fig is None:
        from matplotlib.figure import Figure
        fig = Figure(figsize=figsize, layout="constrained")
    return fig


def scaled_axis(ax, which: str, factor: float, label: str):
    """A secondary axis of ``ax`` showing its x (``which="x"``, on top) or y (``"y"``, on the
    right) values times ``factor``: the exact linear conversion both ways (e.g. units of b to
    um, factor b * 1e6; rpm to w_bar, factor w_bar per rpm). Returns the secondary axis."""
    factor = float(factor)
    if not (factor > 0 and np.isfinite(factor)):
        raise ValueError(f"scaled_axis needs a finite factor > 0, got {factor!r}")
    functions = (lambda v: np.asarray(v, dtype=float) * factor,
                 lambda v: np.asarray(v, dtype=float) / factor)
    if which == "x":
        sec = ax.secondary_xaxis("top", functions=functions)
        sec.set_xlabel(label)
    elif which == "y":
        sec = ax.secondary_yaxis("right", functions=functions)
        sec.set_ylabel(label)
    else:
        raise ValueError(f"which must be 'x' or 'y', got {which!r}")
    return sec


def fit_title(text: str, fig, fontsize: float = 11) -> str:
    """``text`` with each line wrapped at spaces so that it fits the width of ``fig`` at
    ``fontsize`` points (a conservative 0.62 em per character of the default sans-serif
    font)."""
    import textwrap
    width_pt = fig.get_figwidth() * 72.0 * 0.96
    chars = max(20, int(width_pt / (0.62 * fontsize)))
    return "\n".join(textwrap.fill(line, chars, break_long_words=False) or line
                     for line in text.split("\n"))


def display_unit(values, unit) -> tuple[float, str]:
    """(factor, unit) in which to show ``values`` given in ``unit``: lengths [m] below 1 mm in um,
    below 1 m in mm (the largest |value| decides, one unit for them all); anything else as
    given, ``""`` for a dimensionless quantity (``-``, ``1``)."""
    unit = "" if unit in (None, "-", "1") else str(unit)
    if unit == "m":
        top = max((abs(float(v)) for v in values), default=0.0)
        if 0 < top < 1e-3:
            return 1e6, "um"
        if 0 < top < 1:
            return 1e3, "mm"
    return 1.0, unit


def value_texts(values, unit) -> list[str]:
    """Each of ``values`` [``unit``] as text with its unit (:func:`display_unit`): 2e-05 and
    0.000125 m read ``20 um`` and ``125 um``; a dimensionless value is the number alone."""
    factor, shown = display_unit(values, unit)
    return [f"{float(v) * factor:.6g}" + (f" {shown}" if shown else "") for v in values]


# ---- sweeps, studies and maps: what their axes say -------------------------------------------
def axis_label(ds) -> str:
    """The label of a sweep's swept value (``value``: w_bar, the input speed, a key)."""
    a = ds["value"].attrs
    name, units = a.get("name", "value"), a.get("units", "")
    if name == "omega":
        return "w_bar = w / wn"
    if name == "speed_rpm":
        body = train_input(ds)
        return f"input speed ({body}) [rpm]" if body else "driving-gear speed n1 [rpm]"
    return f"{name} [{units}]" if units and units not in ("-", "1") else name


def train_input(ds) -> str | None:
    """The input body of a train's sweep (whose speed ``speed_rpm`` is), None for a pair."""
    import json
    try:
        train = json.loads(ds.attrs.get("config_json", "{}")).get("train")
    except ValueError:
        return None
    return train.get("input") if isinstance(train, dict) else None


def sweep_title(ds, extra=""):
    """A sweep figure's title: the case, the method, the kept periods."""
    return (f"{ds.attrs.get('case', '')}: {ds.attrs.get('method', '')} "
            f"{ds.attrs.get('periods', '')} periods{extra}")
