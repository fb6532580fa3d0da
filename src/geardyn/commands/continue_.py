"""``geardyn continue``: pseudo-arclength continuation of periodic orbits, bifurcation points,
and the branch drawn over a brute-force up/down sweep."""

from __future__ import annotations

import argparse
import sys

from .common import (compile_notice, finite_float, nonnegative_int, param_operating_point,
                     positive_float, positive_int)
from .orbit import add_shooting_args, shooting_kwargs


def register(sub) -> None:
    p = sub.add_parser("continue", help="continue periodic orbits in w_bar, speed or a config "
                       "key: stable/unstable branches, folds, period doublings, Neimark-Sacker",
                       description="Pseudo-arclength continuation of period-n orbits (shooting on "
                       "the stroboscopic map), with fold, period-doubling and Neimark-Sacker "
                       "points located and the period-doubled branches followed. Writes "
                       "branch.nc (or branch.csv), bifurcations.json, branch.png (stable solid, "
                       "unstable dashed, over an up/down sweep) and sweep.nc (or sweep.csv). "
                       "Progress on stderr. Exit status 0 when the continued branch is "
                       "complete (it left the range, closed or rejoined), 3 when it stopped "
                       "short (the corrector failed at the smallest step, or max points): "
                       "its files are written and a line says where and why; 2 for an "
                       "error.")
    p.add_argument("config", help="config file (.toml) or preset name")
    p.add_argument("--omega", nargs="+", type=positive_float, metavar="W",
                   help="START STOP: continue in w_bar from START to STOP; or one W: the "
                        "operating point of --param (as in sweep)")
    p.add_argument("--speed", nargs="+", type=positive_float, metavar="RPM",
                   help="START STOP: continue in the driving-gear speed [rpm] (physical "
                        "configs); or one RPM: the operating point of --param")
    p.add_argument("--param", nargs=3, metavar=("NAME", "START", "STOP"),
                   help="continue in a numeric config key (SI for [physical] configs) at the "
                        "operating point --omega W or --speed RPM (default: the config's "
                        "[simulation] omega or speed)")
    h = p.add_mutually_exclusive_group()
    h.add_argument("--at-omega", type=positive_float, default=None, metavar="W",
                   help="the same as --omega W with --param")
    h.add_argument("--at-speed", type=positive_float, default=None, metavar="RPM",
                   help="the same as --speed RPM with --param")
    add_shooting_args(p)
    p.add_argument("--max-step", type=positive_float, default=None,
                   help="largest arclength step in (q [b], parameter normalised to the range "
                        "s) (default 0.05)")
    p.add_argument("--max-param-step", type=positive_float, default=None,
                   help="largest change of s per step (default 1/250: at least 250 points)")
    p.add_argument("--min-step", type=positive_float, default=None,
                   help="smallest arclength step before giving up (default 1e-7)")
    p.add_argument("--max-points", type=positive_int, default=None,
                   help="points per branch at most (default 3000)")
    p.add_argument("--no-switch", action="store_true",
                   help="do not follow the period-doubled branches from period-doubling points")
    p.add_argument("--sweep-points", type=nonnegative_int, default=60,
                   help="points of the brute-force up/down sweep in the figure (default 60; 0: "
                        "no sweep)")
    p.add_argument("--sweep-transient", type=nonnegative_int, default=300,
                   help="mesh periods discarded at each sweep point (default 300)")
    p.add_argument("--sweep-periods", type=positive_int, default=16,
                   help="mesh periods kept at each sweep point (default 16)")
    p.add_argument("--out", default="out/continue", help="output folder (default out/continue)")
    p.add_argument("--format", choices=("netcdf", "csv"), default="netcdf",
                   help="data format (default netcdf)")
    p.set_defaults(func=run)


def axis_kwargs(args) -> dict:
    """--omega/--speed/--param (and the aliases --at-omega/--at-speed) -> the keywords of
    continue_orbit (one-line errors). As in ``sweep``, --omega/--speed give the range, or with
    --param one value, the operating point."""
    from ..errors import ConfigError
    for opt in ("omega", "speed"):
        v = getattr(args, opt)
        if v is not None and len(v) not in (1, 2):
            raise ConfigError(f"--{opt} takes START STOP (the range), or with --param one value "
                              f"(the operating point), got {len(v)} values")
    if args.param is not None:
        name, a, b = args.param
        try:
            rng = (name, finite_float(a), finite_float(b))
        except argparse.ArgumentTypeError as e:
            raise ConfigError(f"--param {name}: {e}") from None
        point = param_operating_point(args)
        return {"param": rng, "at_omega": point.get("at_omega"),
                "at_speed": point.get("at_speed")}
    if args.at_omega is not None or args.at_speed is not None:
        raise ConfigError("--at-omega/--at-speed go with --param only")
    if (args.omega is None) == (args.speed is None):
        raise ConfigError("give one of --omega START STOP, --speed START STOP or --param NAME "
                          "START STOP")
    opt = "omega" if args.omega is not None else "speed"
    v = getattr(args, opt)
    if len(v) != 2:
        raise ConfigError(f"--{opt} takes START STOP (the range to continue in), got one value "
                          "(one value is the operating point of --param)")
    return {opt: tuple(v)}


#: the exit status of a run whose continued branch stopped before the end of the requested
#: range (its files are written; 0: the branch is complete, 2: an error)
STOPPED_SHORT_STATUS = 3


class BranchProgress:
    """A tqdm bar on stderr per branch followed (the library prints nothing): the share of the
    requested range the branch's last point has reached, that value of the range, the points
    and the last step size, redrawn at most every ``interval`` seconds."""

    def __init__(self, case: str, interval: float = 0.2):
        self.case = case
        self.interval = interval
        self.bar = None
        self.branch = None
        self.pending = None
        self.last = 0.0

    @staticmethod
    def text(p) -> str:
        """The bar's text of a :class:`~geardyn.continuation.ContinuationProgress`."""
        unit = "" if p.unit in ("-", "") else f" {p.unit}"
        name = {"omega": "w_bar "}.get(p.parameter, "" if p.parameter == "speed"
                                       else f"{p.parameter} ")
        if p.points == 0:
            return f"seeking the first orbit at {name}{p.start:.6g}{unit}"
        out = (f"{name}{p.value:.6g}{unit} of {p.start:.6g}-{p.stop:.6g}{unit}, {p.points} "
               f"points, step {p.step:.2g}")
        return out + (f", {p.failures} corrector failures" if p.failures else "")

    def __call__(self, p) -> None:
        import time
        if self.bar is None or p.branch != self.branch:
            self.close()
            from tqdm import tqdm
            desc = f"continue {self.case}: " + (
                "main branch" if p.branch == 0 else f"branch {p.branch}") + f", period-{p.period}"
            self.bar = tqdm(total=1000, desc=desc, file=sys.stderr, dynamic_ncols=True,
                            disable=None, bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                            "{postfix} [{elapsed}]")
            self.branch = p.branch
            self.last = 0.0
        self.pending = p
        now = time.monotonic()
        if now - self.last >= self.interval or p.points <= 1:
            self.last = now
            self._draw()

    def _draw(self) -> None:
        p, self.pending = self.pending, None
        if p is None or self.bar is None:
            return
        self.bar.n = round(1000 * p.fraction)
        self.bar.set_postfix_str(self.text(p), refresh=False)
        self.bar.refresh()

    def close(self, clear: bool = False) -> None:
        """Close the bar, drawn at the last report first (again: nothing); ``clear``: erase
        it (before an error line)."""
        if self.bar is not None:
            if clear:
                self.bar.leave = False
            else:
                self._draw()
            self.bar.close()
            self.bar = None


def print_branch(br, listed_in: str = "bifurcations.json") -> None:
    """A branch's lines: what it is and how it ended, where it stopped short, its located
    points (the grazings and the points of no group one by one, each group of dense points
    next to a grazing as one line)."""
    par = br.parameter
    lab = "main branch" if br.branch_id == 0 else \
        f"period-doubled branch from {par} = {br.parent['value']:.8g}"
    print(f"{br.model.name}: {lab}: period-{br.period}, {len(br.values)} points, "
          f"{int(br.stable.sum())} stable, {br.wall_time_s:.2f} s; {br.stop_reason}")
    line = br.stop_line()
    if line:
        print(f"  {line}")
    groups = br.bifurcation_groups()
    first = {id(g.points[0]): g for g in groups}
    grouped = {id(b) for g in groups for b in g.points}
    for b in br.bifurcations:
        g = first.get(id(b))
        if g is not None:
            print(f"  {g.describe()}; the points are listed in {listed_in}")
        if id(b) not in grouped:
            print(f"  {b.kind:16s} {par} = {b.value:.10g}  ({b.describe()})")


def run(args) -> int:
    from .. import load
    from ..continuation import continue_orbit, follow_period_doublings
    from .sweep import ProgressBar
    model = load(args.config)
    kw = shooting_kwargs(args)
    for name in ("max_step", "min_step", "max_points", "max_param_step"):
        v = getattr(args, name)
        if v is not None:
            kw[name] = v
    kw.update(axis_kwargs(args))
    bar = BranchProgress(model.name)
    try:
        with compile_notice():  # a first run of this gearbox layout compiles its kernels
            main = continue_orbit(model, progress=bar, **kw)
            result = follow_period_doublings(main, depth=0 if args.no_switch else 1,
                                             max_points=kw.get("max_points"), progress=bar)
    except BaseException:
        bar.close(clear=True)
        raise
    finally:
        bar.close()
    if args.sweep_points:
        sweep_bar = ProgressBar(f"sweep {model.name} (up and down)")
        try:
            result = result.with_sweep(args.sweep_points, args.sweep_transient,
                                       args.sweep_periods, progress=sweep_bar)
        except BaseException:
            sweep_bar.close(clear=True)
            raise
        finally:
            sweep_bar.close()
    paths = result.save(args.out, fmt=args.format)
    for br in result:
        print_branch(br)
    for n in result.notes:
        print(f"note: {n}")
    for p in paths:
        print(f"wrote {args.out}/{p.name}", file=sys.stderr)
    if not result.main.complete:
        print(f"geardyn: the continued branch is incomplete ({result.main.stop_line()}); exit "
              f"status {STOPPED_SHORT_STATUS}", file=sys.stderr)
        return STOPPED_SHORT_STATUS
    return 0
