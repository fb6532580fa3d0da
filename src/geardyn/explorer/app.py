"""The explorer's page: Panel widgets and Bokeh figures over the jobs of
:mod:`geardyn.explorer.jobs` (interface layer).

One :class:`Explorer` per browser session (or notebook cell). Every change of a control hands a
new job to the session's point worker (the running one is superseded); the figures are
updated on the page's own thread (the Bokeh document's next tick on a server; at once, then
pushed, in a notebook)."""

from __future__ import annotations

import argparse
import collections
import html
import io
import math
import sys
import threading
import traceback
from functools import partial

import numpy as np
import panel as pn
import param
from bokeh.events import Tap
from bokeh.models import ColumnDataSource, Range1d, Span
from bokeh.plotting import figure

from ..errors import ConfigError, GeardynError
from ..numerics import integrators
from . import controls as C
from . import export, jobs
from .diagrams import MAX_ORDER, NOT_SETTLED, diagram_data, point_summary, time_title

#: CSS classes of the page's parts (the browser tests find them by these)
CSS = {"status": "geardyn-status", "classification": "geardyn-classification",
       "point": "geardyn-point", "details": "geardyn-details", "error": "geardyn-error",
       "speed": "geardyn-speed", "strip": "geardyn-strip", "strip-status": "geardyn-strip-status"}
#: names of the Bokeh models the browser tests read (the plotted data and the strip's marker)
SOURCES = ("time", "spectrum", "phase", "poincare")
#: the strip's colours: a point whose apparent period had settled (or had none), and one whose
#: Poincare samples repeat but still drift (classified non-periodic, ``settled`` 0)
STRIP_COLORS = {"settled": "black", "not settled": "#d62728"}
#: how often a server session applies the results of its jobs to the page [ms]
PAGE_POLL_MS = 100
WARMING = ("warming up: compiling the integrators (once per server start; the first start "
           "after an install takes about a minute)")



def _parse(flag: str, text: str, kind):
    try:
        return kind(str(text).strip())
    except argparse.ArgumentTypeError as e:
        raise ConfigError(f"argument --{flag}: {e}") from None


def _parse_field(label: str, text: str, kind):
    """A field of the page that is no CLI flag: ``label: <the same check's message>``."""
    try:
        return kind(str(text).strip())
    except argparse.ArgumentTypeError as e:
        raise ConfigError(f"{label}: {e}") from None


def _fmt(v, spec=".4g", none="-") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return none
    return format(v, spec)


class Explorer(pn.viewable.Viewer):
    """The interactive explorer of one case (:func:`geardyn.explore`).

    Shown in a notebook it is the same app as ``geardyn explore`` serves. Attributes for
    scripts: ``response`` (the last :class:`geardyn.Response`), ``strip`` (the bifurcation
    strip's :class:`~geardyn.explorer.jobs.StripResult`), ``model`` (the case with the
    controls' values); :meth:`set_point` moves the operating point."""

    strip_points = param.Integer(default=C.STRIP_POINTS, bounds=(2, 2000))

    def __init__(self, model, strip_points: int | None = None, **params):
        from ..model.config import load
        from ..model.params import Model
        super().__init__(**params)
        if strip_points is not None:
            self.strip_points = strip_points
        self.base = model if isinstance(model, Model) else load(model)
        self.model = self.base
        self.axis = C.speed_axis(self.base)
        self.response = None
        self._shown = None  # the arguments of the last _show_point
        self.strip = None
        self._doc = pn.state.curdoc
        self._server = bool(self._doc is not None and self._doc.session_context is not None)
        self._lock = threading.Lock()
        self._models: dict = {(): self.base}
        self._strip_key = None
        self._closed = False
        self._point_worker = jobs.LatestWorker("geardyn-explorer-point")
        self._strip_worker = jobs.LatestWorker("geardyn-explorer-strip")
        self._queue: collections.deque = collections.deque()
        self._poll = None
        self._build()
        if self._server:
            self._poll = pn.state.add_periodic_callback(self._drain, period=PAGE_POLL_MS)
            pn.state.on_session_destroyed(lambda ctx: self.close())
        self._start_warm_up()
        self._request_point()
        self._request_strip()

    # ---- the page --------------------------------------------------------------------------
    def _build(self) -> None:
        base, axis = self.base, self.axis
        point = C.default_point(base, axis)
        lo, hi = C.strip_range(base, axis, point)
        run = C.run_defaults(base)
        self.w_speed = pn.widgets.TextInput(name=axis.label, value=C.number_text(point),
                                            css_classes=[CSS["speed"]], width=300)
        self.w_slider = pn.widgets.FloatSlider(name="", start=lo, end=hi, value=point,
                                               step=(hi - lo) / 1000, width=300,
                                               show_value=False)
        self.w_method = pn.widgets.Select(name="method", options=list(integrators.names()),
                                          value=run["method"], width=300)
        self.w_periods = pn.widgets.TextInput(name="periods kept (periods T)",
                                              value=str(run["periods"]), width=145)
        self.w_transient = pn.widgets.TextInput(name="transient (periods T)",
                                                value=str(run["transient"]), width=145)
        self.controls = C.controls(base)
        self.w_params: dict = {}
        for c in self.controls:
            css = [f"geardyn-param-{c.key.replace('.', '-')}"]
            if c.choices is not None:
                w = pn.widgets.Select(name=c.label, options=list(c.choices), value=c.value,
                                      width=300, css_classes=css, description=c.help or None)
            else:
                w = pn.widgets.TextInput(name=c.label, value=c.value, width=300,
                                         css_classes=css, description=c.help or None)
            self.w_params[c.key] = w
        meshes = list(base.system.mesh_names)
        self.w_mesh = pn.widgets.Select(name="mesh (diagrams and keys)", options=meshes,
                                        value=meshes[0], width=300,
                                        visible=base.is_train, css_classes=["geardyn-mesh"])
        self.error = pn.pane.HTML("", css_classes=[CSS["error"]], visible=False,
                                  sizing_mode="stretch_width",
                                  styles={"color": "#a40000", "font-weight": "600"})
        self.status = pn.pane.HTML(WARMING if not jobs.is_warm() else "computing ...",
                                   css_classes=[CSS["status"]], sizing_mode="stretch_width")
        self.label = pn.pane.HTML("&nbsp;", css_classes=[CSS["classification"]],
                                  styles={"font-size": "1.6em", "font-weight": "600"})
        self.point_text = pn.pane.HTML("", css_classes=[CSS["point"]])
        self.details = pn.pane.HTML("", css_classes=[CSS["details"]],
                                    sizing_mode="stretch_width")
        unit = axis.unit if axis.name == "speed" else "w_bar"
        self.w_strip_lo = pn.widgets.TextInput(name=f"strip from ({unit})",
                                               value=C.number_text(lo), width=140)
        self.w_strip_hi = pn.widgets.TextInput(name=f"strip to ({unit})",
                                               value=C.number_text(hi), width=140)
        self.progress = pn.indicators.Progress(name="strip", value=0, max=self.strip_points,
                                               width=300, bar_color="primary")
        self.strip_status = pn.pane.HTML("", css_classes=[CSS["strip-status"]],
                                         sizing_mode="stretch_width")
        self.downloads = [
            pn.widgets.FileDownload(callback=self._config_file, filename="config.toml",
                                    label="config (TOML)", button_type="primary",
                                    css_classes=["geardyn-download-config"], width=145),
            pn.widgets.FileDownload(callback=self._response_png, filename="response.png",
                                    label="figure (PNG)", css_classes=["geardyn-download-figure"],
                                    width=145),
            pn.widgets.FileDownload(callback=self._strip_png, filename="bifurcation.png",
                                    label="strip (PNG)", css_classes=["geardyn-download-strip"],
                                    width=145),
            pn.widgets.FileDownload(callback=self._data_zip, filename="data.zip",
                                    label="data (zip)", css_classes=["geardyn-download-data"],
                                    width=145),
        ]
        self._figures()
        # the events
        self.w_speed.param.watch(lambda e: self._on_speed(), "value")
        self.w_slider.param.watch(self._on_slider, "value_throttled")
        for w in (self.w_method, self.w_periods, self.w_transient):
            w.param.watch(lambda e: self._request_point(), "value")
        for w in self.w_params.values():
            w.param.watch(lambda e: self._on_param(), "value")
        self.w_mesh.param.watch(lambda e: self._on_mesh(), "value")
        for w in (self.w_strip_lo, self.w_strip_hi):
            w.param.watch(lambda e: self._request_strip(), "value")
        self._show_mesh_controls()
        side = [pn.pane.HTML("<b>operating point</b>"), self.w_speed, self.w_slider,
                self.w_method, pn.Row(self.w_periods, self.w_transient),
                pn.pane.HTML("<b>parameters</b> (config keys; Enter applies)"), self.w_mesh]
        side += list(self.w_params.values())
        side += [pn.pane.HTML("<b>downloads</b>"), pn.Row(*self.downloads[:2]),
                 pn.Row(*self.downloads[2:])]
        title = html.escape(f"geardyn explorer: {base.name}")
        desc = html.escape(str(base.config.get("case", {}).get("description", "")))
        header = pn.Column(pn.pane.HTML(f"<h2 style='margin:4px 0'>{title}</h2>"
                                        f"<div style='color:#555'>{desc}</div>"),
                           sizing_mode="stretch_width")
        result = pn.Column(pn.Row(self.label, self.point_text), self.details, self.error,
                           self.status, sizing_mode="stretch_width")
        grid = pn.GridBox(*[pn.pane.Bokeh(f, sizing_mode="stretch_width")
                            for f in self.figs.values()], ncols=2, sizing_mode="stretch_width")
        strip = pn.Column(pn.Row(self.w_strip_lo, self.w_strip_hi, self.progress),
                          self.strip_status,
                          pn.pane.Bokeh(self.strip_fig, sizing_mode="stretch_width"),
                          sizing_mode="stretch_width")
        self._layout = pn.Column(
            header,
            pn.Row(pn.Column(*side, width=330),
                   pn.Column(result, grid, strip, sizing_mode="stretch_width"),
                   sizing_mode="stretch_width"),
            sizing_mode="stretch_width")

    def _figures(self) -> None:
        """The five figures. Every range is a Range1d with finite limits from the start (set
        from the data when they come): a range left to Bokeh's auto-ranging over a source that
        is still empty has no start or end, and BokehJS logs "could not set initial ranges"
        at every render until the first result."""
        self.sources = {k: ColumnDataSource({"x": [], "y": []}, name=f"geardyn-{k}")
                        for k in SOURCES}
        self.section_source = ColumnDataSource({"x": [], "y": []}, name="geardyn-time-section")
        specs = {
            "time": (self._time_title(self.base, 0), "time [mesh periods]", "y / b", "line"),
            "spectrum": ("(b) amplitude spectrum (mean removed)", "frequency / mesh frequency",
                         "amplitude of y / b", "line"),
            "phase": ("(c) phase portrait", "y / b", "dy/dt_bar", "line"),
            "poincare": ("(d) Poincare map, t = k T", "y / b", "dy/dt_bar", "scatter"),
        }
        self.figs = {}
        colors = {"time": "#1f77b4", "spectrum": "#ff7f0e", "phase": "#2ca02c",
                  "poincare": "#d62728"}
        for k, (title, xl, yl, kind) in specs.items():
            # the ranges are set from the data (the Poincare map's: a single point gets a
            # window around it, as in the saved figure); the spectrum's x is 0..MAX_ORDER
            x0 = (0.0, MAX_ORDER) if k == "spectrum" else (-1.0, 1.0)
            f = figure(title=title, height=260, sizing_mode="stretch_width",
                       tools="pan,wheel_zoom,box_zoom,reset,save", name=f"geardyn-plot-{k}",
                       css_classes=[f"geardyn-plot-{k}"], x_axis_label=xl, y_axis_label=yl,
                       x_range=Range1d(*x0), y_range=Range1d(-1.0, 1.0))
            if kind == "line":
                f.line("x", "y", source=self.sources[k], color=colors[k],
                       line_width=1.0 if k != "phase" else 0.6)
            else:
                f.scatter("x", "y", source=self.sources[k], color=colors[k], size=4)
            self.figs[k] = f
        # the time history's samples at t = k T: the Poincare section's instants
        self.figs["time"].scatter("x", "y", source=self.section_source, color="#d62728", size=5)
        ax = self.axis
        self.strip_source = ColumnDataSource({"x": [], "y": [], "c": [], "color": []},
                                             name="geardyn-strip")
        lo, hi = float(self.w_slider.start), float(self.w_slider.end)
        f = figure(title="bifurcation strip: Poincare samples of y (first mesh; red: not "
                   "settled); click to move the operating point", height=300,
                   sizing_mode="stretch_width",
                   tools="pan,wheel_zoom,box_zoom,reset,save", name="geardyn-plot-strip",
                   css_classes=["geardyn-plot-strip"], x_axis_label=ax.label,
                   y_axis_label="Poincare y / b", x_range=Range1d(lo, hi),
                   y_range=Range1d(-1.0, 1.0))
        f.scatter("x", "y", source=self.strip_source, size=2.5, color="color", alpha=0.6)
        self.strip_mark = Span(location=float(self.w_slider.value), dimension="height",
                               line_color="#ff7f0e", line_width=2, name="geardyn-strip-mark")
        f.add_layout(self.strip_mark)
        f.on_event(Tap, self._on_tap)
        self.strip_fig = f

    def __panel__(self):
        return self._layout

    def _time_title(self, model, mesh: int) -> str:
        b = model.system.meshes[mesh].b
        title = time_title(model.system, mesh)
        return title if b is None else f"{title}  (b = {b * 1e6:.4g} um)"

    # ---- scheduling on the page's thread ---------------------------------------------------
    def _on_page(self, fn) -> None:
        """Run ``fn`` where it may change the page's Bokeh models. On a server: queued, and run
        in order by the session's periodic callback (every ``PAGE_POLL_MS``, with the
        document's lock; the widgets' own callbacks run without it, and Bokeh's next-tick
        callbacks added from other threads can wait or run out of order behind Panel's holds
        of the document). In a notebook: at once, then pushed."""
        if self._closed:
            return
        if self._server:
            self._queue.append(fn)
        else:
            self._guarded(fn)
            try:
                pn.io.push_notebook(self._layout)
            except Exception:  # noqa: BLE001 - not shown in a notebook (yet)
                pass

    def _drain(self) -> None:
        while self._queue:
            self._guarded(self._queue.popleft())

    def _guarded(self, fn) -> None:
        try:
            fn()
        except Exception:  # noqa: BLE001 - a bug: on the console, never a broken page
            traceback.print_exc(file=sys.stderr)
            self._show_message("internal error while updating the page (see the server's "
                               "console)")

    def _start_warm_up(self) -> None:
        if jobs.is_warm():
            return
        method = self.w_method.value

        def warm():
            jobs.warm_up(self.base, method=method)
        threading.Thread(target=warm, name="geardyn-explorer-warm-up", daemon=True).start()

    # ---- events ------------------------------------------------------------------------------
    def _on_speed(self) -> None:
        self._request_point()
        try:
            v = _parse(self.axis.name, self.w_speed.value, _positive_float)
        except ConfigError:
            return
        self._on_page(partial(setattr, self.strip_mark, "location", v))
        if self.w_slider.start <= v <= self.w_slider.end and v != self.w_slider.value:
            self.w_slider.value = v

    def _on_slider(self, event) -> None:
        if event.new is not None:
            self.w_speed.value = C.number_text(float(event.new))

    def _on_tap(self, event) -> None:
        if event.x is None or not math.isfinite(event.x) or event.x <= 0:
            return
        self.w_speed.value = C.number_text(float(event.x))

    def _on_param(self) -> None:
        self._request_point()
        self._request_strip()

    def _on_mesh(self) -> None:
        self._show_mesh_controls()
        if self._shown is not None:  # the diagrams and the details of the chosen mesh
            self._on_page(partial(self._show_point, *self._shown))

    def _show_mesh_controls(self) -> None:
        mesh = self.w_mesh.value
        for c in self.controls:
            self.w_params[c.key].visible = c.mesh is None or c.mesh == mesh

    def set_point(self, value: float) -> None:
        """Move the operating point (rpm, or w_bar for a nondimensional case)."""
        self.w_speed.value = C.number_text(float(value))

    # ---- reading the controls ----------------------------------------------------------------
    def _changes(self) -> dict:
        return {c.key: self.w_params[c.key].value for c in self.controls
                if str(self.w_params[c.key].value).strip() != c.value}

    def _run_settings(self) -> tuple[float, str, int, int]:
        from ..commands.common import nonnegative_int, positive_int
        value = _parse(self.axis.name, self.w_speed.value, _positive_float)
        periods = _parse("periods", self.w_periods.value, positive_int)
        transient = _parse("transient", self.w_transient.value, nonnegative_int)
        return value, self.w_method.value, periods, transient

    def _model_for(self, changes: dict):
        key = tuple(changes.items())
        with self._lock:
            m = self._models.get(key)
        if m is None:
            m = C.apply(self.base, changes)
            with self._lock:
                if len(self._models) > 32:
                    self._models = {(): self.base}
                self._models[key] = m
        return m

    # ---- one operating point -----------------------------------------------------------------
    def _request_point(self) -> None:
        try:
            value, method, periods, transient = self._run_settings()
        except ConfigError as e:
            self._point_worker.cancel()
            self._show_error(str(e))
            return
        changes = self._changes()
        lyapunov = integrators.get(method).capabilities.lyapunov
        axis = self.axis

        def job(check):
            self._wait_warm(check)
            model = self._model_for(changes)
            check()
            self._on_page(partial(self._set_status, "computing ..."))
            first = jobs.run_point(model, axis, value, method, periods, transient, False, check)
            if not lyapunov:
                return model, first
            check()
            self._on_page(partial(self._show_point, model, first, True))
            return model, jobs.run_point(model, axis, value, method, periods, transient, True,
                                         check)

        self._point_worker.submit(job, self._point_done)
        self._set_status("computing ..." if jobs.is_warm() else WARMING)

    def _wait_warm(self, check) -> None:
        while not jobs._warm.wait(0.2):
            check()

    def _point_done(self, result) -> None:
        if isinstance(result, BaseException):
            self._on_page(partial(self._show_failure, result))
        else:
            model, res = result
            self._on_page(partial(self._show_point, model, res, False))

    def _show_failure(self, e: BaseException) -> None:
        if isinstance(e, GeardynError):
            self._show_error(str(e))
        else:
            sys.stderr.write(getattr(e, "explorer_traceback", "") or repr(e))
            self._show_error(f"internal error: {type(e).__name__}: {e} (see the server's "
                             "console)")

    def _show_error(self, message: str) -> None:
        self.error.object = html.escape(message)
        self.error.visible = True
        self.status.object = "refused: the last valid result is shown"

    def _show_message(self, message: str) -> None:
        self.status.object = html.escape(message)

    def _set_status(self, text: str) -> None:
        self.status.object = html.escape(text)

    def _show_point(self, model, res, preliminary: bool) -> None:
        self._shown = (model, res, preliminary)
        self.model = model
        self.response = res.response
        self.error.visible = False
        self.error.object = ""
        for d in self.downloads:
            d.disabled = False
        s = point_summary(res.response, self._mesh_index())
        self.label.object = html.escape(s["label"])
        where = f"w_bar = {s['omega']:.5g}"
        if s["speed_rpm"] is not None:
            where = f"n1 = {s['speed_rpm']:.6g} rpm, " + where
        self.point_text.object = html.escape(where)
        lyap = ("computing ..." if preliminary else
                "not computed" if s["lyapunov"] is None else
                f"{s['lyapunov']:.4g} /t_bar ({s['lyapunov_per_period']:.4g} per period T)")
        rows = [("lyapunov", "largest Lyapunov exponent", lyap),
                ("impact", "impact regime", s["impact_regime"]),
                ("rms", "y rms / peak-to-peak", f"{_fmt(s['y_rms'])} / {_fmt(s['y_ptp'])} b"),
                ("contact", "contact loss",
                 f"{100 * s['contact_loss_fraction']:.1f} % of the time"),
                ("period", "period", _fmt(s["period"], "d", "none found"))]
        if s["settled"] is False:
            rows.append(("settled", "settled", f"no: {NOT_SETTLED} (its Poincare samples repeat "
                         "but still drift; give a longer transient)"))
        rows += engineering_rows(s["engineering"])
        notes = list(res.notes)
        need = s["transient_needed"]
        if need is not None and s["transient"] < need and not notes:
            notes.append(f"the transient ({s['transient']} periods) is shorter than 5 decay "
                         f"times of the slowest mode ({need} periods)")
        body = "".join(f"<tr><td style='padding-right:1em'>{html.escape(k)}</td>"
                       f"<td class='geardyn-{css}'>{html.escape(str(v))}</td></tr>"
                       for css, k, v in rows)
        note = "".join(f"<div style='color:#7a5200'>note: {html.escape(n)}</div>" for n in notes)
        self.details.object = f"<table>{body}</table>{note}"
        self._draw(res.response)
        self.strip_mark.location = res.value
        self.status.object = ("computing the Lyapunov exponent ..." if preliminary else
                              f"ready ({res.seconds:.2f} s)")

    def _mesh_index(self) -> int:
        names = list(self.base.system.mesh_names)
        return names.index(self.w_mesh.value) if self.w_mesh.value in names else 0

    def _draw(self, resp) -> None:
        mesh = self._mesh_index()
        data = diagram_data(resp, mesh)
        for k, src in self.sources.items():
            src.data = {"x": np.asarray(data[k]["x"]), "y": np.asarray(data[k]["y"])}
        self.section_source.data = {"x": np.asarray(data["section"]["x"]),
                                    "y": np.asarray(data["section"]["y"])}
        self.figs["time"].title.text = self._time_title(resp.model, mesh)
        limits = {k: (_limits(data[k]["x"], 0.0 if k == "time" else 0.05), _limits(data[k]["y"]))
                  for k in ("time", "phase")}
        limits["spectrum"] = (None, _limits(data["spectrum"]["y"], low=0.0))
        limits["poincare"] = data["poincare_window"]
        for k, window in limits.items():
            f = self.figs[k]
            for rng, lim in zip((f.x_range, f.y_range), window or (None, None)):
                _set_range(rng, lim)

    # ---- the bifurcation strip ---------------------------------------------------------------
    def _request_strip(self) -> None:
        try:
            lo = _parse_field("strip from", self.w_strip_lo.value, _positive_float)
            hi = _parse_field("strip to", self.w_strip_hi.value, _positive_float)
            if not lo < hi:
                raise ConfigError(f"the strip's range must have from < to, got {lo:g} .. {hi:g}")
        except ConfigError as e:
            self._strip_worker.cancel()
            self.strip_status.object = f"<span class='geardyn-error'>{html.escape(str(e))}</span>"
            return
        changes = self._changes()
        key = (tuple(changes.items()), lo, hi, self.strip_points)
        if key == self._strip_key:
            return
        self._strip_key = key
        n, axis = self.strip_points, self.axis
        self.w_slider.start, self.w_slider.end = lo, hi
        self.w_slider.step = (hi - lo) / 1000
        self._on_page(partial(self._reset_strip, lo, hi))
        self.progress.value = 0
        self.progress.max = n
        self.strip_status.object = "waiting for the warm-up ..." if not jobs.is_warm() else \
            "computing ..."

        def job(check):
            self._wait_warm(check)
            try:
                model = self._model_for(changes)
            except GeardynError:
                raise _Refused() from None  # the point's job says why
            self._on_page(partial(self._strip_progress, None))
            return jobs.run_strip(model, axis, lo, hi, n, C.STRIP_BLOCK, check,
                                  lambda res: (check(), self._on_page(
                                      partial(self._strip_progress, res))))

        self._strip_worker.submit(job, self._strip_done)

    def _reset_strip(self, lo: float, hi: float) -> None:
        _set_range(self.strip_fig.x_range, (lo, hi))
        self.strip_source.data = {"x": [], "y": [], "c": [], "color": []}

    def _strip_progress(self, res) -> None:
        if res is None:
            self.strip_status.object = "computing ..."
            return
        self.strip = res
        done = res.done
        X = np.repeat(res.values[:done], res.poincare_y.shape[1])
        Y = res.poincare_y[:done].ravel()
        C_ = np.repeat(np.asarray(res.classification[:done], dtype=object),
                       res.poincare_y.shape[1])
        drift = np.repeat(res.settled[:done] == 0, res.poincare_y.shape[1])
        color = np.where(drift, STRIP_COLORS["not settled"], STRIP_COLORS["settled"])
        ok = np.isfinite(Y)
        self.strip_source.data = {"x": X[ok], "y": Y[ok], "c": C_[ok],
                                  "color": color[ok].astype(object)}
        _set_range(self.strip_fig.y_range, _limits(Y[ok]))
        self.progress.value = done
        text = (f"{done} of {res.total} points" if done < res.total else
                f"done: {res.total} points")
        n_drift = res.unsettled()
        if n_drift:
            text += (f"; {n_drift} {NOT_SETTLED} (red: their Poincare samples repeat but still "
                     "drift; classified non-periodic)")
        # the sweep warns once per block (its counts and longest need differ): the last one
        shown = res.notes[-1:]
        if len(res.notes) > 1:
            shown = [f"{shown[0]} (the last of {len(res.notes)} such notes, one per block of "
                     f"{C.STRIP_BLOCK} points)"]
        notes = "".join(f"<div style='color:#7a5200'>note: {html.escape(n)}</div>" for n in shown)
        self.strip_status.object = html.escape(text) + notes

    def _strip_done(self, result) -> None:
        if isinstance(result, _Refused):
            self._on_page(partial(setattr, self.strip_status, "object",
                                  "not computed: a parameter is refused"))
        elif isinstance(result, BaseException):
            msg = (str(result) if isinstance(result, GeardynError) else
                   f"internal error: {type(result).__name__}: {result}")
            if not isinstance(result, GeardynError):
                sys.stderr.write(getattr(result, "explorer_traceback", "") or repr(result))
            self._on_page(partial(setattr, self.strip_status, "object",
                                  f"<span class='geardyn-error'>{html.escape(msg)}</span>"))

    # ---- downloads ---------------------------------------------------------------------------
    def _point_kwargs(self) -> dict:
        return self.axis.kwargs(self.response.speed_rpm if self.axis.name == "speed"
                                else self.response.omega)

    def _run_kwargs(self) -> dict:
        r = self.response
        return {"method": r.method, "periods": r.periods, "transient": r.transient}

    def config_text(self) -> str | None:
        """The current config as TOML (with the operating point and the run settings in
        ``[simulation]``), or None before the first result."""
        if self.response is None:
            return None
        return export.config_toml(self.response.model, self._point_kwargs(), self._run_kwargs())

    def _config_file(self):
        text = self.config_text()
        return None if text is None else io.StringIO(text)

    def _response_png(self):
        if self.response is None:
            return None
        mesh = self.w_mesh.value if self.base.is_train else None
        return io.BytesIO(export.response_png(self.response, mesh=mesh))

    def _strip_png(self):
        if self.strip is None or not self.strip.datasets:
            return None
        mark = self.strip_mark.location
        return io.BytesIO(export.strip_png(self.strip.dataset(), mark=mark))

    def _data_zip(self):
        if self.response is None:
            return None
        ds = self.strip.dataset() if self.strip is not None and \
            self.strip.done == self.strip.total else None
        return io.BytesIO(export.data_zip(self.response, ds, self.config_text()))

    # ---- the end -------------------------------------------------------------------------------
    def close(self) -> None:
        """Stop the session's workers (a server calls it when the page is closed)."""
        self._closed = True
        if self._poll is not None:
            try:
                self._poll.stop()
            except Exception:  # noqa: BLE001 - the session is gone already
                pass
        self._point_worker.close()
        self._strip_worker.close()

    def idle(self) -> bool:
        """No job pending or running (for scripts and tests)."""
        return self._point_worker.idle() and self._strip_worker.idle()


def engineering_rows(q: dict) -> list[tuple[str, str, str]]:
    """(css, label, text) of a mesh's engineering quantities (``Response.mesh_quantities``):
    the dynamic factor, and for a physical case the DTE peak-to-peak [um] and the mesh force's
    range [N]; none for a mesh without them."""
    rows = []
    if "dynamic_factor" in q:
        rows.append(("kv", "dynamic factor K_v", _fmt(q["dynamic_factor"])))
    if "dte_ptp_um" in q:
        rows.append(("dte", "DTE peak-to-peak", f"{_fmt(q['dte_ptp_um'])} um"))
    if "force_max_N" in q:
        rows.append(("force", "mesh force", f"{_fmt(q['force_min_N'])} .. "
                     f"{_fmt(q['force_max_N'])} N"))
    return rows


class _Refused(Exception):
    """The strip's case is refused (the point's job shows the message)."""


def _limits(v, pad: float = 0.05, low: float | None = None) -> tuple[float, float] | None:
    """(low, high) of the finite values of ``v`` widened by ``pad`` of their range (``low``:
    the lower limit instead of the smallest value); None without a finite value."""
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo = float(v.min()) if low is None else float(low)
    hi = float(v.max())
    d = pad * (hi - lo) if hi > lo else max(1e-3, 1e-3 * abs(hi))
    return (lo if low is not None else lo - d), hi + d


def _set_range(rng, lim) -> None:
    """Set a Range1d to ``lim`` (low, high), where the reset tool returns too; None: left."""
    if lim is None or not all(math.isfinite(v) for v in lim) or not lim[0] < lim[1]:
        return
    rng.update(start=float(lim[0]), end=float(lim[1]), reset_start=float(lim[0]),
               reset_end=float(lim[1]))


def _positive_float(text: str) -> float:
    from ..commands.common import positive_float
    return positive_float(text)
