"""Results in engineering units: DTE [um], mesh forces [N], the dynamic factor, impacts.

Checked against a second formulation (the statistics of the stored series against the kernels'
running sums), the nondimensional run scaled by b and k_m b, and the linear solution (the
dynamic factor in permanent contact is 1 + force amplitude / F_static)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import geardyn
from geardyn.analysis.engineering import PHYSICAL_QUANTITIES, quantity_names
from geardyn.model.params import Model
from geardyn.numerics.linear import harmonic_response
from geardyn.numerics.result import series_mesh_stats

STAT_KEYS = ("y_mean", "y_rms", "y_max", "y_min", "force_mean", "force_rms", "force_max",
             "force_min", "dte_mean", "dte_rms", "dte_max", "dte_min", "impacts_drive",
             "impacts_back", "impact_velocity_max", "contact_loss_fraction",
             "back_contact_fraction", "contact_force_mean", "contact_force_rms",
             "contact_force_max", "contact_force_min", "compression_mean")


def _close(a, b, rtol):
    return abs(a - b) <= rtol * max(1.0, abs(a), abs(b))


@pytest.mark.parametrize("method", ["rk4", "adaptive"])
@pytest.mark.parametrize("omega", [0.9, 1.6])
def test_kernel_statistics_equal_the_series_statistics(method, omega):
    """The kernels accumulate at every RK4 step (the adaptive one on its output grid) what the
    stored series gives sample by sample: mean, rms, extremes of y, of the mesh force
    k f(y) + 2 xi y' and of y + e, and the impacts (re-contacts from the gap onto either
    flank). 1.6 hits both flanks, 0.9 the drive flank. The adaptive kernel takes the re-contact
    velocity at the located crossing and the gap fractions as times between located
    crossings, the series at its samples: close, not equal."""
    m = geardyn.load("paper")
    r = geardyn.simulate(m, omega=omega, periods=60, transient=100, method=method)
    ref = series_mesh_stats(m.system, omega, r.time[1:], r.states[1:])[0]
    st = r.mesh_stats[0]
    for k in STAT_KEYS:
        tol = 1e-9
        if method == "adaptive":  # located events against samples 1/64 period apart
            tol = {"impact_velocity_max": 0.05, "contact_loss_fraction": 0.01,
                   "back_contact_fraction": 0.01}.get(k, tol)
        assert _close(st[k], ref[k], tol), (k, st[k], ref[k])
    assert st["impacts_drive"] > 0  # the cases do impact: the counts are tested, not zeros
    if omega == 1.6:
        assert st["impacts_back"] > 0


def test_physical_quantities_are_the_nondimensional_run_times_b_and_km_b():
    m = geardyn.load("examples/physical.toml")
    nd = Model(nondim=m.nondim, name="nd")
    w = m.omega_from_speed(9000.0)
    rp = geardyn.simulate(m, omega=w, periods=40, transient=100)
    rn = geardyn.simulate(nd, omega=w, periods=40, transient=100)
    b, kmb = m.physical.b, m.physical.km * m.physical.b
    sp, sn = rp.summary, rn.mesh_stats[0]
    assert _close(sp["dte_ptp_um"], (sn["dte_max"] - sn["dte_min"]) * b * 1e6, 1e-10)
    assert _close(sp["dte_rms_um"], sn["dte_rms"] * b * 1e6, 1e-10)
    assert _close(sp["deflection_mean_um"], sn["y_mean"] * b * 1e6, 1e-10)
    assert _close(sp["force_max_N"], sn["force_max"] * kmb, 1e-10)
    assert _close(sp["force_rms_N"], sn["force_rms"] * kmb, 1e-10)
    assert _close(sp["dynamic_factor"], rn.summary["dynamic_factor"], 1e-10)
    # and the force of the kernels' statistics is the force of the series in N
    assert _close(sp["force_max_N"], float(rp.mesh_force().max()), 1e-9)
    # the nondimensional case reports the dynamic factor and impacts, not um or N
    assert "dte_ptp_um" not in rn.summary and "dynamic_factor" in rn.summary
    assert set(quantity_names(m.system)) == set(PHYSICAL_QUANTITIES)


def _linear_case():
    """The paper's pair with constant stiffness, well loaded and a small error: in contact."""
    m = geardyn.load("paper")
    nd = dataclasses.replace(m.nondim, ka=0.0, ea=0.05, Fm=1.0, mu=0.0)
    return Model(nondim=nd, name="linear")


@pytest.mark.parametrize("omega", [0.6, 1.0, 1.4])
def test_dynamic_factor_in_the_linear_regime_is_one_plus_amplitude_over_static(omega):
    m = _linear_case()
    system = m.system
    law = system.meshes[0]
    T = system.period(omega)
    t = np.linspace(0.0, T, 4001)
    q = harmonic_response(system, omega, t)
    iy = system.mesh_state_index(0)
    y, yd = q[:, iy], q[:, iy + 1]
    assert np.all(y > 1.0)  # in contact all the time: the linear solution applies
    F = law.force(t, y, yd, system.mesh_omega(0, omega))
    F_static = float(system.static_forces()[system.edge_position(law.dof)])
    assert _close(F_static, m.nondim.Fm, 1e-12)
    assert _close(float(F[:-1].mean()), F_static, 1e-9)  # a sinusoid about the static force
    amplitude = 0.5 * (F.max() - F.min())
    kv_linear = 1.0 + amplitude / F_static
    # the force maximum is taken on the output grid: 512 samples per period miss the peak of
    # a sinusoid by at most 1 - cos(pi / 512) = 1.9e-5 of its amplitude
    r = geardyn.simulate(m, omega=omega, periods=10, transient=1500, method="adaptive",
                         rtol=1e-11, atol=1e-13, samples_per_period=512)
    assert r.summary["impacts_drive_per_cycle"] == 0.0
    assert _close(r.summary["dynamic_factor"], kv_linear, 2e-5), (r.summary["dynamic_factor"],
                                                                  kv_linear)
    assert kv_linear > 1.01  # a dynamic increment worth testing


def test_impacts_per_cycle_and_velocity_in_m_s():
    """The paper's case at 1.6 w/wn rattles on both flanks: impacts per mesh cycle between 0
    and 1 on each flank, the re-contact velocity the largest |y'| at a crossing, in m/s."""
    m = geardyn.load("examples/physical.toml")
    r = geardyn.simulate(m, omega=1.6, periods=60, transient=200, method="rk4")
    s = r.summary
    ref = series_mesh_stats(m.system, 1.6, r.time[1:], r.states[1:])[0]
    cycles = 60 * m.system.meshes[0].cycles
    assert _close(s["impacts_drive_per_cycle"], ref["impacts_drive"] / cycles, 1e-12)
    v = ref["impact_velocity_max"] * m.physical.b * m.system.omega_n
    assert _close(s["impact_velocity_max_m_s"], v, 1e-9)
    assert s["units"]["force_max_N"] == "N" and s["units"]["dte_ptp_um"] == "um"


def test_train_meshes_table_and_sweep_columns(tmp_path):
    m = geardyn.load("examples/two_stage.toml")
    r = geardyn.simulate(m, speed=3000.0, periods=10, transient=30, method="rk4")
    rows = r.summary["meshes"]
    assert [row["name"] for row in rows] == list(m.system.mesh_names)
    for i, row in enumerate(rows):
        law = m.system.meshes[i]
        st = r.mesh_stats[i]
        assert _close(row["force_max_N"], st["force_max"] * law.km * law.b, 1e-12)
        assert _close(row["dte_ptp_um"], (st["dte_max"] - st["dte_min"]) * law.b * 1e6, 1e-12)
    ds = geardyn.sweep(m, speed=(3000.0, 3500.0, 2), periods=10, transient=30)
    assert ds["force_max_N"].dims == ("direction", "value", "mesh")
    # the sweep's point at 3000 rpm is the single run (to the rounding of the split steps)
    assert _close(float(ds["force_max_N"].sel(mesh=rows[1]["name"]).values[0, 0]),
                  rows[1]["force_max_N"], 1e-6)
    from geardyn.sweep.dataset import write_csv
    p1, _ = write_csv(ds, tmp_path)
    head = p1.read_text().splitlines()[0].split(",")
    assert f"force_max_N_{rows[1]['name']}" in head and len(head) == len(set(head))


def test_response_file_has_dte_in_um(tmp_path):
    m = geardyn.load("examples/physical.toml")
    r = geardyn.simulate(m, speed=6000.0, periods=5, transient=20)
    ds = r.to_xarray()
    assert ds["dte"].attrs["units"] == "um"
    np.testing.assert_allclose(ds["dte"].values, r.dte() * m.physical.b * 1e6, rtol=1e-12)
    assert _close(ds.attrs["dynamic_factor"], r.summary["dynamic_factor"], 0)


def test_unknown_quantity_is_named_before_the_sweep():
    from geardyn.errors import ConfigError
    from geardyn.sweep.dataset import check_quantity
    m = geardyn.load("examples/physical.toml")
    with pytest.raises(ConfigError, match="force_max_N"):
        check_quantity(m, "force_max")
    check_quantity(m, "dte_ptp_um")
    with pytest.raises(ConfigError, match="lyapunov"):
        check_quantity(geardyn.load("paper"), "lyapunov")


def test_train_block_kernel_statistics_per_mesh_equal_the_series():
    """The generated block kernel (16 lanes at a time, the sweeps' path) accumulates each
    mesh's statistics in its own lane loop after the step: every lane's and every mesh's sums,
    extremes and impacts against its stored series, on a two-mesh train whose meshes lose
    contact (so that the split steps' statistics are exercised too)."""
    from geardyn.numerics import integrators
    from geardyn.numerics.codegen import BLOCK
    m = geardyn.load("examples/idler_train.toml")
    rk4 = integrators.get("rk4")
    omegas = np.linspace(0.6, 1.6, BLOCK + 3)
    r = rk4.run_lanes([m.system], omegas, periods=12, transient=30, store=True,
                      options=rk4.options(steps_per_period=64), check=False)
    assert len(m.system.meshes) == 2 and (r.status == 0).all()
    impacts = np.zeros(2)
    for i, w in enumerate(omegas):
        res = r.result(i)
        # the samples of the kept steps' ends; an impact is a step from the gap onto a
        # flank, so its count takes the window's first sample as the first step's start
        ref = series_mesh_stats(m.system, float(w), res.time[1:], res.series[1:])
        steps = series_mesh_stats(m.system, float(w), res.time, res.series)
        for mi in range(2):
            st = res.mesh_stats[mi]
            for k in STAT_KEYS:
                want = (steps if k.startswith("impact") else ref)[mi][k]
                assert _close(st[k], want, 1e-9), (i, mi, k, st[k], want)
            impacts[mi] += st["impacts_drive"] + st["impacts_back"]
    assert (impacts > 0).all() and r.split_steps.sum() > 0


def test_train_impacts_per_mesh_cycle_are_a_count_of_the_series_over_its_cycles():
    """A period T of the two-stage train is one revolution of the intermediate shaft: 67 cycles
    of stage 1 (the teeth of gear1) and 23 of stage 2 (the teeth of pinion2). Lightly loaded
    (8 N m instead of the example's 120 N m, which never loses contact) both stages rattle on
    the drive flank; the impacts per mesh cycle are the re-contacts counted here on the stored
    series of each mesh's deflection (a step from |y| <= 1 onto a flank) over all the kept
    periods, divided by periods x that mesh's own cycles per T; a sweep's point gives the same."""
    import tomllib
    with open("examples/two_stage.toml", "rb") as f:
        cfg = tomllib.load(f)
    cfg["train"]["input_torque"] = 8.0
    teeth = {g["name"]: g["teeth"] for g in cfg["gear"]}
    m = geardyn.load(cfg)
    periods = 3
    r = geardyn.simulate(m, speed=3500.0, periods=periods, transient=30, method="rk4",
                         series_periods=periods)
    cycles = {"stage1": teeth["gear1"], "stage2": teeth["pinion2"]}
    assert [law.cycles for law in m.system.meshes] == [67, 23] == list(cycles.values())
    assert r.time[-1] - r.time[0] == pytest.approx(periods * r.mesh_period, rel=1e-12)
    rows = r.summary["meshes"]
    counts = {}
    for i, row in enumerate(rows):
        y = r.states[:, m.system.mesh_state_index(i)]
        mode = np.where(y > 1.0, 1, np.where(y < -1.0, -1, 0))
        left = (mode[:-1] == 0) & (mode[1:] != 0)
        drive = int(np.count_nonzero(left & (mode[1:] > 0)))
        back = int(np.count_nonzero(left & (mode[1:] < 0)))
        n = periods * cycles[row["name"]]
        assert drive > n / 4, (row["name"], drive)  # rattling: a count worth dividing
        assert row["impacts_drive_per_cycle"] == pytest.approx(drive / n, rel=1e-12), \
            (row["name"], row["impacts_drive_per_cycle"], drive, n)
        assert row["impacts_back_per_cycle"] == pytest.approx(back / n, abs=1e-15)
        assert r.mesh_quantities(i)["impacts_drive_per_cycle"] == row["impacts_drive_per_cycle"]
        counts[row["name"]] = drive / n
    # the sweeps divide their counts on their own (sweep.dataset): the same point, the same count
    ds = geardyn.sweep(m, speed=(3500.0, 3600.0, 2), periods=periods, transient=30)
    for name, want in counts.items():
        got = float(ds["impacts_drive_per_cycle"].sel(mesh=name).values[0, 0])
        assert got == pytest.approx(want, rel=1e-12), (name, got, want)
