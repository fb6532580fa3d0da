"""The ``[train]`` config: tables ``[train]``, ``[[gear]]``, ``[[rotor]]``, ``[[shaft]]``,
``[[mesh]]`` -> :class:`~geardyn.model.train.Train` (model layer). Every key is checked; a
misspelt key names the nearest valid one. Keys and units: docs/trains.md and
examples/idler_train.toml.

Numeric keys are addressed by paths for sweeps and continuation: ``train.input_torque``,
``gear.<name>.inertia``, ``rotor.<name>.inertia``, ``shaft.<name>.k``, ``mesh.<name>.km`` ...
"""

from __future__ import annotations

import copy
import math
from fractions import Fraction

from ..errors import ConfigError, unknown_key_message
from .checks import config_table as _table
from .checks import config_value as _value
from .train import Gear, LateralSupport, Mesh, Rotor, Shaft, Train, torque_order

#: top-level tables of a train config
TRAIN_TABLES = ("train", "gear", "rotor", "shaft", "mesh")

TRAIN_KEYS = {"input": str, "output": str, "input_torque": float, "torque_harmonics": list,
              "name": str}
GEAR_KEYS = {"name": str, "teeth": int, "base_radius": float, "inertia": float, "mass": float,
             "kx": float, "ky": float, "cx": float, "cy": float, "load_torque": float}
GEAR_REQUIRED = ("name", "teeth", "base_radius", "inertia")
SUPPORT_KEYS = ("mass", "kx", "ky", "cx", "cy")
ROTOR_KEYS = {"name": str, "inertia": float, "load_torque": float}
SHAFT_KEYS = {"name": str, "between": list, "k": float, "c": float, "rigid": bool}
MESH_KEYS = {"name": str, "driving": str, "driven": str, "km": float, "ka": float, "phi": float,
             "c": float, "b": float, "ea": float, "eb": float, "phia": float, "phib": float,
             "mu": float, "stiffness_harmonics": list, "error_harmonics": list,
             "gap_stiffness_ratio": float, "friction": str, "pitch_phase": float,
             "phase": float, "line_of_action_deg": float, "beta": float, "H": float}
MESH_REQUIRED = ("name", "driving", "driven", "km", "c", "b")
#: units of the numeric keys (for labels and sweep axes)
UNITS = {"input_torque": "N m", "load_torque": "N m", "teeth": "-", "base_radius": "m", "inertia": "kg m^2",
         "mass": "kg", "kx": "N/m", "ky": "N/m", "cx": "N s/m", "cy": "N s/m", "k": "N m/rad",
         "km": "N/m", "ka": "N/m", "phi": "rad", "b": "m", "ea": "m", "eb": "m", "phia": "rad",
         "phib": "rad", "mu": "-", "gap_stiffness_ratio": "-", "pitch_phase": "rad",
         "phase": "rad", "line_of_action_deg": "deg", "beta": "rad", "H": "m"}


def is_train_config(cfg: dict) -> bool:
    return any(t in cfg for t in TRAIN_TABLES)


def _list(cfg, name):
    v = cfg.get(name, [])
    if isinstance(v, dict):
        raise ConfigError(f"'{name}' must be an array of tables ([[{name}]]), not a table "
                          f"([{name}])")
    if not isinstance(v, list):
        raise ConfigError(f"'{name}' must be an array of tables ([[{name}]])")
    return v


def _harmonics(where, key, value):
    from .params import _normalise_harmonics
    return _normalise_harmonics(key, value, where)


def train_from_config(cfg: dict, name: str = "train") -> Train:
    """A :class:`Train` from the train tables of a parsed config."""
    t = _table("[train]", cfg.get("train", {}), TRAIN_KEYS)
    gears = []
    for i, g in enumerate(_list(cfg, "gear")):
        where = f"[[gear]] #{i + 1}" if not isinstance(g, dict) or "name" not in g \
            else f"[[gear]] '{g['name']}'"
        d = _table(where, g, GEAR_KEYS, GEAR_REQUIRED)
        support = None
        given = [k for k in SUPPORT_KEYS if k in d]
        if given:
            missing = [k for k in ("mass", "kx", "ky") if k not in d]
            if missing:
                raise ConfigError(f"{where}: a lateral support needs 'mass', 'kx' and 'ky' "
                                  f"(missing '{missing[0]}'); without them the centre is fixed")
            support = LateralSupport(mass=d["mass"], kx=d["kx"], ky=d["ky"],
                                     cx=d.get("cx", 0.0), cy=d.get("cy", 0.0))
        gears.append(Gear(name=d["name"], teeth=d["teeth"], base_radius=d["base_radius"],
                          inertia=d["inertia"], support=support,
                          load_torque=d.get("load_torque", 0.0)))
    rotors = []
    for i, r in enumerate(_list(cfg, "rotor")):
        where = f"[[rotor]] #{i + 1}" if not isinstance(r, dict) or "name" not in r \
            else f"[[rotor]] '{r['name']}'"
        d = _table(where, r, ROTOR_KEYS, ("name", "inertia"))
        rotors.append(Rotor(name=d["name"], inertia=d["inertia"],
                            load_torque=d.get("load_torque", 0.0)))
    shafts = []
    for i, s in enumerate(_list(cfg, "shaft")):
        where = f"[[shaft]] #{i + 1}" if not isinstance(s, dict) or "name" not in s \
            else f"[[shaft]] '{s['name']}'"
        d = _table(where, s, SHAFT_KEYS, ("name", "between"))
        btw = d["between"]
        if len(btw) != 2 or not all(isinstance(b, str) for b in btw):
            raise ConfigError(f"{where}: 'between' must be [upstream, downstream] body names, "
                              f"got {btw!r}")
        rigid = d.get("rigid", False)
        if rigid and ("k" in d or "c" in d):
            raise ConfigError(f"{where}: a rigid shaft takes no 'k' or 'c'")
        if not rigid and "k" not in d:
            raise ConfigError(f"{where}: missing key 'k' (torsional stiffness [N m/rad]; or "
                              "rigid = true)")
        shafts.append(Shaft(name=d["name"], upstream=btw[0], downstream=btw[1],
                            k=d.get("k", math.inf), c=d.get("c", 0.0), rigid=rigid))
    meshes = []
    for i, m in enumerate(_list(cfg, "mesh")):
        where = f"[[mesh]] #{i + 1}" if not isinstance(m, dict) or "name" not in m \
            else f"[[mesh]] '{m['name']}'"
        d = _table(where, m, MESH_KEYS, MESH_REQUIRED)
        for key in ("stiffness_harmonics", "error_harmonics"):
            if key in d:
                d[key] = _harmonics(where, key, d[key])
        meshes.append(Mesh(**d))
    th = ()
    if "torque_harmonics" in t:
        out = []
        for i, h in enumerate(t["torque_harmonics"]):
            if not (isinstance(h, list) and len(h) == 3):
                raise ConfigError(f"[train]: 'torque_harmonics[{i}]' must be [order, amplitude "
                                  f"N m, phase rad], got {h!r}")
            # an exact fraction ("22/7") or a number within TORQUE_ORDER_RTOL of one
            order = float(torque_order(h[0], f"torque_harmonics[{i}] order"))
            out.append((order, _value("[train]", f"torque_harmonics[{i}] amplitude", h[1], float),
                        _value("[train]", f"torque_harmonics[{i}] phase", h[2], float)))
        th = tuple(out)
    train = Train(gears=tuple(gears), meshes=tuple(meshes), rotors=tuple(rotors),
                  shafts=tuple(shafts), input=t.get("input"), output=t.get("output"),
                  input_torque=t.get("input_torque", 0.0), torque_harmonics=th,
                  name=t.get("name", name))
    train.check()
    _check_radii(train)
    check_period(train)
    return train


def check_period(train: Train) -> None:
    """Warn (at load) where the common period T of the excitations spans more than
    :data:`geardyn.settings.LONG_PERIOD_CYCLES` cycles of the fastest one: every period T,
    Poincare sample and "period-n" then counts that many cycles (coprime tooth numbers, the
    hunting-tooth trains, give T = the product of the gears' teeth over the pinions')."""
    import warnings

    from .. import settings
    per = train.periods()
    names = [m.name for m in train.meshes]
    counts = list(zip(names, per["mesh"])) + [
        (f"torque order {Fraction(h[0]).limit_denominator(10 ** 6)}", c)
        for h, c in zip(train.torque_harmonics, per["torque"])]
    fastest, c = max(counts, key=lambda nc: nc[1])
    if c <= settings.LONG_PERIOD_CYCLES:
        return
    revs = per["input_revolutions"]
    warnings.warn(
        f"[train] '{train.name}': the common period T of its excitations is {revs} = "
        f"{float(revs):,.6g} input revolutions, {c:,} cycles of {fastest} ("
        + ", ".join(f"{n} {k:,}" for n, k in counts) + " cycles per T): the Poincare section "
        "is taken once per T, and periods, transients and period-n count T, so a default run "
        "is very long; simulate(section='mesh:NAME') (--section mesh:NAME) takes the section "
        "once per cycle of one mesh instead (docs/trains.md)", stacklevel=3)


#: base radii of a mesh's two gears whose ratio differs from their teeth's by more than this
#: (relative) are warned about
RADIUS_RATIO_TOL = 1e-4


def _check_radii(train: Train) -> None:
    """Warn where a mesh's base radii are not in the ratio of its tooth numbers (r_b = m z
    cos(alpha) / 2 for both gears of a mesh): the speeds follow the teeth and the forces the
    radii, so the static torques then miss the balance by as much (a typo, or too few digits)."""
    import warnings
    gears = {g.name: g for g in train.gears}
    for m in train.meshes:
        a, b = gears[m.driving], gears[m.driven]
        want = a.base_radius * b.teeth / a.teeth
        err = b.base_radius / want - 1.0
        if abs(err) > RADIUS_RATIO_TOL:
            warnings.warn(
                f"[[mesh]] '{m.name}': the base radii of '{a.name}' and '{b.name}' "
                f"({a.base_radius:.6g} m, {b.base_radius:.6g} m) are not in the ratio of their "
                f"teeth ({b.teeth}/{a.teeth}: {want:.7g} m for '{b.name}'), {err:+.1e} "
                "relative; the speeds follow the teeth, the forces the radii", stacklevel=2)


# ---- key paths (sweeps, continuation) ------------------------------------------------------
_PATH_TABLES = {"gear": GEAR_KEYS, "rotor": ROTOR_KEYS, "shaft": SHAFT_KEYS, "mesh": MESH_KEYS}
_NON_NUMERIC = {"name", "driving", "driven", "friction", "between", "rigid",
                "stiffness_harmonics", "error_harmonics", "torque_harmonics", "input", "output"}


def numeric_paths(cfg: dict) -> list[str]:
    """Every numeric key path of a train config (including keys with defaults)."""
    out = ["train.input_torque"]
    for table, keys in _PATH_TABLES.items():
        for el in cfg.get(table, []):
            if not isinstance(el, dict) or "name" not in el:
                continue
            for k, kind in keys.items():
                if kind in (float, int) and k not in _NON_NUMERIC and k != "teeth":
                    if table == "gear" and k in SUPPORT_KEYS and "mass" not in el:
                        continue
                    out.append(f"{table}.{el['name']}.{k}")
    return out


def path_units(path: str) -> str:
    return UNITS.get(path.rsplit(".", 1)[-1], "-")


def with_path(cfg: dict, path: str, value: float) -> dict:
    """A copy of a train config with the numeric key at ``path`` set to ``value``."""
    valid = numeric_paths(cfg)
    if path not in valid:
        parts = path.split(".")
        if parts[-1] in _NON_NUMERIC or parts[-1] == "teeth":
            what = "a whole number of teeth" if parts[-1] == "teeth" else "not numeric"
            raise ConfigError(f"'{path}' is {what}, not a continuous parameter")
        raise ConfigError(unknown_key_message(path, valid, "the train's numeric keys"))
    cfg = copy.deepcopy(cfg)
    parts = path.split(".")
    if parts[0] == "train":
        cfg.setdefault("train", {})[parts[1]] = float(value)
        return cfg
    table, name, key = parts
    for el in cfg[table]:
        if el.get("name") == name:
            el[key] = float(value)
    return cfg
