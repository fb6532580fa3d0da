"""Every default of geardyn in one place (imported by all layers; imports nothing of geardyn).

Each analysis has its own defaults because each asks a different question: a single
``simulate`` wants an accurate time history (tight tolerances, a long transient), a sweep wants
many cheap points, shooting wants a map accurate enough for Newton's method. The command-line
help is generated from these values, so the two cannot disagree.
"""

from __future__ import annotations

from types import MappingProxyType

#: ``geardyn.simulate`` / ``geardyn simulate``
SIMULATE = MappingProxyType({
    "periods": 200,             # periods T kept for the analysis
    "transient": 500,           # periods T discarded first
    "method": "adaptive",
    "steps_per_period": 256,    # RK4 steps per shortest excitation period
    "rtol": 1e-9,               # adaptive: relative tolerance
    "atol": 1e-12,              # adaptive: absolute tolerance [units of b]
    "samples_per_period": 64,   # output samples per period T (adaptive, scipy)
})

#: ``geardyn.sweep`` / ``study`` / ``map`` and the sweeps of the paper report
SWEEP = MappingProxyType({
    "periods": 800,             # periods T kept per point (a train: see "train_min_periods")
    "transient": 200,           # periods T discarded first (a train: ceil(200 / c) periods T)
    # a train whose T holds c cycles of its fastest excitation keeps max(this, ceil(800 / c))
    # periods T by default and discards ceil(200 / c): as many cycles as a pair's defaults,
    # but never fewer Poincare samples than the 0-1 test needs
    "train_min_periods": 100,
    "samples": 200,             # Poincare samples kept per point (at most the periods)
    "method": "rk4",
    "steps_per_period": 128,
    "rtol": 1e-8,
    "atol": 1e-10,
})

#: the scipy reference (``solve_ivp`` restarted at every crossing)
SCIPY = MappingProxyType({
    "rtol": 1e-12,
    "atol": 1e-14,
    "scipy_method": "DOP853",
})

#: shooting, continuation (``orbit``, ``continue``)
SHOOTING = MappingProxyType({
    "rtol": 1e-10,
    "atol": 1e-12,
    "tol": 1e-9,                # Newton tolerance on max |P^n(q) - q| [b]
    "max_iter": 40,
    "transient": 200,           # periods before a 'transient' guess is taken
    "samples": 64,
})

#: pseudo-arclength continuation of periodic orbits by shooting (``continue``); steps in the
#: norm of (q [b], s), s the parameter's share of the requested range
CONTINUATION = MappingProxyType({
    "max_step": 0.05,           # largest arclength step
    "max_param_step": 1.0 / 250,  # largest step of s (1/250 of the range)
    "min_step": 1e-7,           # smallest arclength step before the branch stops
    "max_points": 3000,
    "fd_step": 1e-6,            # finite-difference step of the parameter derivative
    "max_angle_deg": 20.0,      # largest turn of the tangent between two points
    "switch_amplitude": 1e-2,   # first step along the critical eigenvector at a switch [b]
})

#: harmonic balance (``continuation.hb``): its own branch steps (an HB point is cheaper than a
#: shooting one, so its parameter step is coarser: 1/200 of the range)
HB = MappingProxyType({
    "harmonics": 16,
    "tol": 1e-10,               # Newton tolerance on the residual
    "max_iter": 50,
    "samples": 64,              # time samples per period of the alternating-frequency scheme
    "max_step": 0.05,
    "max_param_step": 1.0 / 200,
    "min_step": 1e-7,
    "max_points": 3000,
})

#: a ``[physical]`` pair whose torques miss the steady balance T1/r1 = T2/r2 (the same tooth
#: force from either gear) by more than this fraction is warned about when it is loaded; the
#: seed paper's T1 = 93.73, T2 = 299.05 N m on r1 = 0.024667, r2 = 0.078697 m miss it by
#: 5.4e-5 (the rounding of the printed values), well within
TORQUE_BALANCE_RTOL = 1e-3

#: a gear train whose common period T spans more than this many cycles of its fastest
#: excitation (a mesh or a torque order) is warned about when it is loaded: every period T,
#: Poincare sample and "period-n" then counts that many cycles (a hunting-tooth train
#: 19/61 x 22/67 x 25/73: 77,653 stage-1 cycles per T)
LONG_PERIOD_CYCLES = 1000
#: a torque order given as a float is taken as the nearest fraction with a denominator of at
#: most this (``fractions.Fraction.limit_denominator``) when it lies within
#: ``TORQUE_ORDER_RTOL`` of it; otherwise it is refused (give it as a fraction "p/q")
TORQUE_ORDER_MAX_DENOMINATOR = 1000
TORQUE_ORDER_RTOL = 1e-9

#: memory a single run may plan to use before it is refused (a fraction of the RAM)
MEMORY_FRACTION = 0.5
#: wall time of one compiled slice, so that Ctrl-C and SIGTERM are answered within it [s]
SLICE_SECONDS = 0.25

#: ``geardyn.basins`` / ``geardyn basins`` (basins of attraction) and the multi-start sweeps
BASINS = MappingProxyType({
    "periods": 200,             # periods T kept per start
    "transient": 300,           # periods T discarded first
    "samples": 64,              # Poincare samples kept per start (at most the periods)
    "grid": 64,                 # starts along each axis of the basin plane
    "method": "rk4",
    "steps_per_period": 128,
    "position_half_width": 3.0,  # default range: static equilibrium +- this [b] for positions
    "velocity_half_width": 3.0,  # ... and +- this x w_bar [b wn] for velocities
    "classify_periods": 1000,   # each attractor's classification run: at least this many T
    "classify_samples": 200,    # ... and its Poincare samples kept
})
