"""``geardyn orbit``: one periodic orbit by shooting, its Floquet multipliers and stability."""

from __future__ import annotations

import argparse
import sys

from .common import (add_operating_point_args, compile_notice, nonnegative_int, operating_point,
                     positive_float, positive_int, state_vector)


#: what --guess takes besides its keywords, in its help and errors
STATE_VALUES = ("one comma-separated value per state [b] (10 for a pair: x1,x1',y1,y1',x2,x2',"
                "y2,y2',y,y'; a train's states: `geardyn params`)")


def guess_arg(text: str):
    """``transient``, ``linear``, ``equilibrium`` or one comma-separated value per state (their
    number is checked against the case's states)."""
    from ..continuation.shooting import GUESS_KINDS
    if text in GUESS_KINDS:
        return text
    if "," not in text:
        raise argparse.ArgumentTypeError(
            f"expected one of {', '.join(GUESS_KINDS)} or {STATE_VALUES}, got '{text}'")
    return state_vector(text)


def add_shooting_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--period", type=positive_int, default=1,
                   help="n: look for a fixed point of the period-n stroboscopic map (default 1)")
    p.add_argument("--guess", type=guess_arg, default=None,
                   help="start of Newton: 'transient' (default: integrate --transient periods "
                        "first), 'linear' (analytic linear steady state), 'equilibrium', or "
                        + STATE_VALUES)
    p.add_argument("--transient", type=nonnegative_int, default=None,
                   help="mesh periods integrated for --guess transient (default 200)")
    p.add_argument("--rtol", type=positive_float, default=None,
                   help="integrator relative tolerance (default 1e-10)")
    p.add_argument("--atol", type=positive_float, default=None,
                   help="integrator absolute tolerance [b] (default 1e-12)")
    p.add_argument("--tol", type=positive_float, default=None,
                   help="Newton tolerance on max |P^n(q) - q| [b] (default 1e-9)")


def shooting_kwargs(args) -> dict:
    kw = {"period": args.period, "guess": args.guess}
    for name in ("transient", "rtol", "atol", "tol"):
        v = getattr(args, name)
        if v is not None:
            kw[name] = v
    return kw


def register(sub) -> None:
    p = sub.add_parser("orbit", help="a periodic orbit by shooting, with its Floquet "
                       "multipliers and stability",
                       description="Find a period-n orbit by Newton's method on the "
                       "stroboscopic map (monodromy matrix from the variational equations), and "
                       "write orbit.json (state, multipliers, stability, y_max/y_min/y_rms) and "
                       "orbit.png.")
    p.add_argument("config", help="config file (.toml) or preset name")
    add_operating_point_args(p, required=True)
    add_shooting_args(p)
    p.add_argument("--out", default="out/orbit", help="output folder (default out/orbit)")
    p.add_argument("--no-plot", action="store_true", help="skip orbit.png")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import load
    from ..continuation import find_orbit
    from ..io import dumps, staged_outputs
    model = load(args.config)
    with compile_notice():
        orbit = find_orbit(model, **operating_point(args), **shooting_kwargs(args))
    names = ["orbit.json"]
    with staged_outputs(args.out) as stage:
        (stage / "orbit.json").write_text(dumps(orbit.to_dict()))
        if not args.no_plot:
            fig = orbit.plot()
            fig.savefig(stage / "orbit.png", dpi=120)
            names.append("orbit.png")
    where = f"w_bar = {orbit.omega:.6g}"
    if orbit.speed_rpm is not None:
        where += f" ({orbit.speed_rpm:.6g} rpm)"
    lam = orbit.multipliers[0]
    print(f"{model.name}: {where}: period-{orbit.minimal_period} orbit "
          f"({'stable' if orbit.stable else 'unstable'}, max |mu| = {orbit.spectral_radius:.6g}, "
          f"leading multiplier {lam.real:.6g}{lam.imag:+.6g}i); y in [{orbit.stats['y_min']:.5g}, "
          f"{orbit.stats['y_max']:.5g}] b, rms {orbit.stats['y_rms']:.5g} b; Newton "
          f"{orbit.iterations} iterations, residual {orbit.residual:.2g} b "
          f"({orbit.wall_time_s:.2f} s)")
    for n in names:
        print(f"wrote {args.out}/{n}", file=sys.stderr)
    return 0
