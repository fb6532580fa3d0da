"""Parameter objects of the gear-pair model (physics layer).

Two parameterisations of the same model (seed paper, Eq. 6-10):

* :class:`NondimensionalParams` -- the paper's dimensionless groups of Eq. (9), keyed by the
  paper's symbols (``k11 ... xi55 k25 k45 mu ka phi Fm ea eb phia phib``).
* :class:`PhysicalParams` -- masses, inertias, radii, stiffnesses, damping, torques and errors in
  SI units (Eq. 6-7). ``to_nondimensional()`` gives the groups.

Both are frozen dataclasses; everything that can be derived (``k15``, ``xi25``, ``omega_n``,
the equivalent mass ``m`` ...) is a property, never stored. Nomenclature (symbol, meaning, unit)
is in :data:`NOMENCLATURE`.

Beyond the paper (all optional, defaults reproduce the paper's model):

* ``stiffness_harmonics`` / ``error_harmonics``: extra Fourier terms of k(t) and e(t) as
  ``(order, amplitude, phase)`` triples; order n multiplies the mesh frequency.
* ``gap_stiffness_ratio`` g in [0, 1): stiffness inside the gap over the stiffness outside.
* ``friction = "reversing"``: the friction sign flips at the pitch point, once per mesh cycle, at
  the mesh phase ``pitch_phase`` [rad]; +1 before it (approach), -1 after (recess).
"""

from __future__ import annotations

import functools
import math
import numbers
import sys
from dataclasses import dataclass, field, fields, replace
from typing import Any

from ..errors import ConfigError
from .pair import pair_system

Harmonic = tuple[int, float, float]

FRICTION_MODES = ("constant", "reversing")

#: largest magnitude of a nondimensional group: the equations of motion and the integrators
#: form products and squares of the groups (k11 x1, (n w)^2 e_n, the rates sqrt(k), y^2 for the
#: rms), and the square of a number beyond ~1.3e154 overflows double precision
GROUP_MAX = 1e150
#: phases [rad] are only used through cos/sin: no range limit
PHASE_KEYS = ("phi", "phia", "phib", "pitch_phase")


class DerivedRangeError(ConfigError):
    """A value that makes a derived scale or group overflow, underflow or leave
    ``[-GROUP_MAX, GROUP_MAX]``. ``key``, ``value``, ``unit``: the input held responsible (the
    most extreme of those the quantity is made of); ``consequence``: what happens to which
    quantity, for messages that name the input otherwise (e.g. a ``[geometry]`` key)."""

    def __init__(self, where: str, key: str, value: float, unit: str, consequence: str):
        self.where, self.key, self.value, self.unit = where, key, value, unit
        self.consequence = consequence
        u = f" {unit}" if unit and unit != "-" else ""
        super().__init__(f"{where}: '{key}' = {value:g}{u} makes {consequence}")

#: symbol -> (meaning, unit). Nondimensional quantities have unit "-".
NOMENCLATURE: dict[str, tuple[str, str]] = {
    # nondimensional groups, Eq. (9)
    "k11": ("(w1x/wn)^2, driving gear x-support stiffness ratio", "-"),
    "k22": ("(w1y/wn)^2, driving gear y-support stiffness ratio", "-"),
    "k33": ("(w2x/wn)^2, driven gear x-support stiffness ratio", "-"),
    "k44": ("(w2y/wn)^2, driven gear y-support stiffness ratio", "-"),
    "xi11": ("c1x/(2 m1 wn), damping ratio", "-"),
    "xi22": ("c1y/(2 m1 wn), damping ratio", "-"),
    "xi33": ("c2x/(2 m2 wn), damping ratio", "-"),
    "xi44": ("c2y/(2 m2 wn), damping ratio", "-"),
    "xi55": ("c/(2 m wn), mesh damping ratio", "-"),
    "k25": ("m/m1, equivalent mass over driving gear mass", "-"),
    "k45": ("m/m2, equivalent mass over driven gear mass", "-"),
    "k15": ("mu k25 (derived)", "-"),
    "k35": ("mu k45 (derived)", "-"),
    "xi25": ("xi55 k25 (derived)", "-"),
    "xi45": ("xi55 k45 (derived)", "-"),
    "xi15": ("mu xi25 (derived)", "-"),
    "xi35": ("mu xi45 (derived)", "-"),
    "mu": ("equivalent tooth friction coefficient", "-"),
    "ka": ("k_a/k_m, stiffness fluctuation factor c_eps", "-"),
    "phi": ("phase of the stiffness fluctuation", "rad"),
    "Fm": ("F_m/(m b wn^2) = F_m/(k_m b), mean load", "-"),
    "ea": ("e_a/b, first error amplitude (the paper's e_bar)", "-"),
    "eb": ("e_b/b, second error amplitude", "-"),
    "phia": ("phase of the first error term", "rad"),
    "phib": ("phase of the second error term", "rad"),
    "gap_stiffness_ratio": ("stiffness inside the gap / outside (0 in the paper)", "-"),
    "pitch_phase": ("mesh phase at which the friction reverses", "rad"),
    "omega": ("w_bar = w/wn, nondimensional mesh frequency", "-"),
    # physical quantities, Eq. (6-7)
    "m1": ("equivalent mass of the driving gear", "kg"),
    "m2": ("equivalent mass of the driven gear", "kg"),
    "I1": ("polar moment of inertia of the driving gear", "kg m^2"),
    "I2": ("polar moment of inertia of the driven gear", "kg m^2"),
    "r1": ("base radius of the driving gear", "m"),
    "r2": ("base radius of the driven gear", "m"),
    "k1x": ("support stiffness, driving gear, x", "N/m"),
    "k1y": ("support stiffness, driving gear, y (line of action)", "N/m"),
    "k2x": ("support stiffness, driven gear, x", "N/m"),
    "k2y": ("support stiffness, driven gear, y (line of action)", "N/m"),
    "c1x": ("support damping, driving gear, x", "N s/m"),
    "c1y": ("support damping, driving gear, y", "N s/m"),
    "c2x": ("support damping, driven gear, x", "N s/m"),
    "c2y": ("support damping, driven gear, y", "N s/m"),
    "km": ("mean mesh stiffness", "N/m"),
    "ka_phys": ("amplitude of the mesh stiffness fluctuation (key 'ka' in [physical])", "N/m"),
    "c": ("mesh damping", "N s/m"),
    "b": ("half backlash (the gap is 2b)", "m"),
    "T1": ("torque on the driving gear", "N m"),
    "T2": ("torque on the driven gear", "N m"),
    "ea_phys": ("first static transmission error amplitude (key 'ea' in [physical])", "m"),
    "eb_phys": ("second static transmission error amplitude (key 'eb' in [physical])", "m"),
    "beta": ("meshing angle of Eq. (7)", "rad"),
    "H": ("distance from the meshing point to the pitch point", "m"),
    "z1": ("number of teeth, driving gear", "-"),
    "z2": ("number of teeth, driven gear", "-"),
    "m": ("equivalent mass of the mesh, Eq. (7)", "kg"),
    "omega_n": ("wn = sqrt(km/m), mesh natural frequency", "rad/s"),
    "speed_rpm": ("driving gear (pinion) speed n1", "rpm"),
}


def _check_finite(name: str, value: float, where: str) -> float:
    # strict: a number, not a string that looks like one, and not a bool
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{where}: '{name}' must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"{where}: '{name}' must be finite, got {value!r}")
    return v


def _check_positive(name: str, value: float, where: str) -> None:
    if not value > 0:
        raise ConfigError(f"{where}: '{name}' must be > 0, got {value!r}")


def _check_nonnegative(name: str, value: float, where: str) -> None:
    if not value >= 0:
        raise ConfigError(f"{where}: '{name}' must be >= 0, got {value!r}")


def _normalise_harmonics(name: str, value: Any, where: str) -> tuple[Harmonic, ...]:
    out = []
    try:
        items = list(value)
    except TypeError:
        raise ConfigError(f"{where}: '{name}' must be a list of [order, amplitude, phase]") from None
    for i, h in enumerate(items):
        if isinstance(h, dict):
            unknown = set(h) - {"order", "amplitude", "phase"}
            if unknown:
                raise ConfigError(f"{where}: '{name}[{i}]' has unknown key '{sorted(unknown)[0]}'"
                                  " (valid keys: order, amplitude, phase)")
            h = (h.get("order"), h.get("amplitude"), h.get("phase", 0.0))
        if isinstance(h, (str, bytes)) or not hasattr(h, "__len__") or len(h) != 3:
            raise ConfigError(f"{where}: '{name}[{i}]' must be [order, amplitude, phase], got {h!r}")
        order = h[0]
        if not (isinstance(order, int) or (isinstance(order, float) and order.is_integer())) \
                or int(order) < 1:
            raise ConfigError(f"{where}: '{name}[{i}]' order must be an integer >= 1, got {order!r}")
        amp = _check_finite(f"{name}[{i}] amplitude", h[1], where)
        ph = _check_finite(f"{name}[{i}] phase", h[2], where)
        out.append((int(order), amp, ph))
    return tuple(out)


def _validate_common(obj, where: str, harmonic_names=("stiffness_harmonics", "error_harmonics")):
    if obj.friction not in FRICTION_MODES:
        raise ConfigError(f"{where}: 'friction' must be one of {FRICTION_MODES}, got {obj.friction!r}")
    g = obj.gap_stiffness_ratio
    if not 0 <= g < 1:
        raise ConfigError(f"{where}: 'gap_stiffness_ratio' must be in [0, 1), got {g!r}")
    for name in harmonic_names:
        object.__setattr__(obj, name, _normalise_harmonics(name, getattr(obj, name), where))


@dataclass(frozen=True)
class NondimensionalParams:
    """Dimensionless groups of the seed paper's Eq. (9).

    Displacements are in units of the half backlash b, time is t_bar = wn t.

    Parameters
    ----------
    k11, k22, k33, k44 : float
        Support stiffness ratios (w1x/wn)^2, (w1y/wn)^2, (w2x/wn)^2, (w2y/wn)^2 [-], > 0.
    xi11, xi22, xi33, xi44 : float
        Support damping ratios c/(2 m_i wn) [-], >= 0.
    xi55 : float
        Mesh damping ratio c/(2 m wn) [-], >= 0.
    k25, k45 : float
        m/m1 and m/m2 [-], >= 0 (0 decouples the lateral motion: rigid supports).
    mu : float
        Equivalent friction coefficient [-], >= 0.
    ka : float
        Stiffness fluctuation k_a/k_m [-], first mesh harmonic, 0 <= ka < 1.
    phi : float
        Phase of the stiffness fluctuation [rad].
    Fm : float
        Mean load F_m/(k_m b) [-].
    ea, eb : float
        Error amplitudes e_a/b, e_b/b [-], both at the mesh frequency.
    phia, phib : float
        Phases of the error terms [rad].
    gap_stiffness_ratio : float
        Stiffness inside the gap over outside, in [0, 1) [-].
    stiffness_harmonics : tuple of (order, amplitude, phase)
        Extra terms of k(t)/k_m: amplitude k_n/k_m [-], phase [rad].
    error_harmonics : tuple of (order, amplitude, phase)
        Extra terms of e(t)/b: amplitude e_n/b [-], phase [rad].
    friction : {"constant", "reversing"}
        Constant friction sign (the paper) or reversal at the pitch point.
    pitch_phase : float
        Mesh phase of the pitch point [rad], in [0, 2 pi), used with ``friction="reversing"``.
    """

    k11: float
    k22: float
    k33: float
    k44: float
    xi11: float
    xi22: float
    xi33: float
    xi44: float
    xi55: float
    k25: float
    k45: float
    mu: float
    ka: float
    phi: float
    Fm: float
    ea: float
    eb: float
    phia: float
    phib: float
    gap_stiffness_ratio: float = 0.0
    stiffness_harmonics: tuple[Harmonic, ...] = ()
    error_harmonics: tuple[Harmonic, ...] = ()
    friction: str = "constant"
    pitch_phase: float = math.pi

    REQUIRED = ("k11", "k22", "k33", "k44", "xi11", "xi22", "xi33", "xi44", "xi55", "k25", "k45",
                "mu", "ka", "phi", "Fm", "ea", "eb", "phia", "phib")
    OPTIONAL = ("gap_stiffness_ratio", "stiffness_harmonics", "error_harmonics", "friction",
                "pitch_phase")
    DERIVED = ("k15", "k35", "xi15", "xi25", "xi35", "xi45")

    def __post_init__(self):
        where = "[nondimensional]"
        for name in self.REQUIRED + ("gap_stiffness_ratio", "pitch_phase"):
            object.__setattr__(self, name, _check_finite(name, getattr(self, name), where))
        for name in ("k11", "k22", "k33", "k44"):
            _check_positive(name, getattr(self, name), where)
        for name in ("xi11", "xi22", "xi33", "xi44", "xi55", "k25", "k45", "mu", "ka"):
            _check_nonnegative(name, getattr(self, name), where)
        for name in self.REQUIRED:
            v = getattr(self, name)
            if name not in PHASE_KEYS and abs(v) > GROUP_MAX:
                raise ConfigError(f"{where}: '{name}' = {v:g} is beyond {GROUP_MAX:g} in "
                                  "magnitude: its square overflows double precision")
        _validate_common(self, where)
        total = abs(self.ka) + sum(abs(a) for _, a, _ in self.stiffness_harmonics)
        if total >= 1:
            key = "ka" if not self.stiffness_harmonics else "ka + stiffness_harmonics"
            raise ConfigError(f"{where}: '{key}' sum of |k_n/k_m| = {total:g} must be < 1, "
                              "or the mesh stiffness k(t) turns negative")

    # ---- derived groups (docs/model.md): never stored --------------------------------
    @property
    def k15(self) -> float:
        """mu k25 [-]."""
        return self.mu * self.k25

    @property
    def k35(self) -> float:
        """mu k45 [-]."""
        return self.mu * self.k45

    @property
    def xi25(self) -> float:
        """xi55 k25 = c/(2 m1 wn) [-]."""
        return self.xi55 * self.k25

    @property
    def xi45(self) -> float:
        """xi55 k45 = c/(2 m2 wn) [-]."""
        return self.xi55 * self.k45

    @property
    def xi15(self) -> float:
        """mu xi25 [-]."""
        return self.mu * self.xi25

    @property
    def xi35(self) -> float:
        """mu xi45 [-]."""
        return self.mu * self.xi45

    def stiffness_series(self) -> tuple[Harmonic, ...]:
        """All harmonics of k(t)/k_m - 1: the paper's first one (ka, phi) and the extras."""
        base = ((1, self.ka, self.phi),) if self.ka != 0 else ()
        return base + self.stiffness_harmonics

    def error_series(self) -> tuple[Harmonic, ...]:
        """All harmonics of e(t)/b: (ea, phia), (eb, phib) at the mesh frequency and the extras."""
        base = tuple((1, a, p) for a, p in ((self.ea, self.phia), (self.eb, self.phib)) if a != 0)
        return base + self.error_harmonics

    def stiffness_ratio(self, t, omega: float):
        """k(t)/k_m = k55 at nondimensional times ``t`` (array) for w_bar ``omega``."""
        import numpy as np
        t = np.asarray(t, dtype=float)
        k = np.ones_like(t)
        for n, a, ph in self.stiffness_series():
            k += a * np.cos(n * omega * t + ph)
        return k

    def dead_zone(self, y):
        """f(y) (units of b): g y inside |y| <= 1, y -/+ (1 - g) outside (Eq. 10, ratio g)."""
        import numpy as np
        y = np.asarray(y, dtype=float)
        return y - (1.0 - self.gap_stiffness_ratio) * np.clip(y, -1.0, 1.0)

    def mesh_force(self, t, y, y_dot, omega: float):
        """Nondimensional mesh force k55 f(y) + 2 xi55 y' (Eq. 3 over k_m b)."""
        return self.stiffness_ratio(t, omega) * self.dead_zone(y) + 2.0 * self.xi55 * y_dot

    def as_dict(self, derived: bool = False) -> dict[str, Any]:
        """Plain dictionary of the parameters (and the derived groups if ``derived``)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["stiffness_harmonics"] = [list(h) for h in self.stiffness_harmonics]
        d["error_harmonics"] = [list(h) for h in self.error_harmonics]
        if derived:
            for name in self.DERIVED:
                d[name] = getattr(self, name)
        return d

    def replace(self, **changes) -> NondimensionalParams:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)

    @property
    def system(self):
        """These parameters as the pair's :class:`~geardyn.model.system.GearSystem`."""
        return pair_system(self)

    def static_equilibrium(self):
        """State [x1, x1', y1, y1', x2, x2', y2, y2', y, y'] at rest under the mean load Fm.

        Mean stiffness (k55 = 1), no error, constant friction sign +1: the static equilibrium
        of the pair's assembled system (:meth:`GearSystem.static_equilibrium`, the one
        formulation of every system)."""
        return [float(v) for v in pair_system(self).static_equilibrium()]


#: the inputs of the equivalent mass m of Eq. (7)
_MASS_KEYS = ("r1", "r2", "I1", "I2", "mu", "beta", "H")


@dataclass(frozen=True)
class PhysicalParams:
    """Physical (SI) parameters of the gear pair, Eq. (6-7) of the seed paper.

    All quantities are SI: lengths [m], masses [kg], inertias [kg m^2], stiffness [N/m],
    damping [N s/m], torques [N m], angles [rad]. Speeds are driving-gear (pinion) speeds [rpm];
    the mesh frequency is w = 2 pi n1 z1 / 60 [rad/s].

    Parameters
    ----------
    m1, m2 : float
        Equivalent masses of the driving and driven gears [kg].
    I1, I2 : float
        Polar moments of inertia [kg m^2].
    r1, r2 : float
        Base radii [m].
    k1x, k1y, k2x, k2y : float
        Support stiffness [N/m] (y is the line of action, x the friction direction).
    c1x, c1y, c2x, c2y : float
        Support damping [N s/m].
    km : float
        Mean mesh stiffness [N/m].
    ka : float
        Amplitude of the first harmonic of the mesh stiffness [N/m], 0 <= ka < km.
    c : float
        Mesh damping [N s/m].
    b : float
        Half backlash [m] (the total gap is 2b).
    T1, T2 : float
        Torques on the driving and driven gear [N m]; F_m = m (r1 T1/I1 + r2 T2/I2).
    ea, eb : float
        Static transmission error amplitudes [m].
    phia, phib, phi : float
        Phases of the error terms and the stiffness fluctuation [rad].
    mu : float
        Friction coefficient [-].
    beta : float
        Meshing angle of Eq. (7) [rad].
    H : float
        Distance from the meshing point to the pitch point [m].
    z1, z2 : int
        Tooth numbers of the driving and driven gear [-].
    gap_stiffness_ratio, friction, pitch_phase
        As in :class:`NondimensionalParams`. With ``friction = "reversing"`` the sign of the
        friction force flips at the pitch point; the friction arms R1, R2 inside the equivalent
        mass m of Eq. (7) keep the sign given by ``mu`` (m is a constant of the model, as in the
        paper), so only the forcing terms of Eq. (6) reverse.
    stiffness_harmonics : tuple of (order, amplitude [N/m], phase [rad])
    error_harmonics : tuple of (order, amplitude [m], phase [rad])
    """

    m1: float
    m2: float
    I1: float
    I2: float
    r1: float
    r2: float
    k1x: float
    k1y: float
    k2x: float
    k2y: float
    c1x: float
    c1y: float
    c2x: float
    c2y: float
    km: float
    ka: float
    c: float
    b: float
    T1: float
    T2: float
    ea: float
    eb: float
    phia: float
    phib: float
    phi: float
    mu: float
    beta: float
    H: float
    z1: int
    z2: int
    gap_stiffness_ratio: float = 0.0
    stiffness_harmonics: tuple[Harmonic, ...] = ()
    error_harmonics: tuple[Harmonic, ...] = ()
    friction: str = "constant"
    pitch_phase: float = math.pi

    REQUIRED = ("m1", "m2", "I1", "I2", "r1", "r2", "k1x", "k1y", "k2x", "k2y", "c1x", "c1y",
                "c2x", "c2y", "km", "ka", "c", "b", "T1", "T2", "ea", "eb", "phia", "phib", "phi",
                "mu", "beta", "H", "z1", "z2")
    OPTIONAL = NondimensionalParams.OPTIONAL
    POSITIVE = ("m1", "m2", "I1", "I2", "r1", "r2", "k1x", "k1y", "k2x", "k2y", "km", "b")
    UNITS = {"m1": "kg", "m2": "kg", "I1": "kg m^2", "I2": "kg m^2", "r1": "m", "r2": "m",
             "k1x": "N/m", "k1y": "N/m", "k2x": "N/m", "k2y": "N/m", "c1x": "N s/m",
             "c1y": "N s/m", "c2x": "N s/m", "c2y": "N s/m", "km": "N/m", "ka": "N/m",
             "c": "N s/m", "b": "m", "T1": "N m", "T2": "N m", "ea": "m", "eb": "m",
             "phia": "rad", "phib": "rad", "phi": "rad", "mu": "-", "beta": "rad", "H": "m",
             "z1": "-", "z2": "-", "gap_stiffness_ratio": "-", "pitch_phase": "rad"}

    def __post_init__(self):
        where = "[physical]"
        for name in self.REQUIRED + ("gap_stiffness_ratio", "pitch_phase"):
            if name in ("z1", "z2"):
                continue
            object.__setattr__(self, name, _check_finite(name, getattr(self, name), where))
        for name in ("z1", "z2"):
            z = getattr(self, name)
            if not (isinstance(z, int) or (isinstance(z, float) and z.is_integer())) or z < 1:
                raise ConfigError(f"{where}: '{name}' must be a positive whole number of teeth, "
                                  f"got {z!r}")
            object.__setattr__(self, name, int(z))
        for name in self.POSITIVE:
            _check_positive(name, getattr(self, name), where)
        for name in ("c1x", "c1y", "c2x", "c2y", "c", "mu", "ka"):
            _check_nonnegative(name, getattr(self, name), where)
        _validate_common(self, where)
        total = self.ka + sum(abs(a) for _, a, _ in self.stiffness_harmonics)
        if total >= self.km:
            raise ConfigError(f"{where}: 'ka' (with stiffness_harmonics) = {total:g} N/m must be "
                              f"< km = {self.km:g} N/m, or the mesh stiffness turns negative")
        self._check_derived_range(where)
        if not self.m > 0:
            raise ConfigError(f"{where}: the equivalent mass m of Eq. (7) is {self.m:g} kg (must be "
                              "> 0); check 'mu', 'beta' and 'H' against 'r1', 'r2', 'I1', 'I2'")

    # ---- derived quantities ------------------------------------------------------------
    @property
    def R1(self) -> float:
        """Friction arm of the driving gear, mu (r1 tan(beta) - H) [m], Eq. (7)."""
        return self.mu * (self.r1 * math.tan(self.beta) - self.H)

    @property
    def R2(self) -> float:
        """Friction arm of the driven gear, mu (r2 tan(beta) + H) [m], Eq. (7)."""
        return self.mu * (self.r2 * math.tan(self.beta) + self.H)

    @property
    def m(self) -> float:
        """Equivalent mass of the mesh, Eq. (7) [kg]."""
        inv = self._inverse_mass()
        return 1.0 / inv if inv > 0 else float("-inf")

    def _inverse_mass(self) -> float:
        # products, not ** (a float ** raises OverflowError where a product gives inf)
        return ((self.r1 * self.r1 - self.r1 * self.R1) / self.I1
                + (self.r2 * self.r2 - self.r2 * self.R2) / self.I2)

    @property
    def omega_n(self) -> float:
        """Mesh natural frequency wn = sqrt(km/m) [rad/s]."""
        return math.sqrt(self.km / self.m)

    @property
    def Fm(self) -> float:
        """Mean mesh load F_m = m (r1 T1/I1 + r2 T2/I2) [N], Eq. (7)."""
        return self.m * (self.r1 * self.T1 / self.I1 + self.r2 * self.T2 / self.I2)

    @property
    def force_scale(self) -> float:
        """m b wn^2 = km b [N]: the mesh force of one unit of nondimensional force."""
        return self.km * self.b

    def mesh_frequency(self, speed_rpm: float) -> float:
        """Mesh frequency w = 2 pi n1 z1 / 60 [rad/s] at driving-gear speed ``speed_rpm`` [rpm]."""
        return 2.0 * math.pi * speed_rpm * self.z1 / 60.0

    def omega_bar(self, speed_rpm: float) -> float:
        """Nondimensional mesh frequency w/wn [-] at driving-gear speed ``speed_rpm`` [rpm]."""
        return self.mesh_frequency(speed_rpm) / self.omega_n

    def speed_rpm(self, omega_bar: float) -> float:
        """Driving-gear speed [rpm] at which the nondimensional mesh frequency is ``omega_bar``."""
        return omega_bar * self.omega_n * 60.0 / (2.0 * math.pi * self.z1)

    def _groups(self) -> list[tuple]:
        """The derived groups of Eq. (9) as (name, value, description, inputs, exact zero),
        ``inputs`` the keys the group is made of, ``exact zero`` whether its exact value is 0
        (a zero damping, error or load), so that a computed 0 is not an underflow."""
        m, wn, b, km = self.m, self.omega_n, self.b, self.km
        wn2 = wn * wn
        M = _MASS_KEYS
        out = []
        for name, k, mi, kk, mk in (("k11", self.k1x, self.m1, "k1x", "m1"),
                                     ("k22", self.k1y, self.m1, "k1y", "m1"),
                                     ("k33", self.k2x, self.m2, "k2x", "m2"),
                                     ("k44", self.k2y, self.m2, "k2y", "m2")):
            out.append((name, k / (mi * wn2), f"{name} = {kk}/({mk} wn^2)", (kk, mk, "km") + M,
                        False))
        for name, c, mi, ck, mk in (("xi11", self.c1x, self.m1, "c1x", "m1"),
                                     ("xi22", self.c1y, self.m1, "c1y", "m1"),
                                     ("xi33", self.c2x, self.m2, "c2x", "m2"),
                                     ("xi44", self.c2y, self.m2, "c2y", "m2")):
            out.append((name, c / (2 * mi * wn), f"{name} = {ck}/(2 {mk} wn)",
                        (ck, mk, "km") + M, c == 0))
        out.append(("xi55", self.c / (2 * m * wn), "xi55 = c/(2 m wn)", ("c", "km") + M,
                    self.c == 0))
        out.append(("k25", m / self.m1, "k25 = m/m1", ("m1",) + M, False))
        out.append(("k45", m / self.m2, "k45 = m/m2", ("m2",) + M, False))
        out.append(("ka", self.ka / km, "ka = k_a/k_m", ("ka", "km"), self.ka == 0))
        load = self.r1 * self.T1 / self.I1 + self.r2 * self.T2 / self.I2
        out.append(("Fm", self.Fm / (km * b), "the nondimensional mean load Fm = F_m/(k_m b)",
                    ("T1", "T2", "km", "b") + M, load == 0))
        out.append(("ea", self.ea / b, "ea = e_a/b", ("ea", "b"), self.ea == 0))
        out.append(("eb", self.eb / b, "eb = e_b/b", ("eb", "b"), self.eb == 0))
        for i, (n, a, p) in enumerate(self.stiffness_harmonics):
            out.append((f"stiffness_harmonics[{i}]", a / km,
                        f"the stiffness harmonic {i} amplitude / k_m",
                        (f"stiffness_harmonics[{i}]", "km"), a == 0))
        for i, (n, a, p) in enumerate(self.error_harmonics):
            out.append((f"error_harmonics[{i}]", a / b, f"the error harmonic {i} amplitude / b",
                        (f"error_harmonics[{i}]", "b"), a == 0))
        return out

    def _input(self, key: str) -> tuple[float, str]:
        """(value, unit) of an input key (``stiffness_harmonics[i]``: the amplitude)."""
        if key.endswith("]"):
            name, i = key[:-1].split("[")
            return getattr(self, name)[int(i)][1], ("N/m" if name.startswith("stiffness")
                                                    else "m")
        return getattr(self, key), self.UNITS.get(key, "")

    def _range_error(self, where: str, keys, consequence: str) -> DerivedRangeError:
        # the input held responsible: the most extreme of the quantity's inputs (furthest from
        # 1 in SI): a value of 1e308 among the usual 1e-6 .. 1e9
        best = None
        for k in keys:
            v, unit = self._input(k)
            if v != 0 and math.isfinite(v):
                score = abs(math.log10(abs(v)))
                if best is None or score > best[0]:
                    best = (score, k, v, unit)
        _, key, v, unit = best if best is not None else (0, keys[0], *self._input(keys[0]))
        return DerivedRangeError(where, key, v, unit, consequence)

    def _check_derived_range(self, where: str) -> None:
        """Refuse inputs whose derived scales (m, wn, F_m, k_m b) or groups (Eq. 9) overflow,
        underflow to 0 (from nonzero inputs) or exceed ``GROUP_MAX``, naming the input."""
        def bad_scale(v):  # a positive scale must be a finite normal number
            return not (math.isfinite(v) and v >= sys.float_info.min)

        inv = self._inverse_mass()
        M = _MASS_KEYS
        if not math.isfinite(inv) or (inv > 0 and bad_scale(1.0 / inv)):
            # 1/m = sum of r^2/I terms: inf or nan from an overflow there, or 1/m so large
            # that m underflows
            raise self._range_error(where, M, "the equivalent mass m of Eq. (7) "
                                    + ("overflow" if not math.isfinite(inv) else "underflow to 0"))
        if not inv > 0:
            return  # not a range problem: the m > 0 check names mu, beta, H
        wn = self.omega_n
        if bad_scale(wn):
            how = "overflow" if not wn < math.inf else "underflow to 0"
            raise self._range_error(where, ("km",) + M,
                                    f"the mesh natural frequency wn = sqrt(km/m) {how}")
        for name, v, what, keys, exact_zero in self._groups():
            if not math.isfinite(v):
                raise self._range_error(where, keys, f"{what} overflow")
            if abs(v) > GROUP_MAX:
                raise self._range_error(where, keys, f"{what} = {v:.3g}, beyond {GROUP_MAX:g}: "
                                        "its square overflows double precision")
            if abs(v) < sys.float_info.min and not exact_zero:
                raise self._range_error(where, keys, f"{what} underflow to {v:g}")
        if bad_scale(self.force_scale):
            how = "overflow" if not self.force_scale < math.inf else "underflow to 0"
            raise self._range_error(where, ("km", "b"), f"the force scale k_m b {how}")

    def to_nondimensional(self) -> NondimensionalParams:
        """The dimensionless groups of Eq. (9) (docs/model.md, 'The nondimensional form')."""
        g = {name: v for name, v, *_ in self._groups()}
        return NondimensionalParams(
            k11=g["k11"], k22=g["k22"], k33=g["k33"], k44=g["k44"],
            xi11=g["xi11"], xi22=g["xi22"], xi33=g["xi33"], xi44=g["xi44"], xi55=g["xi55"],
            k25=g["k25"], k45=g["k45"], mu=self.mu, ka=g["ka"], phi=self.phi, Fm=g["Fm"],
            ea=g["ea"], eb=g["eb"], phia=self.phia, phib=self.phib,
            gap_stiffness_ratio=self.gap_stiffness_ratio,
            stiffness_harmonics=tuple((n, g[f"stiffness_harmonics[{i}]"], p) for i, (n, _, p)
                                      in enumerate(self.stiffness_harmonics)),
            error_harmonics=tuple((n, g[f"error_harmonics[{i}]"], p) for i, (n, _, p)
                                  in enumerate(self.error_harmonics)),
            friction=self.friction, pitch_phase=self.pitch_phase)

    def as_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["stiffness_harmonics"] = [list(h) for h in self.stiffness_harmonics]
        d["error_harmonics"] = [list(h) for h in self.error_harmonics]
        return d

    def replace(self, **changes) -> PhysicalParams:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class Model:
    """A case: a gear pair (the nondimensional groups, and the physical parameters when known)
    or a gear train, and the system assembled from it.

    Build one with :func:`geardyn.load` (a TOML file, a preset name or a dictionary).

    Attributes
    ----------
    nondim : NondimensionalParams or None
        The pair's groups (None for a train).
    physical : PhysicalParams or None
        The pair's SI parameters, for configs given in ``[physical]`` (or derived from
        ``[geometry]``).
    name : str
        Case name (file stem or preset name).
    source : str
        Where the case came from (path, ``preset:NAME`` or ``dict``).
    config : dict
        The configuration as read, for provenance in results.
    extra : dict
        Derived quantities from other input tables (e.g. ``[geometry]``), for reports.
    train : Train or None
        The gear train of a ``[train]`` config.
    """

    nondim: NondimensionalParams | None = None
    physical: PhysicalParams | None = None
    name: str = "case"
    source: str = "dict"
    config: dict = field(default_factory=dict, compare=False, repr=False)
    extra: dict = field(default_factory=dict, compare=False, repr=False)
    train: Any = None

    @functools.cached_property
    def system(self):
        """The assembled :class:`~geardyn.model.system.GearSystem` the analyses integrate."""
        if self.train is not None:
            return self.train.system()
        return pair_system(self.nondim, physical=self.physical, label=self.name)

    @property
    def is_train(self) -> bool:
        return self.train is not None

    @property
    def is_physical(self) -> bool:
        """SI parameters are known (physical and geometry pairs, trains): speeds in rpm,
        displacements in m, forces in N."""
        return self.physical is not None or self.train is not None

    def omega_from_speed(self, speed_rpm: float) -> float:
        """w_bar of the reference mesh at the input (driving-gear) speed [rpm]."""
        if self.train is not None:
            if self.train.input is None:
                raise ConfigError(f"case '{self.name}': a speed needs the train's input body "
                                  "([train] input = ...), whose speed it is; or give omega "
                                  "(w_bar of the first mesh)")
            return self.train.omega_bar(speed_rpm)
        if self.physical is None:
            raise ConfigError(f"case '{self.name}': a speed [rpm] needs a [physical], [geometry] "
                              "or [train] config; a [nondimensional] config takes omega (w_bar)")
        return self.physical.omega_bar(speed_rpm)

    def speed_from_omega(self, omega: float) -> float | None:
        """Input (driving-gear) speed [rpm] for w_bar, or None for a nondimensional case."""
        if self.train is not None:
            return None if self.train.input is None else self.train.speed_rpm(omega)
        return None if self.physical is None else self.physical.speed_rpm(omega)

