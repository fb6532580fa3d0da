"""Rich notebook views of results (interface layer): a small summary table and the figure, as
HTML (the figure inlined as a PNG) and as PNG.

:class:`geardyn.Response` shows itself this way in Jupyter (``_repr_html_``, ``_repr_png_``);
a sweep or study Dataset keeps xarray's own view, and :func:`view` gives its rich one::

    ds = geardyn.sweep("paper", speed=(4000, 30000, 120))
    geardyn.view(ds)          # table + bifurcation diagram (a notebook cell shows it)
    geardyn.view(ds).plot()   # the matplotlib Figure
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections import Counter

#: resolution of the figures in the views [dots per inch]
DPI = 80


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return buf.getvalue()


def _fmt(v, spec=".4g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else format(v, spec)
    return html.escape(str(v))


def _table(rows) -> str:
    body = "".join(f"<tr><th style='text-align:left;padding-right:1em'>{html.escape(k)}</th>"
                   f"<td style='text-align:left'>{v}</td></tr>" for k, v in rows)
    return f"<table class='geardyn-summary'>{body}</table>"


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f"<img src='data:image/png;base64,{data}' alt='{html.escape(alt)}' "
            "style='max-width:100%'>")


# ---- a single operating point ------------------------------------------------------------------
def response_rows(resp) -> list[tuple[str, str]]:
    """The summary table of a :class:`geardyn.Response` (label, HTML-escaped value)."""
    from .analysis.classify import impact_regime
    s = resp.summary
    where = f"w_bar = {resp.omega:.6g}"
    if resp.speed_rpm is not None:
        where += f", n1 = {resp.speed_rpm:.6g} rpm"
    rows = [("case", _fmt(resp.model.name)), ("operating point", html.escape(where)),
            ("classification", f"<b>{html.escape(resp.classification)}</b>")]
    if resp.lyapunov is not None:
        rows.append(("largest Lyapunov exponent",
                     f"{_fmt(resp.lyapunov)} /t_bar ({_fmt(s['lyapunov_per_period'])} per "
                     "period T)"))
    tables = s.get("meshes") or [{"name": resp.model.system.meshes[0].name, **{
        k: s[k] for k in ("y_rms", "y_ptp", "contact_loss_fraction")},
        **resp.mesh_quantities(0),
        "impact_regime": impact_regime(s["contact_loss_fraction"], s["back_contact_fraction"])}]
    for row in tables:
        tag = f" ({row['name']})" if len(tables) > 1 else ""
        rows += [(f"impact regime{tag}", _fmt(row["impact_regime"])),
                 (f"y rms / peak-to-peak{tag}", f"{_fmt(row['y_rms'])} / "
                  f"{_fmt(row['y_ptp'])} b"),
                 (f"contact loss{tag}",
                  f"{100 * row['contact_loss_fraction']:.1f} % of the time")]
        if "dynamic_factor" in row:
            rows.append((f"dynamic factor K_v{tag}", _fmt(row["dynamic_factor"])))
        if "dte_ptp_um" in row:
            rows.append((f"DTE peak-to-peak{tag}", f"{_fmt(row['dte_ptp_um'])} um"))
        if "force_max_N" in row:
            rows.append((f"mesh force{tag}", f"{_fmt(row['force_min_N'])} .. "
                         f"{_fmt(row['force_max_N'])} N"))
    rows.append(("run", html.escape(f"{resp.method}, {resp.periods} periods kept after "
                                    f"{resp.transient}, {resp.wall_time_s:.2f} s")))
    return rows


def response_png(resp) -> bytes:
    """The four diagrams of :meth:`geardyn.Response.plot` as PNG bytes."""
    return _png(resp.plot())


def response_html(resp) -> str:
    """The summary table and the figure of a :class:`geardyn.Response` as HTML."""
    return (f"<div class='geardyn-response'>{_table(response_rows(resp))}"
            f"{_img(response_png(resp), 'the four diagrams')}</div>")


# ---- sweeps and studies ---------------------------------------------------------------------------
def _is_response(obj) -> bool:
    """A :class:`geardyn.Response` (told by what it carries, so that this module need not import
    the analysis that makes it: the Response's own views import this module)."""
    return (callable(getattr(obj, "_repr_html_", None)) and hasattr(obj, "mesh_stats")
            and hasattr(obj, "classification") and hasattr(obj, "poincare"))


def _is_sweep(ds) -> bool:
    return hasattr(ds, "data_vars") and "poincare_y" in ds.data_vars and "value" in ds.dims


def sweep_rows(ds) -> list[tuple[str, str]]:
    """The summary table of a sweep or study Dataset."""
    x = ds["value"]
    name = x.attrs.get("long_name") or x.attrs.get("name", "value")
    units = x.attrs.get("units", "")
    u = f" {units}" if units and units not in ("1", "-") else ""
    vals = x.values
    rows = [("case", _fmt(ds.attrs.get("case", ""))),
            ("swept", html.escape(f"{name}: {vals.min():.6g} to {vals.max():.6g}{u}, "
                                  f"{vals.size} points")),
            ("directions", html.escape(", ".join(str(d) for d in ds["direction"].values)))]
    if "variant" in ds.dims:
        vname = ds["variant"].attrs.get("name", "variant")
        rows.append(("variants", html.escape(
            f"{vname} = " + ", ".join(f"{v:g}" for v in ds["variant"].values))))
    counts = Counter(str(c) for c in ds["classification"].values.ravel())
    rows.append(("classifications", html.escape(", ".join(
        f"{k}: {n}" for k, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))))))
    run = [str(ds.attrs[k]) for k in ("method", "periods") if k in ds.attrs]
    if run:
        rows.append(("run", html.escape(f"{run[0]}, {' '.join(run[1:])} periods kept per point"
                                        if len(run) > 1 else run[0])))
    return rows


class SweepView:
    """The rich view of a sweep or study Dataset (:func:`view`): ``_repr_html_`` (table and
    bifurcation diagram), ``_repr_png_``, :meth:`plot` (the Figure)."""

    def __init__(self, ds):
        self.ds = ds

    def plot(self, fig=None):
        """The bifurcation diagram (:func:`geardyn.plots.sweep.plot_bifurcation`)."""
        from .plots.sweep import plot_bifurcation
        return plot_bifurcation(self.ds, fig=fig)

    def _repr_png_(self) -> bytes:
        return _png(self.plot())

    def _repr_html_(self) -> str:
        return (f"<div class='geardyn-sweep'>{_table(sweep_rows(self.ds))}"
                f"{_img(self._repr_png_(), 'bifurcation diagram')}</div>")

    def __repr__(self) -> str:
        return f"SweepView({self.ds.attrs.get('case', '')!r}, {self.ds.sizes['value']} points)"


def view(result):
    """A rich notebook view of a result: a :class:`geardyn.Response` (itself), or a sweep or
    study Dataset of :func:`geardyn.sweep` / :func:`geardyn.study` (a :class:`SweepView`)."""
    from .errors import GeardynError
    if _is_sweep(result):
        return SweepView(result)
    if _is_response(result):  # its own view (this module's response_html / response_png)
        return result
    raise GeardynError(f"view() takes a geardyn.Response or a sweep Dataset, got "
                       f"{type(result).__name__}")
