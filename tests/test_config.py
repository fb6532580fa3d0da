"""Parameters, derived groups and strict config input."""

import math

import pytest
from conftest import BASE, physical_table

import geardyn
from geardyn.model.config import model_from_config, model_with_param
from geardyn.errors import ConfigError
from geardyn.model.params import NondimensionalParams


def test_derived_groups_follow_model_md():
    nd = NondimensionalParams(**BASE)
    assert nd.k15 == pytest.approx(BASE["mu"] * BASE["k25"])
    assert nd.k35 == pytest.approx(BASE["mu"] * BASE["k45"])
    assert nd.xi25 == pytest.approx(BASE["xi55"] * BASE["k25"])
    assert nd.xi45 == pytest.approx(BASE["xi55"] * BASE["k45"])
    assert nd.xi15 == pytest.approx(BASE["mu"] * BASE["xi55"] * BASE["k25"])
    assert nd.xi35 == pytest.approx(BASE["mu"] * BASE["xi55"] * BASE["k45"])


def test_physical_to_nondimensional_by_hand():
    t = physical_table()
    m = model_from_config({"physical": t})
    ph, nd = m.physical, m.nondim
    R1 = t["mu"] * (t["r1"] * math.tan(t["beta"]) - t["H"])
    R2 = t["mu"] * (t["r2"] * math.tan(t["beta"]) + t["H"])
    m_eq = 1 / (t["r1"] * (t["r1"] - R1) / t["I1"] + t["r2"] * (t["r2"] - R2) / t["I2"])
    wn = math.sqrt(t["km"] / m_eq)
    assert ph.m == pytest.approx(m_eq, rel=1e-14)
    assert ph.omega_n == pytest.approx(wn, rel=1e-14)
    assert nd.k22 == pytest.approx(t["k1y"] / t["m1"] / wn ** 2)
    assert nd.xi44 == pytest.approx(t["c2y"] / (2 * t["m2"] * wn))
    assert nd.xi55 == pytest.approx(t["c"] / (2 * m_eq * wn))
    assert nd.k25 == pytest.approx(m_eq / t["m1"])
    assert nd.ka == pytest.approx(t["ka"] / t["km"])
    Fm = m_eq * (t["r1"] * t["T1"] / t["I1"] + t["r2"] * t["T2"] / t["I2"])
    assert nd.Fm == pytest.approx(Fm / (t["km"] * t["b"]))
    assert nd.ea == pytest.approx(t["ea"] / t["b"])
    # mesh frequency 2 pi n1 z1 / 60
    assert ph.omega_bar(3000) == pytest.approx(2 * math.pi * 3000 * 21 / 60 / wn)
    assert ph.speed_rpm(ph.omega_bar(4321.0)) == pytest.approx(4321.0)


def test_harmonics_extend_the_first_harmonic():
    nd = NondimensionalParams(**dict(BASE, ea=0.0, eb=0.0, ka=0.0,
                                     error_harmonics=[[1, 0.2, 0.0], [2, 0.05, 1.0]],
                                     stiffness_harmonics=[[1, 0.2, 0.0], [3, 0.1, 0.5]]))
    assert nd.error_series() == ((1, 0.2, 0.0), (2, 0.05, 1.0))
    assert nd.stiffness_series() == ((1, 0.2, 0.0), (3, 0.1, 0.5))


def _err(cfg):
    with pytest.raises(ConfigError) as e:
        model_from_config(cfg)
    return str(e.value)


def test_unknown_key_names_nearest():
    msg = _err({"nondimensional": dict(BASE, xi5=0.1)})
    assert "'xi5'" in msg and "did you mean" in msg


def test_misspelt_physical_key():
    t = physical_table()
    t["kmm"] = t.pop("km")
    msg = _err({"physical": t})
    assert "'kmm'" in msg and "'km'" in msg


def test_missing_key():
    t = dict(BASE)
    del t["xi22"]
    assert "missing key 'xi22'" in _err({"nondimensional": t})


def test_derived_key_refused():
    assert "'k15' is derived" in _err({"nondimensional": dict(BASE, k15=0.1)})


@pytest.mark.parametrize("key", ["m1", "I2", "k1x", "km", "b"])
def test_nonpositive_physical_values(key):
    assert f"'{key}' must be > 0" in _err({"physical": physical_table(**{key: 0.0})})


def test_ka_at_least_one_refused():
    assert "'ka'" in _err({"nondimensional": dict(BASE, ka=1.0)})
    assert "'ka'" in _err({"physical": physical_table(ka=4e8)})


def test_nan_and_inf_refused():
    assert "'xi55' must be finite" in _err({"nondimensional": dict(BASE, xi55=float("nan"))})
    assert "'T1' must be finite" in _err({"physical": physical_table(T1=float("inf"))})


def test_one_parameter_table_only():
    assert "exactly one" in _err({"nondimensional": BASE, "physical": physical_table()})
    assert "unknown key 'simulaton'" in _err({"nondimensional": BASE, "simulaton": {}})


def test_friction_and_gap_ratio_validated():
    assert "'friction'" in _err({"nondimensional": dict(BASE, friction="sometimes")})
    assert "gap_stiffness_ratio" in _err({"nondimensional": dict(BASE, gap_stiffness_ratio=1.0)})


def test_model_with_param_validates():
    m = model_from_config({"nondimensional": BASE})
    assert model_with_param(m, "ka", 0.3).nondim.ka == 0.3
    with pytest.raises(ConfigError, match="'ka'"):
        model_with_param(m, "ka", 1.5)
    with pytest.raises(ConfigError, match="unknown key 'kaa'"):
        model_with_param(m, "kaa", 0.1)


def test_load_preset_and_file(tmp_path):
    assert "paper" in geardyn.preset_names()
    assert geardyn.load("paper").physical is not None
    f = tmp_path / "case.toml"
    f.write_text("[nondimensional]\n" + "\n".join(f"{k} = {v}" for k, v in BASE.items()))
    m = geardyn.load(f)
    assert m.name == "case" and m.nondim.k11 == BASE["k11"]
    with pytest.raises(ConfigError, match="not found"):
        geardyn.load(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match="neither a config file nor a preset"):
        geardyn.load("no-such-preset")


def test_folder_or_unreadable_file_as_config(tmp_path, monkeypatch):
    with pytest.raises(ConfigError, match="a folder, neither a config file nor a preset"):
        geardyn.load(tmp_path)
    bad = tmp_path / "binary.toml"
    bad.write_bytes(b"\xff\xfe\x00[nondimensional]")
    with pytest.raises(ConfigError, match="not a UTF-8 text file"):
        geardyn.load(bad)
    # a folder named like a preset (e.g. after --out paper) does not hide the preset
    (tmp_path / "paper").mkdir()
    monkeypatch.chdir(tmp_path)
    assert geardyn.load("paper").source == "preset:paper"


@pytest.mark.parametrize("sim,msg", [
    ({"periods": "abc"}, "'periods' must be a whole number >= 1"),
    ({"periods": 2.5}, "'periods' must be a whole number >= 1"),
    ({"transient": -1}, "'transient' must be a whole number >= 0"),
    ({"steps_per_period": 2}, "'steps_per_period' must be a whole number >= 4"),
    ({"rtol": "x"}, "'rtol' must be a number > 0"),
    ({"method": 3}, "'method' must be a string"),
    ({"initial": [0.0] * 9 + ["a"]}, "'initial' must be a list of finite numbers"),
    ({"initial": [0.0] * 9}, "'initial' must be a list of 10 finite numbers"),
])
def test_simulation_table_is_type_checked(sim, msg):
    assert msg in _err({"nondimensional": BASE, "simulation": sim})


def test_simulation_method_is_checked_against_the_registry_where_it_is_used():
    import geardyn
    from geardyn.numerics import integrators
    m = geardyn.load({"nondimensional": BASE, "simulation": {"method": "euler"}})
    with pytest.raises(ConfigError) as e:
        geardyn.simulate(m, omega=1.2)
    assert "[simulation]: 'method'" in str(e.value) and "unknown method 'euler'" in str(e.value)
    assert all(name in str(e.value) for name in integrators.names())


def test_malformed_harmonics_and_string_numbers_refused():
    assert "'stiffness_harmonics[0]' must be [order, amplitude, phase]" in _err(
        {"nondimensional": dict(BASE, stiffness_harmonics=[5])})
    assert "'error_harmonics[0]' must be [order, amplitude, phase]" in _err(
        {"nondimensional": dict(BASE, error_harmonics=["abc"])})
    assert "'ka' must be a number, got '0.2'" in _err({"nondimensional": dict(BASE, ka="0.2")})
    assert "'km' must be a number" in _err({"physical": physical_table(km="4e8")})


def test_geometry_keys_with_defaults_can_be_swept():
    from pathlib import Path
    from geardyn.model.config import numeric_keys
    ex = Path(__file__).resolve().parents[1] / "examples" / "geometry.toml"
    model = geardyn.load(ex)
    keys = numeric_keys(model)
    for k in ("youngs_modulus_2", "mesh_damping", "torque_1", "beta_deg", "density_1",
              "face_width", "b"):
        assert k in keys
    for k in ("friction", "stiffness_model", "blank_diameter", "plane_strain"):
        assert k not in keys
    m2 = model_with_param(model, "youngs_modulus_2", 1.0e11)
    assert m2.physical.km < model.physical.km  # a softer wheel softens the mesh


def test_a_torque_set_by_model_with_param_keeps_the_steady_balance():
    """T1/r1 = T2/r2 (base radii; the same tooth force from either gear): setting T1 sets T2 =
    T1 r2/r1 and setting T2 sets T1 = T2 r1/r2, so the mean mesh load follows the torque (the
    config's T2 stays put without it, and F_m at T1 = 20 N m is 1099 N where T1/r1 is 811 N)."""
    t = physical_table()
    m = geardyn.load({"physical": t})
    a = model_with_param(m, "T1", 20.0).physical
    assert a.T1 == 20.0 and a.T2 == pytest.approx(20.0 * t["r2"] / t["r1"], rel=1e-14)
    b = model_with_param(m, "T2", 100.0).physical
    assert b.T2 == 100.0 and b.T1 == pytest.approx(100.0 * t["r1"] / t["r2"], rel=1e-14)
    # balanced torques: F_m = m T1/r1 (r1^2/I1 + r2^2/I2), T1/r1 but for the friction arms
    R1 = t["mu"] * (t["r1"] * math.tan(t["beta"]) - t["H"])
    R2 = t["mu"] * (t["r2"] * math.tan(t["beta"]) + t["H"])
    m_eq = 1 / (t["r1"] * (t["r1"] - R1) / t["I1"] + t["r2"] * (t["r2"] - R2) / t["I2"])
    F = 20.0 / t["r1"]
    assert a.Fm == pytest.approx(m_eq * F * (t["r1"] ** 2 / t["I1"] + t["r2"] ** 2 / t["I2"]),
                                 rel=1e-12)
    assert a.Fm == pytest.approx(F, rel=0.03)
    # a higher torque, a higher mean load, in proportion
    Fs = [model_with_param(m, "T1", v).physical.Fm for v in (20.0, 110.0, 200.0)]
    assert Fs[0] < Fs[1] < Fs[2] and Fs[2] / Fs[0] == pytest.approx(10.0, rel=1e-12)


def test_unbalanced_torques_are_warned_about_once_at_load(capsys, tmp_path):
    """A [physical] pair whose T1/r1 and T2/r2 differ by more than 1e-3 is warned about at load,
    naming the keys and both forces [N]; the seed's own 93.73 / 299.05 N m miss the balance by
    5.4e-5 (rounding) and load silently, as the examples do; `params` prints the warning."""
    import warnings

    from geardyn.cli import main
    for src in ("examples/physical.toml", {"physical": physical_table()}):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            geardyn.load(src)
    with pytest.warns(UserWarning, match=r"T1/r1 = 20 N m / 0\.024667 m = 810\.8\d* N on the "
                                         r"driving gear, T2/r2 = 299\.05 N m / 0\.078697 m = "
                                         r"3800\.0\d* N") as rec:
        geardyn.load({"physical": physical_table(T1=20.0)})
    assert len(rec) == 1
    text = open("examples/physical.toml").read().replace("T1 = 93.73", "T1 = 20.0")
    f = tmp_path / "unbalanced.toml"
    f.write_text(text)
    assert main(["params", str(f)]) == 0
    err = capsys.readouterr().err
    assert err.count("geardyn: warning: [physical]: the torques are not in balance") == 1
    assert "T2 = T1 r2/r1 = 63.8" in err
