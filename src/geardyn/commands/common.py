"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import math
import re

from ..errors import ConfigError

#: what a parser takes for a negative number rather than an option: argparse's own pattern
#: (-5, -0.5) misses scientific notation (-1e-3, -10e-6) and -inf/-nan, so `--param b -10e-6 ...`
#: read "-10e-6" as an unknown option; every geardyn parser uses this one instead
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$",
                             re.IGNORECASE)


def accept_negative_numbers(parser: argparse.ArgumentParser) -> None:
    """Make ``parser`` read -1e-3 (and -inf, -nan) as a value, like -0.001."""
    parser._negative_number_matcher = NEGATIVE_NUMBER


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread by the handler of :func:`geardyn.cli.main`: the
    command unwinds (and cleans up) as for Ctrl-C; the CLI prints ``geardyn: terminated`` and
    exits with status 143."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM: ``terminated``), with what the command wants the user to know (e.g.
    how to resume); the CLI prints ``geardyn: <message>`` once and exits with status 130 (143
    after SIGTERM)."""

    def __init__(self, message: str = "", terminated: bool = False):
        super().__init__(message)
        self.terminated = terminated

    @classmethod
    def after(cls, exc: BaseException, note: str) -> Interrupted:
        """``interrupted; <note>`` after Ctrl-C, ``terminated; <note>`` after SIGTERM."""
        term = isinstance(exc, Terminated) or getattr(exc, "terminated", False)
        return cls(f"{'terminated' if term else 'interrupted'}; {note}", terminated=term)


def finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got '{text}'")
    return v


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got '{text}'")
    return v


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got '{text}'")
    return v


def nonnegative_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got '{text}'")
    return v


def state_vector(text: str) -> list[float]:
    """Comma-separated state values (their number is checked against the case's states)."""
    parts = [p for p in text.replace(" ", "").split(",") if p]
    if len(parts) < 2:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated state values (10 for a gear pair: x1,x1',y1,y1',x2,x2',"
            f"y2,y2',y,y'), got {len(parts)}")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers, got '{text}'") from None
    if not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"initial values must be finite, got '{text}'")
    return vals


def method_help(defaults, methods) -> str:
    """The --method help from the integrator registry: each method's description."""
    from ..numerics import integrators
    parts = [f"{m}: {integrators.get(m).description}" for m in methods]
    return (f"integrator (default {defaults['method']}); " + "; ".join(parts))


def add_integrator_args(p: argparse.ArgumentParser, periods_default=None,
                        transient_default=None) -> None:
    """--periods --transient --method --steps-per-period --rtol --atol (choices from the
    integrator registry, defaults from geardyn.settings)."""
    from .. import settings
    from ..numerics import integrators
    d = settings.SIMULATE
    p.add_argument("--periods", type=positive_int, default=periods_default,
                   help=f"periods T kept for analysis (default {d['periods']}; T is the mesh "
                        "period of a pair, the common period of a train's excitations)")
    p.add_argument("--transient", type=nonnegative_int, default=transient_default,
                   help=f"periods T discarded first (default {d['transient']}; for a train "
                        f"as many cycles of its fastest excitation, ceil({d['transient']} / c) "
                        "with c its cycles in T)")
    p.add_argument("--method", choices=integrators.names(), default=None,
                   help=method_help(d, integrators.names()))
    p.add_argument("--steps-per-period", type=positive_int, default=None,
                   help=f"RK4 steps per shortest excitation period (default "
                        f"{d['steps_per_period']})")
    p.add_argument("--rtol", type=positive_float, default=None,
                   help=f"adaptive relative tolerance (default {d['rtol']:g})")
    p.add_argument("--atol", type=positive_float, default=None,
                   help=f"adaptive absolute tolerance [b] (default {d['atol']:g})")


def method_options(args, steps_default=None) -> dict:
    """The integrator flags of the chosen ``--method`` as the library's keyword arguments: the
    steps per period for a fixed-step lane method, the tolerances otherwise (the registry says
    which a method is). Flags of the other kind are refused, naming the flags; ``steps_default``
    is the parser's default of --steps-per-period (a default is not a flag the user gave)."""
    from ..numerics import integrators
    steps_given = args.steps_per_period is not None and args.steps_per_period != steps_default
    if integrators.runs_lanes(args.method):
        if args.rtol is not None or args.atol is not None:
            raise ConfigError(f"--rtol/--atol are for --method adaptive; {args.method} takes "
                              "--steps-per-period")
        return ({} if args.steps_per_period is None
                else {"steps_per_period": args.steps_per_period})
    if steps_given:
        raise ConfigError(f"--steps-per-period is for --method rk4; {args.method} takes "
                          "--rtol/--atol")
    return {"rtol": args.rtol, "atol": args.atol}


def add_operating_point_args(p: argparse.ArgumentParser, required: bool = False) -> None:
    """--omega W | --speed RPM: one operating point (read back by :func:`operating_point`)."""
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--omega", type=positive_float, help="nondimensional mesh frequency w_bar")
    g.add_argument("--speed", type=positive_float, help="driving-gear speed [rpm] (physical "
                   "configs; a train's input body)")


def add_parallel_args(p: argparse.ArgumentParser) -> None:
    """--workers and --scheduler: where the chunks of a sweep, map or basin grid run."""
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local threads (rk4) or processes (adaptive); default: all cores")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run the chunks on a dask.distributed scheduler, e.g. "
                        "tcp://10.0.0.5:8786 (see docs/sweeps.md)")


def operating_point(args) -> dict:
    if args.omega is not None and args.speed is not None:
        raise ConfigError("give either --omega or --speed, not both")
    return {"omega": args.omega, "speed": args.speed}


def param_operating_point(args) -> dict:
    """The fixed operating point of a ``--param`` run, from ``--omega W`` or ``--speed RPM``
    (one value each) or, where a command has them, ``--at-omega``/``--at-speed``.

    Returns ``{"at_omega": W}``, ``{"at_speed": RPM}`` or ``{}`` (none given)."""
    point = {}
    for opt, key in (("omega", "at_omega"), ("speed", "at_speed")):
        v = getattr(args, opt)
        alias = getattr(args, key, None)
        if v is not None:
            if len(v) != 1:
                raise ConfigError(f"with --param, --{opt} takes one value (the operating "
                                  f"point), got {len(v)}")
            if alias is not None:
                raise ConfigError(f"--{opt} and --{key.replace('_', '-')} both give the "
                                  "operating point; give one")
            point[key] = v[0]
        elif alias is not None:
            point[key] = alias
    if len(point) > 1:
        raise ConfigError("--param takes one operating point: --omega W or --speed RPM, "
                          "not both")
    return point


# ---- the first run of a gearbox layout: compiling its kernels ---------------------------------
#: CPU time of compiling one kernel entry of a structure [s], about
#: COMPILE_CPU_S[kind][0] + COMPILE_CPU_S[kind][1] x meshes + COMPILE_CPU_S[kind][2] x meshes x
#: states, from cold compiles (empty numba cache) of the pair (1 mesh, 10 states), the two-stage
#: example (2, 8) and a three-stage train (3, 12): the adaptive method's dp45_run 8.4, 8.3 and
#: 9.7 s; an RK4 block kernel (rk4_run_w16) 23 s for the pair, about 75 s for the three-stage
#: train (its straight-line code grows with the meshes times the states; with the tangent map,
#: half as much again)
COMPILE_CPU_S = {"dp45": (7.0, 0.5, 0.03), "rk4": (3.0, 0.0, 2.0), "other": (2.0, 0.0, 0.0)}


def compile_estimate_s(system, entries, load: float | None = None) -> float:
    """About how long compiling the kernel functions ``entries`` of ``system`` takes [s]: their
    CPU time (:data:`COMPILE_CPU_S`) times the share of a core the compiler gets when the
    machine's ``load`` (default: its 1-minute load average) exceeds its cores."""
    import os
    cpu = 0.0
    m, n = len(system.meshes), system.n_state
    for name in entries:
        kind = "dp45" if name.startswith("dp45") else "rk4" if name.startswith("rk4") \
            else "other"
        a, b, c = COMPILE_CPU_S[kind]
        # an RK4 kernel with the tangent map (rk4_run_w1t, ...) carries the variational steps too
        cpu += (a + b * m + c * m * n) * (1.5 if kind == "rk4" and name.endswith("t") else 1.0)
    if load is None:
        try:
            load = os.getloadavg()[0]
        except (AttributeError, OSError):
            load = 0.0
    return cpu * max(1.0, load / (os.cpu_count() or 1))


def compile_message(system, entries) -> str:
    """The line that says a first run compiles: with the estimate, rounded up."""
    s = compile_estimate_s(system, entries)
    about = f"{10 * math.ceil(s / 10):.0f} s" if s < 90 else f"{math.ceil(s / 60):.0f} min"
    return (f"compiling kernels for this gearbox (first run only): about {about} "
            f"({len(system.meshes)} mesh{'es' if len(system.meshes) != 1 else ''}, "
            f"{system.n_state} states, at this machine's load)")


def _say_compiling(system, entries) -> None:
    import sys
    msg = compile_message(system, entries)
    try:  # above a running progress bar, if any
        from tqdm import tqdm
        tqdm.write(msg, file=sys.stderr)
    except ImportError:
        print(msg, file=sys.stderr)


class compile_notice:
    """While a command runs: when its integrator is about to compile the kernels of a structure
    (a first run of this gearbox layout; :func:`geardyn.numerics.compiled.before_first_call`),
    say so on stderr, once, with an estimate of the time."""

    def __enter__(self):
        from ..numerics.compiled import set_compile_hook
        self._old = set_compile_hook(lambda system, entries: _say_compiling(system, entries))
        return self

    def __exit__(self, *exc):
        from ..numerics.compiled import set_compile_hook
        set_compile_hook(self._old)
        return False
