"""Messages of the command line: ``geardyn params`` tells its modes apart and gives the critical
speeds in rpm; parse errors and Ctrl-C are one ``geardyn: ...`` line each."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import geardyn
from geardyn.cli import main
from geardyn.commands.params import params_report

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


# ---- geardyn params: distinct mode labels, critical speeds in rpm ----------------------
@pytest.mark.parametrize("config", ["paper", str(EXAMPLES / "nondimensional.toml"),
                                    str(EXAMPLES / "geometry.toml")])
def test_params_modes_are_told_apart_and_critical_speeds_are_exact(config):
    model = geardyn.load(config)
    rep = params_report(model)
    modes = rep["natural_frequencies"]
    assert [m["mode"] for m in modes] == [1, 2, 3, 4, 5]
    labels = [m["label"] for m in modes]
    assert len(set(labels)) == 5
    for m in modes:
        assert m["dominant_dof"] in model.system.dof_labels and m["dominant_dof"] in m["label"]
        assert m["second_dof"] != m["dominant_dof"]
        assert 0 <= m["second_share"] <= m["dominant_share"] <= 1
    # the frequencies are the eigenvalues of the undamped system in contact, whatever the labels
    from geardyn.numerics.linear import natural_frequencies
    np.testing.assert_allclose([m["w_over_wn"] for m in modes],
                               natural_frequencies(model.nondim)[0], rtol=1e-12)
    ph = model.physical
    if ph is None:
        assert "critical_speeds_rpm" not in rep
        return
    for m, n1 in zip(modes, rep["critical_speeds_rpm"]):
        # mesh frequency 2 pi n1 z1 / 60 [rad/s] equals the natural frequency w_i wn
        w_mesh = 2 * math.pi * n1 * ph.z1 / 60.0
        assert w_mesh == pytest.approx(m["w_over_wn"] * math.sqrt(ph.km / ph.m), rel=1e-12)
        assert m["critical_speed_rpm"] == n1


def test_params_text_prints_the_critical_speeds_and_distinct_modes(capsys):
    nd_cfg = str(EXAMPLES / "nondimensional.toml")
    assert main(["params", nd_cfg]) == 0
    out = capsys.readouterr().out
    modes = [ln.split()[:2] for ln in out.splitlines() if ln.strip()[:1].isdigit()]
    assert [m[0] for m in modes] == ["1", "2", "3", "4", "5"]
    assert main(["params", "paper", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert main(["params", "paper"]) == 0
    out = capsys.readouterr().out
    assert "critical n1 [rpm]" in out
    for n1 in rep["critical_speeds_rpm"]:
        assert f"{n1:.1f}" in out


@pytest.mark.parametrize("config, n", [(str(EXAMPLES / "nondimensional.toml"), 10),
                                       (str(EXAMPLES / "idler_train.toml"), 8)])
def test_state_vector_flags_say_one_value_per_state_and_params_lists_them(config, n, tmp_path,
                                                                          capsys):
    """--guess / --initial take one value per state: 10 for a pair, a train's own count, whose
    states `geardyn params` lists in the order the flags take (the count the flags check)."""
    from geardyn.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    for command, flag in (("orbit", "--guess"), ("continue", "--guess"),
                          ("simulate", "--initial")):
        helptext = next(a.help for a in sub[command]._actions if flag in a.option_strings)
        assert "10 comma-separated" not in helptext and "geardyn params" in helptext
        assert "one comma-separated value per state" in helptext or "one per state" in helptext
    assert "v1,...,v10" not in (EXAMPLES.parent / "README.md").read_text()
    assert main(["params", config]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("states ("))
    names = line.split(": ", 1)[1].split(", ")
    assert line.startswith(f"states ({n}, ") and names == list(geardyn.load(config).system.state_names)
    assert main(["params", config, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["states"] == names
    # one value short: the refusal counts and names the same states, before any integration
    guess = ",".join(["0.1"] * (n - 1))
    assert main(["orbit", config, "--omega", "0.5", "--guess", guess,
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"needs {n} values ({', '.join(names)}), got {n - 1}" in err
    assert not (tmp_path / "o").exists()


# ---- command-line messages ---------------------------------------------------------
@pytest.mark.parametrize("argv", [["simulate", "paper", "--omega", "x"], ["simulate"],
                                  ["sweep", "paper", "--bogus"], ["simulat"], []])
def test_every_parse_error_is_one_geardyn_error_line(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("geardyn: error: ") and err.count("\n") == 1


@pytest.mark.parametrize("command", ["sweep", "study"])
def test_ctrl_c_prints_one_line(command, tmp_path, monkeypatch, capsys):
    import importlib
    pkg = importlib.import_module("geardyn.sweep")
    out = tmp_path / "out"

    def interrupted(*a, **k):
        (out / "chunks").mkdir(parents=True)     # some chunks had finished
        raise KeyboardInterrupt

    monkeypatch.setattr(pkg, "sweep", interrupted)
    monkeypatch.setattr(pkg, "study", interrupted)
    argv = [command, "paper", "--speed", "3000", "4000", "3", "--out", str(out)]
    if command == "study":
        argv[2:2] = ["--vary", "b", "20e-6", "30e-6"]
    assert main(argv) == 130
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("geardyn: interrupted")
    assert "--resume" in lines[0]


def test_ctrl_c_elsewhere_prints_interrupted_once(monkeypatch, capsys):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(geardyn, "simulate", interrupted)
    assert main(["simulate", "paper", "--omega", "1.0"]) == 130
    assert capsys.readouterr().err == "geardyn: interrupted\n"
