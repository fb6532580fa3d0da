"""``geardyn paper --config``: a [geometry] case works (its studies vary the derived physical
parameters), and a case the studies cannot use is one line that names no flag the user did not
give, before any work."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import geardyn
from geardyn import paper as P
from geardyn.cli import main
from geardyn.model.config import model_with_param, parameter_table
from geardyn.errors import ConfigError

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
GEOMETRY = EXAMPLES / "geometry.toml"


def test_study_model_of_a_geometry_case_is_the_same_model_with_physical_keys():
    geo = geardyn.load(GEOMETRY)
    with pytest.raises(ConfigError, match="unknown key 'ka'"):
        model_with_param(geo, "ka", 0.0)              # no stiffness-fluctuation key in [geometry]
    m = P.study_model(geo)
    assert parameter_table(m) == "physical"
    assert m.nondim == geo.nondim and m.physical == geo.physical and m.name == geo.name
    km = geo.physical.km
    for r in P.STIFFNESS_RATIOS:
        v = model_with_param(m, "ka", r * km)
        assert v.nondim.ka == pytest.approx(r)
        # only the first harmonic changes: the derived higher ones are kept
        assert v.nondim.stiffness_harmonics == geo.nondim.stiffness_harmonics
    assert model_with_param(m, "ea", 4 * geo.physical.b).nondim.ea == pytest.approx(4.0)
    assert model_with_param(m, "b", 127e-6).physical.b == 127e-6
    # a physical case is used as it is
    paper = geardyn.load("paper")
    assert P.study_model(paper) is paper


def test_fig7_study_of_a_geometry_case_runs():
    geo = geardyn.load(GEOMETRY)
    km = geo.physical.km
    ds = P.curve_study(P.study_model(geo), "ka", [0.0, 0.4 * km], (9000.0, 12000.0, 2),
                       periods=4, transient=4)
    np.testing.assert_allclose(ds["variant"].values, [0.0, 0.4 * km])
    assert ds.attrs["varied"] == "ka"


def _bad_case(tmp_path):
    """A physical case whose higher stiffness harmonics leave no room for ka/km = 0.4."""
    cfg = geardyn.load("paper").physical.as_dict()
    km = cfg["km"]
    cfg["stiffness_harmonics"] = [[2, 0.7 * km, 0.0]]
    lines = ["[physical]"]
    for k, v in cfg.items():
        lines.append(f"{k} = {json.dumps(v)}")
    path = tmp_path / "harmonics.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_paper_with_a_case_the_studies_cannot_use_is_one_line_before_any_work(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["paper", "--config", str(_bad_case(tmp_path)), "--reduced", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("geardyn: error: ") and err.count("\n") == 1
    assert "'ka'" in err and "--vary" not in err
    assert "Figs. 2-6" not in err                # no progress line: nothing was computed
    assert not out.exists()


def test_paper_library_error_names_no_cli_flag(tmp_path):
    with pytest.raises(ConfigError) as e:
        P.build_report(tmp_path / "q", reduced=True, model=str(EXAMPLES / "nondimensional.toml"))
    assert "--" not in str(e.value) and "physical" in str(e.value)
    with pytest.raises(ConfigError) as e:
        P.build_report(tmp_path / "q", reduced=True, model=str(_bad_case(tmp_path)))
    assert "--" not in str(e.value) and "'ka'" in str(e.value)
    assert not (tmp_path / "q").exists()


@pytest.mark.slow
def test_reduced_paper_report_of_the_geometry_example(tmp_path, capsys):
    out = tmp_path / "geo"
    assert main(["paper", "--config", str(GEOMETRY), "--reduced", "--quiet",
                 "--out", str(out)]) == 0
    assert "report:" in capsys.readouterr().out
    geo = geardyn.load(GEOMETRY)
    ds7 = xr.open_dataset(out / "fig7.nc", engine="h5netcdf")
    np.testing.assert_allclose(ds7["variant"].values,
                               [r * geo.physical.km for r in P.STIFFNESS_RATIOS])
    html = (out / "report.html").read_text()
    assert "given by its geometry" in html
