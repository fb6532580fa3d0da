"""What the explorer lets a user change, for each kind of config, and how a change is applied
(no web framework here: the page only shows these controls and their messages).

Every parameter control is a config key (a key path for a train, e.g. ``mesh.m1.b``) with its
value as text. A change is applied to the case's own config through the library
(:func:`geardyn.model.config.model_with_param`, or the config table itself for the friction
mode) and the case is built again, so a bad value is refused with the library's message: the
one ``geardyn simulate`` prints for a config file holding that value.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

from .. import settings
from ..errors import ConfigError
from ..model.config import (
    model_from_config,
    model_with_param,
    parameter_table,
    simulation_defaults,
)
from ..model.params import NOMENCLATURE, FRICTION_MODES, Model

#: the main parameters shown for a pair, per parameter table (load, backlash, damping,
#: stiffness fluctuation, errors, friction, gap stiffness); ``[geometry]`` derives ka
PAIR_KEYS = {
    "nondimensional": ("Fm", "xi55", "ka", "ea", "eb", "mu", "gap_stiffness_ratio"),
    "physical": ("T1", "T2", "b", "c", "ka", "ea", "eb", "mu", "gap_stiffness_ratio"),
    "geometry": ("normal_load_per_width", "torque_1", "b", "mesh_damping_ratio", "mesh_damping",
                 "ea", "eb", "mu", "gap_stiffness_ratio"),
}
#: each mesh's keys shown for a train
MESH_KEYS = ("km", "ka", "c", "b", "ea", "eb", "mu", "gap_stiffness_ratio")
#: of two keys that give the same quantity in ``[geometry]``, the second is shown only when the
#: config gives it (instead of the first)
GEOMETRY_ALTERNATIVES = {"torque_1": "normal_load_per_width", "mesh_damping": "mesh_damping_ratio"}

#: the range of a pair's bifurcation strip by default, in w_bar [-] (the seed paper's range: a
#: pair's w_bar = 1 is its mesh mode's primary resonance); a train's spans its resonance speeds
STRIP_OMEGA = (0.5, 3.5)
#: a train's strip by default: from this fraction of the lowest of its resonance speeds (and of
#: the operating point) to this multiple of the highest (:func:`resonance_speeds`)
STRIP_MARGIN = (0.8, 1.2)
#: points of the bifurcation strip, computed in blocks of this many (each block reports progress)
STRIP_POINTS = 120
STRIP_BLOCK = 12
#: the explorer's runs, per reference-mesh cycle: kept and discarded cycles (a pair's period T is
#: one cycle; a train's T spans several, so it runs fewer periods T)
KEPT_CYCLES = settings.SIMULATE["periods"]
TRANSIENT_CYCLES = settings.SIMULATE["transient"]
#: the explorer's default method: fixed-step RK4 (the fastest of the registry)
METHOD = "rk4"


@dataclass(frozen=True)
class Control:
    """One parameter control: ``key`` (config key or key path), its label (key and unit),
    unit, initial value as text and meaning (``help``); ``choices`` for a key that takes one
    of a few words; ``mesh`` the train mesh it belongs to (None: the case's own)."""

    key: str
    label: str
    unit: str
    value: str
    choices: tuple[str, ...] | None = None
    mesh: str | None = None
    help: str = ""


def number_text(v) -> str:
    """The text a control shows for a number: 6 significant digits (a value is applied only
    when its text changes, so the config keeps the full precision of the keys left alone)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return "" if v is None else str(v)
    return f"{v:.6g}"


def _describe(key: str, table: str) -> tuple[str, str]:
    """(meaning, unit) of a parameter key."""
    if table == "geometry":
        from ..model.geometry import GEOMETRY_KEYS
        _, unit, text = GEOMETRY_KEYS.get(key, (None, "-", key))
        return text, unit
    if table == "physical":
        from ..model.params import PhysicalParams
        name = {"ka": "ka_phys", "ea": "ea_phys", "eb": "eb_phys"}.get(key, key)
        text = NOMENCLATURE.get(name, (key, "-"))[0].split(" (key ")[0]
        return text, PhysicalParams.UNITS.get(key, "-")
    if table == "train":
        from ..model.train_config import path_units
        what = {"km": "mean mesh stiffness", "ka": "mesh stiffness fluctuation",
                "c": "mesh damping", "b": "half backlash (the gap is 2b)",
                "ea": "first error amplitude", "eb": "second error amplitude",
                "mu": "friction coefficient",
                "gap_stiffness_ratio": "stiffness inside the gap / outside",
                "input_torque": "torque on the input body"}
        return what.get(key.rsplit(".", 1)[-1], key), path_units(key)
    return NOMENCLATURE.get(key, (key, "-"))


def _label(key: str, table: str, short: str | None = None) -> tuple[str, str, str]:
    """(label, unit, meaning) of a key."""
    text, unit = _describe(key, table)
    u = f" [{unit}]" if unit and unit not in ("-", "1") else ""
    return f"{short or key}{u}", unit, text


FRICTION_HELP = "sign of the tooth friction: constant, or reversing at the pitch point"


def controls(model: Model) -> list[Control]:
    """The parameter controls of a case (its kind decides which keys)."""
    table = parameter_table(model)
    cfg = model.config
    out: list[Control] = []
    if table == "train":
        train = model.train
        label, unit, text = _label("train.input_torque", "train", "input_torque")
        out.append(Control("train.input_torque", label, unit, number_text(train.input_torque),
                           help=text))
        for mesh in train.meshes:
            for key in MESH_KEYS:
                path = f"mesh.{mesh.name}.{key}"
                label, unit, text = _label(path, "train", key)
                out.append(Control(path, f"{mesh.name}: {label}", unit,
                                   number_text(getattr(mesh, key)), mesh=mesh.name, help=text))
            out.append(Control(f"mesh.{mesh.name}.friction", f"{mesh.name}: friction", "-",
                               mesh.friction, FRICTION_MODES, mesh=mesh.name, help=FRICTION_HELP))
        return out
    if table == "geometry":
        from ..model.geometry import GEOMETRY_KEYS
        given = cfg.get("geometry", {})
        for key in PAIR_KEYS["geometry"]:
            other = GEOMETRY_ALTERNATIVES.get(key)
            if other is not None and key not in given:
                continue  # the usual key of the two is shown
            if key in GEOMETRY_ALTERNATIVES.values() and any(
                    k in given for k, v in GEOMETRY_ALTERNATIVES.items() if v == key):
                continue  # the config gives the other one
            default = GEOMETRY_KEYS[key][0]
            value = given.get(key, default if isinstance(default, (int, float)) else None)
            label, unit, text = _label(key, table)
            out.append(Control(key, label, unit, number_text(value), help=text))
        out.append(Control("friction", "friction", "-", str(given.get("friction", "constant")),
                           FRICTION_MODES, help=FRICTION_HELP))
        return out
    params = model.nondim if table == "nondimensional" else model.physical
    for key in PAIR_KEYS[table]:
        label, unit, text = _label(key, table)
        out.append(Control(key, label, unit, number_text(getattr(params, key)), help=text))
    out.append(Control("friction", "friction", "-", params.friction, FRICTION_MODES,
                       help=FRICTION_HELP))
    return out


def _with_choice(model: Model, key: str, value: str) -> Model:
    """A copy of ``model`` with the word-valued key ``key`` (the friction mode) set."""
    cfg = copy.deepcopy(model.config)
    table = parameter_table(model)
    if table == "train":
        _, name, k = key.split(".")
        for el in cfg.get("mesh", []):
            if el.get("name") == name:
                el[k] = value
    else:
        if table not in cfg:  # a Model built in Python, not from a config
            cfg[table] = (model.nondim.as_dict() if table == "nondimensional"
                          else model.physical.as_dict())
        cfg[table][key] = value
    return model_from_config(cfg, source=model.source, name=model.name)


def apply(model: Model, changes: dict[str, str]) -> Model:
    """The case with the controls' changed values (``{key: text}``), in the order given.

    Raises :class:`ConfigError` with the library's message for the first value refused."""
    by_key = {c.key: c for c in controls(model)}
    for key, text in changes.items():
        c = by_key.get(key)
        if c is None:
            raise ConfigError(f"unknown control '{key}' for case '{model.name}'")
        if c.choices is not None:
            model = _with_choice(model, key, str(text).strip())
        else:
            # each control sets its own key (T1 and T2 are two controls)
            model = model_with_param(model, key, str(text).strip(), balanced=False)
    return model


# ---- the operating point ----------------------------------------------------------------------
@dataclass(frozen=True)
class SpeedAxis:
    """The quantity the operating point is given in: the input speed [rpm] of a physical case,
    else w_bar [-]."""

    name: str      # "speed" or "omega": the keyword of geardyn.simulate
    label: str
    unit: str

    def kwargs(self, value: float) -> dict:
        return {self.name: float(value)}


def speed_axis(model: Model) -> SpeedAxis:
    if model.speed_from_omega(1.0) is not None:
        who = f"input '{model.train.input}'" if model.is_train else "driving gear"
        return SpeedAxis("speed", f"speed n1 [rpm] ({who})", "rpm")
    return SpeedAxis("omega", "w_bar = w/wn [-]", "-")


def to_axis(model: Model, axis: SpeedAxis, omega: float) -> float:
    """w_bar ``omega`` in the axis' quantity."""
    return float(omega) if axis.name == "omega" else float(model.speed_from_omega(omega))


def resonance_speeds(model: Model) -> list[float]:
    """The input speeds [rpm] of the primary resonances of a physical case, ascending: where a
    mesh's tooth-passing frequency equals a natural frequency of :func:`geardyn.modes.modes`
    (the crossings of its Campbell diagram with the 1 x mesh rays, in that diagram's default
    speed range); [] for a nondimensional case. The 2 x and 3 x mesh crossings lie at 1/2 and
    1/3 of these speeds."""
    if model.speed_from_omega(1.0) is None:
        return []
    from ..modes import modes
    md = modes(model)
    if md.frequency_hz is None:
        return []
    cycles = (model.train.mesh_frequency_ratios() if model.is_train else [model.physical.z1])
    hi = md.speed_range[1]
    speeds = {float(60.0 * f / c) for f in md.frequency_hz for c in cycles}
    return sorted(v for v in speeds if 0 < v <= hi)


def default_point(model: Model, axis: SpeedAxis) -> float:
    """The operating point the explorer starts at, in the axis' quantity: the config's
    ``[simulation]`` speed or omega (checked as every analysis checks it:
    :func:`geardyn.model.operating_point.at`), else w_bar = 1 for a pair (its mesh mode's
    primary resonance), else, for a train, its lowest primary resonance speed
    (:func:`resonance_speeds`; w_bar = 1 of the reference mesh means little there)."""
    from ..model.operating_point import at
    sim = simulation_defaults(model)
    if "speed" in sim or "omega" in sim:
        op = at(model)
        if axis.name == "speed" and op.speed_rpm is not None:
            return float(op.speed_rpm)
        return to_axis(model, axis, op.omega)
    if model.is_train and axis.name == "speed":
        res = resonance_speeds(model)
        if res:
            return float(res[0])
    return to_axis(model, axis, 1.0)


def strip_range(model: Model, axis: SpeedAxis, point: float) -> tuple[float, float]:
    """The default range of the bifurcation strip, widened to hold ``point`` (the operating
    point, in the axis' quantity); rounded outwards to 3 significant digits.

    A pair: w_bar 0.5 to 3.5 (:data:`STRIP_OMEGA`). A train: from 0.8 x the lowest to 1.2 x
    the highest of its primary resonance speeds (:func:`resonance_speeds`, :data:`STRIP_MARGIN`);
    the reference mesh's w_bar is no guide to a train's modes."""
    res = resonance_speeds(model) if model.is_train and axis.name == "speed" else []
    if res:
        lo, hi = STRIP_MARGIN[0] * min(res[0], point), STRIP_MARGIN[1] * max(res[-1], point)
    else:
        lo, hi = (to_axis(model, axis, w) for w in STRIP_OMEGA)
        lo, hi = min(lo, 0.8 * point), max(hi, 1.2 * point)
    return _round(lo, math.floor), _round(hi, math.ceil)


def _round(v: float, how) -> float:
    e = 10 ** (math.floor(math.log10(abs(v))) - 2)
    return float(how(v / e) * e)


def run_defaults(model: Model) -> dict:
    """method, periods and transient of the explorer's runs: the config's ``[simulation]``
    ones, else RK4 over about 200 kept and 500 discarded cycles of the reference mesh."""
    sim = simulation_defaults(model)
    cycles = model.system.ref_cycles
    return {"method": sim.get("method", METHOD),
            "periods": int(sim.get("periods", max(20, math.ceil(KEPT_CYCLES / cycles)))),
            "transient": int(sim.get("transient", max(20, math.ceil(TRANSIENT_CYCLES / cycles))))}
