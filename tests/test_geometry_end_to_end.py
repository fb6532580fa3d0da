"""A [geometry] case through simulate and sweep, end to end."""

from pathlib import Path

import numpy as np
import xarray as xr

import geardyn
from geardyn.cli import main

GEOMETRY = Path(__file__).resolve().parents[1] / "examples" / "geometry.toml"


def test_geometry_case_sweep_matches_single_point_runs():
    model = geardyn.load(GEOMETRY)
    speeds = (8000.0, 26000.0, 4)
    ds = geardyn.sweep(model, speed=speeds, periods=60, transient=60, samples=20,
                       steps_per_period=128)
    assert ds.sizes["value"] == 4
    for i, n1 in enumerate(np.linspace(*speeds[:2], speeds[2])):
        r = geardyn.simulate(model, speed=n1, periods=60, transient=60, method="rk4",
                             steps_per_period=128, lyapunov=False)
        # same integrator, same start (static equilibrium), same steps: the same numbers
        assert np.allclose(ds["poincare_y"].values[0, i], r.poincare[-20:, 8], rtol=0,
                           atol=1e-12)
        assert ds["omega"].values[i] == np.float64(model.omega_from_speed(n1))


def test_geometry_key_sweep_through_the_cli(tmp_path):
    """--param over a [geometry] key re-derives the model at each point: a larger Young's
    modulus [Pa] stiffens the mesh (k_m ~ E) but leaves the masses, so wn ~ sqrt(E) rises and
    w_bar falls at a fixed speed. (The face width would not do: it scales k_m and the blank
    masses alike, leaving wn unchanged.)"""
    out = tmp_path / "s"
    rc = main(["sweep", str(GEOMETRY), "--param", "youngs_modulus", "1.5e11", "2.5e11", "3",
               "--speed", "12000", "--periods", "40", "--transient", "40", "--samples", "10",
               "--out", str(out)])
    assert rc == 0
    ds = xr.open_dataset(out / "sweep.nc", engine="h5netcdf")
    w = ds["omega"].values
    ds.close()
    assert np.all(np.diff(w) < 0)
    # wn ~ sqrt(E) when E sets the mesh stiffness alone: w_bar ~ 1/sqrt(E)
    assert np.allclose(w * np.sqrt([1.5e11, 2.0e11, 2.5e11]), w[0] * np.sqrt(1.5e11), rtol=2e-3)
    models = [geardyn.model.config.model_with_param(geardyn.load(GEOMETRY), "youngs_modulus", v)
              for v in (1.5e11, 2.0e11, 2.5e11)]
    assert np.allclose(w, [m.omega_from_speed(12000.0) for m in models], rtol=1e-12)
