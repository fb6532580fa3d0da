"""``geardyn sweep``: a speed, w_bar or parameter sweep; bifurcation diagram, frequency response."""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

from ..errors import ConfigError
from .. import settings
from .common import (Interrupted, add_parallel_args, compile_notice, finite_float, method_options,
                     nonnegative_int, param_operating_point, positive_int)

#: the default of --steps-per-period (a sweep's)
STEPS_DEFAULT = settings.SWEEP["steps_per_period"]


def add_sweep_options(p, periods_default=None) -> None:
    """The options shared by ``sweep``, ``study`` and ``map`` (defaults from
    ``settings.SWEEP``; None: the library's, which scale a train's with its period T)."""
    d = settings.SWEEP
    p.add_argument("--direction", choices=("independent", "up", "down", "both"),
                   default="independent",
                   help="independent: every point from the same initial state (parallel); "
                        "up/down: each point from its neighbour's final state (continuation, "
                        "shows jumps); both: up and down (hysteresis)")
    p.add_argument("--periods", type=positive_int, default=periods_default,
                   help=f"periods T kept per point (default {d['periods']}; T is the mesh "
                        "period of a pair, the common period of a train's excitations; a "
                        f"train keeps max({d['train_min_periods']}, ceil({d['periods']} / c)) "
                        "periods T, c the cycles of its fastest excitation in T)")
    p.add_argument("--transient", type=nonnegative_int, default=None,
                   help=f"periods T discarded first (default {d['transient']}; a train "
                        f"ceil({d['transient']} / c))")
    p.add_argument("--samples", type=positive_int, default=None,
                   help=f"Poincare samples kept per point, the last ones, one per period T "
                        f"(default {d['samples']}, at most the periods)")
    p.add_argument("--method", choices=("rk4", "adaptive"), default="rk4",
                   help="rk4: compiled fixed-step lanes (default); adaptive: Dormand-Prince with "
                        "the gap crossings located")
    p.add_argument("--steps-per-period", type=positive_int, default=STEPS_DEFAULT,
                   help=f"RK4 steps per shortest excitation period (default {STEPS_DEFAULT})")
    p.add_argument("--rtol", type=float, default=None, help="adaptive rtol (default 1e-8)")
    p.add_argument("--atol", type=float, default=None, help="adaptive atol [b] (default 1e-10)")
    p.add_argument("--section", default=None, metavar="T|mesh:NAME",
                   help="where the Poincare section is taken: T (default), once per period T; "
                        "mesh:NAME, once per cycle of that mesh of a train (--method "
                        "adaptive): --periods, --transient and period-n then count its cycles "
                        "(docs/trains.md)")
    add_parallel_args(p)
    p.add_argument("--lyapunov", action="store_true",
                   help="also compute the largest Lyapunov exponent of every point")
    p.add_argument("--resume", action="store_true",
                   help="reuse the finished chunks in --out and compute only the missing ones")
    p.add_argument("--format", choices=("netcdf", "csv"), default="netcdf",
                   help="data format (default netcdf)")
    p.add_argument("--quantity", default=None, metavar="Q",
                   help="what frequency_response.png shows: y_rms (default, with y_ptp), "
                        "y_ptp, dte_ptp_um, force_max_N, dynamic_factor, ... (any per-point "
                        "variable of the sweep)")


def sweep_kwargs(args) -> dict:
    kw = {"direction": args.direction, "periods": args.periods, "transient": args.transient,
          "samples": args.samples, "method": args.method, "workers": args.workers,
          "scheduler": args.scheduler, "lyapunov": args.lyapunov, "out_dir": args.out,
          "resume": args.resume}
    if args.section is not None:
        kw["section"] = args.section
    if getattr(args, "starts", None) is not None:  # sweep only (study has no --starts)
        kw["starts"] = args.starts
    kw.update(method_options(args, steps_default=STEPS_DEFAULT))
    return kw


class ProgressBar:
    """A tqdm bar with an ETA on stderr (the library itself prints nothing). The sweep calls it
    with 0 done as soon as it knows its size, so the bar shows at once."""

    def __init__(self, desc: str, unit: str = "point"):
        self.desc = desc
        self.unit = unit
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc=self.desc, unit=self.unit, file=sys.stderr,
                            dynamic_ncols=True, disable=None)
            self.bar.update(done)  # points already finished (resume)
            self.last = done
            return
        self.bar.update(done - self.last)
        self.last = done

    def close(self, clear: bool = False):
        """Close the bar (again: nothing); ``clear``: erase it (before an error line)."""
        if self.bar is not None:
            if clear:
                self.bar.leave = False
            self.bar.close()
            self.bar = None


def register(sub) -> None:
    p = sub.add_parser(
        "sweep", help="sweep the speed, w_bar or a parameter (bifurcation diagram, frequency "
        "response, chaos diagnostics)",
        description="Steady response over a range of speeds, w_bar, or any numeric config key "
        "at a fixed speed. Writes sweep.nc (or sweep.csv + poincare.csv), bifurcation.png and "
        "frequency_response.png into --out (and dynamic_factor.png, the computed K_v beside "
        "ISO 6336-1 method B, for a speed sweep of a [geometry] case).")
    p.add_argument("config", help="config file (.toml) or preset name")
    p.add_argument("--omega", type=finite_float, nargs="+", metavar="W",
                   help="START STOP N: sweep w_bar; or one W: the operating point of --param")
    p.add_argument("--speed", type=finite_float, nargs="+", metavar="RPM",
                   help="START STOP N: sweep the driving-gear speed [rpm]; or one RPM: the "
                        "operating point of --param")
    p.add_argument("--param", nargs=4, metavar=("NAME", "START", "STOP", "N"),
                   help="sweep a numeric config key of the case's table ([physical] keys in SI)")
    add_sweep_options(p)
    p.add_argument("--starts", type=positive_int, default=None, metavar="K",
                   help="K initial states per point (independent sweeps): the attractors of "
                        "each point with their basin share (see docs/basins.md)")
    p.add_argument("--out", default="out/sweep", help="output folder (default out/sweep)")
    p.set_defaults(func=run)


def _int_text(label, text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise ConfigError(f"{label}: N must be a whole number, got '{text}'") from None
    if not v.is_integer():
        raise ConfigError(f"{label}: N must be a whole number, got '{text}'")
    return int(v)


def axis_kwargs(args) -> dict:
    """--omega/--speed/--param -> the keywords of geardyn.sweep (one-line errors)."""
    if args.param is not None:
        name, a, b, n = args.param
        try:
            a, b = float(a), float(b)
        except ValueError:
            raise ConfigError(f"--param {name}: START and STOP must be numbers, got "
                              f"{args.param[1]!r} {args.param[2]!r}") from None
        return {"param": (name, a, b, _int_text(f"--param {name}", n)),
                **param_operating_point(args)}
    if (args.omega is None) == (args.speed is None):
        raise ConfigError("give one of --omega START STOP N, --speed START STOP N or --param "
                          "NAME START STOP N")
    opt = "omega" if args.omega is not None else "speed"
    v = getattr(args, opt)
    if len(v) != 3:
        raise ConfigError(f"--{opt} takes START STOP N, got {len(v)} value(s)")
    return {opt: (v[0], v[1], _int_text(f"--{opt}", v[2]))}


def print_summary(ds, paths) -> None:
    for d in ds["direction"].values:
        sub = ds.sel(direction=d)
        counts = Counter(str(c) for c in sub["classification"].values.ravel())
        text = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        print(f"{d}: {text}")
        nf = int(sub["failed"].values.sum())
        if nf:
            print(f"{d}: {nf} point(s) failed, e.g. {sub['failure_reason'].values[sub['failed'].values][0]}")
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)


def with_progress(desc: str, out, call, unit: str = "point"):
    """``call(progress)`` with a progress bar: the chunked analyses' run (sweep, study, map,
    basins). Ctrl-C or SIGTERM (geardyn.cli prints the one line) says where the finished chunks
    are and how to resume, when any finished (a run that finished none leaves no chunks
    folder)."""
    bar = ProgressBar(desc, unit=unit)
    try:
        with compile_notice():
            return call(bar)
    except KeyboardInterrupt as e:
        bar.close()
        out = Path(out)
        where = (f"{out}/chunks" if (out / "chunks").is_dir()
                 else str(out) if any(out.glob("**/chunks")) else None)
        if where is not None:
            raise Interrupted.after(e, f"finished chunks are in {where}: rerun the same "
                                       "command with --resume to compute only the rest") \
                from None
        raise
    except BaseException:
        bar.close(clear=True)
        raise
    finally:
        bar.close()


def run(args) -> int:
    from .. import load
    from ..sweep import save, sweep
    from ..sweep.dataset import check_quantity
    model = load(args.config)
    check_quantity(model, args.quantity, args.lyapunov)
    kw = axis_kwargs(args)
    kw.update(sweep_kwargs(args))
    ds = with_progress(f"sweep {model.name}", args.out, lambda bar: sweep(model, progress=bar,
                                                                         **kw))
    paths = save(ds, args.out, fmt=args.format, quantity=args.quantity)
    print_summary(ds, paths)
    return 0
