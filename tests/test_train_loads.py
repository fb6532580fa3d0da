"""Load torques on any body of a train, unloaded branches, the tooth contact force and the tooth
compression, the dynamic factor of a coast drive, and the impact regime's round-off.

The case of the report: pinion -> idler -> two output gears. With one [train] output the second
output carries no load; with a ``load_torque`` on it (a power take-off) the static forces are the
torques over the base radii, computed here by hand."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

import geardyn
from geardyn.analysis.classify import impact_regime
from geardyn.analysis.engineering import UNLOADED_NOTE
from geardyn.errors import ConfigError

#: base radii as the idler example rounds them (m z cos 20 deg / 2, module 3 mm)
R = {"pinion": 0.032421, "idler": 0.052156, "out1": 0.071890, "out2": 0.057795}
TEETH = {"pinion": 23, "idler": 37, "out1": 51, "out2": 41}
T_IN = 50.0

CFG = {
    "case": {"name": "two-outputs"},
    "train": {"input": "pinion", "output": "out1", "input_torque": T_IN},
    "gear": [
        {"name": "pinion", "teeth": 23, "base_radius": R["pinion"], "inertia": 3.5e-4},
        {"name": "idler", "teeth": 37, "base_radius": R["idler"], "inertia": 2.34e-3},
        {"name": "out1", "teeth": 51, "base_radius": R["out1"], "inertia": 8.45e-3},
        {"name": "out2", "teeth": 41, "base_radius": R["out2"], "inertia": 5.0e-3}],
    "mesh": [
        {"name": "m1", "driving": "pinion", "driven": "idler", "km": 4.0e8, "ka": 6e7,
         "c": 650.0, "b": 20e-6, "ea": 8e-6},
        {"name": "m2", "driving": "idler", "driven": "out1", "km": 4.2e8, "ka": 6e7,
         "c": 700.0, "b": 20e-6, "ea": 8e-6, "phase": 1.3},
        {"name": "m3", "driving": "idler", "driven": "out2", "km": 4.1e8, "ka": 6e7,
         "c": 680.0, "b": 20e-6, "ea": 8e-6, "phase": 0.4}],
}


def _cfg(**loads):
    cfg = copy.deepcopy(CFG)
    for g in cfg["gear"]:
        if g["name"] in loads:
            g["load_torque"] = loads[g["name"]]
    return cfg


def _gear(cfg, name):
    return next(g for g in cfg["gear"] if g["name"] == name)


def _run(model, **kw):
    kw.setdefault("periods", 12)
    kw.setdefault("transient", 40)
    kw.setdefault("method", "adaptive")  # one compiled kernel for every run and the sweep
    return geardyn.simulate(model, speed=3000.0, **kw)


# ---- load torques: the static balance -------------------------------------------------------
def test_a_take_off_load_gives_the_static_forces_of_the_torques_over_the_radii():
    """A load_torque on out2 and the output out1 taking the balance: the mesh into out2 carries
    L2 / r_out2, the mesh into out1 the output's load over r_out1, where the output's load
    balances the input through the speed ratios (T_in = L1 n1 + L2 n2 over the input's speed),
    and the pinion's mesh T_in / r_pinion (the idler passes both branches on)."""
    L2 = 30.0
    m = geardyn.load(_cfg(out2=L2))
    F = m.train.static_torques()
    n1, n2 = TEETH["pinion"] / TEETH["out1"], TEETH["pinion"] / TEETH["out2"]
    L1 = (T_IN - L2 * n2) / n1
    assert m.train.load_torques() == pytest.approx({"out1": L1, "out2": L2}, rel=1e-12)
    # the radii are rounded (the speeds follow the teeth): the forces to that rounding
    assert F["m3"] == pytest.approx(L2 / R["out2"], rel=1e-5)
    assert F["m2"] == pytest.approx(L1 / R["out1"], rel=1e-5)
    assert F["m1"] == pytest.approx(T_IN / R["pinion"], rel=1e-5)
    assert m.train.loaded_meshes() == {"m1": True, "m2": True, "m3": True}
    # the same loads given on both outputs, no [train] output: the same static forces
    cfg = _cfg(out1=L1, out2=L2)
    del cfg["train"]["output"]
    F2 = geardyn.load(cfg).train.static_torques()
    for k in F:
        assert F2[k] == pytest.approx(F[k], rel=1e-9)


def test_loads_that_do_not_balance_the_input_are_refused_naming_the_keys():
    cfg = _cfg(out1=40.0, out2=30.0)
    del cfg["train"]["output"]
    with pytest.raises(ConfigError) as e:
        geardyn.load(cfg)
    msg = str(e.value)
    for key in ("train.input_torque", "gear.out1.load_torque", "gear.out2.load_torque",
                "output"):
        assert key in msg, msg
    # the value it proposes balances the train
    need = float(msg.rsplit("gear.out2.load_torque = ", 1)[1].split(" N m")[0])
    assert need == pytest.approx((T_IN - 40.0 * 23 / 51) / (23 / 41), rel=1e-10)
    cfg = _cfg(out1=40.0, out2=need)
    del cfg["train"]["output"]
    geardyn.load(cfg)  # balanced: accepted


def test_a_load_torque_on_the_output_or_the_input_is_refused():
    with pytest.raises(ConfigError, match="'out1'.*'load_torque' on the \\[train\\] output"):
        geardyn.load(_cfg(out1=10.0))
    with pytest.raises(ConfigError, match="'pinion'.*'load_torque' on the \\[train\\] input"):
        geardyn.load(_cfg(pinion=10.0))
    with pytest.raises(ConfigError, match="load_torque.*must be a number"):
        cfg = _cfg()
        _gear(cfg, "out2")["load_torque"] = "ten"
        geardyn.load(cfg)


def test_without_output_a_load_takes_the_input_torque():
    """[train] without 'output': an input torque needs a load somewhere (the old message names
    both ways)."""
    cfg = _cfg()
    del cfg["train"]["output"]
    with pytest.raises(ConfigError, match="needs both 'input' and 'output'.*'load_torque'"):
        geardyn.load(cfg)


def test_load_torque_is_a_sweepable_key():
    from geardyn.model.config import model_with_param, numeric_keys
    m = geardyn.load(_cfg(out2=30.0))
    assert "gear.out2.load_torque" in numeric_keys(m)
    m2 = model_with_param(m, "gear.out2.load_torque", 45.0)
    assert m2.train.static_torques()["m3"] == pytest.approx(45.0 / R["out2"], rel=1e-5)


# ---- an unloaded branch -----------------------------------------------------------------------
def test_an_unloaded_output_has_no_dynamic_factor_and_no_contact(tmp_path):
    """One [train] output: out2 carries no load; its static force is round-off (the radii's
    rounding against the teeth), its K_v undefined (NaN, null in summary.json, with the note),
    its regime no-contact, while the loaded meshes keep theirs."""
    m = geardyn.load(_cfg())
    assert m.train.loaded_meshes() == {"m1": True, "m2": True, "m3": False}
    F = m.train.static_torques()
    assert abs(F["m3"]) < 1e-6 * F["m1"]
    r = _run(m)
    rows = {row["name"]: row for row in r.summary["meshes"]}
    m3 = rows["m3"]
    assert math.isnan(m3["dynamic_factor"]) and m3["dynamic_factor_note"] == UNLOADED_NOTE
    assert m3["contact_loss_fraction"] > 1 - 1e-9
    assert m3["impact_regime"] == "no-contact"
    # never touching: the contact force is zero, the model's total force is c y' in the gap
    assert m3["contact_force_max_N"] == 0.0 and m3["contact_force_min_N"] == 0.0
    for name in ("m1", "m2"):
        assert 1.0 < rows[name]["dynamic_factor"] < 3.0
        assert "dynamic_factor_note" not in rows[name]
    r.save(tmp_path, plot=False)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["meshes"][2]["dynamic_factor"] is None
    # a sweep says the same
    ds = geardyn.sweep(m, speed=(3000.0, 3200.0, 2), periods=12, transient=40, method="adaptive")
    assert np.isnan(ds["dynamic_factor"].sel(mesh="m3").values).all()
    assert np.isfinite(ds["dynamic_factor"].sel(mesh="m1").values).all()
    assert set(ds["impact_regime_m3"].values.ravel()) == {"no-contact"}


def test_a_take_off_loads_the_branch():
    """The same train with a take-off on out2: m3 carries its load, its mean mesh force is the
    static force L2 / r_out2 (a periodic response does not accelerate the train on average) and
    it has a dynamic factor; the meshes that carry the take-off's power keep theirs."""
    L2 = 30.0
    m = geardyn.load(_cfg(out2=L2))
    r = _run(m)
    rows = {row["name"]: row for row in r.summary["meshes"]}
    row = rows["m3"]
    assert row["impact_regime"] != "no-contact"
    assert 1.0 < row["dynamic_factor"] < 5.0
    assert row["force_mean_N"] == pytest.approx(L2 / R["out2"], rel=2e-3)
    assert 0 < row["contact_force_mean_N"] <= row["contact_force_max_N"]


# ---- the impact regime ------------------------------------------------------------------------
def test_impact_regime_thresholds_do_not_flip_on_round_off():
    assert impact_regime(0.9999999999999998, 0.0) == "no-contact"
    assert impact_regime(1.0, 0.0) == "no-contact"
    assert impact_regime(2e-16, 0.0) == "no-impact"
    assert impact_regime(0.0, 0.0) == "no-impact"
    assert impact_regime(0.3, 1e-17) == "single-sided"
    assert impact_regime(0.3, 0.1) == "double-sided"
    assert impact_regime(0.7, 0.3 - 1e-16) == "single-sided"  # gap and back flank only
    assert impact_regime(math.nan, 0.0) == "failed"


# ---- coast drive -------------------------------------------------------------------------------
def _one_mesh(torque, ea):
    return {"train": {"input": "pinion", "output": "wheel", "input_torque": torque},
            "gear": [{"name": "pinion", "teeth": 23, "base_radius": 0.032421,
                      "inertia": 3.5e-4},
                     {"name": "wheel", "teeth": 51, "base_radius": 0.071890,
                      "inertia": 8.45e-3}],
            "mesh": [{"name": "m", "driving": "pinion", "driven": "wheel", "km": 4.0e8,
                      "ka": 6e7, "c": 650.0, "b": 20e-6, "ea": ea}]}


def test_coast_drive_dynamic_factor_is_the_back_flanks():
    """A reversed torque with a reversed error is the mirror image y -> -y of the drive: the
    coast drive's K_v (the back flank's largest contact force over its negative static force)
    is the drive's, and its contact force is the drive's negated."""
    drive = _run(geardyn.load(_one_mesh(50.0, 8e-6)), periods=10, transient=30)
    coast = _run(geardyn.load(_one_mesh(-50.0, -8e-6)), periods=10, transient=30)
    d, c = drive.summary["meshes"][0], coast.summary["meshes"][0]
    assert d["dynamic_factor"] > 1.05
    assert c["dynamic_factor"] == pytest.approx(d["dynamic_factor"], rel=1e-9)
    assert c["contact_force_min_N"] == pytest.approx(-d["contact_force_max_N"], rel=1e-9)
    # the signed series mirrored: the coast drive's largest is minus the drive's smallest
    assert c["contact_force_max_N"] == pytest.approx(-d["contact_force_min_N"], rel=1e-9)
    assert c["contact_force_max_N"] < 0 and c["impact_regime"] == "no-impact"


# ---- the contact force and the tooth compression --------------------------------------------
def test_contact_force_in_the_files_is_the_pushing_mesh_force(tmp_path):
    """timeseries.csv's contact_force_<mesh>_N is the mesh force where a flank touches and
    pushes (y > 1: max(F, 0); y < -1: min(F, 0)) and zero in the gap; response.nc holds the
    same; the contact force statistics of summary.json are those of the kernels."""
    m = geardyn.load("examples/idler_train.toml")
    r = geardyn.simulate(m, omega=1.2, periods=6, transient=30, method="rk4")
    r.write_csv(tmp_path)
    with open(tmp_path / "timeseries.csv") as f:
        head = f.readline().strip().split(",")
    X = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    col = {n: i for i, n in enumerate(head)}
    gap_seen = False
    for mesh in ("m1", "m2"):
        y, F, C = (X[:, col[k]] for k in (f"y_{mesh}", f"mesh_force_{mesh}_N",
                                          f"contact_force_{mesh}_N"))
        want = np.where(y > 1, np.maximum(F, 0), 0) + np.where(y < -1, np.minimum(F, 0), 0)
        np.testing.assert_allclose(C, want, rtol=1e-10, atol=1e-6)
        gap = np.abs(y) <= 1
        gap_seen |= bool(gap.any() and np.abs(F[gap]).max() > 1.0)
    assert gap_seen  # the gap's c y' is in the mesh force and not in the contact force
    ds = r.to_xarray()
    np.testing.assert_allclose(ds["contact_force_m1"].values, r.contact_force(mesh=0),
                               rtol=1e-12)
    assert ds["contact_force_m1"].attrs["units"] == "N"


def test_deflection_holds_the_half_backlash_and_compression_does_not():
    """In permanent drive-flank contact y = 1 + compression: deflection_mean_um is the half
    backlash more than compression_mean_um, and the static compression is F_static / k_m (the
    two-stage example at 3000 rpm, where its meshes never separate)."""
    m = geardyn.load("examples/two_stage.toml")
    r = geardyn.simulate(m, speed=3000.0, periods=10, transient=30, method="rk4")
    F = m.train.static_torques()
    for row, law in zip(r.summary["meshes"], m.system.meshes):
        assert row["contact_loss_fraction"] == 0.0
        b_um = law.b * 1e6
        assert row["deflection_mean_um"] - row["compression_mean_um"] == pytest.approx(b_um,
                                                                                      rel=1e-9)
        assert row["compression_static_um"] == pytest.approx(F[law.name] / law.km * 1e6,
                                                             rel=1e-12)
        # the mean compression is about the static one (the dynamic part is small here)
        assert row["compression_mean_um"] == pytest.approx(row["compression_static_um"],
                                                           rel=0.05)
        assert row["compression_max_um"] == pytest.approx((row["y_max"] - 1) * b_um, rel=1e-12)


def test_a_pair_summary_has_its_impact_regime():
    m = geardyn.load("examples/physical.toml")
    r = geardyn.simulate(m, omega=1.6, periods=30, transient=100, method="rk4")
    s = r.summary
    assert s["impact_regime"] == impact_regime(s["contact_loss_fraction"],
                                               s["back_contact_fraction"])
    assert s["impact_regime"] == "double-sided"
    # K_v from the contact force on the drive flank
    F_static = m.system.static_forces()[0] * m.system.meshes[0].force_scale
    assert s["dynamic_factor"] == pytest.approx(s["contact_force_max_N"] / F_static, rel=1e-12)
    assert s["contact_force_min_N"] < 0 <= s["contact_force_max_N"] <= s["force_max_N"]
