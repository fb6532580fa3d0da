"""Reading cases: TOML files, built-in presets and dictionaries -> :class:`~geardyn.model.params.Model`.

A config holds exactly one parameter table:

* ``[nondimensional]``: the paper's groups of Eq. (9) (keys of
  :class:`~geardyn.model.params.NondimensionalParams`),
* ``[physical]``: SI parameters of Eq. (6-7) (keys of :class:`~geardyn.model.params.PhysicalParams`),
* ``[geometry]``: gear geometry, from which the physical parameters are derived
  (:mod:`geardyn.model.geometry`),

and optionally ``[case]`` (``name``, ``description``, ``notes``: text kept with results) and
``[simulation]`` (default run settings, see :data:`SIMULATION_KEYS`). Unknown keys are errors
that name the nearest valid key.
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import ConfigError, unknown_key_message
from .params import Model, NondimensionalParams, PhysicalParams

TABLES = ("nondimensional", "physical", "geometry", "case", "simulation", "train", "gear",
          "rotor", "shaft", "mesh")
#: the tables of a gear train (:mod:`geardyn.model.train_config`)
TRAIN_TABLES = ("train", "gear", "rotor", "shaft", "mesh")
CASE_KEYS = ("name", "description", "notes", "sources")
#: defaults for a run that a config may set in ``[simulation]``
SIMULATION_KEYS = {
    "periods": int, "transient": int, "method": str, "steps_per_period": int,
    "rtol": float, "atol": float, "omega": float, "speed": float,
    "samples_per_period": int, "initial": list,
}


def _check_simulation(sim: dict) -> None:
    """Types and ranges of the ``[simulation]`` table (the same rules as the CLI flags)."""
    where = "[simulation]"
    for key, value in sim.items():
        kind = SIMULATION_KEYS[key]
        if kind is int:
            lo = {"transient": 0, "steps_per_period": 4}.get(key, 1)
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise ConfigError(f"{where}: '{key}' must be a whole number >= {lo}, "
                                  f"got {value!r}")
        elif kind is float:
            if (isinstance(value, bool) or not isinstance(value, (int, float))
                    or not math.isfinite(value) or not value > 0):
                raise ConfigError(f"{where}: '{key}' must be a number > 0, got {value!r}")
        elif kind is str:
            # the method's name is checked against the integrator registry where it is used
            if not isinstance(value, str):
                raise ConfigError(f"{where}: '{key}' must be a string, got {value!r}")
        elif kind is list:
            ok = (isinstance(value, list) and len(value) >= 2
                  and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                          and math.isfinite(v) for v in value))
            if not ok:
                raise ConfigError(f"{where}: '{key}' must be a list of finite numbers (one per "
                                  "state; 10 for a gear pair: "
                                  f"(x1, x1', y1, y1', x2, x2', y2, y2', y, y'), got {value!r}")


def preset_names() -> list[str]:
    """Names of the presets shipped with geardyn."""
    d = resources.files("geardyn") / "presets"
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def _read_preset(name: str) -> dict:
    d = resources.files("geardyn") / "presets" / f"{name}.toml"
    return tomllib.loads(d.read_text())


def load(source: str | Path | dict, name: str | None = None) -> Model:
    """Load a case from a TOML file, a preset name, or a config dictionary.

    Parameters
    ----------
    source : str, Path or dict
        Path of a ``.toml`` file, the name of a built-in preset (see :func:`preset_names`,
        e.g. ``"paper"``), or a dictionary with the same tables as a config file.
    name : str, optional
        Case name; defaults to the file stem, the preset name, or ``[case] name``.

    Returns
    -------
    Model
    """
    if isinstance(source, dict):
        cfg, src, default_name = copy.deepcopy(source), "dict", "case"
    else:
        s = str(source)
        path = Path(s)
        # a file (or a name ending in .toml) is a config file; anything else may be a preset,
        # so a folder that happens to be called like a preset does not hide it
        if path.is_file() or (path.suffix == ".toml" and s not in preset_names()):
            if not path.exists():
                raise ConfigError(f"config file '{s}' not found")
            if not path.is_file():
                raise ConfigError(f"config '{s}' is not a file")
            try:
                cfg = tomllib.loads(path.read_text(encoding="utf-8"))
            except tomllib.TOMLDecodeError as e:
                raise ConfigError(f"config file '{s}' is not valid TOML: {e}") from None
            except UnicodeDecodeError:
                raise ConfigError(f"config file '{s}' is not a UTF-8 text file") from None
            except OSError as e:
                raise ConfigError(f"config file '{s}' cannot be read: {e.strerror}") from None
            src, default_name = str(path), path.stem
        elif s in preset_names():
            cfg, src, default_name = _read_preset(s), f"preset:{s}", s
        else:
            folder = "a folder, " if path.is_dir() else ""
            raise ConfigError(f"'{s}' is {folder}neither a config file nor a preset "
                              f"(presets: {', '.join(preset_names())})")
    model = model_from_config(cfg, source=src, name=name or default_name)
    check_torque_balance(model)
    return model


#: the torque keys of a ``[physical]`` pair that keep the steady balance T1/r1 = T2/r2 when
#: one of them is set by :func:`model_with_param` (a sweep, map, study or continuation of it):
#: key -> (the other torque, its radius, the key's own radius)
BALANCED_TORQUES = {"T1": ("T2", "r2", "r1"), "T2": ("T1", "r1", "r2")}


def torque_imbalance(phys) -> float:
    """How far a pair's torques miss the steady balance: (T1/r1 - T2/r2) / max(|T1/r1|,
    |T2/r2|), the two tooth forces [N] each gear's torque asks for (0 when both are 0)."""
    f1, f2 = phys.T1 / phys.r1, phys.T2 / phys.r2
    big = max(abs(f1), abs(f2))
    return 0.0 if big == 0 else (f1 - f2) / big


def check_torque_balance(model: Model) -> None:
    """Warn (once, at load) where a ``[physical]`` pair's torques are not in balance beyond
    :data:`geardyn.settings.TORQUE_BALANCE_RTOL`: at a steady speed the driving gear's torque
    and the driven gear's load give the same tooth force, T1/r1 = T2/r2 (base radii); otherwise
    the mean mesh load F_m = m (r1 T1/I1 + r2 T2/I2) of Eq. (7) lies between the two and is
    not the transmitted load. A ``[geometry]`` case derives T2 from T1 (balanced)."""
    import warnings

    from .. import settings
    phys = model.physical
    if phys is None or parameter_table(model) != "physical":
        return
    err = torque_imbalance(phys)
    if abs(err) <= settings.TORQUE_BALANCE_RTOL:
        return
    f1, f2 = phys.T1 / phys.r1, phys.T2 / phys.r2
    warnings.warn(
        f"[physical]: the torques are not in balance: T1/r1 = {phys.T1:g} N m / {phys.r1:g} m "
        f"= {f1:.6g} N on the driving gear, T2/r2 = {phys.T2:g} N m / {phys.r2:g} m = "
        f"{f2:.6g} N on the driven gear ({100 * (f2 / f1 - 1) if f1 else math.inf:+.3g} %); a "
        f"steady speed needs T2 = T1 r2/r1 = {phys.T1 * phys.r2 / phys.r1:.6g} N m; the mean "
        f"mesh load F_m = m (r1 T1/I1 + r2 T2/I2) = {phys.Fm:.6g} N is then neither of them "
        "(a sweep or map of T1 or T2 sets the other through r2/r1)", stacklevel=3)


def _check_keys(table: dict, valid, where: str) -> None:
    for key in table:
        if key not in valid:
            raise ConfigError(unknown_key_message(key, valid, where))


def _check_missing(table: dict, required, where: str) -> None:
    missing = [k for k in required if k not in table]
    if missing:
        more = (f" (and {len(missing) - 1} more: {', '.join(missing[1:])})"
                if len(missing) > 1 else "")
        raise ConfigError(f"{where}: missing key '{missing[0]}'{more}")


def _nondim_from_table(table: dict) -> NondimensionalParams:
    valid = NondimensionalParams.REQUIRED + NondimensionalParams.OPTIONAL
    derived = NondimensionalParams.DERIVED
    for key in table:
        if key in derived:
            raise ConfigError(f"[nondimensional]: '{key}' is derived (k15 = mu k25, k35 = mu k45, "
                              "xi25 = xi55 k25, xi45 = xi55 k45, xi15 = mu xi25, xi35 = mu xi45) "
                              "and must not be given")
    _check_keys(table, valid, "[nondimensional]")
    _check_missing(table, NondimensionalParams.REQUIRED, "[nondimensional]")
    return NondimensionalParams(**table)


def _physical_from_table(table: dict, where="[physical]") -> PhysicalParams:
    valid = PhysicalParams.REQUIRED + PhysicalParams.OPTIONAL
    _check_keys(table, valid, where)
    _check_missing(table, PhysicalParams.REQUIRED, where)
    return PhysicalParams(**table)


def model_from_config(cfg: dict, source: str = "dict", name: str = "case") -> Model:
    """Build a :class:`Model` from a parsed config dictionary (see module docstring)."""
    if not isinstance(cfg, dict):
        raise ConfigError("a config must be a table (dictionary)")
    for key, value in cfg.items():
        if key not in TABLES:
            raise ConfigError(unknown_key_message(key, TABLES, "the config (top-level table)"))
        if key in TRAIN_TABLES[1:]:
            if not isinstance(value, list):
                raise ConfigError(f"'{key}' must be an array of tables ([[{key}]])")
        elif not isinstance(value, dict):
            raise ConfigError(f"'{key}' must be a table ([{key}])")
    params_tables = [t for t in ("nondimensional", "physical", "geometry") if t in cfg]
    if any(t in cfg for t in TRAIN_TABLES):
        params_tables.append("train")
    if len(params_tables) != 1:
        if not params_tables:
            raise ConfigError("the config needs one of the tables [nondimensional], [physical], "
                              "[geometry] or a gear train ([train], [[gear]], [[mesh]] ...)")
        raise ConfigError(f"the config has {', '.join('[' + t + ']' for t in params_tables)}; "
                          "give exactly one parameter table")
    case = cfg.get("case", {})
    _check_keys(case, CASE_KEYS, "[case]")
    sim = cfg.get("simulation", {})
    _check_keys(sim, SIMULATION_KEYS, "[simulation]")
    _check_simulation(sim)
    name = case.get("name", name)
    extra: dict[str, Any] = {}
    kind = params_tables[0]
    if kind == "train":
        from .train_config import train_from_config
        train = train_from_config(cfg, name=str(name))
        if "initial" in sim and len(sim["initial"]) != train.system().n_state:
            names = ", ".join(train.system().state_names)
            raise ConfigError(f"[simulation]: 'initial' needs {train.system().n_state} values "
                              f"({names}), got {len(sim['initial'])}")
        return Model(name=str(name), source=source, config=cfg, train=train)
    if "initial" in sim and len(sim["initial"]) != 10:
        raise ConfigError(f"[simulation]: 'initial' must be a list of 10 finite numbers (x1, "
                          f"x1', y1, y1', x2, x2', y2, y2', y, y'), got {sim['initial']!r}")
    if kind == "nondimensional":
        nd = _nondim_from_table(cfg["nondimensional"])
        phys = None
    elif kind == "physical":
        phys = _physical_from_table(cfg["physical"])
        nd = phys.to_nondimensional()
    else:
        from .geometry import model_tables_from_geometry, physical_from_geometry
        ptable, extra = model_tables_from_geometry(dict(cfg["geometry"]))
        _check_keys(ptable, PhysicalParams.REQUIRED + PhysicalParams.OPTIONAL,
                    "[geometry] (derived physical parameters)")
        phys = physical_from_geometry(ptable, cfg["geometry"])
        nd = phys.to_nondimensional()
    return Model(nondim=nd, physical=phys, name=str(name), source=source, config=cfg,
                 extra=extra)


def simulation_defaults(model: Model) -> dict:
    """The ``[simulation]`` table of the case's config (validated key names)."""
    return dict(model.config.get("simulation", {}))


def parameter_table(model: Model) -> str:
    """Which config table the case's numeric keys live in: nondimensional, physical, geometry,
    or train (key paths such as ``mesh.m1.km``)."""
    if model.train is not None:
        return "train"
    for t in ("geometry", "physical", "nondimensional"):
        if t in model.config:
            return t
    return "nondimensional" if model.physical is None else "physical"


def numeric_keys(model: Model) -> list[str]:
    """Numeric config keys of the case that can be changed by :func:`model_with_param`."""
    table = parameter_table(model)
    if table == "train":
        from .train_config import numeric_paths
        return numeric_paths(model.config)
    if table == "nondimensional":
        names = NondimensionalParams.REQUIRED + ("gap_stiffness_ratio", "pitch_phase")
    elif table == "physical":
        names = tuple(k for k in PhysicalParams.REQUIRED if k not in ("z1", "z2")) + (
            "gap_stiffness_ratio", "pitch_phase")
    else:
        from .geometry import GEOMETRY_KEYS

        def numeric(key, default, unit):
            # numbers, required numbers (None), and defaults that refer to another key or
            # quantity ("0.5 d1", "youngs_modulus", "alpha_w"); not the string options
            if default is None:
                return True
            if isinstance(default, bool):
                return False
            if isinstance(default, (int, float)):
                return True
            return default in GEOMETRY_KEYS or default[:1].isdigit() or unit != "-"

        names = tuple(k for k, (d, u, _) in GEOMETRY_KEYS.items() if numeric(k, d, u))
    return list(names)


def _not_continuous(model: Model, table: str, name: str) -> str | None:
    """Why the known config key ``name`` cannot be set to a number by :func:`model_with_param`
    (None: it is not one of the case's non-numeric keys)."""
    from .params import FRICTION_MODES
    teeth = {"z1": "driving gear", "z2": "driven gear"}
    harmonics = ("stiffness_harmonics", "error_harmonics")
    if table == "geometry":
        from .geometry import GEOMETRY_CHOICES, GEOMETRY_KEYS
        if name in GEOMETRY_CHOICES:
            return f"is not numeric (it is one of {', '.join(GEOMETRY_CHOICES[name])})"
        if name in GEOMETRY_KEYS and isinstance(GEOMETRY_KEYS[name][0], bool):
            return "is not numeric (it is true or false)"
        return None
    if name in teeth and table == "physical":
        return f"is a whole number of teeth ({teeth[name]}), not a continuous parameter"
    if name == "friction":
        return f"is not numeric (it is one of {', '.join(FRICTION_MODES)})"
    if name in harmonics:
        return "is a list of [order, amplitude, phase] harmonics, not a number"
    if table == "nondimensional" and name in NondimensionalParams.DERIVED:
        return "is derived (k15 = mu k25, xi25 = xi55 k25, ...); vary the groups it comes from"
    return None


def model_with_param(model: Model, name: str, value: float, balanced: bool = True) -> Model:
    """A copy of ``model`` with the numeric config key ``name`` set to ``value``.

    The key is looked up in the case's own parameter table (``[physical]`` keys are SI, e.g.
    ``b`` in m; ``[nondimensional]`` keys are the paper's groups). The result is validated
    again, so a value that makes the model invalid raises :class:`ConfigError`.

    A pair's torque keeps the steady balance (:data:`BALANCED_TORQUES`): setting ``T1`` sets
    ``T2 = T1 r2/r1`` and setting ``T2`` sets ``T1 = T2 r1/r2`` (base radii), so that a sweep,
    map, study or continuation of a torque varies the transmitted load, T1/r1 = T2/r2 [N].
    ``balanced=False`` sets the key alone (the explorer's controls, one per key).
    """
    table = parameter_table(model)
    if table == "train":
        from .train_config import with_path
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"'{name}' must be a number, got {value!r}") from None
        return model_from_config(with_path(model.config, name, v), source=model.source,
                                 name=model.name)
    valid = numeric_keys(model)
    if name not in valid:
        why = _not_continuous(model, table, name)
        if why is not None:
            raise ConfigError(f"'{name}' {why} (case '{model.name}', [{table}])")
        raise ConfigError(unknown_key_message(name, valid, f"the [{table}] parameters of case "
                                              f"'{model.name}'"))
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"'{name}' must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"'{name}' must be finite, got {value!r}")
    cfg = copy.deepcopy(model.config)
    if table not in cfg:  # a Model built in Python, not from a config
        cfg[table] = (model.nondim.as_dict() if table == "nondimensional"
                      else model.physical.as_dict())
    cfg[table][name] = v
    if balanced and table == "physical" and name in BALANCED_TORQUES:
        other, r_other, r_own = BALANCED_TORQUES[name]
        cfg[table][other] = v * float(cfg[table][r_other]) / float(cfg[table][r_own])
    return model_from_config(cfg, source=model.source, name=model.name)


def model_to_config(model: Model) -> dict:
    """A config dictionary that rebuilds ``model`` (for provenance in saved results)."""
    if model.config:
        return copy.deepcopy(model.config)
    if model.physical is not None:
        return {"physical": model.physical.as_dict()}
    return {"nondimensional": model.nondim.as_dict()}
