"""Exceptions raised by geardyn.

Every error a user can cause by input derives from :class:`GeardynError`, so the command line
can turn it into one clear line (no traceback).
"""

from __future__ import annotations

import difflib


class GeardynError(ValueError):
    """Bad input or an impossible request; the message names the offending key or value.

    ``keywords``: the library keyword arguments the message names (``steps_per_period``,
    ``at_omega``), so that the command line can put its own flags in their place."""

    def __init__(self, *args, keywords: tuple[str, ...] = ()):
        super().__init__(*args)
        self.keywords = tuple(keywords)


class ConfigError(GeardynError):
    """A configuration file or dictionary is invalid."""


class IntegrationError(GeardynError):
    """The integration failed (the solution blew up, or the step size collapsed)."""

    def __init__(self, message: str, time: float | None = None):
        super().__init__(message)
        self.time = time


def unknown_key_message(key: str, valid, where: str) -> str:
    """Message for an unknown key, with the nearest valid key when there is one."""
    close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return f"unknown key '{key}' in {where}{hint} (valid keys: {', '.join(sorted(valid))})"
