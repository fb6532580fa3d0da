"""Checking the values of a config table (model layer): each key's kind, with one error naming
the table, the key and the value (the train and the planetary tables use them).
"""

from __future__ import annotations

import math
import numbers

from ..errors import ConfigError, unknown_key_message


def config_value(where, key, v, kind):
    """``v`` of ``key`` in ``where`` checked as ``kind`` (float, int, bool, str, dict or list)."""
    if kind is float:
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise ConfigError(f"{where}: '{key}' must be a number, got {v!r}")
        if not math.isfinite(v):
            raise ConfigError(f"{where}: '{key}' must be finite, got {v!r}")
        return float(v)
    if kind is int:
        if isinstance(v, bool) or not (isinstance(v, int) or (isinstance(v, float)
                                                              and v.is_integer())):
            raise ConfigError(f"{where}: '{key}' must be a whole number, got {v!r}")
        return int(v)
    if kind is bool:
        if not isinstance(v, bool):
            raise ConfigError(f"{where}: '{key}' must be true or false, got {v!r}")
        return v
    if kind is str:
        if not isinstance(v, str):
            raise ConfigError(f"{where}: '{key}' must be a string, got {v!r}")
        return v
    if kind is dict:
        if not isinstance(v, dict):
            raise ConfigError(f"{where}: '{key}' must be a table, got {v!r}")
        return v
    if not isinstance(v, list):
        raise ConfigError(f"{where}: '{key}' must be a list, got {v!r}")
    return v


def config_table(where, table, keys, required=()):
    """The values of ``table`` checked against ``keys`` (key -> kind): an unknown key names the
    nearest valid one; ``required`` keys must be there."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} must be a table, got {table!r}")
    for k in table:
        if k not in keys:
            raise ConfigError(unknown_key_message(k, keys, where))
    missing = [k for k in required if k not in table]
    if missing:
        raise ConfigError(f"{where}: missing key '{missing[0]}'")
    return {k: config_value(where, k, v, keys[k]) for k, v in table.items()}
