"""Single operating point: :func:`simulate` and its result :class:`Response` (analysis layer)."""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import settings
from .analysis.classify import (
    SETTLE_DECAY_TIMES,
    classify,
    impact_regime,
    is_settled,
    lyapunov_tolerance,
    settling_drift,
    transient_needed,
    zero_one_K,
    zero_one_note,
)
from .analysis.periodicity import detect_period
from .analysis.spectrum import amplitude_spectrum
from .analysis.engineering import dynamic_factor_note, mesh_quantities, quantity_names
from .model.config import model_to_config, simulation_defaults
from .errors import ConfigError
from .model.operating_point import resolve
from .numerics import integrators
from .numerics.integrators import check_common, raise_for_status
from .numerics.integrators.adaptive import stats_samples
from .numerics.memory import check_memory
from .model.params import Model

DEFAULT_PERIODS = settings.SIMULATE["periods"]
DEFAULT_TRANSIENT = settings.SIMULATE["transient"]
#: by default the stored time series takes at most this many bytes: a longer run keeps the
#: last whole periods that fit (``series_periods``); its statistics, Poincare samples and
#: Lyapunov exponent still cover every kept period
SERIES_CAP_BYTES = 2 ** 30
#: a train's default stored series holds at least this many periods T
TRAIN_SERIES_MIN_PERIODS = 10
#: Poincare samples (the last ones) the period detector looks at
DETECT_WINDOW = 64


def _resolve(model, omega, speed):
    """(Model, w_bar, speed [rpm] or None): the operating point (one resolver for all)."""
    model, op = resolve(model, omega, speed)
    return model, op.omega, op.speed_rpm


@dataclass
class Response:
    """Steady response at one operating point.

    Attributes
    ----------
    model : Model
    omega : float
        Nondimensional mesh frequency w_bar [-] (of the reference mesh for a train).
    speed_rpm : float or None
        Driving-gear (input) speed [rpm] (physical cases).
    method : str
        The integrator (``adaptive``, ``rk4`` or ``scipy``).
    options : dict
        Method settings (tolerances or steps per period, samples per period).
    time : (n,) array
        Nondimensional time t_bar of the kept samples.
    states : (n, n_state) array
        The states (``model.system.state_names``; the pair's: x1, x1', y1, y1', x2, x2', y2,
        y2', y, y') in units of b (velocities nondimensional, d/dt_bar).
    poincare_time, poincare : (K,), (K, n_state)
        Stroboscopic samples at t_bar = k T after the transient (T: the common period of the
        excitations, the mesh period 2 pi / w_bar for a pair).
    samples_per_period : int
        Samples of ``states`` per period T.
    stats : dict
        mean/rms/peak-to-peak of y etc. over the kept periods (the first mesh).
    mesh_stats : list of dict
        Every mesh's statistics (y, the mesh force in units of k_m b, the dynamic transmission
        error, the impacts).
    period : int or None
        Period of the Poincare sequence (None: non-periodic).
    classification : str
    counters : dict
        Steps, rejected steps, right-hand-side evaluations, events.
    lyapunov : float or None
        Largest Lyapunov exponent [1/t_bar], if computed.
    series_periods : int or None
        Periods covered by ``time``/``states`` (the last ones) when fewer than ``periods``;
        None: all of them.
    section, section_cycles : str, int
        ``"T"`` and 1: the Poincare samples and the periods are once per T; ``"mesh:NAME"``
        and the cycles of that mesh per T: once per cycle of that mesh (``periods``,
        ``transient``, ``period`` and :attr:`mesh_period` then count its cycles).
    """

    model: Model
    omega: float
    speed_rpm: float | None
    method: str
    options: dict
    periods: int
    transient: int
    time: np.ndarray
    states: np.ndarray
    poincare_time: np.ndarray
    poincare: np.ndarray
    samples_per_period: int
    stats: dict
    period: int | None
    classification: str
    counters: dict = field(default_factory=dict)
    lyapunov: float | None = None
    lyapunov_trace: np.ndarray | None = None
    diagnostics: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    series_periods: int | None = None
    mesh_stats: list = field(default_factory=list)
    #: where the Poincare section is taken: "T" (once per common period T) or "mesh:NAME"
    #: (once per cycle of that mesh, ``section_cycles`` of them per T)
    section: str = "T"
    section_cycles: int = 1

    # ---- convenient views ----------------------------------------------------------------
    @property
    def system(self):
        return self.model.system

    def _mesh(self, mesh) -> int:
        names = self.system.mesh_names
        if mesh is None:
            return 0
        if isinstance(mesh, str):
            if mesh not in names:
                raise ConfigError(f"unknown mesh '{mesh}' (meshes: {', '.join(names)})")
            return names.index(mesh)
        if not 0 <= int(mesh) < len(names):
            raise ConfigError(f"mesh index {mesh} out of range (meshes: {', '.join(names)})")
        return int(mesh)

    def mesh_columns(self, mesh=None) -> tuple[int, int]:
        """State indices of a mesh's y and y' (default: the first mesh)."""
        i = self.system.mesh_state_index(self._mesh(mesh))
        return i, i + 1

    @property
    def y(self) -> np.ndarray:
        """Mesh deflection minus static error, y/b [-] (the first mesh)."""
        return self.states[:, self.mesh_columns()[0]]

    @property
    def y_dot(self) -> np.ndarray:
        """dy/dt_bar [-] (the first mesh)."""
        return self.states[:, self.mesh_columns()[1]]

    @property
    def mesh_period(self) -> float:
        """T [t_bar]: the period of the Poincare samples (2 pi / w_bar for a pair; for a train
        the common period of all its excitations, or with ``section = "mesh:NAME"`` one cycle
        of that mesh, T / section_cycles)."""
        return self.system.period(self.omega) / self.section_cycles

    def stiffness_ratio(self, t=None, mesh=None) -> np.ndarray:
        """k(t)/k_m at the sample times (or at ``t``)."""
        m = self._mesh(mesh)
        return self.system.meshes[m].stiffness_ratio(self.time if t is None else t,
                                                    self.system.mesh_omega(m, self.omega))

    def mesh_force(self, t=None, states=None, mesh=None) -> np.ndarray:
        """Dynamic mesh force [N] (physical cases): k(t) f(y) + c y' (Eq. 3), at the sample
        times, or at times ``t`` with ``states`` (e.g. the Poincare samples)."""
        m = self._mesh(mesh)
        law = self.system.meshes[m]
        if law.force_scale is None:
            raise ConfigError("the mesh force in N needs a physical case")
        if t is None:
            t, states = self.time, self.states
        iy, iv = self.mesh_columns(m)
        return law.force_scale * law.force(t, states[:, iy], states[:, iv],
                                           self.system.mesh_omega(m, self.omega))

    def contact_force(self, t=None, states=None, mesh=None) -> np.ndarray:
        """Tooth contact force [N] (physical cases): the mesh force where a flank touches and
        pushes, positive on the drive flank, negative on the back flank, zero in the gap
        (:meth:`geardyn.model.system.MeshLaw.contact_force`), at the sample times or at ``t``
        with ``states``."""
        m = self._mesh(mesh)
        if t is None:
            t, states = self.time, self.states
        iy, _ = self.mesh_columns(m)
        return self.system.meshes[m].contact_force(states[:, iy],
                                                   self.mesh_force(t, states, mesh=m))

    def spectrum(self, component: str = "y"):
        """Amplitude spectrum of a state (default: the first mesh's y): (frequency over the
        reference mesh frequency, amplitude)."""
        names = self.system.state_names
        i = self.mesh_columns()[0] if component == "y" else names.index(component) \
            if component in names else None
        if i is None:
            raise ConfigError(f"unknown state '{component}' (states: {', '.join(names)})")
        order, amp = amplitude_spectrum(self.states[:-1, i], self.samples_per_period)
        return order * self.section_cycles / self.system.ref_cycles, amp

    @property
    def summary(self) -> dict:
        """What ``summary.json`` holds."""
        from ._version import __version__
        system = self.system
        model = self.model
        f_mesh = None
        if self.speed_rpm is not None:
            f_mesh = (model.physical.mesh_frequency(self.speed_rpm) / (2 * math.pi)
                      if model.physical is not None else
                      model.train.reference_mesh_frequency(self.speed_rpm) / (2 * math.pi))
        s = {"classification": self.classification, "period": self.period,
             "omega": self.omega, "speed_rpm": self.speed_rpm,
             "mesh_frequency_hz": f_mesh,
             "case": model.name, "source": model.source,
             "y_mean": self.stats["y_mean"], "y_rms": self.stats["y_rms"],
             "y_ptp": self.stats["y_ptp"], "y_max": self.stats["y_max"],
             "y_min": self.stats["y_min"],
             "contact_loss_fraction": self.stats["contact_loss_fraction"],
             "back_contact_fraction": self.stats["back_contact_fraction"],
             "units": {"y": "b (half backlash)", "omega": "w/wn", "speed_rpm": "rpm (driving gear)",
                       "t": "wn t", "decay_time": "t_bar (1/wn)",
                       "transient_needed": self._period_word(), "lyapunov": "1/t_bar",
                       "lyapunov_per_period": "1/" + self._period_word(one=True)},
             "method": self.method, **{k: v for k, v in self.options.items()},
             "periods": self.periods, "transient": self.transient,
             "counters": {k: v for k, v in self.counters.items() if k != "tangents"},
             "lyapunov": self.lyapunov,
             "lyapunov_per_period": (None if self.lyapunov is None
                                     else self.lyapunov * self.mesh_period),
             **self.diagnostics,
             "wall_time_s": self.wall_time_s, "geardyn_version": __version__}
        if self.series_periods is not None and self.series_periods < self.periods:
            s["series_periods"] = self.series_periods
            s["series_note"] = (
                f"the time series (response.nc / timeseries.csv, the time history, spectrum "
                f"and phase portrait) holds the last {self.series_periods} of the "
                f"{self.periods} kept {self._period_word()}; "
                "the statistics, the Poincare samples and "
                "the Lyapunov exponent cover all of them")
        s["units"].update({k: u for k, (u, _) in quantity_names(system).items()})
        if not model.is_train:
            s["impact_regime"] = impact_regime(self.stats["contact_loss_fraction"],
                                               self.stats["back_contact_fraction"])
            s.update(self.mesh_quantities(0))
            note = self._kv_note(0)
            if note:
                s["dynamic_factor_note"] = note
        if model.physical is not None:
            F = self.mesh_force()
            s["mesh_force_mean_N"] = float(F.mean())
            s["mesh_force_max_N"] = float(F.max())
            s["mesh_force_min_N"] = float(F.min())
            s["b_m"] = model.physical.b
        if model.is_train:
            T = self.mesh_period
            per = model.train.periods()
            s["units"]["speed_rpm"] = f"rpm ('{model.train.input}', the input)"
            s["units"]["omega"] = f"w/wn of mesh '{system.meshes[0].name}'"
            s["units"]["y"] = "b of each mesh"
            T = system.period(self.omega)
            c = system.max_cycles
            s["period_T"] = {
                "t_bar": T, "seconds": T / system.omega_n,
                "input_revolutions": float(per["input_revolutions"]),
                "input_revolutions_exact": str(per["input_revolutions"]),
                "mesh_cycles": {m.name: m.cycles for m in system.meshes},
                "torque_order_cycles": {t.label: t.cycles for t in system.torques},
                "fastest_cycles": c,
                "long": c > settings.LONG_PERIOD_CYCLES,
                "note": ("the Poincare samples are taken, and periods counted, once per T: "
                         "the common period of every mesh frequency and torque order")}
            kept = self.periods / self.section_cycles  # periods T
            s["cycles_run"] = {
                "kept": {m.name: kept * m.cycles for m in system.meshes},
                "transient": {m.name: self.transient / self.section_cycles * m.cycles
                              for m in system.meshes},
                "note": "cycles of each mesh in the kept and the discarded time"}
            if self.section != "T":
                s["section"] = self.section
                s["period_T"]["note"] = (
                    f"the Poincare samples are taken, and periods counted, once per cycle of "
                    f"mesh '{self.section[5:]}' ({self.section_cycles} per T, T / "
                    f"{self.section_cycles} = {self.mesh_period:.6g} t_bar): a period-n "
                    "response repeats after n of its cycles; the other excitations are not in "
                    "step with it, so a response periodic only in T is not period-n here "
                    "(docs/trains.md, 'Section per mesh cycle')")
            s["meshes"] = self.mesh_table()
        return s

    def _period_word(self, one: bool = False) -> str:
        """What the periods count: mesh periods (a pair), periods T (a train), cycles of a
        mesh (a mesh section); ``one``: the singular."""
        if self.section != "T":
            return f"{'cycle' if one else 'cycles'} of mesh '{self.section[5:]}'"
        if self.model.is_train:
            return "period T" if one else "periods T"
        return "mesh period" if one else "mesh periods"

    def mesh_table(self) -> list[dict]:
        """Per mesh: name, y_max, y_min, y_rms [b], contact_loss_fraction,
        back_contact_fraction, impact_regime, the engineering quantities
        (:meth:`mesh_quantities`) and, where K_v is undefined, ``dynamic_factor_note``."""
        out = []
        for m, law in enumerate(self.system.meshes):
            st = self.mesh_stats[m]
            row = {"name": law.name, "y_max": st["y_max"], "y_min": st["y_min"],
                   "y_rms": st["y_rms"], "y_mean": st["y_mean"], "y_ptp": st["y_ptp"],
                   "contact_loss_fraction": st["contact_loss_fraction"],
                   "back_contact_fraction": st["back_contact_fraction"],
                   "impact_regime": impact_regime(st["contact_loss_fraction"],
                                                  st["back_contact_fraction"])}
            row.update(self.mesh_quantities(m))
            note = self._kv_note(m)
            if note:
                row["dynamic_factor_note"] = note
            if law.force_scale is not None:
                row["b_m"] = law.b
            out.append(row)
        return out

    def _kv_note(self, m: int) -> str | None:
        """Why mesh m has no dynamic factor (an unloaded mesh), or None."""
        if "force_max" not in self.mesh_stats[m]:
            return None
        return dynamic_factor_note(self.system, m)

    def mesh_quantities(self, mesh=None) -> dict:
        """The engineering quantities of one mesh (:mod:`geardyn.analysis.engineering`): DTE and
        deflection [um], dynamic mesh force [N], dynamic factor, impacts per mesh cycle and the
        largest re-contact velocity [m/s]; units of b for nondimensional cases."""
        m = self._mesh(mesh)
        st = self.mesh_stats[m]
        if "force_max" not in st:
            return {}
        # periods T (the kept periods count cycles of one mesh with a mesh section)
        periods = self.periods if self.section_cycles == 1 else self.periods / self.section_cycles
        return mesh_quantities(self.system, m, st, periods)

    def dte(self, t=None, states=None, mesh=None) -> np.ndarray:
        """The dynamic transmission error y_d = y + e(t) of a mesh [b] (the seed's Eq. 1-2)."""
        m = self._mesh(mesh)
        t = self.time if t is None else t
        states = self.states if states is None else states
        law = self.system.meshes[m]
        y = states[:, self.system.mesh_state_index(m)]
        return y + law.error_value(t, self.system.mesh_omega(m, self.omega))

    # ---- output --------------------------------------------------------------------------
    def _force_columns(self, t, states):
        """(names, arrays, long names) of the forces [N] for the files: ``mesh_force`` (the
        model's total mesh force) and ``contact_force`` (the tooth contact force) for a pair,
        ``mesh_force_<mesh>`` and ``contact_force_<mesh>`` for each mesh of a train; none for
        nondimensional cases."""
        if self.model.physical is not None:
            meshes = [(0, "")]
        elif self.model.is_train:
            meshes = [(i, m.name) for i, m in enumerate(self.system.meshes)]
        else:
            return [], [], []
        names, arrays, long_names = [], [], []
        for i, name in meshes:
            tag = f"_{name}" if name else ""
            of = f" of {name}" if name else ""
            F = self.mesh_force(t, states, mesh=i)
            names.append(f"mesh_force{tag}")
            arrays.append(F)
            long_names.append(f"dynamic mesh force{of} k(t) f(y) + c y'")
        for i, name in meshes:
            tag = f"_{name}" if name else ""
            of = f" of {name}" if name else ""
            names.append(f"contact_force{tag}")
            arrays.append(self.contact_force(t, states, mesh=i))
            long_names.append(f"tooth contact force{of} (zero in the gap, never pulling)")
        return names, arrays, long_names

    def to_xarray(self):
        """An ``xarray.Dataset`` with the time series, Poincare samples and provenance."""
        import xarray as xr

        from ._version import __version__
        data = {}
        for i, name in enumerate(self.system.state_names):
            unit = "b" if "_dot" not in name else "b wn (d/dt_bar)"
            data[name] = (("t",), self.states[:, i], {"units": unit, "long_name": name})
            data[f"poincare_{name}"] = (("sample",), self.poincare[:, i],
                                        {"units": unit, "long_name": f"{name} at t = k T"})
        names, forces, whats = self._force_columns(None, None)
        _, pforces, _ = self._force_columns(self.poincare_time, self.poincare)
        for name, F, PF, what in zip(names, forces, pforces, whats):
            data[name] = (("t",), F, {"units": "N", "long_name": what})
            data[f"poincare_{name}"] = (("sample",), PF,
                                        {"units": "N", "long_name": f"{what} at t = k T"})
        dte_unit, dte_scale = "b", 1.0
        if all(law.force_scale is not None for law in self.system.meshes):
            dte_unit = "um"
        for m, law in enumerate(self.system.meshes):
            name = "dte" if len(self.system.meshes) == 1 else f"dte_{law.name}"
            scale = law.b * 1e6 if dte_unit == "um" else dte_scale
            what = "dynamic transmission error y_d = y + e" + (
                f" of mesh {law.name}" if len(self.system.meshes) > 1 else "")
            data[name] = (("t",), self.dte(mesh=m) * scale, {"units": dte_unit, "long_name": what})
        coords = {"t": ("t", self.time, {"units": "1/wn", "long_name": "nondimensional time"}),
                  "poincare_t": ("sample", self.poincare_time,
                                 {"units": "1/wn", "long_name": "Poincare sample time k T"})}
        attrs = {"geardyn_version": __version__, "case": self.model.name,
                 "source": self.model.source,
                 "config_json": json.dumps(model_to_config(self.model), default=str),
                 "summary_json": json.dumps(_jsonable(self.summary)),
                 "omega": self.omega, "method": self.method,
                 "options_json": json.dumps(self.options)}
        if self.speed_rpm is not None:
            attrs["speed_rpm"] = self.speed_rpm
        if self.system.omega_n is not None:
            attrs["omega_n_rad_s"] = self.system.omega_n
        for m, law in enumerate(self.system.meshes):
            prefix = "" if len(self.system.meshes) == 1 else f"{law.name}_"
            for k, v in self.mesh_quantities(m).items():
                attrs[prefix + k] = v
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def _repr_html_(self) -> str:
        """Jupyter: a summary table and the four diagrams (:mod:`geardyn.reprs`)."""
        from .reprs import response_html
        return response_html(self)

    def _repr_png_(self) -> bytes:
        """Jupyter: the four diagrams as PNG."""
        from .reprs import response_png
        return response_png(self)

    def plot(self, ax=None, fig=None, last_periods: int = 10, max_order: float = 4.0,
             mesh=None):
        """The four panels of the paper's Figs. 2-6: time history, spectrum, phase portrait,
        Poincare map, into four Axes ``ax`` or a Figure ``fig`` (default: a new Figure); for a
        train one row of them per mesh (or only ``mesh``). Returns the matplotlib Figure;
        never shows it."""
        from .plots.response import plot_response
        return plot_response(self, fig=fig, ax=ax, last_periods=last_periods,
                             max_order=max_order, mesh=mesh)

    def save(self, out_dir: str | Path, fmt: str = "netcdf", plot: bool = True,
             mesh=None) -> list[Path]:
        """Write response.png, response.nc (or timeseries.csv + poincare.csv) and summary.json
        into ``out_dir``, all or nothing. Returns the paths written."""
        from .io import dumps, staged_outputs
        if fmt not in ("netcdf", "csv"):
            raise ConfigError(f"format must be 'netcdf' or 'csv', got {fmt!r}")
        names = ["summary.json"]
        with staged_outputs(out_dir) as stage:
            (stage / "summary.json").write_text(dumps(self.summary))
            if fmt == "netcdf":
                self.to_xarray().to_netcdf(stage / "response.nc", engine="h5netcdf")
                names.append("response.nc")
            else:
                self.write_csv(stage)
                names += ["timeseries.csv", "poincare.csv"]
            if plot:
                # a bare Figure renders without pyplot: no global backend state is touched
                self.plot(mesh=mesh).savefig(stage / "response.png", dpi=120)
                names.append("response.png")
        # files of an earlier run in the other format would contradict summary.json
        stale = ["timeseries.csv", "poincare.csv"] if fmt == "netcdf" else ["response.nc"]
        if not plot:
            stale.append("response.png")
        for name in stale:
            (Path(out_dir) / name).unlink(missing_ok=True)
        return [Path(out_dir) / n for n in names]

    def write_csv(self, folder: str | Path) -> None:
        """timeseries.csv and poincare.csv: columns t, the states (and mesh_force_N,
        contact_force_N); for a train also t_s [s], mesh_force_<mesh>_N and
        contact_force_<mesh>_N."""
        folder = Path(folder)
        for fname, t, X in (("timeseries.csv", self.time, self.states),
                            ("poincare.csv", self.poincare_time, self.poincare)):
            header = ["t"]
            cols = [t]
            if self.model.is_train:
                header.append("t_s")
                cols.append(t / self.system.omega_n)
            header += list(self.system.state_names)
            cols += [X[:, i] for i in range(X.shape[1])]
            names, forces, _ = self._force_columns(t, X)
            for name, F in zip(names, forces):
                header.append(f"{name}_N")
                cols.append(F)
            np.savetxt(folder / fname, np.column_stack(cols), delimiter=",",
                       header=",".join(header), comments="", fmt="%.12g")


def transient_check(system, omega: float, transient: int, from_rest: bool = True,
                    section_cycles: int = 1) -> dict:
    """Compare the transient (``transient`` periods T at w_bar ``omega``) with
    ``SETTLE_DECAY_TIMES`` slowest decay times tau of the linear system in contact
    (:func:`geardyn.numerics.linear.decay_time`), and warn when it is shorter and the run starts
    from rest (the static equilibrium; a given initial state may already be near the response).

    Returns ``{"decay_time": tau [t_bar] or None (undamped), "transient_needed": periods T or
    None, "mode": the degree of freedom of the slowest mode}``. With ``section_cycles`` = c the
    periods are T / c (a mesh section: one cycle of that mesh)."""
    from .model.system import as_system
    from .numerics.linear import decay_time
    system = as_system(system)
    tau, mode = decay_time(system)
    # periods T (for a pair the mesh period): the reference frequency over its cycles per T
    need = transient_needed(tau, omega * section_cycles / system.ref_cycles)
    # a transient that is not a whole number is refused by the integrator, with its message
    valid = isinstance(transient, (int, np.integer)) and not isinstance(transient, bool)
    if from_rest and valid and need is not None and transient < need:
        T = system.period(omega) / section_cycles
        word = ("mesh cycles" if section_cycles > 1 else
                "periods T" if system.max_cycles > 1 else "mesh periods")
        warnings.warn(
            f"the transient of {transient} {word} ({transient * T:.4g} t_bar at "
            f"w_bar = {omega:g}) is shorter than {SETTLE_DECAY_TIMES:g} decay times of the "
            f"slowest mode in y ({mode}, tau = {tau:.4g} t_bar): the response may not have "
            f"settled; a transient of {need} {word} lets it decay to "
            f"e^-{SETTLE_DECAY_TIMES:g}", stacklevel=3)
    return {"decay_time": None if not math.isfinite(tau) else tau, "transient_needed": need,
            "mode": mode}


def _jsonable(obj):
    from .io import to_jsonable
    return to_jsonable(obj)


def poincare_columns(system) -> list[int]:
    """State indices of every mesh's (y, y'): what the period detector compares."""
    out = []
    for m in range(len(system.meshes)):
        i = system.mesh_state_index(m)
        out += [i, i + 1]
    return out


def response_period_of(system, poincare, mesh_stats) -> int | None:
    """Period of the Poincare sequence of every mesh's (y, y'), or None; the tolerance is
    relative to the largest peak-to-peak of y and y' over the meshes."""
    scale = max(max(st["y_ptp"], st["y_dot_max"] - st["y_dot_min"]) for st in mesh_stats)
    P = poincare[:, poincare_columns(system)]
    from .analysis.classify import MAX_PERIOD
    return detect_period(P[-DETECT_WINDOW:], scale=scale, max_period=MAX_PERIOD)


def simulate(model, omega: float | None = None, *, speed: float | None = None,
             periods: int | None = None, transient: int | None = None,
             method: str | None = None, steps_per_period: int | None = None,
             rtol: float | None = None, atol: float | None = None, initial=None,
             samples_per_period: int | None = None, lyapunov: bool | None = None,
             series_periods: int | None = None, progress=None,
             section: str | None = None) -> Response:
    """Simulate one operating point and analyse the steady response.

    Parameters
    ----------
    model : Model, path, preset name or dict
        The case (see :func:`geardyn.load`): a gear pair or a gear train.
    omega : float, optional
        Nondimensional mesh frequency w_bar = w/wn [-] (of the first mesh for a train).
    speed : float, optional
        Driving-gear speed n1 [rpm] (physical cases; a train's input body); w = 2 pi n1 z1 / 60.
    periods : int
        Periods T kept for analysis (default 200, or ``[simulation] periods``); T is the mesh
        period of a pair, the common period of all excitations of a train.
    transient : int
        Periods T discarded first (default 500 for a pair, or ``[simulation] transient``; for
        a train as many cycles of its fastest excitation: :func:`default_transient`).
    method : str
        Integrator from the registry (:func:`geardyn.numerics.integrators.names`): default
        ``adaptive`` (Dormand-Prince 5(4) with the gap crossings located), ``rk4``, ``scipy``.
    steps_per_period : int
        RK4 steps per shortest excitation period (default 256).
    rtol, atol : float
        Adaptive tolerances (default 1e-9, 1e-12 [units of b]).
    initial : one value per state, optional
        Initial state; default: static equilibrium under the mean load.
    samples_per_period : int
        Samples per period of the stored time series for the adaptive and scipy methods
        (default 64); RK4 stores every step. The statistics and the classification do not
        depend on it (they are taken on at least 64 samples per period).
    lyapunov : bool, optional
        Compute the largest Lyapunov exponent (variational equation with the exact piecewise
        Jacobian), which tells quasi-periodic from chaotic responses. Default: on for the
        methods that can (``adaptive``, ``rk4``; about twice the cost).
    series_periods : int, optional
        Periods of the time series to keep (the last ones; ``adaptive`` and ``rk4``).
        Default: all ``periods`` while the series takes at most :data:`SERIES_CAP_BYTES`
        (1 GiB), else the last periods that fit; for a train the last max(10, ceil(200 / c))
        periods T, c the cycles of its fastest excitation (a mesh or a torque order) in T;
        ``summary.json`` then says so
        (``series_periods``, ``series_note``). The statistics, the Poincare samples and the
        Lyapunov exponent always cover all ``periods``.
    progress : callable(done, total), optional
        Called with the periods done after each compiled slice (about a quarter second).
    section : str, optional
        Where the Poincare section is taken: ``"T"`` (default) once per common period T;
        ``"mesh:NAME"`` once per cycle of the mesh NAME (the adaptive method), for a train
        whose T spans many cycles (a hunting-tooth train's thousands). ``periods``,
        ``transient``, ``series_periods`` and "period-n" then count cycles of that mesh
        (defaults: 200 kept, ceil(500 c_NAME / c) discarded, c the fastest excitation's cycles
        per T), the statistics cover the kept cycles (not necessarily a whole T), and a
        response that repeats only after T shows as not period-n (docs/trains.md).

    Returns
    -------
    Response

    Notes
    -----
    Before it starts, the memory the run will take is estimated (:func:`memory_estimate`); a
    run that would need more than half the machine's memory is refused with the amount.
    """
    model, omega, speed = _resolve(model, omega, speed)
    system = model.system
    section, c_s = section_of(system, section)
    sim = simulation_defaults(model)
    defaults = {**settings.SIMULATE, **sim}
    periods = int(defaults["periods"]) if periods is None else periods
    if transient is None:
        transient = int(sim["transient"]) if "transient" in sim else \
            default_transient(system, c_s)
    if method is None:
        method = defaults["method"]
        try:
            integ = integrators.get(method)
        except ConfigError as e:
            raise ConfigError(f"[simulation]: 'method': {e}") from None
    else:
        integ = integrators.get(method)
    opts = integ.options(defaults, steps_per_period=steps_per_period, rtol=rtol, atol=atol,
                         samples_per_period=samples_per_period)
    if lyapunov is None:
        lyapunov = integ.capabilities.lyapunov
    if lyapunov and not integ.capabilities.lyapunov:
        raise ConfigError(f"the {integ.name} method does not compute Lyapunov exponents")
    if section != "T" and not integ.capabilities.sections:
        takers = [m for m in integrators.names() if integrators.get(m).capabilities.sections]
        raise ConfigError(f"section = {section!r} (once per mesh cycle) needs the "
                          f"{' or '.join(takers)} method: {integ.name} restarts its excitation "
                          "tables every period T")
    if initial is None and "initial" in sim:
        initial = sim["initial"]
    check_common(omega, periods, transient)
    if integ.capabilities.lanes:  # RK4 stores every step
        from .numerics.integrators.rk4 import check_steps, steps_per_T
        check_steps(system, omega, opts.steps_per_period, speed)
        M = steps_per_T(system, opts.steps_per_period)
    else:  # per period T (per mesh cycle with a mesh section)
        M = -(-int(opts.samples_per_period) * system.max_cycles // c_s)
    K = _series_periods(series_periods, periods, M, integ, system.n_state,
                        -(-system.max_cycles // c_s))
    word = (f"cycles of mesh '{section[5:]}'" if section != "T" else
            "periods T" if system.max_cycles > 1 else "mesh periods")
    check_memory(memory_estimate(method, periods, K, M, lyapunov, system.n_state),
                 f"simulate ({periods} kept {word}, a time series of {K} of them x {M} "
                 f"{'steps' if integ.capabilities.lanes else 'samples'} each)",
                 "lower periods (--periods), series_periods (--series-periods) or "
                 + ("steps_per_period (--steps-per-period)" if integ.capabilities.lanes else
                    "samples_per_period (--samples-per-period)")
                 + (", or take the section once per mesh cycle (section = 'mesh:NAME', "
                    "--section mesh:NAME)" if section == "T" and system.max_cycles > 1 else ""))
    settle = transient_check(system, omega, transient, from_rest=initial is None,
                             section_cycles=c_s)
    extra = {"section_cycles": c_s} if c_s != 1 else {}
    run = raise_for_status(integ.run(system, omega, periods=periods, transient=transient,
                                     options=opts, initial=initial, store=True,
                                     lyapunov=lyapunov, progress=progress,
                                     series_periods=K if K < periods else None, **extra))
    if not run.mesh_stats:  # scipy's statistics: from the stored series
        run.mesh_stats = [dict(run.stats)]
    # the amplitudes the period tolerance is relative to: from the statistics (every RK4 step,
    # or at least 64 samples per period), never from a decimated stored series
    period = response_period_of(system, run.poincare, run.mesh_stats)
    settled = None
    if period is not None:
        settled = True
        for m, st in enumerate(run.mesh_stats):
            iy = system.mesh_state_index(m)
            y_ptp, y_dot_ptp = float(st["y_ptp"]), float(st["y_dot_max"] - st["y_dot_min"])
            if not is_settled(run.poincare[:, iy], run.poincare[:, iy + 1], period, y_ptp,
                              y_dot_ptp):
                settled = False
                d = settling_drift(run.poincare[:, iy], period, y_ptp)
                warnings.warn(
                    f"the response at w_bar = {omega:g} has not settled: its last Poincare "
                    f"samples repeat with period {period}, but the mean of y moves by "
                    f"{100 * d:.3g} % of its peak-to-peak between the first and the second half "
                    f"of the {periods} kept periods; classified non-periodic (settled: false); "
                    "give a longer transient"
                    + (f" (>= {settle['transient_needed']} {word})"
                       if settle["transient_needed"] and transient < settle["transient_needed"]
                       else ""), stacklevel=2)
                break
        if not settled:
            period = None
    iy0 = system.mesh_state_index(0)
    zero_one_k = zero_one_K(run.poincare[:, iy0])
    kept_time = periods * 2 * math.pi * system.ref_cycles / omega / c_s  # periods * T (/ c_s)
    label = classify(period, run.lyapunov, zero_one_k, kept_time=kept_time,
                     samples=len(run.poincare), settled=settled)
    # K only from enough samples (None otherwise), and why not
    diagnostics = {"zero_one_K": zero_one_k if math.isfinite(zero_one_k) else None,
                   "zero_one_K_note": zero_one_note(len(run.poincare)), "settled": settled,
                   "decay_time": settle["decay_time"],
                   "transient_needed": settle["transient_needed"]}
    if run.lyapunov is not None:
        diagnostics["lyapunov_tolerance"] = lyapunov_tolerance(kept_time)
    return Response(model=model, omega=omega, speed_rpm=speed, method=integ.name,
                    options=run.options, periods=periods, transient=transient, time=run.time,
                    states=run.series, poincare_time=run.poincare_time, poincare=run.poincare,
                    samples_per_period=M, stats=run.stats, period=period,
                    classification=label, counters=run.counters, diagnostics=diagnostics,
                    lyapunov=run.lyapunov, lyapunov_trace=run.lyapunov_trace,
                    wall_time_s=run.wall_time_s, series_periods=K if K < periods else None,
                    mesh_stats=run.mesh_stats, section=section, section_cycles=c_s)


def section_of(system, section: str | None) -> tuple[str, int]:
    """(``"T"`` or ``"mesh:NAME"``, cycles of the section's period per T) of ``section``
    (None: ``"T"``, once per common period T), the mesh name checked."""
    if section is None or section == "T":
        return "T", 1
    if not isinstance(section, str) or not section.startswith("mesh:"):
        raise ConfigError(f"section must be 'T' (once per common period T) or 'mesh:NAME' (once "
                          f"per cycle of a mesh), got {section!r}", keywords=("section",))
    name = section[5:]
    names = system.mesh_names
    if name not in names:
        raise ConfigError(f"section {section!r}: unknown mesh '{name}' (meshes: "
                          f"{', '.join(names)})", keywords=("section",))
    return section, int(system.meshes[names.index(name)].cycles)


def default_transient(system, section_cycles: int = 1) -> int:
    """The default transient [periods T]: as many cycles of the fastest excitation as a pair's
    default (``settings.SIMULATE['transient']`` mesh periods; a pair's T is one cycle), so
    ceil(500 / c) for a train whose T spans c cycles of its fastest excitation, a mesh or a
    torque order (8 T for a 21/67 x 23/71 gearbox, whose T holds 67 stage-1 cycles: 500 T
    would be 33,500 of them).
    :func:`transient_check` still warns where the slowest mode needs longer. With a mesh
    section (``section_cycles`` = c_s cycles of that mesh per T) the same time in its cycles,
    ceil(500 c_s / c)."""
    return max(1, math.ceil(DEFAULT_TRANSIENT * section_cycles / system.max_cycles))


def _series_periods(series_periods, periods: int, M: int, integ, n_state: int = 10,
                    cycles: int = 1) -> int:
    """Periods of the stored time series (the last ones), from ``series_periods``. By default
    a pair keeps all (up to :data:`SERIES_CAP_BYTES`); a train whose T spans ``cycles`` > 1
    cycles of its fastest excitation keeps the last max(:data:`TRAIN_SERIES_MIN_PERIODS`,
    ceil(200 / cycles)) periods T, at least as many cycles as a pair's default 200 (all of
    them would be a file of hundreds of MB)."""
    partial = integ.capabilities.lanes or integ.capabilities.tangents
    if series_periods is None:
        if not partial:  # scipy's statistics come from the stored series
            return periods
        fit = SERIES_CAP_BYTES // (_held_samples(integ.name, M) * n_state * 8)
        K = min(periods, max(fit, 10))
        if cycles > 1:
            K = min(K, max(TRAIN_SERIES_MIN_PERIODS, math.ceil(DEFAULT_PERIODS / cycles)))
        return int(K)
    if isinstance(series_periods, bool) or not isinstance(series_periods, (int, np.integer)) \
            or series_periods < 1:
        raise ConfigError(f"series_periods must be a whole number >= 1, got {series_periods!r}")
    if series_periods > periods:
        raise ConfigError(f"series_periods ({series_periods}) must be <= periods ({periods})")
    if not partial and series_periods < periods:
        raise ConfigError(f"the {integ.name} method keeps the whole series (its statistics come "
                          "from it): series_periods does not apply")
    return int(series_periods)


def _held_samples(method: str, M: int) -> int:
    """Samples per period the integrator holds for a series of ``M`` per period: every RK4
    step; the adaptive and scipy methods sample at least 64 per period (the statistics' grid)
    and hand back every k-th."""
    return M if integrators.runs_lanes(method) else stats_samples(M)


def memory_estimate(method: str, periods: int, series_periods: int, M: int,
                    lyapunov: bool, n_state: int = 10) -> int:
    """Bytes a :func:`simulate` run (and writing its files) takes, about: the series of
    ``series_periods`` periods as the integrator holds it (:func:`_held_samples` per period,
    ``n_state`` states of 8 bytes, and its times) with the copies made writing it at ``M``
    samples per period (mesh force, CSV table, spectrum: measured at 1.0-1.2 times the series,
    counted as 1.5), what grows with ``periods`` (the Poincare samples, their times and the
    Lyapunov trace), and 50 MiB for the figure."""
    row = 8 * n_state
    n_held = series_periods * _held_samples(method, M) + 1
    n = series_periods * M + 1
    per_sample = row if method != "scipy" else 500 * n_state // 10  # scipy: Python lists first
    series = n_held * (per_sample + 8) + int(1.5 * n * row)
    per_period = row + 8 + (8 if lyapunov else 0)
    return int(series + 2 * periods * per_period + 50 * 2 ** 20)
