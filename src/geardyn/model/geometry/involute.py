"""The involute function and its inverse [rad] (model layer, gear geometry).

Its own module so that the tooth geometry (:mod:`.gears`) and the potential-energy stiffness
(:mod:`.energy`), which the geometry calls, both take it from below.
"""

from __future__ import annotations

import math

import numpy as np


def involute(alpha):
    """Involute function inv(alpha) = tan(alpha) - alpha [rad]."""
    return np.tan(alpha) - alpha


def inverse_involute(value: float) -> float:
    """The angle alpha [rad] in [0, pi/2) with inv(alpha) = ``value`` (Newton iteration)."""
    if not value >= 0:
        raise ValueError(f"inverse_involute: the involute function is >= 0, got {value!r}")
    if value == 0:
        return 0.0
    a = (3.0 * value) ** (1.0 / 3.0) if value < 0.5 else math.atan(value + 1.0)
    for _ in range(60):
        t = math.tan(a)
        f = t - a - value
        step = f / (t * t)
        a -= step
        a = min(max(a, 1e-12), math.pi / 2 - 1e-12)
        if abs(step) < 1e-15:
            break
    return a
