"""The command line: outputs, columns, summaries, and one-line errors for bad input."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from conftest import BASE, physical_table

from geardyn.cli import main

PHYS_KEYS_ORDER = ("x1", "x1_dot", "y1", "y1_dot", "x2", "x2_dot", "y2", "y2_dot", "y", "y_dot")


def _toml(table: str, d: dict) -> str:
    lines = [f"[{table}]"]
    for k, v in d.items():
        lines.append(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"')
    return "\n".join(lines).replace("nan", "nan") + "\n"


@pytest.fixture
def nondim_cfg(tmp_path):
    p = tmp_path / "nd.toml"
    p.write_text(_toml("nondimensional", BASE))
    return p


@pytest.fixture
def phys_cfg(tmp_path):
    p = tmp_path / "ph.toml"
    p.write_text(_toml("physical", physical_table()))
    return p


def test_simulate_netcdf_outputs(nondim_cfg, tmp_path, capsys):
    out = tmp_path / "o"
    rc = main(["simulate", str(nondim_cfg), "--omega", "1.2", "--periods", "20",
               "--transient", "600", "--out", str(out)])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["response.nc", "response.png",
                                                      "summary.json"]
    s = json.loads((out / "summary.json").read_text())
    assert s["classification"] == "period-1" and s["period"] == 1
    assert s["omega"] == 1.2 and s["method"] == "adaptive" and s["rtol"] == 1e-9
    for key in ("y_mean", "y_rms", "y_ptp", "contact_loss_fraction", "geardyn_version"):
        assert key in s
    assert 0 <= s["contact_loss_fraction"] < 1
    ds = xr.open_dataset(out / "response.nc", engine="h5netcdf")
    assert ds["y"].size == 20 * 64 + 1
    T = 2 * np.pi / 1.2
    assert np.allclose(ds["poincare_t"].values, (600 + np.arange(1, 21)) * T)
    # Poincare samples are the states at t = k T: they coincide with the series there
    assert np.allclose(ds["poincare_y"].values[-1], ds["y"].values[-1], atol=1e-12)
    assert json.loads(ds.attrs["config_json"])["nondimensional"]["k11"] == BASE["k11"]
    ds.close()


def test_simulate_csv_physical_columns(phys_cfg, tmp_path):
    out = tmp_path / "o"
    rc = main(["simulate", str(phys_cfg), "--speed", "9000", "--periods", "10",
               "--transient", "50", "--method", "rk4", "--format", "csv", "--out", str(out)])
    assert rc == 0
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", *PHYS_KEYS_ORDER, "mesh_force_N", "contact_force_N"]
    assert len(rows) == 1 + 10 * 256 + 1
    with open(out / "poincare.csv") as f:
        prow = list(csv.reader(f))
    assert prow[0] == ["t", *PHYS_KEYS_ORDER, "mesh_force_N", "contact_force_N"] \
        and len(prow) == 11
    # the Poincare rows are the series rows at t = k T (every 256th step), force included
    assert [float(v) for v in prow[-1]] == [float(v) for v in rows[-1]]
    s = json.loads((out / "summary.json").read_text())
    assert s["speed_rpm"] == 9000 and s["steps_per_period"] == 256
    force = np.array([float(r[-2]) for r in rows[1:]])
    # the mean mesh force carries the load: T1/r1 within the dynamic swing
    assert force.min() < 93.73 / 0.024667 < force.max()


def test_simulate_initial_state(nondim_cfg, tmp_path):
    out = tmp_path / "o"
    init = "0.1,0,0,0,0,0,0,0,1.5,0"
    assert main(["simulate", str(nondim_cfg), "--omega", "1.2", "--periods", "5",
                 "--transient", "0", "--initial", init, "--format", "csv",
                 "--out", str(out)]) == 0
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    # the first sample is the given state at t = 0
    assert [float(v) for v in rows[1]] == [0.0, 0.1, 0, 0, 0, 0, 0, 0, 0, 1.5, 0.0]
    # and it differs from the default start (the static equilibrium)
    out2 = tmp_path / "o2"
    assert main(["simulate", str(nondim_cfg), "--omega", "1.2", "--periods", "5",
                 "--transient", "0", "--format", "csv", "--out", str(out2)]) == 0
    with open(out2 / "timeseries.csv") as f:
        assert float(list(csv.reader(f))[1][9]) != 1.5


def test_params_json(phys_cfg, capsys):
    assert main(["params", str(phys_cfg), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("k11", "xi55", "k15", "xi25", "xi35", "Fm", "ea"):
        assert k in d["nondimensional"]
    assert d["z1"] == 21 and d["omega_n"] > 0
    # w_bar = 1 at the speed reported
    assert d["speed_rpm_at_omega_1"] * 2 * np.pi * 21 / 60 == pytest.approx(d["omega_n"])


def _run_cli(args, tmp_path):
    r = subprocess.run([sys.executable, "-m", "geardyn.cli", *args], capture_output=True,
                       text=True, cwd=tmp_path)
    return r.returncode, r.stdout, r.stderr


def _bad_cfg(tmp_path, table, d, name="bad.toml"):
    p = tmp_path / name
    p.write_text(_toml(table, d))
    return str(p)


BAD = [
    ("nondimensional", dict(BASE, xi5=0.1), "unknown key 'xi5'"),
    ("nondimensional", {k: v for k, v in BASE.items() if k != "k44"}, "missing key 'k44'"),
    ("physical", physical_table(m1=-1.0), "'m1' must be > 0"),
    ("physical", physical_table(b=0.0), "'b' must be > 0"),
    ("nondimensional", dict(BASE, ka=1.2), "'ka'"),
    ("nondimensional", dict(BASE, Fm=float("nan")), "'Fm' must be finite"),
]


@pytest.mark.parametrize("table,d,msg", BAD)
def test_bad_config_one_line_error(tmp_path, capsys, table, d, msg):
    cfg = _bad_cfg(tmp_path, table, d)
    out = tmp_path / "out"
    rc = main(["simulate", cfg, "--omega", "1.0", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert msg in err and "\n" not in err and "Traceback" not in err
    assert not out.exists()


def test_bad_input_in_subprocess_has_no_traceback(tmp_path):
    cfg = _bad_cfg(tmp_path, "nondimensional", dict(BASE, kaa=0.1))
    rc, out, err = _run_cli(["simulate", cfg, "--omega", "1"], tmp_path)
    assert rc == 2 and "did you mean 'ka'" in err and "Traceback" not in err
    rc, _, err = _run_cli(["simulate", cfg, "--omega", "-1"], tmp_path)
    assert rc == 2 and "--omega" in err and "Traceback" not in err


def test_speed_needs_physical(nondim_cfg, tmp_path, capsys):
    assert main(["simulate", str(nondim_cfg), "--speed", "3000", "--out",
                 str(tmp_path / "o")]) == 2
    assert "a speed [rpm] needs a [physical]" in capsys.readouterr().err


def test_too_few_steps_names_the_mode(nondim_cfg, tmp_path, capsys):
    rc = main(["simulate", str(nondim_cfg), "--omega", "0.3", "--method", "rk4",
               "--steps-per-period", "8", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "too few for the stiffest mode" in err and "needs at least" in err
    assert not (tmp_path / "o").exists()
    # the library names its keyword, the command line its flag
    assert err.startswith("geardyn: error: --steps-per-period = 8 is too few")


def test_library_keywords_in_errors_read_as_the_commands_flags(nondim_cfg, tmp_path, capsys):
    """A library error names its keyword arguments (at_omega, starts, direction); the command
    line shows its own flags in their place (sweep's operating point of --param is --omega or
    --speed), and leaves config keys (quoted, or the valid-key list) as they are."""
    assert main(["sweep", str(nondim_cfg), "--param", "Fm", "0.05", "0.2", "5", "--out",
                 str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "needs the operating point: --omega (w_bar) or --speed [rpm]" in err
    assert "at_omega" not in err and "omega/speed in the config's [simulation]" in err
    assert main(["sweep", str(nondim_cfg), "--omega", "0.5", "1", "4", "--starts", "4",
                 "--direction", "up", "--out", str(tmp_path / "b")]) == 2
    assert "--starts (several initial states per point) needs --direction 'independent'" in \
        capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(nondim_cfg.read_text() + "\n[simulation]\nsteps_per_perod = 64\n")
    assert main(["simulate", str(bad), "--omega", "0.5", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'steps_per_period'?" in err and ", steps_per_period," in err
    assert not any((tmp_path / d).exists() for d in "abc")


@pytest.mark.parametrize("method", ["adaptive", "rk4"])
def test_blow_up_reports_time_and_leaves_nothing(tmp_path, capsys, method):
    # undamped, strong stiffness fluctuation at the parametric resonance: unbounded growth
    d = dict(BASE, xi11=0.0, xi22=0.0, xi33=0.0, xi44=0.0, xi55=0.0, mu=0.0, ka=0.6, Fm=0.5,
             ea=0.1, eb=0.0)
    cfg = _bad_cfg(tmp_path, "nondimensional", d)
    out = tmp_path / "o"
    rc = main(["simulate", cfg, "--omega", "3.2", "--method", method, "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "blew up" in err and "t_bar =" in err
    assert not out.exists()


def test_existing_out_dir_keeps_old_files_on_failure(tmp_path, capsys, nondim_cfg):
    out = tmp_path / "o"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    rc = main(["simulate", str(nondim_cfg), "--omega", "0.3", "--method", "rk4",
               "--steps-per-period", "8", "--out", str(out)])
    assert rc == 2 and [p.name for p in out.iterdir()] == ["keep.txt"]


def test_plot_into_given_axes_or_new_figure():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    import geardyn
    r = geardyn.simulate({"nondimensional": BASE}, omega=1.2, periods=8, transient=8,
                         lyapunov=False)
    fig = r.plot()
    assert len(fig.axes) == 4 and r.classification in fig._suptitle.get_text()
    f2 = Figure()
    axs = f2.subplots(2, 2)
    assert r.plot(ax=axs) is f2
    assert axs[1, 1].get_title().startswith("(d) Poincare map")
    with pytest.raises(ValueError, match="4 Axes"):
        r.plot(ax=axs[0])


def test_out_is_a_file(nondim_cfg, tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    rc = main(["simulate", str(nondim_cfg), "--omega", "1.2", "--periods", "5", "--out", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "is a file, not a folder" in err and f.read_text() == "x"


def test_folder_as_config_one_line(tmp_path, capsys):
    rc = main(["params", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "a folder" in err and "\n" not in err


def test_options_of_the_other_method_refused(nondim_cfg, tmp_path, capsys):
    rc = main(["simulate", str(nondim_cfg), "--omega", "1.2", "--method", "rk4", "--rtol",
               "1e-6", "--out", str(tmp_path / "a")])
    assert rc == 2 and "'rtol' does not apply to the rk4 method" in capsys.readouterr().err
    rc = main(["simulate", str(nondim_cfg), "--omega", "1.2", "--steps-per-period", "64",
               "--out", str(tmp_path / "b")])
    assert rc == 2 and "'steps_per_period' does not apply to the adaptive method" in \
        capsys.readouterr().err


def test_rerun_in_the_other_format_leaves_no_stale_data(nondim_cfg, tmp_path):
    out = tmp_path / "o"
    args = ["simulate", str(nondim_cfg), "--omega", "1.2", "--periods", "4", "--transient", "4",
            "--out", str(out)]
    assert main(args + ["--format", "csv"]) == 0
    assert (out / "timeseries.csv").exists()
    assert main(args) == 0
    assert sorted(p.name for p in out.iterdir()) == ["response.nc", "response.png",
                                                      "summary.json"]


def test_sweep_out_is_a_file(nondim_cfg, tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    rc = main(["sweep", str(nondim_cfg), "--omega", "1.0", "1.2", "3", "--periods", "5",
               "--transient", "5", "--out", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "is a file, not a folder" in err and f.read_text() == "x"


def test_the_command_line_starts_without_the_heavy_layers():
    """``import geardyn.cli`` (every command's parser) loads neither numba nor scipy, xarray,
    matplotlib or dask: a command imports the layers it uses when it runs. And importing the
    submodules geardyn.simulate / geardyn.sweep leaves geardyn.simulate / geardyn.sweep the
    functions."""
    import subprocess
    import sys
    code = ("import sys, geardyn.cli; heavy = [m for m in ('numba', 'scipy', 'xarray', "
            "'matplotlib', 'dask') if m in sys.modules]; print(heavy); "
            "import geardyn.sweep.dataset, geardyn.simulate, geardyn; "
            "print(callable(geardyn.sweep), callable(geardyn.simulate))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "[]", out
    assert out[1] == "True True"


def test_the_package_pickles_by_name():
    """Functions sent to Dask workers refer to the package: the package module (its own class,
    for the lazy names) pickles by name, with pickle and with cloudpickle, to the same module."""
    import pickle

    import cloudpickle

    import geardyn
    assert pickle.loads(pickle.dumps(geardyn)) is geardyn
    f = pickle.loads(cloudpickle.dumps(lambda: geardyn.__version__))
    assert f() == geardyn.__version__


def test_version_is_written_once_and_installed_as_such():
    """`geardyn --version`, the package's ``__version__`` and the installed metadata (which
    pyproject.toml reads from geardyn/_version.py) are one number."""
    from importlib.metadata import version

    import geardyn
    r = subprocess.run([sys.executable, "-m", "geardyn.cli", "--version"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stdout.strip() == f"geardyn {geardyn.__version__}"
    assert version("geardyn") == geardyn.__version__
