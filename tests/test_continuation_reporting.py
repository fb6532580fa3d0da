"""What a continuation tells its user: progress while it runs, where and why a branch stopped
short (and the command's exit status), dense bifurcation points next to a grazing grouped into
one line, and a branch figure that draws each mesh of a train (a grazing on the mesh that
grazes) over the train's input speed."""

from __future__ import annotations

import io
import json
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from test_continuation_engine import _Parabola
from test_orbit import SDOF

import geardyn
from geardyn.cli import main
from geardyn.commands.continue_ import STOPPED_SHORT_STATUS, BranchProgress
from geardyn.continuation import BifurcationPoint, Engine, continue_orbit
from geardyn.continuation.continuation import ContinuationProgress, group_bifurcations
from geardyn.errors import GeardynError
from geardyn.plots.continuation import plot_branches


def _model(table):
    return geardyn.load({"nondimensional": dict(table)})


def _cfg(tmp_path):
    cfg = tmp_path / "sdof.toml"
    cfg.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in SDOF.items()))
    return cfg


# ---- the engine: how a trace ended, and its progress ------------------------------------------
class _Wall(_Parabola):
    """The parabola's residual, which cannot be evaluated past s = 0.3 (as an orbit that the
    integrator cannot follow): the corrector fails there down to the smallest step."""

    failures = (GeardynError,)

    def evaluate(self, u):
        if u[1] > 0.3:
            raise GeardynError("no orbit here")
        return super().evaluate(u)


def test_the_engine_says_how_a_trace_ended_and_reports_its_progress():
    eng = Engine(_Parabola(), min_step=1e-8, max_step=0.05, max_param_step=0.02)
    seen = []
    pts, _ = eng.trace(eng.solve_fixed(np.array([-0.7]), 0.0), 0.01, progress=seen.append)
    assert eng.stop_kind == "start"            # round the fold and out at s = 0: complete
    assert seen[0].points == 1 and seen[-1].points == len(pts) and seen[-1].s == 0.0
    assert max(p.s for p in seen) == pytest.approx(0.5, abs=1e-3)     # the fold
    assert all(b.points >= a.points for a, b in zip(seen, seen[1:]))

    eng = Engine(_Parabola(), min_step=1e-8, max_step=0.05, max_param_step=0.02, max_points=12)
    pts, stop = eng.trace(eng.solve_fixed(np.array([-0.7]), 0.0), 0.01)
    assert eng.stop_kind == "max_points" and len(pts) == 12

    eng = Engine(_Wall(), min_step=1e-6, max_step=0.05, max_param_step=0.02)
    seen = []
    pts, stop = eng.trace(eng.solve_fixed(np.array([-0.7]), 0.0), 0.01, progress=seen.append)
    assert eng.stop_kind == "min_step" and "min_step" in stop
    assert 0.28 < pts[-1].s <= 0.3
    # the failures are reported as they happen, the step halving each time
    last = seen[-1]
    assert last.failures == eng.corrector_failures > 5 and last.step < 1e-6
    assert last.points == len(pts)


# ---- continue_orbit: progress, complete or stopped short ----------------------------------------
def test_continue_orbit_reports_progress_over_the_requested_range():
    seen = []
    br = continue_orbit(_model(SDOF), omega=(0.4, 1.0), progress=seen.append)
    assert isinstance(seen[0], ContinuationProgress)
    assert seen[0].points == 0 and seen[0].value == 0.4      # the first orbit is being sought
    assert (seen[0].start, seen[0].stop, seen[0].parameter) == (0.4, 1.0, "omega")
    assert seen[-1].points == len(br) and seen[-1].value == pytest.approx(br.values[-1])
    assert seen[-1].fraction == 1.0
    assert all(b.points >= a.points for a, b in zip(seen, seen[1:]))
    # the value each report gives is the one of a point of the branch
    assert all(np.min(np.abs(br.values - p.value)) < 1e-12 for p in seen[1:])
    assert br.complete and br.stop_kind == "end" and br.stop_line() is None


def test_a_branch_stopped_short_says_where_and_why():
    br = continue_orbit(_model(SDOF), omega=(0.4, 1.0), max_points=20)
    assert br.stop_kind == "max_points" and not br.complete
    assert br.stop_line() == (f"stopped at w_bar = {br.values[-1]:.8g} of the requested 0.4-1 "
                              "because the branch reached max_points = 20")
    d = br.to_dict()
    assert d["complete"] is False and d["stopped"] == br.stop_line()
    # in a speed: its unit, and the furthest value when the branch turned back before it stopped
    sp = continue_orbit("paper", speed=(2500, 2700), max_param_step=0.02, max_points=8)
    assert sp.stop_line().startswith(f"stopped at {sp.values[-1]:.8g} rpm of the requested "
                                     "2500-2700 rpm because")


def test_the_command_exits_3_when_the_branch_stops_short_and_0_when_complete(tmp_path, capsys):
    cfg = _cfg(tmp_path)
    out = tmp_path / "short"
    rc = main(["continue", str(cfg), "--omega", "0.4", "1.0", "--max-points", "20",
               "--sweep-points", "0", "--no-switch", "--out", str(out)])
    text, err = capsys.readouterr()
    assert rc == STOPPED_SHORT_STATUS == 3
    line = next(ln for ln in text.splitlines() if "stopped at" in ln)
    assert "of the requested 0.4-1 because the branch reached max_points = 20" in line
    assert "exit status 3" in err.splitlines()[-1]
    rep = json.loads((out / "bifurcations.json").read_text())   # the files are written
    assert rep["branches"][0]["complete"] is False and (out / "branch.png").exists()
    rc = main(["continue", str(cfg), "--omega", "0.4", "1.0", "--sweep-points", "0",
               "--no-switch", "--out", str(tmp_path / "full")])
    text = capsys.readouterr().out
    assert rc == 0 and "stopped at" not in text


class _TTY(io.StringIO):
    def isatty(self):
        return True


def test_the_command_shows_a_progress_bar_on_stderr(tmp_path, monkeypatch, capsys):
    cfg = _cfg(tmp_path)
    tty = _TTY()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(["continue", str(cfg), "--omega", "0.4", "1.0", "--sweep-points", "0",
                 "--no-switch", "--out", str(tmp_path / "c")]) == 0
    shown = tty.getvalue()
    assert "main branch, period-1" in shown and "100%" in shown
    assert "of 0.4-1, " in shown and " points, step " in shown
    assert "seeking the first orbit at w_bar 0.4" in shown
    p = ContinuationProgress(0, 1, "speed", "rpm", 2000.0, 5000.0, 3376.2, 812, 1.2e-5, 14)
    assert BranchProgress.text(p) == ("3376.2 rpm of 2000-5000 rpm, 812 points, step 1.2e-05, "
                                      "14 corrector failures")
    assert p.fraction == pytest.approx(1376.2 / 3000)


# ---- dense bifurcations next to a grazing ---------------------------------------------------------
def _bif(kind, value, index, mesh=None, flank=None):
    return BifurcationPoint(kind=kind, index=index, value=float(value), omega=value / 1e4,
                            speed_rpm=float(value), state=np.zeros(2), multipliers=np.zeros(2),
                            critical=None if kind == "grazing" else -1 + 0j, period=1,
                            y_max=1.5, y_min=1.0, mesh=mesh, flank=flank)


def _issue_list():
    """The reported run's pattern over 2000-5000 rpm: an isolated fold, the grazing of m2 at
    3343.3 rpm followed by 30 folds and period doublings back and forth in 3347-3376 rpm, an
    isolated fold, a dense run with no grazing, and a grazing with only two points after it."""
    pts = [_bif("fold", 2500, 10), _bif("grazing", 3343.3, 40, "m2", "drive")]
    for k in range(30):
        pts.append(_bif("fold" if k % 2 else "period-doubling", 3347 + (7 * k) % 30, 41 + k))
    pts += [_bif("fold", 4000, 90)]
    pts += [_bif("fold", 4300 + k, 100 + k) for k in range(5)]
    pts += [_bif("grazing", 4800, 120, "m1", "back"), _bif("fold", 4801, 121),
            _bif("fold", 4802, 122)]
    return pts


def test_dense_points_after_a_grazing_are_one_group_by_the_stated_rule():
    pts = _issue_list()
    (g,) = group_bifurcations(pts, 3000.0, parameter="speed", unit="rpm")
    assert len(g.points) == 30 and g.counts == {"period-doubling": 15, "fold": 15}
    assert (g.low, g.high) == (3347.0, 3376.0) and g.after
    assert g.grazings == [pts[1]]
    assert g.describe().startswith(
        "15 period doublings and 15 folds (30 points) between 3347 and 3376 rpm, after the "
        "grazing of mesh m2 at 3343.3 rpm (drive flank, y_min = +1: the edge of contact loss "
        "and impacts): the branch is non-smooth there")
    d = g.to_dict()
    assert d["count"] == 30 and d["grazing"]["mesh"] == "m2" and d["indices"][0] == 41
    # the rule: the points next to the grazing within `fraction` of the range of its value.
    # At 0.1 % of 3000 rpm (3 rpm) the first fold, 3.7 rpm past the grazing, is no longer
    assert group_bifurcations(pts, 3000.0, fraction=0.001) == []
    # at 1 % (30 rpm) the group ends before the fifth point (3375 rpm, 31.7 rpm past it)
    (g1,) = group_bifurcations(pts, 3000.0, fraction=0.01)
    assert [b.value for b in g1.points] == [3347.0, 3354.0, 3361.0, 3368.0]
    # a grazing with fewer than min_points others is no group; with min_points 2 it is
    (g2,) = [g for g in group_bifurcations(pts, 3000.0, min_points=2) if g.grazings[0].mesh == "m1"]
    assert g2.counts == {"fold": 2} and g2.describe().startswith(
        "2 folds between 4801 and 4802, after the grazing of mesh m1 at 4800 (back flank, "
        "y_min = -1")
    # points on both sides of the grazing along the branch: "around"
    around = [_bif("fold", 1.0, 0), _bif("grazing", 1.001, 1, flank="drive"), _bif("fold", 1.002, 2),
              _bif("period-doubling", 1.003, 3)]
    (g3,) = group_bifurcations(around, 1.0)
    assert not g3.after and "around the grazing at 1.001" in g3.describe()
    (g4,) = group_bifurcations(around[:1] + around[2:] + around[1:2], 1.0)
    assert g4.before and "before the grazing at 1.001" in g4.describe()


def test_the_command_prints_a_group_as_one_line(monkeypatch, capsys):
    """print_branch: the grazing, then the group's one line, the others one by one."""
    from geardyn.commands.continue_ import print_branch
    pts = _issue_list()
    br = SimpleNamespace(parameter="speed", unit="rpm", branch_id=0, period=1,
                         model=SimpleNamespace(name="idler-train"), values=np.zeros(130),
                         stable=np.ones(130, bool), wall_time_s=1.0, stop_reason="left",
                         bifurcations=pts, stop_line=lambda: None,
                         bifurcation_groups=lambda: group_bifurcations(pts, 3000.0,
                                                                       parameter="speed",
                                                                       unit="rpm"))
    print_branch(br)
    lines = capsys.readouterr().out.splitlines()
    # header, fold 2500, grazing, the group, fold 4000, 5 folds, grazing, 2 folds
    assert len(lines) == 1 + 1 + 1 + 1 + 1 + 5 + 1 + 2
    assert lines[2].split()[0] == "grazing" and "3343.3" in lines[2]
    assert lines[3].strip().startswith("15 period doublings and 15 folds (30 points) between "
                                       "3347 and 3376 rpm, after the grazing of mesh m2")
    assert lines[3].endswith("the points are listed in bifurcations.json")


def test_a_real_branch_prints_its_dense_points_after_the_grazing_as_one_line(tmp_path, capsys):
    """The paper preset over 2738-6000 rpm: where the teeth start to lose contact (the drive
    flank's grazing near 3353 rpm) its branch zig-zags through folds and period doublings
    within about 100 rpm; those points are one group, printed as one line, and each is still
    in bifurcations.json."""
    out = tmp_path / "c"
    assert main(["continue", "paper", "--speed", "2738", "6000", "--no-switch",
                 "--sweep-points", "0", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    rep = json.loads((out / "bifurcations.json").read_text())
    bifs = rep["bifurcations"]
    groups = rep["branches"][0]["bifurcation_groups"]
    assert groups
    g = groups[0]
    graz = next(b for b in bifs if b["index"] == g["grazing"]["index"])
    assert graz["kind"] == "grazing" and graz["flank"] == "drive" and g["after"]
    assert graz["y_min"] == pytest.approx(1.0, abs=1e-9)
    members = [b for b in bifs if b["index"] in g["indices"]]
    assert len(members) == g["count"] >= 3 and "grazing" not in {b["kind"] for b in members}
    assert all(graz["index"] < b["index"] for b in members)
    values = [b["value"] for b in members]
    assert (min(values), max(values)) == (g["from"], g["to"])
    # within 10 % of the range of the grazing, and the points next to them along the branch
    # farther
    window = 0.1 * (6000 - 2738)
    assert all(abs(v - graz["value"]) <= window for v in values)
    pos = [k for k, b in enumerate(bifs) if b["index"] in g["indices"]
           or b["index"] == graz["index"]]
    # one stretch of the branch's points (other grazings among them)
    assert all(bifs[k]["kind"] == "grazing" for k in range(pos[0], pos[-1] + 1) if k not in pos)
    k = pos[-1] + 1  # past the grazings that close the stretch, the next point is farther
    while k < len(bifs) and bifs[k]["kind"] == "grazing" and \
            abs(bifs[k]["value"] - graz["value"]) <= window:
        k += 1
    if k < len(bifs):
        assert abs(bifs[k]["value"] - graz["value"]) > window
    # the points of the groups are not printed one by one: one line each group instead
    lines = text.splitlines()
    assert sum(ln == f"  {x['summary']}; the points are listed in bifurcations.json"
               for x in groups for ln in lines) == len(groups)
    grouped = {i for x in groups for i in x["indices"]}
    one_by_one = [ln for ln in lines if ln.startswith("  ") and " speed = " in ln]
    assert len(one_by_one) == len(bifs) - len(grouped)


# ---- the branch figure of a train ---------------------------------------------------------------
def _markers(ax, marker):
    return [(float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in ax.get_lines()
            if ln.get_marker() == marker and len(ln.get_xdata()) == 1]


def _train_branch():
    """A two-mesh train's branch over the input speed: m1 always in contact (y_min 1.16), m2's
    y_min passing 1 at 3350 rpm (index 10), a fold at index 15."""
    x = np.linspace(3300.0, 3400.0, 21)
    m1 = {"y_max": 1.9 + 0 * x, "y_min": 1.16 + 0 * x, "y_rms": 1.5 + 0 * x}
    m2 = {"y_max": 2.4 - 0.002 * (x - 3300), "y_min": 1.3 - 0.006 * (x - 3300),
          "y_rms": 1.6 + 0 * x}
    graz = _bif("grazing", 3350.0, 10, "m2", "drive")
    graz.y_min = float(m2["y_min"][10])
    fold = _bif("fold", x[15], 15, "m1")
    return SimpleNamespace(period=1, branch_id=0, values=x, y_max=m1["y_max"], y_min=m1["y_min"],
                           stable=np.arange(21) < 15, bifurcations=[graz, fold], parent=None,
                           parameter="speed", unit="rpm", mesh_y={"m1": m1, "m2": m2},
                           model=SimpleNamespace(name="idler", is_train=True))


def test_a_train_branch_figure_has_a_panel_per_mesh_and_the_grazing_on_its_mesh():
    br = _train_branch()
    fig = plot_branches([br])
    ax1, ax2 = fig.axes
    assert ax1.get_ylabel().startswith("mesh m1") and ax2.get_ylabel().startswith("mesh m2")
    assert ax2.get_xlabel() == "input speed [rpm]"
    # the grazing marker: on m2's panel at m2's y_min there (1.0), none on m1's
    assert _markers(ax2, "^") == [(3350.0, pytest.approx(1.0))]
    assert _markers(ax1, "^") == []
    assert "grazing of mesh m2 (y_min = +1)" in [t.get_text()
                                                 for t in ax2.get_legend().get_texts()]
    # the fold on each panel, at that mesh's y_max
    assert _markers(ax1, "o") == [(br.values[15], pytest.approx(1.9))]
    assert _markers(ax2, "o") == [(br.values[15], pytest.approx(br.mesh_y["m2"]["y_max"][15]))]
    # each panel's curves are its mesh's
    ys = [ln.get_ydata() for ln in ax2.get_lines() if len(ln.get_xdata()) > 1]
    assert any(len(y) == 16 and np.allclose(y, br.mesh_y["m2"]["y_min"][:16]) for y in ys)
    # one Axes: the mesh asked for
    from matplotlib.figure import Figure
    ax = Figure().subplots()
    plot_branches([br], ax=ax, mesh="m2")
    assert _markers(ax, "^") == [(3350.0, pytest.approx(1.0))]
    with pytest.raises(ValueError, match="one of m1, m2"):
        plot_branches([br], ax=Figure().subplots(), mesh="m3")


def test_a_pair_branch_figure_keeps_one_panel_and_its_labels():
    br = continue_orbit(_model(SDOF), omega=(0.6, 0.8))
    g = next(b for b in br.bifurcations if b.kind == "grazing")
    fig = br.plot()
    (ax,) = fig.axes
    assert ax.get_xlabel() == "w_bar = w / wn" and ax.get_ylabel() == "y_max and y_min / b"
    assert _markers(ax, "^") == [(g.value, pytest.approx(br.y_min[g.index]))]
    assert br.y_min[g.index] == pytest.approx(1.0, abs=1e-9)
    sp = SimpleNamespace(**{**vars(_train_branch()), "mesh_y": None,
                            "model": SimpleNamespace(name="pair")})
    sp.bifurcations = []
    assert plot_branches([sp]).axes[0].get_xlabel() == "driving-gear speed n1 [rpm]"


def test_the_idler_trains_branch_figure_marks_m2s_grazing_on_m2():
    """The reported case: the idler train's mesh m2 starts to lose contact near 3343.3 rpm
    while m1 stays in contact (y_min about 1.16): the marker is on m2's panel at m2's y_min
    (+1), and the axis is the input speed."""
    m = geardyn.load("examples/idler_train.toml")
    br = continue_orbit(m, speed=(3340.0, 3346.0), max_param_step=0.5)
    g = next(b for b in br.bifurcations if b.kind == "grazing")
    assert g.mesh == "m2" and g.flank == "drive" and 3340 < g.value < 3346
    assert br.mesh_y["m2"]["y_min"][g.index] == pytest.approx(1.0, abs=1e-9)
    assert br.mesh_y["m1"]["y_min"][g.index] > 1.05       # m1 in contact, far from its flank
    fig = br.plot()
    ax1, ax2 = fig.axes
    assert _markers(ax2, "^") == [(g.value, pytest.approx(1.0, abs=1e-9))]
    assert _markers(ax1, "^") == []
    assert ax2.get_xlabel() == "input speed [rpm]"
