"""Adaptive steps per mesh cycle, pair against trains: figures printed, nothing asserted.

    python benchmarks/bench_steps.py            # 10 + 10 periods T per case
    python benchmarks/bench_steps.py --quick    # 4 + 4

The adaptive Dormand-Prince 5(4) method takes as many steps as the fastest mode of the system
asks for, not as many as its meshes: an explicit step resolves (for accuracy, and for stability
where a mode is barely excited) the shortest natural period. So the figure that compares cases
is the accepted steps per period of the highest natural frequency f_max; the steps per mesh cycle
then follow as that figure times f_max / f_mesh. Printed for the seed paper's pair, the physical
example pair and the two train examples at 3000 rpm, and for the paper's pair at the speed that
puts its f_max / f_mesh where the two-stage train's is (same default tolerances throughout).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import print_machine

import geardyn
from geardyn.model import operating_point
from geardyn.modes import modes
from geardyn.numerics import integrators

ROOT = Path(__file__).resolve().parents[1]
AD = integrators.get("adaptive")


def case(cfg: str, speed_rpm: float, periods: int):
    model = geardyn.load(cfg)
    op = operating_point.at(model, speed=speed_rpm)
    s = model.system
    r = AD.run(s, op.omega, periods=periods, transient=periods, options=AD.options(), store=False)
    cycles = 2 * periods * s.max_cycles
    md = modes(model)
    w = np.asarray(md.w_over_wn, dtype=float)  # natural frequencies over the reference wn
    f = np.asarray(md.frequency_hz, dtype=float)
    # the fastest mesh frequency at this speed, over the same wn, then in Hz
    w_mesh = max(s.mesh_omega(m, op.omega) for m in range(len(s.meshes)))
    f_max = float(f[w > 0].max())
    fm = f_max * w_mesh / float(w[w > 0].max())
    per_cycle = r.counters["accepted_steps"] / cycles
    return dict(case=Path(cfg).stem, speed=speed_rpm, meshes=len(s.meshes), states=s.n_state,
                f_mesh=fm, f_max=f_max, per_cycle=per_cycle,
                per_fmax=per_cycle / (f_max / fm), rejected=r.counters["rejected_steps"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    periods = 4 if a.quick else 10
    print_machine()
    print(f"adaptive, default tolerances, {periods} transient + {periods} kept periods T per case")
    rows = [case("paper", 3000, periods),
            case(str(ROOT / "examples/physical.toml"), 3000, periods),
            case(str(ROOT / "examples/two_stage.toml"), 3000, periods),
            case(str(ROOT / "examples/idler_train.toml"), 3000, periods)]
    # the paper's pair at the speed where its f_max / f_mesh equals the two-stage train's
    two = rows[2]
    ratio = two["f_max"] / two["f_mesh"]
    s_eq = 3000 * (rows[0]["f_max"] / rows[0]["f_mesh"]) / ratio
    rows.append(case("paper", round(s_eq, 1), periods))
    print(f"{'case':<12} {'rpm':>8} {'meshes':>6} {'states':>6} {'f_mesh Hz':>10} {'f_max Hz':>9} "
          f"{'f_max/f_mesh':>12} {'steps/cycle':>11} {'steps per f_max period':>22}")
    for r in rows:
        print(f"{r['case']:<12} {r['speed']:>8.1f} {r['meshes']:>6} {r['states']:>6} "
              f"{r['f_mesh']:>10.0f} {r['f_max']:>9.0f} {r['f_max'] / r['f_mesh']:>12.2f} "
              f"{r['per_cycle']:>11.0f} {r['per_fmax']:>22.1f}")


if __name__ == "__main__":
    main()
