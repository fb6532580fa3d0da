"""``geardyn modes``: natural modes, energy shares and the Campbell diagram of a case."""

from __future__ import annotations

import sys

from .common import positive_float


def register(sub) -> None:
    p = sub.add_parser("modes", help="natural modes of the linearised pair or train, their "
                       "energy shares, and the Campbell diagram",
                       description="Natural frequencies and mode shapes of the system "
                       "linearised with every mesh in contact at its mean stiffness (no damping, "
                       "no friction), each mode's strain-energy share in every mesh, shaft and "
                       "support, and for physical configs the Campbell diagram: natural "
                       "frequencies against the input speed with the mesh orders (and their "
                       "harmonics) and torque orders as rays; their crossings are listed as "
                       "resonance speeds. Writes modes.json and campbell.png.")
    p.add_argument("config", help="config file (.toml) or preset name")
    p.add_argument("--speed", type=positive_float, nargs="+", metavar="RPM", default=None,
                   help="an operating speed [rpm] (marked; the diagram spans 0 to twice it) or "
                        "a range LO HI [rpm] (default: up to 1.2 times the speed at which the "
                        "first mesh reaches the highest natural frequency); physical "
                        "configs ([physical], [geometry], [train]) only")
    p.add_argument("--out", default="out/modes", help="output folder (default out/modes)")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import load
    from ..errors import ConfigError
    from ..modes import modes
    model = load(args.config)
    speed = None
    if args.speed is not None and not model.is_physical:
        raise ConfigError(f"--speed {' '.join(f'{v:g}' for v in args.speed)}: a Campbell diagram "
                          "needs speeds in rpm, given by a [physical], [geometry] or [train] "
                          f"config; '{args.config}' is nondimensional (its modes are in w/wn: "
                          "leave --speed out)")
    if args.speed is not None:
        if len(args.speed) > 2:
            raise ConfigError(f"--speed takes one operating speed or a range LO HI, got "
                              f"{len(args.speed)} values")
        speed = args.speed[0] if len(args.speed) == 1 else tuple(args.speed)
    res = modes(model, speed=speed)
    paths = res.save(args.out)
    print(f"{model.name}: {len(res.w_over_wn)} modes (every mesh in contact at mean stiffness)")
    for i, lab in enumerate(res.labels):
        f = f"{res.frequency_hz[i]:10.1f} Hz" if res.frequency_hz is not None else ""
        top = max(res.energy_shares.items(), key=lambda kv: kv[1][i])
        print(f"  {i + 1:3d}  w/wn {res.w_over_wn[i]:8.4f} {f}  energy mostly in "
              f"{res.element_label(top[0])} ({100 * top[1][i]:.0f} %)")
    if res.crossings:             # once per mode and excitation frequency, all orders named
        print(f"resonance speeds in {res.speed_range[0]:g}..{res.speed_range[1]:g} rpm:")
        for r in res.crossings[:20]:
            print(f"  {r['speed_rpm']:10.1f} rpm  mode {r['mode']} x {r['order']}  "
                  f"({r['frequency_hz']:.1f} Hz)")
        if len(res.crossings) > 20:
            print(f"  ... {len(res.crossings) - 20} more in modes.json")
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return 0
