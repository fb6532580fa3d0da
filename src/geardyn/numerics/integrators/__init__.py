"""The integrator registry (numerics layer): one place that lists the methods, their options and
what each can do. Every caller asks the registry (``get(name)``) instead of branching on names;
the command line takes its ``--method`` choices from :func:`names`.

Adding a method: write a module with a subclass of :class:`~.base.Integrator` (its ``name``,
``capabilities``, ``options`` class and ``run``), and add it to ``_REGISTRY`` below.
"""

from __future__ import annotations

from ...errors import ConfigError
from .adaptive import Adaptive
from .base import (Capabilities, Integrator, Options, check_common,  # noqa: F401 (public names)
                   initial_state, raise_for_status)
from .rk4 import RK4
from .scipy_ref import Scipy

def get(name) -> Integrator:
    """The integrator called ``name`` (or ``name`` itself if it is an Integrator)."""
    if isinstance(name, Integrator):
        return name
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown method {name!r} (methods: {', '.join(_REGISTRY)})") from None


def names(capability: str | None = None) -> tuple[str, ...]:
    """Registered method names (those with ``capability`` when given)."""
    return tuple(n for n, m in _REGISTRY.items()
                 if capability is None or getattr(m.capabilities, capability))


def runs_lanes(name) -> bool:
    """Whether the method integrates many parameter sets in one compiled call, on a fixed step
    grid (the sweeps' lane path, steps_per_period its option), rather than point by point:
    callers branch on this capability, not on method names."""
    return get(name).capabilities.lanes


_REGISTRY: dict[str, Integrator] = {m.name: m for m in (Adaptive(), RK4(), Scipy())}
