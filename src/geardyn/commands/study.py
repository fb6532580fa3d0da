"""``geardyn study``: a family of frequency-response curves, one per value of a config key
(the seed paper's Figs. 7 and 8), or a phase portrait per value at one speed (Fig. 9)."""

from __future__ import annotations

import sys

from .. import settings
from ..errors import ConfigError
from .common import finite_float, method_options
from .sweep import (STEPS_DEFAULT, _int_text, add_sweep_options, print_summary, sweep_kwargs,
                    with_progress)


def register(sub) -> None:
    p = sub.add_parser(
        "study", help="one frequency-response curve per value of a parameter, or phase "
        "portraits per value",
        description="Sweep --omega or --speed for every value of the config key --vary; one "
        "figure (frequency_response.png) and one dataset (study.nc) for the family. With "
        "--phase-portraits and one --omega/--speed value: a phase portrait per value "
        "(phase_portraits.png).")
    p.add_argument("config", help="config file (.toml) or preset name")
    p.add_argument("--vary", nargs="+", required=True, metavar="NAME V",
                   help="NAME V1 V2 ...: the config key and its values ([physical] keys in SI)")
    p.add_argument("--omega", type=finite_float, nargs="+", metavar="W",
                   help="START STOP N (or one W with --phase-portraits)")
    p.add_argument("--speed", type=finite_float, nargs="+", metavar="RPM",
                   help="START STOP N [rpm] (or one RPM with --phase-portraits)")
    p.add_argument("--phase-portraits", action="store_true",
                   help="a phase portrait per value at one operating point (Fig. 9)")
    add_sweep_options(p)
    p.add_argument("--out", default="out/study", help="output folder (default out/study)")
    p.set_defaults(func=run)


def _vary(args):
    if len(args.vary) < 2:
        raise ConfigError("--vary takes NAME V1 [V2 ...]")
    name, *vals = args.vary
    try:
        values = [float(v) for v in vals]
    except ValueError:
        raise ConfigError(f"--vary {name}: the values must be numbers, got {vals}") from None
    return name, values


def run(args) -> int:
    from .. import load
    from ..plots.common import value_texts
    from ..sweep import phase_portraits, save, study
    from ..sweep.dataset import check_quantity
    model = load(args.config)
    check_quantity(model, args.quantity, args.lyapunov)
    name, values = _vary(args)
    if (args.omega is None) == (args.speed is None):
        raise ConfigError("give one of --omega or --speed")
    opt = "omega" if args.omega is not None else "speed"
    v = getattr(args, opt)
    if args.phase_portraits:
        return _portraits(args, model, name, values, opt, v, phase_portraits)
    if len(v) != 3:
        raise ConfigError(f"--{opt} takes START STOP N, got {len(v)} value(s) (one value only "
                          "with --phase-portraits)")
    kw = sweep_kwargs(args)
    kw[opt] = (v[0], v[1], _int_text(f"--{opt}", v[2]))
    ds = with_progress(f"study {model.name} ({name})", args.out,
                       lambda bar: study(model, vary=name, values=values, progress=bar, **kw))
    paths = save(ds, args.out, fmt=args.format, quantity=args.quantity)
    for i, val in enumerate(value_texts(values, ds["variant"].attrs.get("units"))):
        print(f"{name} = {val}:", end=" ")
        print_summary(ds.isel(variant=i), [])
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0


def _portraits(args, model, name, values, opt, v, phase_portraits):
    from ..io import dumps, staged_outputs
    from ..model.operating_point import param_units
    from ..plots.common import value_texts
    from ..plots.sweep import plot_phase_portraits
    if len(v) != 1:
        raise ConfigError(f"--phase-portraits takes one --{opt} value (the operating point), "
                          f"got {len(v)}")
    kw = {"periods": min(settings.SWEEP["periods"] if args.periods is None else args.periods,
                         400), "transient": args.transient,
          "method": args.method, "lyapunov": args.lyapunov,
          **method_options(args, steps_default=STEPS_DEFAULT)}
    resps = phase_portraits(model, vary=name, values=values, **{opt: v[0]}, **kw)
    summary = [{name: val, **{k: r.summary[k] for k in (
        "classification", "period", "omega", "speed_rpm", "y_rms", "y_ptp",
        "contact_loss_fraction", "lyapunov", "zero_one_K", "zero_one_K_note")}}
        for val, r in zip(values, resps)]
    unit = param_units(model, name)
    with staged_outputs(args.out) as stage:
        fig = plot_phase_portraits(resps, name, values, unit=unit)
        fig.savefig(stage / "phase_portraits.png", dpi=120)
        (stage / "phase_portraits.json").write_text(dumps(summary))
    for s, text in zip(summary, value_texts(values, unit)):
        print(f"{name} = {text}: {s['classification']}")
    for f in ("phase_portraits.png", "phase_portraits.json"):
        print(f"wrote {args.out}/{f}", file=sys.stderr)
    return 0
