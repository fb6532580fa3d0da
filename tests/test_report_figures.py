"""The figures say what the data say: secondary axes are exact conversions, a period-1 Poincare
map is one point in a sensible window, titles and labels fit and are legible, legends name every
curve and cover none."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr
from matplotlib.axes._secondary_axes import SecondaryAxis

import geardyn
from geardyn import paper as P
from geardyn.plots import paper as PF
from geardyn.plots.continuation import plot_branches
from geardyn.plots.response import plot_response
from geardyn.plots.sweep import plot_bifurcation

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.fixture(scope="module")
def physical_p1():
    """examples/physical.toml at 12000 rpm: period-1 (the reported case)."""
    model = geardyn.load(EXAMPLES / "physical.toml")
    resp = geardyn.simulate(model, speed=12000, lyapunov=False)
    assert resp.classification == "period-1"
    return resp


def _secondary_axes(fig):
    return [c for ax in fig.axes for c in ax.child_axes if isinstance(c, SecondaryAxis)]


def _check_secondary(sec, forward, rel=1e-9):
    """Every tick of the secondary axis ``sec`` sits over the parent value it converts from:
    forward(parent value under the tick) == tick value, relative ``rel``. Returns the ticks."""
    parent = sec._parent
    x = sec._orientation == "x"
    ticks = np.asarray(sec.get_xticks() if x else sec.get_yticks(), dtype=float)
    lo, hi = parent.get_xlim() if x else parent.get_ylim()
    assert len(ticks) >= 3
    checked = 0
    for t in ticks:
        pt = (t, 0.0) if x else (0.0, t)
        disp = sec.transData.transform([pt])[0]
        under = parent.transData.inverted().transform([disp])[0][0 if x else 1]
        if not min(lo, hi) <= under <= max(lo, hi):
            continue  # ticks beyond the axis end are not drawn
        assert forward(under) == pytest.approx(t, rel=rel, abs=rel * max(abs(v) for v in ticks))
        checked += 1
    assert checked >= 2
    return ticks


# ---- item 1: the w_bar axis of Figs. 7 and 8 ----------------------------------------------
def test_fig7_w_bar_axis_is_the_exact_conversion_of_the_rpm_axis():
    model = geardyn.load("paper")
    ph = model.physical
    # three speeds only: the old axis interpolated between the data and clamped outside them
    ds = P.curve_study(model, "ka", [0.0, 0.2 * ph.km], (6000.0, 9000.0, 3), periods=4,
                       transient=4)
    np.testing.assert_allclose(ds["omega"].values, [ph.omega_bar(n) for n in
                                                    ds["speed_rpm"].values], rtol=1e-12)
    fig = PF.fig_curves(ds, ["a", "b"], "Fig. 7", ph)
    fig.draw_without_rendering()
    sec, amp = sorted(_secondary_axes(fig), key=lambda a: a._orientation)
    assert sec.get_xlabel() == "w_bar = w/wn"
    assert amp.get_ylabel() == "dynamic amplitude [um]"
    _check_secondary(amp, lambda a: a * ph.b * 1e6)

    def w_bar(n1):  # w = 2 pi n1 z1 / 60, w_bar = w / wn: written out, not the code's
        return 2 * math.pi * n1 * ph.z1 / 60.0 / math.sqrt(ph.km / ph.m)

    ticks = _check_secondary(sec, w_bar)
    assert min(ticks) < ph.omega_bar(6000.0) and max(ticks) > ph.omega_bar(9000.0)
    # the reported numbers: w_bar = 1 sits over 9126 rpm, w_bar = 4 over 36504 rpm
    parent = sec._parent
    for w in (1.0, 4.0):
        disp = sec.transData.transform([(w, 0.0)])[0]
        n1 = parent.transData.inverted().transform([disp])[0][0]
        assert n1 == pytest.approx(model.speed_from_omega(w), rel=1e-9)


def test_paper_bifurcation_diagram_um_axes_are_exact():
    model = geardyn.load("paper")
    ph = model.physical
    ds = geardyn.sweep(model, speed=(6000.0, 9000.0, 3), direction="both", periods=4,
                       transient=4, samples=4)
    fig = PF.fig_bifurcation(ds, [(7000.0, "x")], ph)
    fig.draw_without_rendering()
    secs = _secondary_axes(fig)
    assert len(secs) == 2                      # up and down
    for sec in secs:
        assert sec.get_ylabel() == "Poincare y [um]"
        _check_secondary(sec, lambda y: y * ph.b * 1e6)


# ---- item 3: a period-1 Poincare map is one point ----------------------------------------
def test_period1_poincare_panel_is_one_point_in_a_window_of_the_response(physical_p1):
    r = physical_p1
    P1 = r.poincare
    spread = max(np.ptp(P1[:, 8]), np.ptp(P1[:, 9]))
    assert 1e-9 < spread < 1e-4 * np.ptp(r.y)   # the reported case: above the old 1e-9 limit
    fig = plot_response(r)
    fig.draw_without_rendering()
    ax = next(a for a in fig.axes if a.get_title().startswith("(d)"))
    (x0, x1), (v0, v1) = ax.get_xlim(), ax.get_ylim()
    # centred on the point
    assert (x0 + x1) / 2 == pytest.approx(np.mean(P1[:, 8]), abs=1e-9 * np.ptp(r.y))
    assert (v0 + v1) / 2 == pytest.approx(np.mean(P1[:, 9]), abs=1e-9 * np.ptp(r.y_dot))
    # a window of the size of the response, in which the samples collapse to one point
    for width, ptp, pts in ((x1 - x0, np.ptp(r.y), P1[:, 8]), (v1 - v0, np.ptp(r.y_dot),
                                                              P1[:, 9])):
        assert 0.01 * ptp < width < ptp
        assert np.ptp(pts) < 1e-3 * width
    # plain tick labels, no offset such as "1e-6 - 1.3524e-1"
    assert ax.xaxis.get_major_formatter().get_offset() == ""
    assert ax.yaxis.get_major_formatter().get_offset() == ""


def test_spread_poincare_map_keeps_its_own_limits(physical_p1):
    import dataclasses
    r = physical_p1
    P2 = r.poincare.copy()
    P2[1::2, 8] += 0.3 * np.ptp(r.y)          # a period-2 sequence
    shifted = dataclasses.replace(r, poincare=P2)
    fig = plot_response(shifted)
    fig.draw_without_rendering()
    ax = next(a for a in fig.axes if a.get_title().startswith("(d)"))
    x0, x1 = ax.get_xlim()
    assert x0 <= P2[:, 8].min() and x1 >= P2[:, 8].max()


# ---- item 17: displacements in um beside units of b ----------------------------------------
def test_response_figure_has_exact_um_axes_for_a_physical_case(physical_p1):
    r = physical_p1
    fig = plot_response(r)
    fig.draw_without_rendering()
    secs = _secondary_axes(fig)
    assert len(secs) == 4                      # time history, spectrum, phase portrait, Poincare
    b_um = r.model.physical.b * 1e6
    for sec in secs:
        label = sec.get_xlabel() if sec._orientation == "x" else sec.get_ylabel()
        assert "[um]" in label
        _check_secondary(sec, lambda y: y * b_um)
    # no axis label runs into another (the um label of (a) sits next to (b)'s own label)
    rend = _renderer(fig)
    boxes = [a.get_window_extent(rend) for ax in fig.axes + secs
             for a in (ax.xaxis.label, ax.yaxis.label) if a.get_text()]
    assert len(boxes) == 12
    for i, bi in enumerate(boxes):
        for bj in boxes[i + 1:]:
            assert not bi.overlaps(bj)


def test_response_figure_of_a_nondimensional_case_has_no_um_axes():
    model = geardyn.load(EXAMPLES / "nondimensional.toml")
    r = geardyn.simulate(model, omega=1.2, periods=20, transient=20, lyapunov=False)
    assert _secondary_axes(plot_response(r)) == []


# ---- item 17: titles fit ---------------------------------------------------------------------
def _renderer(fig):
    """Draw ``fig`` on an Agg canvas and return its renderer (for the artists' extents)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _inside_figure(fig, artist):
    bb = artist.get_window_extent(_renderer(fig))
    return bb.x0 >= 0 and bb.x1 <= fig.bbox.width and bb.y1 <= fig.bbox.height


def test_titles_of_figs_2_to_6_fit_the_figure(physical_p1):
    r = copy.copy(physical_p1)
    r.lyapunov = -0.0123456                    # the longest title: with lambda and K
    r.diagnostics = dict(r.diagnostics, zero_one_K=-0.2345678)
    # Fig. 4's title, the longest (it ran 17 px past both edges of the 1100 px PNG)
    row = {"figure": "Fig. 4", "paper_rpm": 4199.15, "speed_rpm": 13397.29,
           "omega": 1.467981, "regime": "period-3", "expected": "period-3",
           "lyapunov_per_period": -0.00703123, "zero_one_K": 0.0123456, "response": r}
    fig = PF.fig_point(row)
    assert _inside_figure(fig, fig._suptitle)
    assert "lambda_max" in fig._suptitle.get_text()
    fig = plot_response(r)                     # the simulate command's own title
    assert _inside_figure(fig, fig._suptitle)


# ---- item 17: the regime labels over the sweep of b --------------------------------------------
def test_gap_sweep_labels_are_as_large_as_the_tick_labels_and_clear_the_title():
    b = np.array([10e-6, 30e-6, 50e-6, 70e-6])
    ds = xr.Dataset({"poincare_y": (("direction", "value", "sample"), np.ones((1, 4, 3))),
                     "classification": (("direction", "value"),
                                        np.array([["period-1", "period-12", "chaotic",
                                                   "quasi-periodic"]]))},
                    coords={"value": b})
    fig = PF.fig_gap_sweep(ds)
    rend = _renderer(fig)
    (ax,) = fig.axes
    tick = ax.get_xticklabels()[0].get_fontsize()
    texts = [t for t in ax.texts if t.get_text() in ("P1", "P12", "C", "QP")]
    assert len(texts) == 4
    title = ax.title.get_window_extent(rend)
    for t in texts:
        assert t.get_fontsize() >= tick
        assert not t.get_window_extent(rend).overlaps(title)


# ---- item 17: one x label under a study's stacked panels ------------------------------------
def test_study_bifurcation_diagram_labels_x_once():
    nd = {"nondimensional": geardyn.load(EXAMPLES / "nondimensional.toml").nondim.as_dict()}
    ds = geardyn.study(nd, vary="ka", values=[0.0, 0.1, 0.2], omega=(1.0, 1.3, 3), periods=4,
                       transient=4, samples=4)
    fig = plot_bifurcation(ds)
    labels = [ax.get_xlabel() for ax in fig.axes]
    assert len(labels) == 3
    assert labels[:-1] == ["", ""] and labels[-1] == "w_bar = w / wn"


# ---- item 17: a legend entry for each period-doubled branch -------------------------------------
def _branch(period, bid, parent_value, offset):
    x = np.linspace(1.5, 1.9, 11)
    return SimpleNamespace(period=period, branch_id=bid, values=x, y_max=x + offset,
                           y_min=x - offset, stable=np.arange(11) < 6, bifurcations=[],
                           parent=None if parent_value is None else {"value": parent_value},
                           parameter="omega", unit="-", model=SimpleNamespace(name="case"))


def test_branch_legend_tells_the_period_doubled_branches_apart():
    branches = [_branch(1, 0, None, 0.0), _branch(2, 1, 1.55, 1.0), _branch(2, 2, 1.7, 2.0),
                _branch(2, 3, 1.8, 3.0)]
    fig = plot_branches(branches)
    (ax,) = fig.axes
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(texts) == len(set(texts)) == 8     # 4 branches x (stable, unstable)
    for value in ("1.55", "1.7", "1.8"):
        assert sum(value in t and t.startswith("period-2") for t in texts) == 2
    # each entry's colour is its branch's
    handles = ax.get_legend().legend_handles
    colours = {t: h.get_color() for t, h in zip(texts, handles)}
    assert len({colours[t] for t in texts if "1.55" in t}) == 1
    assert colours[next(t for t in texts if "1.55" in t)] != \
        colours[next(t for t in texts if "1.7" in t)]


# ---- item 17: the mesh-stiffness legend covers no curve --------------------------------------
def test_mesh_stiffness_legend_covers_no_curve():
    from geardyn.model.geometry import mesh_stiffness_of_case
    model = geardyn.load(EXAMPLES / "geometry.toml")
    ax = mesh_stiffness_of_case(model, points=256).plot()
    fig = ax.figure
    rend = _renderer(fig)
    leg = ax.get_legend().get_window_extent(rend)
    for line in ax.get_lines():
        xy = ax.transData.transform(np.column_stack(line.get_data()))
        inside = ((xy[:, 0] > leg.x0) & (xy[:, 0] < leg.x1) & (xy[:, 1] > leg.y0)
                  & (xy[:, 1] < leg.y1))
        assert not inside.any(), line.get_label()
    assert _inside_figure(fig, ax.get_legend())


# ---- issue 23 item 15: Campbell colours and labels, train panels' time axis, tick labels ----
THREE_STAGE = """
[case]
name = "three-stage"
[train]
input = "motor"
output = "gear3"
input_torque = 120.0
[[rotor]]
name = "motor"
inertia = 0.012
[[shaft]]
name = "input_shaft"
between = ["motor", "pinion1"]
k = 4.0e4
c = 4.0
[[shaft]]
name = "s2"
between = ["gear1", "pinion2"]
k = 2.5e5
c = 10.0
[[shaft]]
name = "s3"
between = ["gear2", "pinion3"]
k = 5.0e5
c = 10.0
""" + "".join(f"""
[[gear]]
name = "{name}"
teeth = {z}
base_radius = {r}
inertia = {j}
""" for name, z, r, j in (("pinion1", 19, 0.0223, 1.2e-4), ("gear1", 61, 0.0223 * 61 / 19, 1.2e-2),
                          ("pinion2", 22, 0.031, 3.5e-4), ("gear2", 67, 0.031 * 67 / 22, 3.2e-2),
                          ("pinion3", 25, 0.04, 8e-4), ("gear3", 73, 0.04 * 73 / 25, 8e-2))) + \
    "".join(f"""
[[mesh]]
name = "st{i}"
driving = "pinion{i}"
driven = "gear{i}"
km = {km}
ka = 5.0e7
c = 1000.0
b = 20e-6
""" for i, km in ((1, 4.0e8), (2, 5.0e8), (3, 6.0e8)))


@pytest.fixture(scope="module")
def three_stage_modes(tmp_path_factory):
    from geardyn.modes import modes
    path = tmp_path_factory.mktemp("three") / "three_stage.toml"
    path.write_text(THREE_STAGE)
    return modes(geardyn.load(path))


def test_campbell_gives_every_ray_its_own_colour(three_stage_modes):
    """Three stages x 3 harmonics = 9 rays: the colour cycle of 8 gave '1 x mesh st1' and
    '3 x mesh st3' the same orange; each ray has its own colour, none the modes' blue, and the
    line style tells the harmonic."""
    from matplotlib.colors import to_rgba
    m = three_stage_modes
    assert len(m.rays) == 9
    ax = m.plot()
    by_name = {ln.get_label(): ln for ln in ax.get_lines()}
    colours = [to_rgba(by_name[r["name"]].get_color()) for r in m.rays]
    assert len(set(colours)) == len(colours)
    assert to_rgba("C0") not in colours
    styles = {r["name"]: by_name[r["name"]].get_linestyle() for r in m.rays}
    assert styles["1 x mesh st1"] == styles["1 x mesh st3"] != styles["3 x mesh st3"]
    # longer lists: still distinct (tab20 less its blues, then evenly spaced hues)
    from geardyn.plots.modes import ray_colors
    for n in (1, 9, 10, 18, 19, 40):
        cs = ray_colors(n)
        assert len(cs) == n and len(set(cs)) == n and to_rgba("C0") not in cs


def _mode_labels(ax):
    import re
    return [t for t in ax.texts if re.fullmatch(r"\d+: \d+ Hz", t.get_text())]


def test_campbell_labels_of_close_modes_are_a_text_height_apart(three_stage_modes):
    """Modes 5 and 6 of the three-stage train are 139 Hz apart (under a label's height at this
    scale): their labels overlapped. Every label's box clears the next one's, stays in the axes
    and names its mode; a moved label has a leader to its line."""
    m = three_stage_modes
    f = np.asarray(m.frequency_hz)
    assert np.min(np.diff(np.sort(f))) < 0.02 * f.max()  # the case has close modes
    ax = m.plot()
    fig = ax.figure
    rend = _renderer(fig)
    labels = _mode_labels(ax)
    assert len(labels) == len(f)
    from matplotlib.text import Text          # the text's own box (an Annotation's holds its leader)
    boxes = sorted(((Text.get_window_extent(t, rend), t) for t in labels), key=lambda bt: bt[0].y0)
    height = max(b.height for b, _ in boxes)
    for (b0, _), (b1, _) in zip(boxes, boxes[1:]):
        assert b1.y0 - b0.y0 >= height * 0.999     # at least a text height apart
        assert not b0.overlaps(b1)
    axbox = ax.get_window_extent(rend)
    for b, t in boxes:
        assert axbox.y0 <= b.y0 and b.y1 <= axbox.y1 + 0.5
        i = int(t.get_text().split(":")[0]) - 1
        f_px = ax.transData.transform([(0.0, f[i])])[0][1]
        # near its line (within a few label heights), with a leader where it was moved
        assert abs(b.y0 - f_px) < 4 * height
        if abs(b.y0 - f_px) > 0.5 * height:
            assert t.arrow_patch is not None


@pytest.fixture(scope="module")
def idler_response():
    model = geardyn.load(EXAMPLES / "idler_train.toml")
    return geardyn.simulate(model, speed=3000, lyapunov=False)  # period-1: a Poincare window


def _span_of_time_panel(ax):
    x = ax.get_lines()[0].get_xdata()
    return float(x[-1] - x[0])


def test_train_time_history_counts_the_mesh_cycles_it_shows(idler_response):
    """A train's panel (a) shows the last 10 cycles of its mesh: its title said "last 10
    periods" over an axis of mesh cycles (a period T of a train holds several: 67 of stage 1
    on the two-stage example). Title, axis label and the plotted span now say the same."""
    import re
    r = idler_response
    fig = plot_response(r)
    rows = [a for a in fig.axes if "(a) time history" in a.get_title()]
    assert len(rows) == len(r.model.system.meshes)
    for ax, mesh in zip(rows, r.model.system.meshes):
        title = ax.get_title()
        n = int(re.search(r"last (\d+) mesh cycles", title).group(1))
        assert f"({mesh.cycles} per period T)" in title
        assert ax.get_xlabel() == f"time [cycles of mesh {mesh.name}]"
        assert _span_of_time_panel(ax) == pytest.approx(n, rel=1e-9)
        # the mesh's own cycles: n of them last n / cycles periods T
        t = ax.get_lines()[0].get_xdata()
        assert (t[1] - t[0]) * r.samples_per_period / mesh.cycles == pytest.approx(1, rel=1e-9)


def test_pair_time_history_keeps_mesh_periods(physical_p1):
    fig = plot_response(physical_p1)
    ax = next(a for a in fig.axes if "(a) time history" in a.get_title())
    assert ax.get_title() == "(a) time history, last 10 periods"
    assert ax.get_xlabel() == "time [mesh periods]"
    assert _span_of_time_panel(ax) == pytest.approx(10, rel=1e-9)


def _x_tick_labels_clear(fig):
    """(axis, visible tick label boxes) of every x axis of ``fig``, secondary ones included."""
    rend = _renderer(fig)
    out = []
    for ax in fig.axes + _secondary_axes(fig):
        lo, hi = sorted(ax.get_xlim())
        boxes = [lab.get_window_extent(rend) for tick, lab in
                 zip(ax.xaxis.get_major_ticks(), ax.xaxis.get_ticklabels())
                 if lab.get_visible() and lab.get_text() and
                 lo - 1e-9 * (hi - lo) <= tick.get_loc() <= hi + 1e-9 * (hi - lo)]
        out.append((ax, sorted(boxes, key=lambda b: b.x0)))
    return out


@pytest.mark.parametrize("case", ["idler", "pair"])
def test_x_tick_labels_of_the_response_panels_do_not_run_together(case, idler_response,
                                                                  physical_p1):
    """The Poincare panel's um axis on top read "28.17528.200..." on a train (the idler's
    "23.950 23.975 ..." 5 px apart): two tick labels of an x axis are half an em apart at least,
    and no axis has more than 6 labels (the pair's top axes had 9)."""
    r = idler_response if case == "idler" else physical_p1
    if case == "idler":
        assert r.classification == "period-1"          # the Poincare map in a window
    fig = plot_response(r)
    checked = 0
    for ax, boxes in _x_tick_labels_clear(fig):
        size = ax.xaxis.get_ticklabels()[0].get_fontsize() if boxes else 0.0
        half_em = 0.5 * size * fig.dpi / 72.0
        assert len(boxes) <= 6, (ax.get_xlabel(), len(boxes))
        for b0, b1 in zip(boxes, boxes[1:]):
            assert b1.x0 - b0.x1 >= half_em, (ax.get_xlabel(), b1.x0 - b0.x1, half_em)
        checked += len(boxes) >= 2
    assert checked >= 4
