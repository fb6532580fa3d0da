"""The operating point and the swept quantity, resolved in one place (model layer).

Every analysis (simulate, sweep, map, basins, orbit, continue, harmonic balance) takes its
operating point as ``omega`` (w_bar of the reference mesh) or ``speed`` (the input body's rpm:
the pair's driving gear, a train's ``input``), or sweeps one of them or a numeric config key at
a fixed operating point. :func:`resolve` and :func:`axis` turn those arguments into numbers once;
the defaults come from the config's ``[simulation]`` table. The errors name the argument or key
the user gave (``omega``, ``speed``, ``at_omega``, the config key), never a command-line flag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np

from ..errors import ConfigError

SPEED_NAMES = ("speed", "speed_rpm")


@dataclass(frozen=True)
class OperatingPoint:
    """w_bar of the reference mesh [-] and the input speed [rpm] (None for nondimensional
    cases)."""

    omega: float
    speed_rpm: float | None = None


def _positive(label, v) -> float:
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v) or v <= 0:
        what = "a number of rpm" if "speed" in label else "a finite number"
        raise ConfigError(f"{label} must be {what} > 0, got {v!r}")
    return float(v)


def at(model, omega=None, speed=None, *, defaults: bool = True,
       what: str = "the operating point") -> OperatingPoint:
    """The operating point from ``omega`` (w_bar) or ``speed`` [rpm], or the config's
    ``[simulation]`` omega/speed when neither is given (``defaults``)."""
    if omega is None and speed is None and defaults:
        sim = dict(model.config.get("simulation", {}))
        omega, speed = sim.get("omega"), sim.get("speed")
    if omega is not None and speed is not None:
        raise ConfigError("give either omega (w_bar) or speed [rpm], not both")
    if omega is None and speed is None:
        raise ConfigError(f"give {what}: omega (w_bar) or speed [rpm] (or omega/speed in the "
                          "config's [simulation] table)")
    if speed is not None:
        s = _positive("speed", speed)
        return OperatingPoint(float(model.omega_from_speed(s)), s)
    w = _positive("omega (w_bar)", omega)
    return OperatingPoint(w, model.speed_from_omega(w))


def resolve(model, omega=None, speed=None):
    """(Model, OperatingPoint): ``model`` loaded if it is a path, preset or dict."""
    from .params import Model
    if not isinstance(model, Model):
        from .config import load
        model = load(model)
    return model, at(model, omega, speed)


# ---- parameters ---------------------------------------------------------------------------------
def param_units(model, name: str) -> str:
    """Unit of a swept quantity: w_bar, speed or a numeric config key of the case."""
    if name == "omega":
        return "1"
    if name in SPEED_NAMES:
        return "rpm"
    from .config import parameter_table
    table = parameter_table(model)
    if table == "train":
        from .train_config import path_units
        return path_units(name)
    if table == "physical":
        from .params import PhysicalParams
        return PhysicalParams.UNITS.get(name, "-")
    if table == "geometry":
        from .geometry import GEOMETRY_KEYS
        u = GEOMETRY_KEYS.get(name, (None, "", ""))[1]
        return u
    return "-"


def param_long_name(model, name: str) -> str:
    if name == "omega":
        return "nondimensional mesh frequency w_bar = w/wn"
    if name in SPEED_NAMES:
        return "input speed n1" if model.is_train else "driving-gear speed n1"
    from .config import parameter_table
    return f"config key {name} ([{parameter_table(model)}])"


def model_at(model, name: str, value: float, point: OperatingPoint | None = None):
    """(Model, w_bar, speed [rpm] or None) with the swept quantity ``name`` at ``value``:
    ``omega`` and ``speed`` set the operating point; a config key changes the case, and the
    operating point ``point`` is held (its speed when it has one)."""
    from .config import model_with_param
    if name == "omega":
        w = _positive("omega (w_bar)", value)
        return model, w, model.speed_from_omega(w)
    if name in SPEED_NAMES:
        s = _positive("speed", value)
        return model, float(model.omega_from_speed(s)), s
    m = model_with_param(model, name, float(value))
    if point is None:
        raise ConfigError(f"a change of '{name}' needs the operating point it is held at: "
                          "omega (w_bar) or speed [rpm]")
    if point.speed_rpm is not None:
        s = point.speed_rpm
        return m, float(m.omega_from_speed(s)), s
    return m, point.omega, m.speed_from_omega(point.omega)


def value_range(label: str, r) -> np.ndarray:
    """numpy.linspace(START, STOP, N) from (START, STOP, N), checked."""
    try:
        start, stop, n = r
    except (TypeError, ValueError):
        raise ConfigError(f"{label} must be (START, STOP, N), got {r!r}") from None
    for what, v in (("START", start), ("STOP", stop)):
        if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v):
            raise ConfigError(f"{label}: {what} must be a finite number, got {v!r}")
    if isinstance(n, bool) or not (isinstance(n, Integral) or
                                   (isinstance(n, float) and n.is_integer())):
        raise ConfigError(f"{label}: N must be a whole number >= 1, got {n!r}")
    n = int(n)
    if n < 1:
        raise ConfigError(f"{label}: N must be >= 1, got {n}")
    if start > stop:
        raise ConfigError(f"{label}: START {start:g} > STOP {stop:g}")
    if n > 1 and start == stop:
        raise ConfigError(f"{label}: START = STOP = {start:g} needs N = 1, got N = {n}")
    return np.linspace(float(start), float(stop), n)


@dataclass
class Axis:
    """A swept quantity and the case at each of its values.

    Attributes
    ----------
    name : str
        ``omega``, ``speed_rpm`` or the config key (path).
    units, long_name : str
    values : (N,) array
        The swept values.
    models : list of Model
        The case at each value (the same object for omega and speed sweeps).
    omegas, speeds : (N,) arrays
        w_bar and the input speed [rpm] (NaN for nondimensional cases) at each value.
    point : OperatingPoint or None
        The operating point held in a sweep of a config key.
    """

    name: str
    units: str
    long_name: str
    values: np.ndarray
    models: list
    omegas: np.ndarray
    speeds: np.ndarray
    point: OperatingPoint | None = None

    def as_dict(self) -> dict:
        return {"name": self.name, "units": self.units, "long_name": self.long_name,
                "values": self.values, "models": self.models, "omegas": self.omegas,
                "speeds": self.speeds}

    def __getitem__(self, key):  # the dict form the sweep engine reads
        return self.as_dict()[key]


def axis(model, *, omega=None, speed=None, param=None, at_omega=None, at_speed=None) -> Axis:
    """The swept axis of a sweep or map: exactly one of ``omega=(START, STOP, N)`` [w_bar],
    ``speed=(START, STOP, N)`` [rpm] or ``param=(KEY, START, STOP, N)`` (held at ``at_omega``
    or ``at_speed``, default: the config's ``[simulation]`` omega or speed)."""
    given = [k for k, v in (("omega", omega), ("speed", speed), ("param", param)) if v is not None]
    if len(given) != 1:
        raise ConfigError("give exactly one of omega=(START, STOP, N), speed=(START, STOP, N) "
                          f"or param=(NAME, START, STOP, N); got {given or 'none'}")
    if given[0] != "param" and (at_omega is not None or at_speed is not None):
        raise ConfigError("at_omega / at_speed fix the operating point of a param sweep; with "
                          f"{given[0]}=... they are not used")
    if omega is not None:
        vals = value_range("omega", omega)
        if vals[0] <= 0:
            raise ConfigError(f"omega: START must be > 0 (w_bar), got {vals[0]:g}")
        return Axis("omega", param_units(model, "omega"), param_long_name(model, "omega"), vals,
                    [model] * vals.size, vals,
                    np.array([model.speed_from_omega(w) or math.nan for w in vals]))
    if speed is not None:
        vals = value_range("speed", speed)
        if vals[0] <= 0:
            raise ConfigError(f"speed: START must be > 0 rpm, got {vals[0]:g}")
        om = np.array([model.omega_from_speed(float(s)) for s in vals])
        return Axis("speed_rpm", "rpm", param_long_name(model, "speed"), vals,
                    [model] * vals.size, om, vals)
    try:
        name, *r = param
    except (TypeError, ValueError):
        raise ConfigError(f"param must be (NAME, START, STOP, N), got {param!r}") from None
    if not isinstance(name, str):
        raise ConfigError(f"param: NAME must be a config key (a string), got {name!r}")
    vals = value_range(f"param {name}", tuple(r))
    if at_omega is not None and at_speed is not None:
        raise ConfigError("give either at_omega (w_bar) or at_speed [rpm], not both")
    if at_omega is None and at_speed is None:
        sim = dict(model.config.get("simulation", {}))
        at_omega, at_speed = sim.get("omega"), sim.get("speed")
        if at_omega is None and at_speed is None:
            raise ConfigError(f"a sweep of '{name}' needs the operating point: at_omega (w_bar) "
                              "or at_speed [rpm] (or omega/speed in the config's [simulation])",
                              keywords=("at_omega", "at_speed"))
    if at_speed is not None:
        point = OperatingPoint(math.nan, _positive("at_speed", at_speed))
    else:
        point = OperatingPoint(_positive("at_omega", at_omega), None)
    models, oms, sps = [], [], []
    for v in vals:
        try:
            m, w, s = model_at(model, name, float(v), point)
        except ConfigError as e:
            raise ConfigError(f"param {name} = {v:g}: {e}") from None
        models.append(m)
        oms.append(w)
        sps.append(math.nan if s is None else s)
    return Axis(name, param_units(model, name), param_long_name(model, name), vals, models,
                np.array(oms), np.array(sps), point)
