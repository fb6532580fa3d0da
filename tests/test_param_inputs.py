"""Inputs that used to be accepted and give nonsense, or refused with a misleading message:
config keys that are not continuous parameters, negative numbers in scientific notation on the
command line, and values whose derived groups leave the double-precision range."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest
from conftest import BASE, physical_table

import geardyn
from geardyn.cli import main
from geardyn.model.config import model_with_param
from geardyn.errors import ConfigError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _one_line_error(capsys, argv):
    try:
        rc = main(argv)
    except SystemExit as e:  # a usage error of argparse
        rc = e.code
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    return err[0]


# ---- keys that are not continuous parameters -------------------------------------------------
@pytest.mark.parametrize("source,key,msg", [
    ("physical", "z1", "'z1' is a whole number of teeth (driving gear), not a continuous"),
    ("physical", "z2", "'z2' is a whole number of teeth (driven gear), not a continuous"),
    ("physical", "friction", "'friction' is not numeric (it is one of constant, reversing)"),
    ("physical", "stiffness_harmonics", "'stiffness_harmonics' is a list of [order, amplitude"),
    ("nondimensional", "friction", "'friction' is not numeric (it is one of constant, reversing)"),
    ("nondimensional", "error_harmonics", "'error_harmonics' is a list of [order, amplitude"),
    ("nondimensional", "k15", "'k15' is derived"),
    ("geometry", "stiffness_model", "'stiffness_model' is not numeric (it is one of "
                                    "potential_energy, iso_scaled, contact_lines)"),
    ("geometry", "blank_diameter", "'blank_diameter' is not numeric (it is one of reference, tip)"),
    ("geometry", "plane_strain", "'plane_strain' is not numeric (it is true or false)"),
])
def test_known_keys_that_are_not_continuous_say_so(source, key, msg):
    model = (geardyn.load({"physical": physical_table()}) if source == "physical" else
             geardyn.load({"nondimensional": BASE}) if source == "nondimensional" else
             geardyn.load(EXAMPLES / "geometry.toml"))
    with pytest.raises(ConfigError) as e:
        model_with_param(model, key, 1.0)
    assert msg in str(e.value) and "unknown key" not in str(e.value)


def test_unknown_keys_still_name_the_nearest():
    with pytest.raises(ConfigError, match="unknown key 'kmm'.*did you mean 'km'"):
        model_with_param(geardyn.load({"physical": physical_table()}), "kmm", 1.0)


def test_sweep_param_z1_on_the_command_line(capsys):
    err = _one_line_error(capsys, ["sweep", str(EXAMPLES / "physical.toml"), "--param", "z1",
                                   "20", "30", "11", "--speed", "3000"])
    assert "'z1' is a whole number of teeth" in err


# ---- negative numbers in scientific notation ----------------------------------------------
def test_negative_scientific_numbers_are_values_not_options(capsys, tmp_path):
    # argparse's own pattern took -10e-6 for an option ("expected 4 arguments"); now it is
    # read as the number -1e-5, and the sweep refuses the negative backlash by its key
    err = _one_line_error(capsys, ["sweep", "paper", "--param", "b", "-10e-6", "60e-6", "4",
                                   "--speed", "3600", "--out", str(tmp_path / "o")])
    assert "'b' must be > 0, got -1e-05" in err and "expected 4 arguments" not in err
    assert not (tmp_path / "o").exists()
    # a value of a flag: the value error, not a usage error
    err = _one_line_error(capsys, ["continue", "paper", "--omega", "-1e-3", "1"])
    assert "argument --omega: expected a finite number > 0, got '-1e-3'" in err
    err = _one_line_error(capsys, ["simulate", "paper", "--omega", "-1E+2"])
    assert "got '-1E+2'" in err
    err = _one_line_error(capsys, ["simulate", "paper", "--omega", "-inf"])
    assert "expected a finite number > 0, got '-inf'" in err


def test_negative_scientific_start_of_a_param_range_is_used(tmp_path):
    # -1e-1 .. 1e-1 of phia (a phase, any sign) runs: the negative start reaches the sweep
    out = tmp_path / "o"
    rc = main(["sweep", str(EXAMPLES / "nondimensional.toml"), "--param", "phia", "-1e-1",
               "1e-1", "3", "--omega", "1.2", "--periods", "8", "--transient", "20",
               "--format", "csv", "--out", str(out)])
    assert rc == 0
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    assert [float(r.split(",")[0]) for r in rows] == [-0.1, 0.0, 0.1]


# ---- derived groups out of the double-precision range -------------------------------------
def _physical_error(**changes) -> str:
    with pytest.raises(ConfigError) as e:
        geardyn.load({"physical": physical_table(**changes)})
    return str(e.value)


@pytest.mark.parametrize("key,value,text", [
    # the three reported: b ran (Fm = 0 by underflow, k_m b = inf), km and m1 were refused
    # with "'k11' must be > 0, got 0.0", a key the user never wrote
    ("b", 1e308, "'b' = 1e+308 m makes the nondimensional mean load Fm = F_m/(k_m b) "
                 "underflow to 0"),
    ("km", 1e308, "'km' = 1e+308 N/m makes the mesh natural frequency wn = sqrt(km/m) overflow"),
    ("m1", 1e308, "'m1' = 1e+308 kg makes k11 = k1x/(m1 wn^2) underflow to 0"),
    # tiny ones: the groups become ~1e303 (the integration blew up at t = 0)
    ("b", 1e-308, "'b' = 1e-308 m makes the nondimensional mean load Fm = F_m/(k_m b) = "),
    ("m1", 1e-308, "'m1' = 1e-308 kg makes k11 = k1x/(m1 wn^2) = "),
    ("c1x", 1e-308, "'c1x' = 1e-308 N s/m makes xi11 = c1x/(2 m1 wn) underflow"),
    ("r1", 1e308, "'r1' = 1e+308 m makes the equivalent mass m of Eq. (7) overflow"),
])
def test_values_whose_groups_overflow_or_underflow_are_refused_by_the_users_key(key, value,
                                                                                 text):
    msg = _physical_error(**{key: value})
    assert msg.startswith("[physical]: ") and text in msg
    assert "'k11' must be" not in msg and "[nondimensional]" not in msg


def test_range_check_leaves_ordinary_and_exactly_zero_inputs_alone():
    # zero damping, error and load are exact zeros, not underflows
    m = geardyn.load({"physical": physical_table(c1x=0.0, c=0.0, ea=0.0, eb=0.0, T1=0.0,
                                                 T2=0.0)})
    assert m.nondim.xi11 == 0 and m.nondim.xi55 == 0 and m.nondim.Fm == 0 and m.nondim.ea == 0
    # the groups are those of Eq. (9), written another way: k11 = k1x m / (m1 km) ...
    t = physical_table()
    p = geardyn.load({"physical": t}).physical
    nd = p.to_nondimensional()
    assert nd.k11 == pytest.approx(t["k1x"] * p.m / (t["m1"] * t["km"]), rel=1e-13)
    assert nd.xi55 == pytest.approx(t["c"] / (2 * (t["km"] * p.m) ** 0.5), rel=1e-13)
    assert nd.Fm == pytest.approx(p.Fm / (t["km"] * t["b"]), rel=1e-13)
    assert nd.ea == pytest.approx(t["ea"] / t["b"], rel=1e-13)


def test_nondimensional_groups_beyond_the_range_are_refused():
    with pytest.raises(ConfigError, match=r"\[nondimensional\]: 'k11' = 1e\+200 is beyond"):
        geardyn.load({"nondimensional": dict(BASE, k11=1e200)})
    assert geardyn.load({"nondimensional": dict(BASE, phia=1e200)}).nondim.phia == 1e200


def test_huge_backlash_on_the_command_line_is_one_line_and_writes_nothing(tmp_path, capsys):
    cfg = tmp_path / "big_b.toml"
    text = (EXAMPLES / "physical.toml").read_text()
    assert "\nb = 20e-6" in text
    cfg.write_text(text.replace("\nb = 20e-6", "\nb = 1e308"))
    out = tmp_path / "o"
    err = _one_line_error(capsys, ["simulate", str(cfg), "--speed", "3000", "--out", str(out)])
    assert err.startswith("geardyn: error: [physical]: 'b' = 1e+308 m makes")
    assert not out.exists()


@pytest.mark.parametrize("key,value,text", [
    ("b", 1e308, "[geometry]: 'b' = 1e+308 m makes the nondimensional mean load"),
    ("face_width", 1e308, "[geometry]: 'face_width' = 1e+308 m gives the physical parameter "
                          "'m1' = inf kg, which overflows"),
    ("density", 1e-308, "[geometry]: 'density' = 1e-308 kg/m^3 gives the physical parameter"),
    ("mesh_damping_ratio", 1e-308, "[geometry]: 'mesh_damping_ratio' = 1e-308 gives the "
                                   "physical parameter 'c'"),
    # a formula of the geometry itself breaks down (it raised ValueError / ZeroDivisionError)
    ("module", 1e308, "the most extreme value given is 'module' = 1e+308 m"),
    ("youngs_modulus", 1e-308, "the most extreme value given is 'youngs_modulus' = 1e-308 Pa"),
])
def test_geometry_route_names_the_geometry_key(key, value, text):
    import tomllib
    cfg = tomllib.loads((EXAMPLES / "geometry.toml").read_text())
    cfg["geometry"][key] = value
    with pytest.raises(ConfigError) as e, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpy's, on the way to the nan
        geardyn.load(cfg)
    assert text in str(e.value), str(e.value)
