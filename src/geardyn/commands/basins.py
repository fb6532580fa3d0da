"""``geardyn basins``: basins of attraction at one operating point, and the attractors."""

from __future__ import annotations

import sys

from ..errors import ConfigError
from .common import (add_operating_point_args, add_parallel_args, finite_float,
                     method_options, nonnegative_int, positive_float, positive_int)


def register(sub) -> None:
    from .. import settings
    d = settings.BASINS
    p = sub.add_parser(
        "basins", help="basins of attraction: which attractor each start of a grid of initial "
        "states reaches (coexisting responses)",
        description="Integrate a grid of initial states (two states varied, the others at the "
        "static equilibrium) and identify the attractor each reaches. Writes basins.png, "
        "basins.nc (or basins.csv) and attractors.json into --out.")
    p.add_argument("config", help="config file (.toml) or preset name")
    add_operating_point_args(p)
    p.add_argument("--plane", default=None, metavar="A,B",
                   help="the two varied states (default: the first mesh's deflection and "
                        "velocity, y,y_dot for a pair; a train's are named after its meshes, "
                        "e.g. y_stage1,y_dot_stage1)")
    p.add_argument("--range", type=finite_float, nargs=4, metavar=("A0", "A1", "B0", "B1"),
                   default=None, help="the rectangle of the plane [b; velocities b wn] "
                   "(default: static equilibrium +- 3 b, velocities +- 3 w_bar b wn)")
    p.add_argument("--grid", type=int, nargs="+", metavar=("N", "M"), default=None,
                   help=f"starts along A [and B] (default {d['grid']}; at least 2)")
    p.add_argument("--periods", type=positive_int, default=d["periods"],
                   help=f"periods T kept per start (default {d['periods']})")
    p.add_argument("--transient", type=nonnegative_int, default=d["transient"],
                   help=f"periods T discarded first (default {d['transient']})")
    p.add_argument("--samples", type=positive_int, default=None,
                   help=f"Poincare samples kept per start (default {d['samples']})")
    p.add_argument("--method", choices=("rk4", "adaptive"), default="rk4",
                   help="rk4: compiled fixed-step lanes (default); adaptive: Dormand-Prince "
                        "with the gap crossings located")
    p.add_argument("--steps-per-period", type=positive_int, default=None,
                   help=f"RK4 steps per mesh period (default {d['steps_per_period']})")
    p.add_argument("--rtol", type=positive_float, default=None, help="adaptive rtol")
    p.add_argument("--atol", type=positive_float, default=None, help="adaptive atol [b]")
    add_parallel_args(p)
    p.add_argument("--resume", action="store_true",
                   help="reuse the finished chunks of starts in --out (of a stopped run of the "
                        "same basins) and compute only the missing ones")
    p.add_argument("--out", default="out/basins", help="output folder (default out/basins)")
    p.add_argument("--format", choices=("netcdf", "csv"), default="netcdf",
                   help="data format (default netcdf)")
    p.set_defaults(func=run)


def _grid(values):
    if values is None:
        return None
    if len(values) > 2:
        raise ConfigError(f"--grid takes N or N M, got {len(values)} values")
    if any(v < 2 for v in values):
        raise ConfigError(f"--grid needs at least 2 starts along each axis, got "
                          f"{' '.join(str(v) for v in values)}")
    return values[0] if len(values) == 1 else tuple(values)


def run(args) -> int:
    from .. import load
    from ..basins import DEFAULT_GRID, basins
    from .sweep import with_progress
    model = load(args.config)
    grid = _grid(args.grid)
    kw = method_options(args)
    res = with_progress(
        f"basins {model.name}", args.out,
        lambda bar: basins(model, omega=args.omega, speed=args.speed, plane=args.plane,
                           range=args.range, grid=DEFAULT_GRID if grid is None else grid,
                           periods=args.periods, transient=args.transient,
                           samples=args.samples, method=args.method, workers=args.workers,
                           scheduler=args.scheduler, progress=bar, out_dir=args.out,
                           resume=args.resume, **kw), unit="start")
    paths = res.save(args.out, fmt=args.format)
    from ..sweep.store import remove_finished
    remove_finished(args.out)  # the chunks served a resume; the basins are written
    for line in res.summary_lines():
        print(line)
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return 0
