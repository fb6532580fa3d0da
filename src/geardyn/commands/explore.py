"""``geardyn explore``: the interactive explorer, a local web app on 127.0.0.1."""

from __future__ import annotations

import argparse

from .common import compile_notice


def port_arg(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535, got '{text}'")
    return v


def register(sub) -> None:
    from ..explorer.server import DEFAULT_PORT
    p = sub.add_parser(
        "explore", help="the interactive explorer (a local web app)",
        description="Serve the interactive explorer of a case on 127.0.0.1: controls for the "
        "operating point, the main parameters, the method and the periods; the four diagrams, "
        "the classification, the largest Lyapunov exponent and the impact regime, updated on "
        "every change; a bifurcation strip over the speed range (click it to move the "
        "operating point); downloads of the config (TOML), the figures and the data. Works "
        "offline: every script is served by this server. Needs geardyn[explorer].")
    p.add_argument("config", nargs="?", default="paper",
                   help="config file (.toml) or preset name (default: the 'paper' preset)")
    p.add_argument("--port", type=port_arg, default=DEFAULT_PORT,
                   help=f"port on 127.0.0.1 (default {DEFAULT_PORT}; 0: any free port)")
    p.add_argument("--no-browser", action="store_true",
                   help="do not open a browser (the URL is printed)")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import load
    from ..errors import ConfigError
    from ..explorer import require
    from ..explorer.server import PortInUse, check_port, serve
    model = load(args.config)  # a config that does not load: its one line, before the server
    require()
    try:
        check_port(args.port)  # before the server and its warm-up
        with compile_notice():  # the server's runs, on its threads
            serve(model, port=args.port, open_browser=not args.no_browser)
    except PortInUse as e:
        hint = (f"try --port {e.free}" if e.free is not None else
                "try --port 0 (any free port)")
        raise ConfigError(f"--port {args.port}: 127.0.0.1:{args.port} is in use; {hint}") \
            from None
    return 0
