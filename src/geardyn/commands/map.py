"""``geardyn map``: a 2-D regime map, operating point x a numeric config key (map.png, map.nc)."""

from __future__ import annotations

import sys
from collections import Counter

from ..errors import ConfigError
from .common import finite_float
from .sweep import _int_text, add_sweep_options, sweep_kwargs, with_progress

DIRECTIONS = ("independent", "up", "down")


def register(sub) -> None:
    p = sub.add_parser(
        "map", help="2-D regime map: the steady response over the speed or w_bar x a config "
        "key (impact regime, periodicity, contours of a quantity)",
        description="Steady response on an N x M grid: --omega or --speed (the operating point) "
        "x the numeric config key --param. Writes map.nc (or map.csv + poincare.csv) and map.png "
        "(impact regime as colours, hatched where not periodic, contours of --quantity) into "
        "--out.")
    p.add_argument("config", help="config file (.toml) or preset name")
    p.add_argument("--omega", type=finite_float, nargs=3, metavar=("START", "STOP", "N"),
                   help="the first axis: w_bar from START to STOP in N values")
    p.add_argument("--speed", type=finite_float, nargs=3, metavar=("START", "STOP", "N"),
                   help="the first axis: the input (driving-gear) speed [rpm], N values")
    p.add_argument("--param", nargs=4, metavar=("KEY", "START", "STOP", "M"), required=True,
                   help="the second axis: a numeric config key of the case's table ([physical] "
                        "keys in SI, e.g. T1 [N m], b [m]; mesh.m1.km for a train), M values")
    add_sweep_options(p)
    for a in p._actions:  # the sweep's options, as they apply to a map
        if a.dest == "direction":
            a.choices = DIRECTIONS
            a.help = ("independent: every point from the same initial state (parallel); "
                      "up/down: for each value of --param a continuation along the first "
                      "axis, each point from its neighbour's final state")
        elif a.dest == "quantity":
            a.help = ("what map.png contours: dynamic_factor (default for physical cases), "
                      "y_rms (default otherwise), dte_ptp_um, force_max_N, ... (any per-point "
                      "variable)")
    p.add_argument("--out", default="out/map", help="output folder (default out/map)")
    p.set_defaults(func=run)


def axis_kwargs(args) -> dict:
    """--omega/--speed and --param -> the keywords of geardyn.regime_map (one-line errors)."""
    if (args.omega is None) == (args.speed is None):
        raise ConfigError("give one of --omega START STOP N or --speed START STOP N (the first "
                          "axis of the map)")
    opt = "omega" if args.omega is not None else "speed"
    a, b, n = getattr(args, opt)
    key, pa, pb, m = args.param
    try:
        pa, pb = float(pa), float(pb)
    except ValueError:
        raise ConfigError(f"--param {key}: START and STOP must be numbers, got "
                          f"{args.param[1]!r} {args.param[2]!r}") from None
    kw = {opt: (a, b, _int_text(f"--{opt}", n)),
          "param": (key, pa, pb, _int_text(f"--param {key}", m))}
    for label, count in ((f"--{opt}", kw[opt][2]), (f"--param {key}", kw["param"][3])):
        if count < 2:
            raise ConfigError(f"{label}: a map needs N >= 2 values on each axis, got {count}"
                              + (" (for one value use geardyn sweep)" if count == 1 else ""))
    return kw


def print_summary(ds, paths) -> None:
    n = ds.sizes["value"] * ds.sizes["param"]
    from ..sweep.schema import train_meshes
    # a train: every mesh's impact regimes (the pair-named variable is its reference mesh's)
    rows = ([(f"impact regimes of mesh {m}", f"impact_regime_{m}")
             for m in train_meshes(ds, "impact_regime")] or [("impact regimes", "impact_regime")])
    for what, var in (*rows, ("classifications", "classification")):
        counts = Counter(str(c) for c in ds[var].values.ravel())
        print(f"{what} ({n} points): " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    nf = int(ds["failed"].values.sum())
    if nf:
        print(f"{nf} point(s) failed, e.g. "
              f"{ds['failure_reason'].values[ds['failed'].values].ravel()[0]}")
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)


def run(args) -> int:
    from .. import load
    from ..sweep.dataset import check_quantity
    from ..sweep.maps import regime_map, save_map
    model = load(args.config)
    check_quantity(model, args.quantity, args.lyapunov)
    kw = axis_kwargs(args)
    kw.update(sweep_kwargs(args))
    ds = with_progress(f"map {model.name}", args.out,
                       lambda bar: regime_map(model, progress=bar, **kw))
    paths = save_map(ds, args.out, fmt=args.format, quantity=args.quantity)
    print_summary(ds, paths)
    return 0
