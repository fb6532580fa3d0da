"""Gear trains: elements (gears, rotors, shafts, meshes, applied torques) assembled into one
:class:`~geardyn.model.system.GearSystem` (model layer). docs/trains.md has the derivation.

Conventions (SI throughout, converted once, at the end of :meth:`Train.system`):

* each body's rotation theta is the deviation from its nominal rotation, positive in its own
  direction of rotation under load; a gear with a lateral support has a centre (x, y) in a
  global frame, otherwise its centre is fixed;
* a mesh from driving gear a to driven gear b with base radii r_a, r_b and line of action at
  angle alpha (unit vector n = (cos alpha, sin alpha), friction direction t = (sin alpha,
  -cos alpha)) has the deflection ``delta = r_a theta_a - r_b theta_b + (u_a - u_b) . n - e(t)``
  and the force ``F = k(t) f(delta) + c delta'``; F acts as -F n + s mu F t on a's centre and
  the opposite on b's, with the torques -(r_a - R_a) F on a and +(r_b - R_b) F on b
  (R_a = mu (r_a tan beta - H), R_b = mu (r_b tan beta + H): the friction arms of the seed's
  Eq. 7, zero without beta and H);
* a shaft i -> j carries the torque k (theta_i - theta_j) + c (theta_i' - theta_j'); a rigid
  shaft makes its two bodies one;
* the input body carries ``input_torque`` (and its harmonics, in orders of the input's
  rotation); any body may carry a ``load_torque`` (a power take-off, a second output, drag),
  which resists its rotation; the output body (``[train] output``) carries the load that
  balances the input torque and the other loads through the speed ratios. Without an output
  the loads must balance the input themselves (``sum T_i n_i / n_in = 0`` over the applied
  mean torques, n_i the nominal speeds), or the train is refused with the imbalance.

The coordinates are the edges' deflections (and the lateral displacements): the train's free
rigid-body rotation is not a coordinate, and carries no force (the torques balance). The edge
accelerations follow from the bodies' equations of motion:
``delta_e'' = sum_bodies G_e I^-1 (torques) + (lateral part) - e_e''``. With one mesh between
two laterally supported gears and the line of action at 90 deg this is the seed's Eq. (6)-(7)
exactly (tests/test_trains.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from ..errors import ConfigError
from .system import GearSystem, MeshLaw, ShaftLaw, TorqueSource

Harmonic = tuple[int, float, float]


@dataclass(frozen=True)
class LateralSupport:
    """A gear centre on springs and dampers in the global x and y directions.

    mass [kg], kx, ky [N/m], cx, cy [N s/m]."""

    mass: float
    kx: float
    ky: float
    cx: float = 0.0
    cy: float = 0.0


@dataclass(frozen=True)
class Gear:
    """A toothed body: name, teeth, base_radius [m], inertia [kg m^2], optional support,
    load_torque [N m] (a load resisting its rotation: a power take-off, an output, drag)."""

    name: str
    teeth: int
    base_radius: float
    inertia: float
    support: LateralSupport | None = None
    load_torque: float = 0.0


@dataclass(frozen=True)
class Rotor:
    """A body without teeth (motor, load, flywheel): name, inertia [kg m^2], load_torque
    [N m] (a load resisting its rotation)."""

    name: str
    inertia: float
    load_torque: float = 0.0


@dataclass(frozen=True)
class Shaft:
    """A torsional link between two bodies: k [N m/rad], c [N m s/rad], or rigid."""

    name: str
    upstream: str
    downstream: str
    k: float = math.inf
    c: float = 0.0
    rigid: bool = False


@dataclass(frozen=True)
class Mesh:
    """A mesh from the driving gear to the driven gear, with the keys of ``[physical]``:
    km, ka [N/m], phi [rad], c [N s/m], b [m] (half backlash), ea, eb [m], phia, phib [rad],
    mu [-], stiffness_harmonics [(order, N/m, rad)], error_harmonics [(order, m, rad)],
    gap_stiffness_ratio, friction, pitch_phase [rad]; phase psi [rad] (its offset in its
    own cycle), line_of_action_deg [deg], beta [rad], H [m] (Eq. 7's friction arms)."""

    name: str
    driving: str
    driven: str
    km: float
    c: float
    b: float
    ka: float = 0.0
    phi: float = 0.0
    ea: float = 0.0
    eb: float = 0.0
    phia: float = 0.0
    phib: float = 0.0
    mu: float = 0.0
    stiffness_harmonics: tuple[Harmonic, ...] = ()
    error_harmonics: tuple[Harmonic, ...] = ()
    gap_stiffness_ratio: float = 0.0
    friction: str = "constant"
    pitch_phase: float = math.pi
    phase: float = 0.0
    line_of_action_deg: float = 90.0
    beta: float = 0.0
    H: float = 0.0

    def stiffness_series(self) -> tuple[Harmonic, ...]:
        base = ((1, self.ka, self.phi),) if self.ka != 0 else ()
        return base + tuple(self.stiffness_harmonics)

    def error_series(self) -> tuple[Harmonic, ...]:
        base = tuple((1, a, p) for a, p in ((self.ea, self.phia), (self.eb, self.phib)) if a != 0)
        return base + tuple(self.error_harmonics)


def _snap(v: float) -> float:
    """cos/sin of multiples of 90 degrees are exactly 0 or +-1 (structure of the kernels)."""
    return 0.0 if abs(v) < 1e-12 else (math.copysign(1.0, v) if abs(abs(v) - 1.0) < 1e-12 else v)


def torque_order(value, key: str = "torque_harmonics order") -> Fraction:
    """A torque order (cycles per revolution of the input) as an exact fraction: a string
    ``"p/q"`` (or a decimal) as written, a number as the nearest fraction with a denominator of
    at most :data:`geardyn.settings.TORQUE_ORDER_MAX_DENOMINATOR` when it lies within
    :data:`geardyn.settings.TORQUE_ORDER_RTOL` of it (0.5, 1.5, 22/7 as a float). Anything
    else is refused naming ``key`` and the value: the common period T is the denominator's
    revolutions (and more), so a rounded irrational order (3.14159) would make T hundreds of
    thousands of revolutions without a word."""
    from .. import settings
    qmax = settings.TORQUE_ORDER_MAX_DENOMINATOR
    if isinstance(value, Fraction):
        f = value
    elif isinstance(value, str):
        try:
            f = Fraction(value.strip().replace(" ", ""))
        except (ValueError, ZeroDivisionError):
            raise ConfigError(f"[train]: '{key}' must be a number or a fraction \"p/q\", got "
                              f"{value!r}") from None
    elif isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ConfigError(f"[train]: '{key}' must be a finite number or a fraction \"p/q\", "
                          f"got {value!r}")
    else:
        f = Fraction(value).limit_denominator(qmax)
        if abs(float(f) - value) > settings.TORQUE_ORDER_RTOL * abs(value):
            raise ConfigError(
                f"[train]: '{key}' = {value!r} is not a fraction with a denominator of at most "
                f"{qmax} (the nearest, {f}, is {abs(float(f) - value):.2g} off): the excitations "
                "repeat only after a whole number of cycles of each, so the order must be exact; "
                f"give it as a fraction string, e.g. \"{f}\"")
    if not f > 0:
        raise ConfigError(f"[train]: '{key}' must be > 0, got {value!r}")
    if f.denominator > qmax:
        raise ConfigError(f"[train]: '{key}' = {value!r} has the denominator {f.denominator}, "
                          f"more than {qmax}: the common period T would span at least "
                          f"{f.denominator} input revolutions; give a fraction with a smaller "
                          f"denominator (e.g. \"{f.limit_denominator(qmax)}\")")
    return f


def _fraction(x) -> Fraction:
    return torque_order(x)


def _gcd_fractions(values) -> Fraction:
    g = None
    for v in values:
        v = Fraction(v)
        if g is None:
            g = v
        else:
            g = Fraction(math.gcd(g.numerator * v.denominator, v.numerator * g.denominator),
                         g.denominator * v.denominator)
    return g


@dataclass(frozen=True)
class Train:
    """A gear train: bodies, shafts, meshes, the input and output and the applied torque.

    Build one from a ``[train]`` config (:func:`geardyn.load`) or directly; :meth:`system`
    assembles it (validating the topology first)."""

    gears: tuple[Gear, ...]
    meshes: tuple[Mesh, ...]
    rotors: tuple[Rotor, ...] = ()
    shafts: tuple[Shaft, ...] = ()
    input: str | None = None
    output: str | None = None
    input_torque: float = 0.0
    #: (order of the input's rotation, amplitude [N m], phase [rad])
    torque_harmonics: tuple[tuple[float, float, float], ...] = ()
    name: str = "train"
    _cache: dict = field(default_factory=dict, compare=False, hash=False, repr=False)

    # ---- topology ---------------------------------------------------------------------------
    @property
    def bodies(self) -> dict:
        out = {}
        for b in tuple(self.gears) + tuple(self.rotors):
            out[b.name] = b
        return out

    def _groups(self):
        """Rigid groups (union-find over the rigid shafts): body name -> group index."""
        names = list(self.bodies)
        parent = {n: n for n in names}

        def find(a):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        for s in self.shafts:
            if s.rigid:
                ra, rb = find(s.upstream), find(s.downstream)
                if ra == rb:
                    raise ConfigError(f"[[shaft]] '{s.name}' closes a loop (its bodies are "
                                      "already joined); closed loops are not supported")
                parent[rb] = ra
        roots = []
        group = {}
        for n in names:
            r = find(n)
            if r not in roots:
                roots.append(r)
            group[n] = roots.index(r)
        return group, len(roots)

    def check(self) -> None:
        """Refuse a train that cannot be assembled, with one line naming what is wrong."""
        names = [b.name for b in tuple(self.gears) + tuple(self.rotors)]
        elements = names + [s.name for s in self.shafts] + [m.name for m in self.meshes]
        seen = set()
        for n in elements:
            if not isinstance(n, str) or not n:
                raise ConfigError(f"every [[gear]], [[rotor]], [[shaft]] and [[mesh]] needs a "
                                  f"'name', got {n!r}")
            if n in seen:
                raise ConfigError(f"the name '{n}' is used twice (names of gears, rotors, "
                                  "shafts and meshes must differ)")
            seen.add(n)
        bodies = self.bodies
        if not self.meshes:
            raise ConfigError("[train] needs at least one [[mesh]]")
        for g in self.gears:
            if not (isinstance(g.teeth, int) and g.teeth >= 1):
                raise ConfigError(f"[[gear]] '{g.name}': 'teeth' must be a whole number >= 1, "
                                  f"got {g.teeth!r}")
            for key in ("base_radius", "inertia"):
                if not getattr(g, key) > 0:
                    raise ConfigError(f"[[gear]] '{g.name}': '{key}' must be > 0, got "
                                      f"{getattr(g, key)!r}")
            if g.support is not None:
                for key in ("mass", "kx", "ky"):
                    if not getattr(g.support, key) > 0:
                        raise ConfigError(f"[[gear]] '{g.name}': '{key}' must be > 0, got "
                                          f"{getattr(g.support, key)!r}")
                for key in ("cx", "cy"):
                    if not getattr(g.support, key) >= 0:
                        raise ConfigError(f"[[gear]] '{g.name}': '{key}' must be >= 0, got "
                                          f"{getattr(g.support, key)!r}")
        for r in self.rotors:
            if not r.inertia > 0:
                raise ConfigError(f"[[rotor]] '{r.name}': 'inertia' must be > 0, got "
                                  f"{r.inertia!r}")
        for s in self.shafts:
            for end in (s.upstream, s.downstream):
                if end not in bodies:
                    raise ConfigError(_unknown_body(f"[[shaft]] '{s.name}'", end, bodies))
            if s.upstream == s.downstream:
                raise ConfigError(f"[[shaft]] '{s.name}' joins '{s.upstream}' to itself")
            if not s.rigid:
                if not (s.k > 0 and math.isfinite(s.k)):
                    raise ConfigError(f"[[shaft]] '{s.name}': 'k' must be a finite number > 0 "
                                      f"(or rigid = true), got {s.k!r}")
                if not s.c >= 0:
                    raise ConfigError(f"[[shaft]] '{s.name}': 'c' must be >= 0, got {s.c!r}")
        gear_names = {g.name for g in self.gears}
        pairs = {}
        for m in self.meshes:
            for role, end in (("driving", m.driving), ("driven", m.driven)):
                if end not in bodies:
                    raise ConfigError(_unknown_body(f"[[mesh]] '{m.name}' ({role})", end, bodies))
                if end not in gear_names:
                    raise ConfigError(f"[[mesh]] '{m.name}': '{end}' is a rotor (no teeth); a "
                                      "mesh joins two [[gear]]s")
            if m.driving == m.driven:
                raise ConfigError(f"[[mesh]] '{m.name}' meshes '{m.driving}' with itself")
            key = frozenset((m.driving, m.driven))
            if key in pairs:
                raise ConfigError(f"[[mesh]] '{m.name}' and '{pairs[key]}' both join "
                                  f"'{m.driving}' and '{m.driven}' (two meshes between the same "
                                  "pair)")
            pairs[key] = m.name
            for key_, lo in (("km", 0), ("b", 0)):
                v = getattr(m, key_)
                if not (v > lo and math.isfinite(v)):
                    raise ConfigError(f"[[mesh]] '{m.name}': '{key_}' must be > 0, got {v!r}")
            for key_ in ("c", "mu", "ka"):
                v = getattr(m, key_)
                if not (v >= 0 and math.isfinite(v)):
                    raise ConfigError(f"[[mesh]] '{m.name}': '{key_}' must be >= 0, got {v!r}")
            total = m.ka + sum(abs(a) for _, a, _ in m.stiffness_harmonics)
            if total >= m.km:
                raise ConfigError(f"[[mesh]] '{m.name}': 'ka' (with stiffness_harmonics) = "
                                  f"{total:g} N/m must be < km = {m.km:g} N/m, or the mesh "
                                  "stiffness turns negative")
            if not 0 <= m.gap_stiffness_ratio < 1:
                raise ConfigError(f"[[mesh]] '{m.name}': 'gap_stiffness_ratio' must be in "
                                  f"[0, 1), got {m.gap_stiffness_ratio!r}")
            if m.friction not in ("constant", "reversing"):
                raise ConfigError(f"[[mesh]] '{m.name}': 'friction' must be 'constant' or "
                                  f"'reversing', got {m.friction!r}")
        meshed = {m.driving for m in self.meshes} | {m.driven for m in self.meshes}
        for g in self.gears:
            if g.name not in meshed:
                raise ConfigError(f"[[gear]] '{g.name}' is in no [[mesh]]")
        for role in ("input", "output"):
            v = getattr(self, role)
            if v is not None and v not in bodies:
                raise ConfigError(_unknown_body(f"[train] '{role}'", v, bodies))
        loads = self._given_loads()
        for name, v in loads.items():
            if not math.isfinite(v):
                raise ConfigError(f"{_table_of(self, name)} '{name}': 'load_torque' must be "
                                  f"finite, got {v!r}")
        if self.input_torque != 0 or self.torque_harmonics:
            if self.input is None or (self.output is None and not loads):
                raise ConfigError("[train]: 'input_torque' needs both 'input' and 'output' (the "
                                  "body it drives and the body whose load balances it), or "
                                  "'input' and a 'load_torque' on the bodies that take its power")
            if self.input == self.output:
                raise ConfigError("[train]: 'input' and 'output' must be different bodies")
        if self.output is not None and self.output in loads:
            raise ConfigError(f"{_table_of(self, self.output)} '{self.output}': 'load_torque' "
                              f"on the [train] output: the output's load is what balances the "
                              "input torque and the other loads; give the body a "
                              "'load_torque' and no [train] 'output', or drop its "
                              "'load_torque'")
        if self.input is not None and self.input in loads:
            raise ConfigError(f"{_table_of(self, self.input)} '{self.input}': 'load_torque' "
                              "on the [train] input: its torque is 'input_torque'")
        # the edges must form a tree over the rigid groups: connected, no loop
        group, ngroups = self._groups()
        parent = list(range(ngroups))

        def find(a):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        for kind, name, a, b in self._edges_raw():
            ga, gb = find(group[a]), find(group[b])
            if ga == gb:
                raise ConfigError(f"{kind} '{name}' closes a loop ('{a}' and '{b}' are already "
                                  "connected); closed loops (planetary sets, split paths) are "
                                  "not supported yet")
            parent[gb] = ga
        ref = self.input or self.meshes[0].driving
        root = find(group[ref])
        for n in bodies:
            if find(group[n]) != root:
                raise ConfigError(f"body '{n}' is not connected to '{ref}' (the "
                                  f"{'input' if self.input else 'reference mesh'}) by meshes and "
                                  "shafts")
        if loads and self.output is None:
            self._check_balance(loads)

    def _given_loads(self) -> dict[str, float]:
        """The bodies' ``load_torque`` [N m] where given (nonzero)."""
        return {b.name: float(b.load_torque) for b in tuple(self.gears) + tuple(self.rotors)
                if b.load_torque != 0}

    def _check_balance(self, loads: dict) -> None:
        """Refuse loads that do not balance the input torque through the speed ratios (no
        output takes the balance): the train would accelerate as a whole."""
        ratios = self.speed_ratios_unchecked()
        power_in = self.input_torque * float(ratios[self.input]) if self.input else 0.0
        taken = {n: L * float(ratios[n]) for n, L in loads.items()}
        residual = power_in - sum(taken.values())
        scale = abs(power_in) + sum(abs(v) for v in taken.values())
        if abs(residual) <= BALANCE_RTOL * scale:
            return
        terms = ", ".join(f"{_path_of(self, n)} = {L:g} N m x {_ratio_text(ratios[n])}"
                          for n, L in loads.items())
        inp = (f"train.input_torque = {self.input_torque:g} N m at '{self.input}'"
               if self.input else "no input torque")
        last = list(loads)[-1]
        need = (power_in - sum(v for n, v in taken.items() if n != last)) / float(ratios[last])
        raise ConfigError(
            f"[train]: the loads do not balance the input torque through the speed ratios: "
            f"{inp}; {terms} (load x speed over the input's) take "
            f"{sum(taken.values()):.10g} N m where the input gives {power_in:.10g} N m "
            f"(imbalance {residual:+.4g} N m at the input, the train would accelerate as a "
            f"whole); name a [train] 'output' to take the balance, or set "
            f"{_path_of(self, last)} = {need:.12g} N m")

    def load_torques(self) -> dict[str, float]:
        """The mean load torque [N m] on every loaded body (positive: resisting its rotation):
        the given ``load_torque`` values, and the output's, which balances the input torque and
        the other loads through the speed ratios."""
        out = self._given_loads()
        if self.output is not None:
            out[self.output] = self._output_load()
        return out

    def _output_load(self) -> float:
        ratios = self.speed_ratios_unchecked()
        load = 0.0
        if self.input is not None:
            load = self.input_torque * float(ratios[self.input] / ratios[self.output])
        for n, L in self._given_loads().items():
            load -= L * float(ratios[n] / ratios[self.output])
        return load

    def applied_torques(self) -> dict[str, float]:
        """The mean torque [N m] applied to each body in its direction of rotation: the input
        torque (positive) and the loads (negative); bodies without one are left out."""
        out = {n: -L for n, L in self.load_torques().items()}
        if self.input is not None and self.input_torque != 0:
            out[self.input] = self.input_torque
        return out

    def loaded_meshes(self) -> dict[str, bool]:
        """Whether each mesh carries a mean load: False where the bodies beyond it (on the side
        away from the input) carry no applied torque, or torques that balance among themselves
        through the speed ratios (an unloaded branch: its static force is zero but for
        round-off)."""
        self.check()
        group, ngroups = self._groups()
        applied = self.applied_torques()
        ratios = self.speed_ratios_unchecked()
        power = {n: T * float(ratios[n]) for n, T in applied.items()}
        total = sum(abs(v) for v in power.values())
        adj = {g: [] for g in range(ngroups)}
        for kind, name, a, b in self._edges_raw():
            adj[group[a]].append((name, group[b]))
            adj[group[b]].append((name, group[a]))
        ref = group[self.input or self.meshes[0].driving]
        out = {}
        for m in self.meshes:
            gb = group[m.driven]
            # the component of b without the mesh; the far side is the one without ref
            seen, todo = {gb}, [gb]
            while todo:
                g = todo.pop()
                for name, h in adj[g]:
                    if name != m.name and h not in seen:
                        seen.add(h)
                        todo.append(h)
            far = seen if ref not in seen else set(range(ngroups)) - seen
            far_power = [v for n, v in power.items() if group[n] in far]
            out[m.name] = bool(far_power) and not (
                abs(sum(far_power)) <= BALANCE_RTOL * total)
        return out

    def _edges_raw(self):
        out = []
        for m in self.meshes:
            out.append(("[[mesh]]", m.name, m.driving, m.driven))
        for s in self.shafts:
            if not s.rigid:
                out.append(("[[shaft]]", s.name, s.upstream, s.downstream))
        return out

    # ---- kinematics -------------------------------------------------------------------------
    def speed_ratios(self) -> dict[str, Fraction]:
        """Nominal speed of every body over the input body's (the reference mesh's driving
        gear when there is no input), as exact fractions of the tooth numbers."""
        self.check()
        return self.speed_ratios_unchecked()

    def speed_ratios_unchecked(self) -> dict[str, Fraction]:
        """:meth:`speed_ratios` of a train whose topology is already checked."""
        group, n = self._groups()
        teeth = {g.name: g.teeth for g in self.gears}
        ref = self.input or self.meshes[0].driving
        ratio_g = {group[ref]: Fraction(1)}
        changed = True
        while changed:
            changed = False
            for m in self.meshes:
                ga, gb = group[m.driving], group[m.driven]
                if ga in ratio_g and gb not in ratio_g:
                    ratio_g[gb] = ratio_g[ga] * teeth[m.driving] / teeth[m.driven]
                    changed = True
                elif gb in ratio_g and ga not in ratio_g:
                    ratio_g[ga] = ratio_g[gb] * teeth[m.driven] / teeth[m.driving]
                    changed = True
            for s in self.shafts:
                ga, gb = group[s.upstream], group[s.downstream]
                if ga in ratio_g and gb not in ratio_g:
                    ratio_g[gb] = ratio_g[ga]
                    changed = True
                elif gb in ratio_g and ga not in ratio_g:
                    ratio_g[ga] = ratio_g[gb]
                    changed = True
        return {name: ratio_g[group[name]] for name in self.bodies}

    def mesh_frequency_ratios(self) -> list[Fraction]:
        """Each mesh's tooth-passing frequency over the input's rotation frequency."""
        r = self.speed_ratios()
        teeth = {g.name: g.teeth for g in self.gears}
        return [r[m.driving] * teeth[m.driving] for m in self.meshes]

    def periods(self) -> dict:
        """Cycles per common period T of each mesh and torque order, and T in revolutions of
        the input (reference) body: {'mesh': [...], 'torque': [...], 'input_revolutions': x}
        (the torque orders as exact fractions: :func:`torque_order`)."""
        mesh_r = self.mesh_frequency_ratios()
        tq_r = [_fraction(h[0]) for h in self.torque_harmonics]
        g = _gcd_fractions(mesh_r + tq_r)
        return {"mesh": [int(r / g) for r in mesh_r], "torque": [int(r / g) for r in tq_r],
                "input_revolutions": Fraction(1) / g}

    # ---- assembly ---------------------------------------------------------------------------
    def system(self) -> GearSystem:
        """The assembled, nondimensional system (cached)."""
        got = self._cache.get("system")
        if got is None:
            got = self._assemble()
            self._cache["system"] = got
        return got

    def _assemble(self) -> GearSystem:
        self.check()
        group, ngroups = self._groups()
        bodies = self.bodies
        gears = {g.name: g for g in self.gears}
        # absolute coordinates: lateral (x, y) of supported gears, then the groups' rotations
        lat_names, lat_mass, lat_k, lat_c, lat_of = [], [], [], [], {}
        for g in self.gears:
            if g.support is not None:
                lat_of[g.name] = len(lat_names)
                s = g.support
                for axis, k, c in (("x", s.kx, s.cx), ("y", s.ky, s.cy)):
                    lat_names.append(f"u{axis}_{g.name}")
                    lat_mass.append(s.mass)
                    lat_k.append(k)
                    lat_c.append(c)
        nl = len(lat_names)
        inertia = np.zeros(ngroups)
        for name, b in bodies.items():
            inertia[group[name]] += b.inertia
        npos = nl + ngroups

        def theta(name):
            return nl + group[name]

        edges = []  # (kind, element)
        for m in self.meshes:
            edges.append(("mesh", m))
        for s in self.shafts:
            if not s.rigid:
                edges.append(("shaft", s))
        ne = len(edges)
        G = np.zeros((ne, npos))     # kinematics: delta_e = G_e . p
        Bn = np.zeros((ne, npos))    # force distribution of F_e (normal part)
        Bf = np.zeros((ne, npos))    # friction part (times s mu)
        for e, (kind, el) in enumerate(edges):
            if kind == "mesh":
                a, b = gears[el.driving], gears[el.driven]
                al = math.radians(el.line_of_action_deg)
                n = (_snap(math.cos(al)), _snap(math.sin(al)))
                t = (_snap(math.sin(al)), _snap(-math.cos(al)))
                Ra = el.mu * (a.base_radius * math.tan(el.beta) - el.H)
                Rb = el.mu * (b.base_radius * math.tan(el.beta) + el.H)
                G[e, theta(a.name)] += a.base_radius
                G[e, theta(b.name)] -= b.base_radius
                Bn[e, theta(a.name)] -= a.base_radius - Ra
                Bn[e, theta(b.name)] += b.base_radius - Rb
                for gear, sign in ((a, 1.0), (b, -1.0)):
                    if gear.name in lat_of:
                        i = lat_of[gear.name]
                        for k in range(2):
                            G[e, i + k] += sign * n[k]
                            Bn[e, i + k] -= sign * n[k]
                            Bf[e, i + k] += sign * t[k]
            else:
                G[e, theta(el.upstream)] += 1.0
                G[e, theta(el.downstream)] -= 1.0
                Bn[e, theta(el.upstream)] -= 1.0
                Bn[e, theta(el.downstream)] += 1.0
        # applied torques on the rotations
        Tvec = np.zeros(npos)
        if self.input is not None:
            Tvec[theta(self.input)] += self.input_torque
        for name, L in self.load_torques().items():
            Tvec[theta(name)] -= L
        th = slice(nl, npos)
        Iinv = 1.0 / inertia
        H = (G[:, th] * Iinv) @ Bn[:, th].T          # H[e, e'] = sum G_e I^-1 Bn_e'
        f0 = (G[:, th] * Iinv) @ Tvec[th]
        mass = np.array(lat_mass)
        Nl = (Bn[:, :nl] / mass) if nl else np.zeros((ne, 0))
        Fl = (Bf[:, :nl] / mass) if nl else np.zeros((ne, 0))
        Gl = G[:, :nl]
        # ---- nondimensional form: the reference (first) mesh's wn, b; each mesh its own b ----
        ref = self.meshes[0]
        m_eq = -1.0 / H[0, 0]
        if not (m_eq > 0 and math.isfinite(m_eq)):
            raise ConfigError(f"[[mesh]] '{ref.name}': its equivalent mass (Eq. 7) is "
                              f"{m_eq:g} kg; check 'mu', 'beta' and 'H' against the radii and "
                              "inertias")
        wn = math.sqrt(ref.km / m_eq)
        b_ref = ref.b
        r_ref = gears[ref.driving].base_radius
        scale = np.zeros(ne)
        unit = np.zeros(ne)
        for e, (kind, el) in enumerate(edges):
            if kind == "mesh":
                scale[e], unit[e] = el.b, el.km * el.b
            else:
                scale[e] = b_ref / r_ref
                unit[e] = el.k * scale[e]
        lat_scale = b_ref
        w2 = wn * wn
        Hn = H * unit[None, :] / (scale[:, None] * w2)
        Gn = Gl * lat_scale / scale[:, None] if nl else np.zeros((ne, 0))
        load = f0 / (scale * w2)
        mesh_idx = [e for e, (k, _) in enumerate(edges) if k == "mesh"]
        Nn = np.array([Nl[e] * unit[e] / (lat_scale * w2) for e in mesh_idx]) if nl else \
            np.zeros((len(mesh_idx), 0))
        Fn = np.array([Fl[e] * unit[e] / (lat_scale * w2) for e in mesh_idx]) if nl else \
            np.zeros((len(mesh_idx), 0))
        per = self.periods()
        ref_cycles = per["mesh"][0]
        loaded = self.loaded_meshes()
        # DOFs: lateral first, then the edges
        dof_names = list(lat_names)
        vel_names = [f"{n[:2]}_dot_{n[3:]}" for n in lat_names]
        kinds = ["lateral"] * nl
        labels = [f"{n[:2]} (centre of gear '{n[3:]}', global {n[1]})" for n in lat_names]
        scales = [lat_scale] * nl
        energy = [k * lat_scale ** 2 for k in lat_k]
        mesh_laws, shaft_laws = [], []
        for e, (kind, el) in enumerate(edges):
            dof = nl + e
            if kind == "mesh":
                dof_names.append(f"y_{el.name}")
                vel_names.append(f"y_dot_{el.name}")
                kinds.append("mesh")
                labels.append(f"y_{el.name} (deflection of mesh '{el.name}')")
                mi = len(mesh_laws)
                mesh_laws.append(MeshLaw(
                    name=el.name, dof=dof, xi=el.c * wn / (2.0 * el.km),
                    gap_ratio=el.gap_stiffness_ratio,
                    stiffness=tuple((n_, a / el.km, p) for n_, a, p in el.stiffness_series()),
                    error=tuple((n_, a / el.b, p) for n_, a, p in el.error_series()),
                    friction=el.friction, mu=el.mu, pitch_phase=el.pitch_phase,
                    cycles=per["mesh"][mi], psi=el.phase, b=el.b, km=el.km,
                    loaded=loaded[el.name]))
            else:
                dof_names.append(f"phi_{el.name}")
                vel_names.append(f"phi_dot_{el.name}")
                kinds.append("shaft")
                labels.append(f"phi_{el.name} (twist of shaft '{el.name}')")
                shaft_laws.append(ShaftLaw(name=el.name, dof=dof, xi=el.c * wn / (2.0 * el.k),
                                           scale=scale[e], torque_scale=unit[e]))
            scales.append(scale[e])
            energy.append((el.km if kind == "mesh" else el.k) * scale[e] ** 2)
        torques = []
        if self.input is not None:
            gin = np.zeros(npos)
            gin[theta(self.input)] = 1.0
            proj = (G[:, th] * Iinv) @ gin[th] / (scale * w2)
            for k, (order, amp, ph) in enumerate(self.torque_harmonics):
                torques.append(TorqueSource(cycles=per["torque"][k], phase=float(ph),
                                            amplitude=tuple(float(v) for v in amp * proj),
                                            label=f"order {order:g} of '{self.input}'"))
        # structural masks: what the topology couples, whatever the values
        H_mask = (G[:, th] != 0) @ (Bn[:, th] != 0).T
        N_mask = np.array([Bn[e, :nl] != 0 for e in mesh_idx]).reshape(len(mesh_idx), nl)
        FR_mask = np.array([Bf[e, :nl] != 0 for e in mesh_idx]).reshape(len(mesh_idx), nl)
        G_mask = (Gl != 0) if nl else np.zeros((ne, 0), bool)
        return GearSystem(
            dof_names=tuple(dof_names), dof_kinds=tuple(kinds), lateral=tuple(range(nl)),
            k_lat=tuple(float(k / (m * w2)) for k, m in zip(lat_k, lat_mass)),
            xi_lat=tuple(float(c / (2.0 * m * wn)) for c, m in zip(lat_c, lat_mass)),
            edges=tuple(range(nl, nl + ne)), meshes=tuple(mesh_laws), shafts=tuple(shaft_laws),
            N=Nn, FR=Fn, H=Hn, G=Gn, load=tuple(float(v) for v in load),
            torques=tuple(torques), ref_cycles=ref_cycles,
            N_mask=N_mask, FR_mask=FR_mask, H_mask=H_mask, G_mask=G_mask,
            dof_scale=tuple(float(s) for s in scales), dof_labels=tuple(labels),
            velocity_names=tuple(vel_names),
            dof_energy=tuple(float(v) for v in energy),
            omega_n=wn, label=self.name)

    # ---- operating point ------------------------------------------------------------------
    def omega_n(self) -> float:
        return self.system().omega_n

    def reference_mesh_frequency(self, speed_rpm: float) -> float:
        """The reference mesh's frequency [rad/s] at input speed ``speed_rpm`` [rpm]."""
        r = self.mesh_frequency_ratios()[0]
        return float(r) * 2.0 * math.pi * speed_rpm / 60.0

    def omega_bar(self, speed_rpm: float) -> float:
        """w_bar of the reference mesh at input speed ``speed_rpm`` [rpm]."""
        return self.reference_mesh_frequency(speed_rpm) / self.omega_n()

    def speed_rpm(self, omega_bar: float) -> float:
        r = float(self.mesh_frequency_ratios()[0])
        return omega_bar * self.omega_n() * 60.0 / (2.0 * math.pi * r)

    def static_torques(self) -> dict:
        """Torque [N m] in every shaft and the force [N] in every mesh at rest under the load."""
        s = self.system()
        F = s.static_forces()
        out = {}
        for mi, m in enumerate(s.meshes):
            out[m.name] = float(F[s.edge_position(m.dof)]) * m.force_scale
        for sh in s.shafts:
            out[sh.name] = float(F[s.edge_position(sh.dof)]) * sh.torque_scale
        return out


#: loads that balance the input torque through the speed ratios to this fraction of the
#: torques' sum (each times its body's speed over the input's) count as balanced
BALANCE_RTOL = 1e-9


def _table_of(train, name) -> str:
    return "[[gear]]" if name in {g.name for g in train.gears} else "[[rotor]]"


def _path_of(train, name) -> str:
    return f"{'gear' if name in {g.name for g in train.gears} else 'rotor'}.{name}.load_torque"


def _ratio_text(r: Fraction) -> str:
    return f"{r.numerator}/{r.denominator}" if r.denominator != 1 else f"{r.numerator}"


def _unknown_body(where, name, bodies) -> str:
    import difflib
    close = difflib.get_close_matches(str(name), list(bodies), n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return (f"{where}: unknown body '{name}'{hint} (bodies: {', '.join(sorted(bodies))})")
