"""What a continuation tells its user: progress while it runs, where and why a branch stopped
short (and the command's exit status), and dense bifurcation points next to a grazing grouped
into one line."""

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
    pts += [_bif("fold", 4500 + k, 100 + k) for k in range(5)]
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
        "grazing of mesh m2 at 3343.3 rpm (drive flank: contact loss and impacts begin): the "
        "branch is non-smooth there")
    d = g.to_dict()
    assert d["count"] == 30 and d["grazing"]["mesh"] == "m2" and d["indices"][0] == 41
    # the rule: each point within `fraction` of the range of the one before. At 0.1 % of
    # 3000 rpm (3 rpm) the first fold, 3.7 rpm past the grazing, is no longer in its run
    assert group_bifurcations(pts, 3000.0, fraction=0.001) == []
    # a grazing with fewer than min_points others is no group; with min_points 2 it is
    (g2,) = [g for g in group_bifurcations(pts, 3000.0, min_points=2) if g.grazings[0].mesh == "m1"]
    assert g2.counts == {"fold": 2} and "back flank" in g2.describe()
    # points on both sides of the grazing along the branch: "around"
    around = [_bif("fold", 1.0, 0), _bif("grazing", 1.001, 1, flank="drive"), _bif("fold", 1.002, 2),
              _bif("period-doubling", 1.003, 3)]
    (g3,) = group_bifurcations(around, 1.0)
    assert not g3.after and "around the grazing at 1.001" in g3.describe()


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
