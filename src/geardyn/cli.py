"""The ``geardyn`` command line: a thin layer over the Python API.

Every error caused by input is printed as one line ``geardyn: error: ...`` (no traceback) and
the exit status is 2; output files are written only when a command succeeds. The output folder
(``--out``) is checked before any work. Ctrl-C (SIGINT) and SIGTERM stop a command the same way:
staged outputs are removed (a sweep keeps its finished chunks for ``--resume``), one line
``geardyn: interrupted`` or ``geardyn: terminated`` is printed, and the exit status is 130 or
143 (128 + the signal number). A reader that stops reading the output early (``geardyn params
case.toml | head``) ends a command quietly, without a traceback, with the status 141 (128 +
SIGPIPE, the status a shell reports for a command that the same closed pipe stops).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import warnings

from ._version import __version__
from .commands.common import Interrupted, Terminated
from .errors import GeardynError

#: subcommand modules under geardyn.commands, in the order shown by --help
COMMAND_MODULES = ("simulate", "params", "modes", "sweep", "study", "map", "paper",
                   "mesh_stiffness", "orbit", "continue_", "explore", "basins")


def _on_sigterm(signum, frame):
    """SIGTERM: raise :class:`~geardyn.commands.common.Terminated` in the main thread, so that
    the command unwinds and cleans up exactly as for Ctrl-C."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: a second one must not cut the cleanup
    raise Terminated()


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        from .commands.common import accept_negative_numbers
        accept_negative_numbers(self)  # -1e-3 is a number, not an option

    def error(self, message):  # one line "geardyn: error: ...", exit 2, as for GeardynError
        command = self.prog.split()[1:]  # subparsers are called "geardyn simulate" ...
        where = f"{' '.join(command)}: " if command else ""
        self.exit(2, f"geardyn: error: {where}{message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="geardyn", description=(
        "Nonlinear dynamics of spur gear pairs: coupled lateral-torsional model with backlash, "
        "time-varying mesh stiffness, transmission error and friction."))
    parser.add_argument("--version", action="version", version=f"geardyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMAND_MODULES:
        # a listed command that fails to import is an error, never a command silently missing
        mod = importlib.import_module(f"geardyn.commands.{name}")
        mod.register(sub)
    for p in sub.choices.values():  # the command's own parser, for its errors' flags
        p.set_defaults(_parser=p)
    return parser


#: library keywords that a command's --param operating point gives by another flag
_POINT_FLAGS = {"at_omega": "--omega", "at_speed": "--speed"}


def _in_flags(e: GeardynError, parser: argparse.ArgumentParser | None) -> str:
    """A library error as the command line's user reads it: the library names its keyword
    arguments (``steps_per_period``, ``at_omega``: the error's ``keywords``); where one is a
    flag of this command, the flag stands in its place (``--steps-per-period``, ``--omega``)."""
    import re
    message = str(e)
    keywords = getattr(e, "keywords", ())
    if parser is None or not keywords:
        return message
    flags = {}
    have = parser._option_string_actions
    for k in keywords:
        flag = "--" + k.replace("_", "-")
        if k in _POINT_FLAGS and "--param" in have and _POINT_FLAGS[k] in have:
            flags[k] = _POINT_FLAGS[k]
        elif flag in have:
            flags[k] = flag
    if not flags:
        return message
    pattern = re.compile(r"(?<![\w'\"-])(" + "|".join(map(re.escape, flags)) + r")(?![\w'\"])")
    return pattern.sub(lambda m: flags[m.group(1)], message)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"geardyn: warning: {message}", file=sys.stderr)


#: the exit status when the standard output's reader has gone (128 + SIGPIPE, as a shell reports
#: for ``yes | head``)
EXIT_BROKEN_PIPE = 141


def _detach_stdout() -> None:
    """After a broken pipe: the standard output's descriptor pointed at the null device, so
    that the interpreter's own flush at exit writes nowhere instead of failing again (the
    recipe of Python's documentation for SIGPIPE)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no descriptor (captured or closed)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns its exit status (0, 2 for an input error, 130/143 when
    interrupted/terminated, 141 when the output's reader closed the pipe)."""
    try:
        try:
            return _main(argv)
        finally:  # what is still buffered fails here, not in the interpreter's exit
            if sys.stdout is not None:
                sys.stdout.flush()
    except BrokenPipeError:
        _detach_stdout()
        return EXIT_BROKEN_PIPE


def _main(argv: list[str] | None) -> int:
    warnings.showwarning = _show_warning
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: signals stay as they are
        previous = None
    try:
        out = getattr(args, "out", None)
        if out is not None:
            from .io import check_output_dir
            check_output_dir(out)  # before any work: every command with --out
        return int(args.func(args) or 0)
    except GeardynError as e:
        print(f"geardyn: error: {_in_flags(e, getattr(args, '_parser', None))}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:  # one line; a command may say how to resume
        term = isinstance(e, Terminated) or getattr(e, "terminated", False)
        msg = str(e) if isinstance(e, Interrupted) and str(e) else \
            ("terminated" if term else "interrupted")
        print(f"geardyn: {msg}", file=sys.stderr)
        return 128 + int(signal.SIGTERM if term else signal.SIGINT)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
