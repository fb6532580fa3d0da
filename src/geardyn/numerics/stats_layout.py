"""Per-mesh statistics the kernels accumulate over the kept window (numerics layer).

One row of ``NSTAT_MESH`` numbers per mesh, in this order. ``y`` is the mesh deflection minus
the static error in units of that mesh's b (the seed's y/b), ``F`` the nondimensional mesh force
k(t) f(y) + 2 xi y' (units of k_m b), ``dte`` the dynamic transmission error y + e(t)/b
(the seed's y_d = y + e, Eq. 1-2). The gap and back-flank entries count steps (RK4) or hold
times (adaptive, from the located events); impacts count re-contacts from the gap onto the drive
or the back flank, with the largest |y'| at re-contact [b wn].

``C`` is the tooth contact force: ``F`` where a flank touches and pushes, zero in the gap and
zero where the damping term would pull the touching flanks together (``max(F, 0)`` for
y > 1, ``min(F, 0)`` for y < -1: positive on the drive flank, negative on the back flank),
and ``P`` the tooth compression ``y - clip(y, -1, 1)`` (y - 1 on the drive flank, y + 1 on the
back flank, zero in the gap; units of b): the deflection beyond first contact of a flank.
"""

from __future__ import annotations

(S_SUM, S_SUM2, S_MAX, S_MIN, S_YDMAX, S_YDMIN, S_GAP, S_BACK,
 S_FSUM, S_FSUM2, S_FMAX, S_FMIN, S_DSUM, S_DSUM2, S_DMAX, S_DMIN,
 S_IMP_DRIVE, S_IMP_BACK, S_IMP_VMAX, S_CSUM, S_CSUM2, S_CMAX, S_CMIN, S_PSUM) = range(24)
NSTAT_MESH = 24

#: entries that start at -inf (running maxima) and +inf (running minima)
MAX_ENTRIES = (S_MAX, S_YDMAX, S_FMAX, S_DMAX, S_CMAX)
MIN_ENTRIES = (S_MIN, S_YDMIN, S_FMIN, S_DMIN, S_CMIN)

NAMES = ("S_SUM", "S_SUM2", "S_MAX", "S_MIN", "S_YDMAX", "S_YDMIN", "S_GAP", "S_BACK",
         "S_FSUM", "S_FSUM2", "S_FMAX", "S_FMIN", "S_DSUM", "S_DSUM2", "S_DMAX", "S_DMIN",
         "S_IMP_DRIVE", "S_IMP_BACK", "S_IMP_VMAX", "S_CSUM", "S_CSUM2", "S_CMAX", "S_CMIN",
         "S_PSUM")


def empty(n_mesh: int):
    """A fresh (n_mesh, NSTAT_MESH) accumulator: zeros, maxima at -inf, minima at +inf."""
    import numpy as np
    a = np.zeros((n_mesh, NSTAT_MESH))
    a[:, list(MAX_ENTRIES)] = -np.inf
    a[:, list(MIN_ENTRIES)] = np.inf
    return a
