"""
Continuation through folds
==========================

The same softening resonance as in the sweep example, by pseudo-arclength continuation of the
period-1 orbit (shooting on the stroboscopic map, Floquet multipliers from the variational
equations, docs/continuation.md). The branch turns at two folds, where a Floquet multiplier
passes +1; the part between them is unstable (dashed), and it is the boundary between the basins
of the two stable orbits. On the way up the teeth start to lose contact where y_min passes 1 (the
grazing, a point of its own before the upper fold). The brute-force up and down sweeps land on
the stable parts and jump at the folds.
"""

import geardyn
from geardyn.continuation import make_parameter
from geardyn.continuation.sweeps import project_sweep

model = geardyn.load("sdof.toml")
branch = geardyn.continue_orbit(model, omega=(0.4, 1.0))
print(f"{len(branch)} orbits, {branch.stop_reason}")
for b in branch.bifurcations:
    print(f"{b.kind} at w_bar = {b.value:.5f}: {b.describe()}")

# %%
# Three orbits at w_bar = 0.6: two stable, one unstable between them.
for orbit in sorted(branch.solutions_at(0.6), key=lambda o: o.stats["y_max"]):
    print(f"y_max = {orbit.stats['y_max']:.3f} b, stable: {orbit.stable}")

# %%
# The branch over the brute-force sweeps (40 speeds each way).
sweep = project_sweep(model, make_parameter(model, "omega", 0.4, 1.0), 40, 200, 8)
ax = branch.plot(sweep=sweep)
