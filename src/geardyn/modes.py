"""Natural modes of the linearised system and the Campbell (interference) diagram (analysis layer).

The linearisation: every mesh in contact at its mean stiffness, no damping, no friction
(:func:`geardyn.numerics.linear.natural_modes` gives the frequencies and shapes of
``q'' = -K q`` in the system's coordinates). For each mode the strain energy of every spring
(each mesh in contact, each shaft, each lateral support) is 1/2 E_i phi_i^2 with the DOF's energy
scale E_i (:attr:`~geardyn.model.system.GearSystem.dof_energy`); its share of the mode's total
says which element the mode lives in.

The Campbell diagram plots the natural frequencies [Hz] against the input speed [rpm], with the
excitation orders as rays through the origin: each mesh's tooth-passing frequency and its
harmonics, and the torque orders. A crossing is a resonance speed: there an excitation
frequency equals a natural frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import ConfigError
from .numerics.linear import natural_modes

#: harmonics of each mesh frequency drawn in the Campbell diagram
MESH_HARMONICS = 3


@dataclass
class Modes:
    """The natural modes of a case.

    Attributes
    ----------
    model : Model
    w_over_wn : (n,) array
        Natural frequencies over the reference mesh's wn [-].
    frequency_hz : (n,) array or None
        Natural frequencies [Hz] (physical cases).
    shapes : (n, n_dof) array
        Mode shapes in the system's coordinates (largest component 1).
    labels : list of str
        Each mode's label (its two largest displacement shares).
    energy_shares : dict
        Element name -> (n,) array: its share of each mode's strain energy [-].
    element_labels : dict
        Element name -> how it reads in a sentence (:meth:`element_label`).
    orders : list of dict
        The excitation orders: ``name``, ``cycles_per_rev`` (cycles per input revolution).
    resonances : list of dict
        Crossings in the speed range, one per order: ``mode``, ``order``, ``speed_rpm``,
        ``frequency_hz`` (two meshes at the same order give two entries at one speed).
    speed_range : (lo, hi) [rpm] or None
    rays : list of dict
        The distinct excitation frequencies: ``name`` (every order at it, e.g. ``1 x meshes
        m1, m2``), ``cycles_per_rev``, ``orders`` (their names in :attr:`orders`).
    crossings : list of dict
        The resonances once per mode and ray: ``mode``, ``order`` (the ray's name), ``orders``,
        ``speed_rpm``, ``frequency_hz``; what is printed and marked.
    """

    model: object
    w_over_wn: np.ndarray
    frequency_hz: np.ndarray | None
    shapes: np.ndarray
    labels: list
    energy_shares: dict
    orders: list = field(default_factory=list)
    resonances: list = field(default_factory=list)
    speed_range: tuple | None = None
    operating_speed_rpm: float | None = None
    rays: list = field(default_factory=list)
    crossings: list = field(default_factory=list)
    element_labels: dict = field(default_factory=dict)

    def element_label(self, name: str) -> str:
        """How an element of :attr:`energy_shares` reads in a sentence: ``the mesh`` for a
        pair's one mesh (its key is ``mesh mesh``), ``mesh m1``, ``shaft s``, ``support x1``."""
        return self.element_labels.get(name, name)

    def to_dict(self) -> dict:
        """What ``modes.json`` holds."""
        from ._version import __version__
        sysm = self.model.system
        out = {"case": self.model.name, "source": self.model.source,
               "geardyn_version": __version__,
               "linearisation": "every mesh in contact at its mean stiffness; no damping, no "
                                "friction",
               "dof_names": list(sysm.dof_names), "modes": []}
        for i in range(len(self.w_over_wn)):
            m = {"mode": i + 1, "label": self.labels[i], "w_over_wn": float(self.w_over_wn[i]),
                 "shape": {n: float(v) for n, v in zip(sysm.dof_names, self.shapes[i])},
                 "energy_shares": {k: float(v[i]) for k, v in self.energy_shares.items()}}
            if self.frequency_hz is not None:
                m["frequency_hz"] = float(self.frequency_hz[i])
            out["modes"].append(m)
        if self.frequency_hz is not None:
            out["omega_n_rad_s"] = sysm.omega_n
            out["orders"] = self.orders
            out["speed_range_rpm"] = list(self.speed_range) if self.speed_range else None
            out["operating_speed_rpm"] = self.operating_speed_rpm
            out["resonances"] = self.resonances
        return out

    def plot(self, ax=None):
        """The Campbell diagram (physical cases): natural frequencies [Hz] against the input
        speed [rpm], the excitation orders as rays, the resonances marked."""
        from .plots.modes import plot_campbell
        return plot_campbell(self, ax=ax)

    def save(self, out_dir, fmt: str = "json", plot: bool = True) -> list[Path]:
        """Write modes.json (and campbell.png for physical cases) into ``out_dir``, all or
        nothing."""
        from .io import dumps, staged_outputs
        if fmt != "json":
            raise ConfigError(f"format must be 'json' for modes, got {fmt!r}")
        names = ["modes.json"]
        with staged_outputs(out_dir) as stage:
            (stage / "modes.json").write_text(dumps(self.to_dict()))
            if plot and self.frequency_hz is not None:
                self.plot().figure.savefig(stage / "campbell.png", dpi=120)
                names.append("campbell.png")
        return [Path(out_dir) / n for n in names]


def _element_names(system) -> list[tuple[str, int]]:
    out = []
    for i, kind in enumerate(system.dof_kinds):
        if kind == "mesh":
            out.append((f"mesh {system.meshes[[m.dof for m in system.meshes].index(i)].name}", i))
        elif kind == "shaft":
            out.append((f"shaft {system.shafts[[s.dof for s in system.shafts].index(i)].name}", i))
        else:
            out.append((f"support {system.dof_names[i]}", i))
    return out


def _element_labels(model, names) -> dict:
    """Element name -> its phrase: a pair's one mesh (named ``mesh``) is ``the mesh``; a train's
    meshes, the shafts and supports read as their names."""
    return {n: ("the mesh" if n.startswith("mesh ") and not model.is_train else n)
            for n in names}


def _orders(model) -> list[tuple]:
    """(name, cycles per input revolution, mesh harmonic h or None, mesh name or None) of each
    excitation order."""
    out = []
    if model.is_train:
        ratios = model.train.mesh_frequency_ratios()
        for m, r in zip(model.train.meshes, ratios):
            for h in range(1, MESH_HARMONICS + 1):
                out.append((f"{h} x mesh {m.name}", float(h * r), h, m.name))
        for order, _, _ in model.train.torque_harmonics:
            out.append((f"torque order {order:g}", float(order), None, None))
    elif model.physical is not None:
        z1 = model.physical.z1
        for h in range(1, MESH_HARMONICS + 1):
            out.append((f"{h} x mesh", float(h * z1), None, None))
    return out


def excitation_orders(model) -> list[dict]:
    """Each mesh's tooth-passing order (and its harmonics up to :data:`MESH_HARMONICS`) and each
    torque order, in cycles per revolution of the input body."""
    return [{"name": name, "cycles_per_rev": c} for name, c, _, _ in _orders(model)]


def excitation_rays(model) -> list[dict]:
    """The distinct excitation frequencies: the orders at the same cycles per input revolution
    (to 1e-9, e.g. both meshes of an idler train, one tooth-passing frequency) as one ray,
    ``name`` naming them all (``3 x meshes m1, m2``), with ``cycles_per_rev`` and ``orders``
    (their names), in the order of :func:`excitation_orders`' first order of each."""
    groups = []
    for entry in _orders(model):
        for g in groups:
            if math.isclose(g[0][1], entry[1], rel_tol=1e-9, abs_tol=0.0):
                g.append(entry)
                break
        else:
            groups.append([entry])
    rays = []
    for g in groups:
        parts, meshes = [], {}
        for name, _, h, mesh in g:
            if h is None:
                parts.append(name)
            elif h in meshes:
                meshes[h].append(mesh)
            else:
                meshes[h] = [mesh]
                parts.append(h)             # placeholder, named below
        name = ", ".join(
            p if isinstance(p, str) else
            (f"{p} x mesh {meshes[p][0]}" if len(meshes[p]) == 1 else
             f"{p} x meshes {', '.join(meshes[p])}") for p in parts)
        rays.append({"name": name, "cycles_per_rev": g[0][1], "orders": [e[0] for e in g]})
    return rays


def modes(model, speed=None) -> Modes:
    """Natural modes, energy shares and, for a physical case, the Campbell diagram over the
    input speed range ``speed = (lo, hi)`` [rpm], or from 0 to twice an operating speed
    ``speed`` [rpm] (marked in the diagram); default: 0 to 1.2 times the speed at which the
    reference mesh frequency reaches the highest natural frequency. A nondimensional case has
    no speeds (its modes are in w/wn only): a ``speed`` there raises :class:`ConfigError`."""
    from .model.config import load
    from .model.params import Model
    if not isinstance(model, Model):
        model = load(model)
    if speed is not None and not model.is_physical:
        raise ConfigError(f"case '{model.name}': speed {speed!r}: a Campbell diagram needs speeds "
                          "in rpm, given by a [physical], [geometry] or [train] config; this one "
                          "is nondimensional (its modes are in w/wn)")
    sysm = model.system
    nm = natural_modes(sysm)
    w = np.array([m["w_over_wn"] for m in nm])
    shapes = np.array([m["shape"] for m in nm])
    E = np.asarray(sysm.dof_energy if sysm.dof_energy is not None else np.ones(sysm.n_dof))
    parts = 0.5 * E[None, :] * shapes ** 2
    total = parts.sum(axis=1)
    total[total == 0] = 1.0
    shares = {name: parts[:, i] / total for name, i in _element_names(sysm)}
    freq = None
    orders, res, rng, rays, crossings = [], [], None, [], []
    if model.is_physical:
        freq = w * sysm.omega_n / (2 * math.pi)
        orders = excitation_orders(model)
        rays = excitation_rays(model)
        operating = None
        if speed is None:
            hi = 1.2 * 60.0 * float(freq.max()) / orders[0]["cycles_per_rev"]
            rng = (0.0, hi)
        elif isinstance(speed, (int, float)) and not isinstance(speed, bool):
            if not (math.isfinite(speed) and speed > 0):
                raise ConfigError(f"speed must be a number of rpm > 0, got {speed!r}")
            operating = float(speed)
            rng = (0.0, 2.0 * operating)
        else:
            try:
                lo, hi = (float(v) for v in speed)
            except (TypeError, ValueError):
                raise ConfigError(f"speed must be (LO, HI) [rpm], got {speed!r}") from None
            if not (0 <= lo < hi and math.isfinite(hi)):
                raise ConfigError(f"speed range must have 0 <= LO < HI, got {lo:g}, {hi:g}")
            rng = (lo, hi)
        for i, f in enumerate(freq):
            for o in orders:
                n = 60.0 * f / o["cycles_per_rev"]  # rpm where the order's frequency is f
                if rng[0] <= n <= rng[1]:
                    res.append({"mode": i + 1, "order": o["name"], "speed_rpm": float(n),
                                "frequency_hz": float(f)})
            for ray in rays:
                n = 60.0 * f / ray["cycles_per_rev"]
                if rng[0] <= n <= rng[1]:
                    crossings.append({"mode": i + 1, "order": ray["name"],
                                      "orders": list(ray["orders"]), "speed_rpm": float(n),
                                      "frequency_hz": float(f)})
        res.sort(key=lambda r: r["speed_rpm"])
        crossings.sort(key=lambda r: r["speed_rpm"])
    out = Modes(model=model, w_over_wn=w, frequency_hz=freq, shapes=shapes,
                labels=[m["label"] for m in nm], energy_shares=shares, orders=orders,
                resonances=res, speed_range=rng, rays=rays, crossings=crossings,
                element_labels=_element_labels(model, shares))
    if model.is_physical:
        out.operating_speed_rpm = operating
    return out
