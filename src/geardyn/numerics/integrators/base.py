"""What every integrator is (numerics layer): the :class:`Integrator` interface, its
:class:`Capabilities` and :class:`Options`, and the checks the methods share. The methods'
modules import it from here, and the registry (:mod:`geardyn.numerics.integrators`) lists them,
so nothing imports the registry from below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ...errors import ConfigError, IntegrationError


@dataclass(frozen=True)
class Capabilities:
    """What a method can do.

    lanes: integrates many parameter sets in one compiled call (sweeps' fast path);
    events: locates every gap crossing exactly; tangents: carries tangent vectors (monodromy
    matrices, shooting); lyapunov: the largest Lyapunov exponent; sweeps: usable per point in
    sweeps, maps and basins; sections: takes the Poincare section (and counts its periods)
    once per cycle of one excitation instead of once per common period T
    (``run(..., section_cycles=c)``)."""

    lanes: bool = False
    events: bool = False
    tangents: bool = False
    lyapunov: bool = False
    sweeps: bool = False
    sections: bool = False


@dataclass(frozen=True)
class Options:
    """Base of each method's options (a frozen dataclass; the fields are the option names)."""

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class Integrator:
    """A method: ``name``, ``description``, ``capabilities``, ``options_class``, ``run``."""

    name = ""
    description = ""
    capabilities = Capabilities()
    options_class = Options

    def options(self, defaults: dict | None = None, **given) -> Options:
        """The method's options from ``given`` (None = not given) over ``defaults``.

        An option of another method is refused, naming the methods that take it."""
        own = self.options_class.names()
        for key, value in given.items():
            if value is not None and key not in own:
                takers = [m.name for m in Integrator.__subclasses__()  # the methods defined
                          if key in m.options_class.names()]
                raise ConfigError(f"'{key}' does not apply to the {self.name} method (it goes "
                                  f"with {' or '.join(takers) or 'no method'}; the {self.name} "
                                  f"method takes {', '.join(own)})")
        values = {}
        for key in own:
            v = given.get(key)
            if v is None and defaults is not None:
                v = defaults.get(key)
            if v is not None:
                values[key] = v
        opts = self.options_class(**values)
        opts.validate()
        return opts

    def run(self, system, omega, *, periods, transient, options, initial=None, store=True,
            lyapunov=False, tangents=None, n_poincare=None, progress=None,
            series_periods=None):
        """One run (a :class:`~geardyn.numerics.result.RunResult`); ``series_periods``: store
        the last that many kept periods of the time series (default all)."""
        raise NotImplementedError

    def kernel_entries(self, lanes: int = 1, lyapunov: bool = False) -> tuple[str, ...]:
        """Names of the compiled kernel functions a run of ``lanes`` lanes calls (for
        :func:`geardyn.numerics.compiled.is_compiled`)."""
        return ()


# ---- checks shared by the methods ----------------------------------------------------------
def check_common(omega, periods, transient):
    if not (isinstance(omega, (int, float, np.floating)) and not isinstance(omega, bool)
            and math.isfinite(omega) and omega > 0):
        raise ConfigError(f"omega (w_bar) must be a finite number > 0, got {omega!r}")
    if not (isinstance(periods, (int, np.integer)) and not isinstance(periods, bool)
            and periods >= 1):
        raise ConfigError(f"periods must be a whole number >= 1, got {periods!r}")
    if not (isinstance(transient, (int, np.integer)) and not isinstance(transient, bool)
            and transient >= 0):
        raise ConfigError(f"transient must be a whole number >= 0, got {transient!r}")


def initial_state(system, initial=None) -> np.ndarray:
    """The initial state: given (one value per state) or the static equilibrium."""
    if initial is None:
        return np.asarray(system.static_equilibrium(), dtype=float)
    q = np.asarray(initial, dtype=float).ravel()
    n = system.n_state
    if q.size != n:
        names = ", ".join(system.state_names)
        raise ConfigError(f"initial state needs {n} values ({names}), got {q.size}")
    if not np.all(np.isfinite(q)):
        raise ConfigError(f"initial state must be finite, got {list(q)}")
    return q


def raise_for_status(result, system=None):
    """Raise :class:`IntegrationError` for a failed :class:`RunResult` (its message)."""
    if result.status != 0:
        raise IntegrationError(result.message, time=result.counters.get("fail_time"))
    return result
