"""What a branch is continued in (analyses layer): :class:`Parameter` (``omega``, ``speed`` or a
numeric config key, with the operating point held for a key) and :func:`make_parameter`, which
checks it. Its own module, below both the continuation and its reference sweeps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..model.config import model_with_param, numeric_keys, simulation_defaults
from ..model.operating_point import OperatingPoint, model_at, param_units
from ..model.params import Model


# ---- the continuation parameter ----------------------------------------------------------------
@dataclass
class Parameter:
    """What is continued: ``omega`` (w_bar), ``speed`` (driving-gear speed [rpm]) or a numeric
    config key (SI for a physical case), from ``start`` to ``stop``; with a config key, the
    operating point is held at ``at_omega`` (w_bar) or ``at_speed`` [rpm]."""

    name: str
    start: float
    stop: float
    unit: str
    model: Model
    at_omega: float | None = None
    at_speed: float | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def span(self) -> float:
        return self.stop - self.start

    def value(self, s: float) -> float:
        return self.start + s * self.span

    def s_of(self, value: float) -> float:
        return (value - self.start) / self.span

    def system(self, value: float):
        """(system, omega, speed_rpm) at parameter ``value``."""
        key = float(value)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        name = "speed" if self.name == "speed" else self.name
        try:
            m, w, sp = model_at(self.model, name, float(value), self._point())
        except ConfigError as e:
            if name in ("omega", "speed"):
                raise ConfigError(f"{e}: the continuation reached {value:g}") from None
            raise
        out = (m.system, float(w), sp)
        if len(self._cache) > 20000:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _point(self):
        if self.at_speed is not None:
            return OperatingPoint(math.nan, self.at_speed)
        if self.at_omega is not None:
            return OperatingPoint(self.at_omega, None)
        return None


def make_parameter(model: Model, name: str, start: float, stop: float,
                   at_omega: float | None = None, at_speed: float | None = None) -> Parameter:
    """Check and build a :class:`Parameter` (errors name the offending key or value)."""
    for what, v in (("start", start), ("stop", stop)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)):
            raise ConfigError(f"continuation {what} of '{name}' must be a finite number, got {v!r}")
    if start == stop:
        raise ConfigError(f"continuation range of '{name}' is empty: start = stop = {start:g}")
    if name in ("omega", "speed"):
        if at_omega is not None or at_speed is not None:
            raise ConfigError(f"at_omega/at_speed fix the operating point for a config key; "
                              f"they do not go with the parameter '{name}'")
        if min(start, stop) <= 0:
            raise ConfigError(f"the {name} range must be > 0, got {start:g} .. {stop:g}")
        if name == "speed":
            model.omega_from_speed(1.0)  # raises for a nondimensional case
        unit = "-" if name == "omega" else "rpm"
        return Parameter(name, float(start), float(stop), unit, model)
    if name not in numeric_keys(model):
        model_with_param(model, name, start)  # raises with the valid keys
    if at_omega is not None and at_speed is not None:
        raise ConfigError(f"continuing the config key '{name}' takes one operating point: "
                          "at_omega (w_bar) or at_speed [rpm], not both")
    if at_omega is None and at_speed is None:
        sim = simulation_defaults(model)
        if "omega" not in sim and "speed" not in sim:
            raise ConfigError(f"continuing the config key '{name}' needs the operating point: "
                              "give at_omega (w_bar) or at_speed [rpm], or omega or speed in the "
                              "config's [simulation] table", keywords=("at_omega", "at_speed"))
        at_omega, at_speed = sim.get("omega"), sim.get("speed")
    if at_speed is not None:
        model.omega_from_speed(float(at_speed))
    elif not (isinstance(at_omega, (int, float)) and at_omega > 0):
        raise ConfigError(f"at_omega (w_bar) must be a number > 0, got {at_omega!r}")
    unit = param_units(model, name)
    for v in (start, stop):
        model_with_param(model, name, v)  # both ends must give a valid model
    return Parameter(name, float(start), float(stop), unit, model,
                     None if at_omega is None else float(at_omega),
                     None if at_speed is None else float(at_speed))
