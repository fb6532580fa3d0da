"""The assembled model: what every integrator, the linear analysis, shooting and harmonic balance
take (model layer). One description of the physics; the kernels are generated from it.

A :class:`GearSystem` is a second-order system in nondimensional coordinates (time
``t_bar = wn t`` of the reference mesh, see docs/model.md). Its degrees of freedom are of three
kinds:

* ``lateral``: a gear centre's displacement along one axis of the global frame (units of the
  reference half backlash b);
* ``mesh``: the deflection of one mesh minus its static transmission error,
  ``y_m = delta_m / b_m`` (units of that mesh's own b, so every dead zone is at |y| = 1);
* ``shaft``: the twist of a flexible shaft (in its own scale ``b_ref / r_ref``).

Meshes and shafts are the *edges* of the train (its couplings). The rigid-body rotation of the
train carries no force and is not a coordinate (relative coordinates). With ``F`` the vector of
the edges' nondimensional forces::

    mesh m:   F_m = k_m(t) f(y_m) + 2 xi_m y_m'        (k_m(t) = 1 + sum of harmonics)
    shaft s:  F_s = z_s + 2 xi_s z_s'

the accelerations are (the seed paper's Eq. (6), generalised; docs/model.md)::

    lateral i:  z_i'' = -k_i z_i - 2 xi_i z_i' + sum_m (N[m, i] + s_m(t) mu_m FR[m, i]) F_m
    edge e:     z_e'' = f_e(t) + sum_e' H[e, e'] F_e' + sum_i G[e, i] z_i''

``f_e(t)`` holds the mean load, the error forcing -e_e''/b_e of a mesh edge and the torque
harmonics. Each coefficient array has a *mask* of its structural non-zeros (what the topology
couples, whatever the values): the generated kernels carry a term for each masked entry, so a
value that passes through zero in a sweep does not change the kernel.

Every harmonic of mesh m has the argument ``h (w_m t + psi_m) + phase_h`` with
``w_m = w_bar cycles_m / ref_cycles``; the excitations repeat with the common period
``T = 2 pi ref_cycles / w_bar`` (``ref_cycles``: cycles of the reference mesh per T).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError

Harmonic = tuple[int, float, float]


@dataclass(frozen=True)
class MeshLaw:
    """Nonlinear law of one mesh (nondimensional).

    Attributes
    ----------
    name : str
    dof : int
        Index of its deflection coordinate y_m = delta_m / b_m.
    xi : float
        Damping ratio: the force has the term 2 xi y' [-].
    gap_ratio : float
        Stiffness inside the gap over outside, g in [0, 1) [-].
    stiffness : tuple of (order, amplitude, phase)
        Harmonics of k(t)/k_m - 1 [-, rad].
    error : tuple of (order, amplitude, phase)
        Harmonics of e(t)/b_m [-, rad].
    friction : {"constant", "reversing"}
    mu : float
        Friction coefficient [-].
    pitch_phase : float
        Mesh phase [rad] at which a reversing friction force changes sign.
    cycles : int
        Mesh cycles per common period T.
    psi : float
        Offset of the mesh in its own cycle [rad].
    b : float or None
        Half backlash [m] (physical cases), the unit of y_m.
    km : float or None
        Mean mesh stiffness [N/m] (physical cases): km b is the unit of F_m.
    loaded : bool
        Whether the mesh carries a mean load (False: a branch of a train beyond which no body
        carries a torque; its static force is zero but for round-off, and its dynamic factor is
        undefined).
    """

    name: str
    dof: int
    xi: float
    gap_ratio: float = 0.0
    stiffness: tuple[Harmonic, ...] = ()
    error: tuple[Harmonic, ...] = ()
    friction: str = "constant"
    mu: float = 0.0
    pitch_phase: float = math.pi
    cycles: int = 1
    psi: float = 0.0
    b: float | None = None
    km: float | None = None
    loaded: bool = True

    @property
    def force_scale(self) -> float | None:
        """k_m b_m [N]: the mesh force of one unit of F_m (physical cases)."""
        return None if self.b is None or self.km is None else self.km * self.b

    # ---- the law on arrays (numpy), for the analyses that work in the time or frequency
    # domain outside the compiled kernels; the kernels are generated from the same fields ----
    def stiffness_ratio(self, t, omega_m: float):
        """k(t)/k_m at nondimensional times ``t`` for the mesh frequency ``omega_m``."""
        t = np.asarray(t, dtype=float)
        k = np.ones_like(t)
        for n, a, ph in self.stiffness:
            k = k + a * np.cos(n * omega_m * t + (n * self.psi + ph))
        return k

    def error_value(self, t, omega_m: float):
        """e(t)/b_m."""
        t = np.asarray(t, dtype=float)
        e = np.zeros_like(t)
        for n, a, ph in self.error:
            e = e + a * np.cos(n * omega_m * t + (n * self.psi + ph))
        return e

    def error_forcing(self, t, omega_m: float):
        """-e''(t)/b_m (nondimensional time): the forcing of the mesh's own coordinate."""
        t = np.asarray(t, dtype=float)
        F = np.zeros_like(t)
        for n, a, ph in self.error:
            nw = n * omega_m
            F = F + nw * nw * a * np.cos(nw * t + (n * self.psi + ph))
        return F

    def dead_zone(self, y):
        """f(y) [units of b]: g y inside |y| <= 1, y -/+ (1 - g) outside (Eq. 4, ratio g)."""
        y = np.asarray(y, dtype=float)
        return y - (1.0 - self.gap_ratio) * np.clip(y, -1.0, 1.0)

    def dead_zone_slope(self, y):
        """f'(y): 1 in contact, g in the gap."""
        return np.where(np.abs(np.asarray(y, dtype=float)) > 1.0, 1.0, self.gap_ratio)

    def force(self, t, y, y_dot, omega_m: float):
        """The nondimensional mesh force k(t) f(y) + 2 xi y' (Eq. 3 over k_m b)."""
        return self.stiffness_ratio(t, omega_m) * self.dead_zone(y) + 2.0 * self.xi * \
            np.asarray(y_dot, dtype=float)

    @staticmethod
    def contact_force(y, force):
        """The tooth contact force from the mesh force ``force`` at deflections ``y``: the
        mesh force where a flank touches and pushes (``max(F, 0)`` on the drive flank y > 1,
        ``min(F, 0)`` on the back flank y < -1), zero in the gap and where the damping term
        would pull the touching flanks together (units of ``force``)."""
        y = np.asarray(y, dtype=float)
        F = np.asarray(force, dtype=float)
        return np.where(y > 1.0, np.maximum(F, 0.0), 0.0) + \
            np.where(y < -1.0, np.minimum(F, 0.0), 0.0)

    @staticmethod
    def compression(y):
        """The tooth compression y - clip(y, -1, 1) [units of b]: the deflection beyond the
        first touch of a flank (y - 1 on the drive flank, y + 1 on the back flank, zero in the
        gap)."""
        y = np.asarray(y, dtype=float)
        return y - np.clip(y, -1.0, 1.0)

    def friction_sign(self, t, omega_m: float):
        """+1, or with reversing friction -1 from the pitch phase to the end of each cycle."""
        t = np.asarray(t, dtype=float)
        if self.friction != "reversing":
            return np.ones_like(t)
        theta = np.mod(omega_m * t + self.psi, 2.0 * math.pi)
        return np.where(theta < self.pitch_phase % (2.0 * math.pi), 1.0, -1.0)


@dataclass(frozen=True)
class ShaftLaw:
    """A flexible shaft (linear): F_s = z_s + 2 xi z_s'.

    ``scale``: the twist [rad] of one unit of z_s; ``torque_scale``: the torque [N m] of one
    unit of F_s (physical cases)."""

    name: str
    dof: int
    xi: float
    scale: float | None = None
    torque_scale: float | None = None


@dataclass(frozen=True)
class TorqueSource:
    """A harmonic of the applied torque, seen by the edges: f_e += amplitude[e] cos(w t + phase)
    with w = w_bar cycles / ref_cycles."""

    cycles: int
    phase: float
    amplitude: tuple[float, ...]
    label: str = ""


def _tup2(a, shape) -> tuple[tuple[float, ...], ...]:
    a = np.asarray(a, float).reshape(shape)
    return tuple(tuple(float(v) for v in a[i]) for i in range(shape[0]))


def _mask(a, shape) -> tuple[tuple[bool, ...], ...]:
    a = np.asarray(a, bool).reshape(shape)
    return tuple(tuple(bool(v) for v in a[i]) for i in range(shape[0]))


@dataclass(frozen=True)
class GearSystem:
    """An assembled gear system in nondimensional form (module docstring).

    Build one with :func:`geardyn.model.pair_system` (the seed's pair) or
    :meth:`geardyn.model.Train.system` (any train); the fields are plain numbers so the object
    pickles (sweeps ship it to workers) and hashes its structure for the kernel cache.
    """

    dof_names: tuple[str, ...]
    dof_kinds: tuple[str, ...]
    lateral: tuple[int, ...]
    k_lat: tuple[float, ...]
    xi_lat: tuple[float, ...]
    edges: tuple[int, ...]
    meshes: tuple[MeshLaw, ...]
    shafts: tuple[ShaftLaw, ...] = ()
    N: tuple = ()
    FR: tuple = ()
    H: tuple = ()
    G: tuple = ()
    load: tuple[float, ...] = ()
    torques: tuple[TorqueSource, ...] = ()
    ref_cycles: int = 1
    N_mask: tuple = ()
    FR_mask: tuple = ()
    H_mask: tuple = ()
    G_mask: tuple = ()
    #: coefficient arrays ("N", "FR", "H", "G") whose values are part of the structure (written
    #: into the generated code as numbers, e.g. the pair's H = [[-1]] and G = [[0, 1, 0, -1]])
    fixed: tuple[str, ...] = ()
    #: meters (or rad) per unit of each coordinate, None for nondimensional cases
    dof_scale: tuple | None = None
    dof_units: tuple[str, ...] = ()
    #: a longer label of each DOF for reports (default: its name)
    dof_labels: tuple[str, ...] = ()
    #: the name of each DOF's velocity (default: its name + "_dot")
    velocity_names: tuple[str, ...] = ()
    #: the strain energy of each DOF's own spring is 1/2 dof_energy[i] z_i^2 (the mesh in
    #: contact, the shaft, the support): [J] for physical cases, units of k_m b^2 of the
    #: reference mesh otherwise (the modes' energy shares)
    dof_energy: tuple | None = None
    #: wn [rad/s] of the reference mesh (physical cases)
    omega_n: float | None = None
    label: str = "system"
    notes: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        n = len(self.dof_names)
        nl, ne, nm = len(self.lateral), len(self.edges), len(self.meshes)
        shapes = {"N": (nm, nl), "FR": (nm, nl), "H": (ne, ne), "G": (ne, nl)}
        for name, shape in shapes.items():
            given = getattr(self, name)
            a = np.zeros(shape) if len(given) == 0 else np.asarray(given, float).reshape(shape)
            object.__setattr__(self, name, _tup2(a, shape))
            m = getattr(self, name + "_mask")
            mm = (a != 0) if len(m) == 0 else np.asarray(m, bool).reshape(shape)
            object.__setattr__(self, name + "_mask", _mask(mm, shape))
        if len(self.dof_kinds) != n:
            raise ValueError("dof_kinds must match dof_names")
        if sorted(self.lateral + self.edges) != list(range(n)):
            raise ValueError("every DOF is either lateral or an edge")
        mesh_dofs = [m.dof for m in self.meshes]
        shaft_dofs = [s.dof for s in self.shafts]
        if sorted(mesh_dofs + shaft_dofs) != sorted(self.edges):
            raise ValueError("every edge is a mesh or a shaft")
        if len(self.load) != ne:
            raise ValueError("load needs one value per edge")
        for t in self.torques:
            if len(t.amplitude) != ne:
                raise ValueError("a torque source needs one amplitude per edge")
        if not self.dof_units:
            object.__setattr__(self, "dof_units", tuple("b" for _ in range(n)))
        if not self.dof_labels:
            object.__setattr__(self, "dof_labels", tuple(self.dof_names))

    # ---- sizes and names --------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return len(self.dof_names)

    @property
    def n_state(self) -> int:
        return 2 * len(self.dof_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Positions and velocities interleaved: ``(q0, q0_dot, q1, q1_dot, ...)``."""
        vel = self.velocity_names or tuple(f"{n}_dot" for n in self.dof_names)
        out = []
        for name, v in zip(self.dof_names, vel):
            out += [name, v]
        return tuple(out)

    @property
    def mesh_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.meshes)

    def mesh_state_index(self, m: int) -> int:
        """Index of mesh m's deflection y_m in the state vector (its velocity is the next)."""
        return 2 * self.meshes[m].dof

    def edge_position(self, dof: int) -> int:
        """Position of an edge DOF in the edge ordering (rows of H, G, load)."""
        return self.edges.index(dof)

    def mesh_frequency_ratio(self, m: int) -> float:
        """w_m / w_bar: mesh m's frequency over the reference mesh's."""
        return self.meshes[m].cycles / self.ref_cycles

    def mesh_omega(self, m: int, omega: float) -> float:
        """Mesh m's nondimensional frequency at reference w_bar ``omega``."""
        return omega * (self.meshes[m].cycles / self.ref_cycles)

    def period(self, omega: float) -> float:
        """The common period T = 2 pi ref_cycles / w_bar of all excitations [t_bar]."""
        return 2.0 * math.pi * self.ref_cycles / omega

    @property
    def max_cycles(self) -> int:
        """Cycles per T of the fastest excitation (mesh or torque order)."""
        return max([m.cycles for m in self.meshes] + [t.cycles for t in self.torques] + [1])

    @property
    def lcm_cycles(self) -> int:
        """Least common multiple of the cycles per T of all excitations: RK4 takes a multiple of
        it as its steps per T, so every excitation's table repeats on whole steps."""
        out = 1
        for c in [m.cycles for m in self.meshes] + [t.cycles for t in self.torques]:
            out = out * c // math.gcd(out, c)
        return out

    # ---- structure (what the generated kernels depend on) ---------------------------------
    def structure(self) -> dict:
        """The part of the system that fixes the generated code (not the values)."""
        return {"n": self.n_dof, "kinds": list(self.dof_kinds), "lateral": list(self.lateral),
                "edges": list(self.edges), "meshes": [m.dof for m in self.meshes],
                "shafts": [s.dof for s in self.shafts], "torques": len(self.torques),
                "N": [list(r) for r in self.N_mask], "FR": [list(r) for r in self.FR_mask],
                "H": [list(r) for r in self.H_mask], "G": [list(r) for r in self.G_mask],
                "fixed": {name: [list(r) for r in getattr(self, name)] for name in self.fixed}}

    def structure_key(self) -> str:
        s = json.dumps(self.structure(), sort_keys=True)
        return hashlib.sha256(s.encode()).hexdigest()[:16]

    # ---- static equilibrium -------------------------------------------------------------
    def static_forces(self) -> np.ndarray:
        """Edge forces F (one per edge) at rest under the mean load: H F = -load."""
        H = np.asarray(self.H, float).reshape(len(self.edges), len(self.edges))
        rhs = -np.asarray(self.load, float)
        try:
            return np.linalg.solve(H, rhs)
        except np.linalg.LinAlgError:
            raise ConfigError("the train has no static equilibrium (its torsional coupling "
                              "matrix is singular)") from None

    def static_equilibrium(self) -> np.ndarray:
        """State at rest under the mean load: mean stiffness, no error, friction sign +1.

        The edge forces balance the load (torsional part); each lateral coordinate carries the
        forces of its meshes on its support; each mesh deflection is where its dead zone gives
        the mesh force; each shaft twist its force."""
        F = self.static_forces()
        q = np.zeros(self.n_state)
        for li, dof in enumerate(self.lateral):
            acc = None
            for mi, mesh in enumerate(self.meshes):
                e = self.edge_position(mesh.dof)
                terms = []
                if self.N_mask[mi][li]:
                    terms.append(self.N[mi][li] * F[e])
                if self.FR_mask[mi][li]:
                    terms.append(mesh.mu * self.FR[mi][li] * F[e])
                for term in terms:
                    acc = term if acc is None else acc + term
            q[2 * dof] = 0.0 if acc is None else acc / self.k_lat[li]
        for mesh in self.meshes:
            fm = float(F[self.edge_position(mesh.dof)])
            q[2 * mesh.dof] = inverse_dead_zone(fm, mesh.gap_ratio)
        for shaft in self.shafts:
            q[2 * shaft.dof] = float(F[self.edge_position(shaft.dof)])
        return q

    # ---- convenience ----------------------------------------------------------------------
    def replace(self, **changes) -> GearSystem:
        from dataclasses import replace
        return replace(self, **changes)


def inverse_dead_zone(fm: float, g: float) -> float:
    """The deflection y [units of b] at which the dead zone f(y) gives ``fm``: inside the gap
    (|fm| <= g, g > 0) y = fm / g, otherwise on the drive or back flank."""
    if g > 0 and abs(fm) <= g:
        y = fm / g
    elif fm >= 0:
        y = fm + (1 - g)
    else:
        y = fm - (1 - g)
    if fm == 0 and g == 0:
        y = 0.0
    return y


def as_system(obj) -> GearSystem:
    """The :class:`GearSystem` of a system, or of anything with one as its ``system``: a case
    (:class:`~geardyn.model.params.Model`) or the pair's
    :class:`~geardyn.model.params.NondimensionalParams`."""
    if isinstance(obj, GearSystem):
        return obj
    sysm = getattr(obj, "system", None)
    if isinstance(sysm, GearSystem):
        return sysm
    raise TypeError(f"not a gear system, case or parameter set: {type(obj).__name__}")
