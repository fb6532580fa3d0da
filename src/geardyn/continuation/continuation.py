"""Pseudo-arclength continuation of periodic orbits by shooting, with bifurcation detection and
location, branch switching at period doublings, and the branches as results.

The unknowns are u = (q, s): the state q at the Poincare section [units of b] and the
normalised parameter s = (lambda - start) / (stop - start), so that the range of interest is
s in [0, 1] whatever the parameter's units (w_bar, rpm, or an SI config key). The branch is the
zero set of G(q, s) = P^n(q; lambda(s)) - q (:class:`ShootingResidual`), followed by the
continuation engine of :mod:`.engine` (predictor along the unit tangent, corrector Newton with
the arclength condition, step-size control through folds, bifurcations located by regula falsi
on the step), the same engine as the harmonic-balance branches of :mod:`.hb`. Here:

* dG/du = [M - I, dP/ds]: M = dP/dq is the monodromy matrix from the variational equations
  (exact); dP/ds is a forward finite difference in the parameter (step ``fd_step`` in s), which
  only affects the convergence rate and the tangent, not the accuracy of the orbits (G = 0 is
  solved to ``tol``);
* corrector: at most 8 Newton iterations; the step grows (x1.5) after at most 2, shrinks (x0.7)
  after at least 4; no step changes s by more than ``max_param_step`` (1/250 by default: at
  least 250 points over the range);
* test functions (:mod:`.floquet`): a sign change of the parameter component of the tangent is
  a fold, of det(M + I) a period doubling, of det(M - I) without a fold a branch point, and a
  change of the number of complex multipliers outside the unit circle a Neimark-Sacker point
  (reported only where the located pair lies on the circle).

At a period-doubling point :func:`switch_branch` starts the period-2n branch along the critical
eigenvector; :func:`follow_period_doublings` does so at every period-doubling point of a branch
(and, with ``depth``, of the branches found) and returns them as a :class:`BranchSet`, which
saves them (with an up/down sweep to draw them over) as ``geardyn continue`` writes them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import settings
from ..errors import ConfigError, GeardynError, IntegrationError
from ..model.config import model_with_param
from ..model.params import Model
from .engine import STOPPED_SHORT, Engine, Point, Residual, TraceProgress
from .floquet import (
    TAU_NOISE,
    bifurcation_tests,
    critical_multiplier,
    crossings,
    eigenvector,
    floquet_multipliers,
    is_stable,
)
from .output import SavedResult, branches_to_xarray, provenance, write_branches_csv
from .parameter import Parameter, make_parameter  # noqa: F401  (public here too)
from .shooting import (
    DEFAULT_ATOL,
    DEFAULT_MAX_ITER,
    DEFAULT_RTOL,
    DEFAULT_SAMPLES,
    DEFAULT_TOL,
    DEFAULT_TRANSIENT,
    PeriodicOrbit,
    PeriodMap,
    initial_guess,
    minimal_period,
    newton_fixed_point,
    orbit_from_eval,
)

DEFAULT_MAX_STEP = settings.CONTINUATION["max_step"]
DEFAULT_MAX_PARAM_STEP = settings.CONTINUATION["max_param_step"]
DEFAULT_MIN_STEP = settings.CONTINUATION["min_step"]
DEFAULT_MAX_POINTS = settings.CONTINUATION["max_points"]
DEFAULT_FD_STEP = settings.CONTINUATION["fd_step"]
DEFAULT_MAX_ANGLE_DEG = settings.CONTINUATION["max_angle_deg"]
CORRECTOR_ITER = 8
#: a located period-doubling or branch point whose critical multiplier is farther than this
#: from -1 or +1 was not located: the test function jumped between its two neighbours instead
#: of passing zero (a non-smooth point, e.g. where a mesh grazes), and the point says so
LOCATED_TOL = 1e-3
#: the flanks a mesh's y_min grazes: contact loss begins where y_min passes +1 (the drive
#: flank), back-flank contact where it passes -1
FLANKS = (("drive", 1.0), ("back", -1.0))


def _grazing_kind(mi: int, flank: str) -> str:
    """The engine's kind of a grazing of mesh ``mi`` on ``flank`` (:func:`_grazing_of` reads
    it back): one kind per mesh and flank, so that each is located on its own test."""
    return f"grazing/{mi}/{flank}"


def _grazing_of(kind: str) -> tuple[int, str] | None:
    """(mesh index, flank) of a grazing kind, None for the other kinds."""
    if not kind.startswith("grazing/"):
        return None
    _, mi, flank = kind.split("/")
    return int(mi), flank
#: branch switching: the amplitude of the first step along the critical eigenvector [b]
DEFAULT_SWITCH_AMPLITUDE = settings.CONTINUATION["switch_amplitude"]
#: dense bifurcations near a grazing (:func:`group_bifurcations`): the located points next to
#: a grazing along the branch, each within this fraction of the requested range of the
#: grazing's value, ...
GROUP_FRACTION = 0.1
#: ... form a group when there are at least this many of them (grazings apart)
GROUP_MIN_POINTS = 3

#: the kinds' names in a sentence: (one, several)
_NAMES = {"fold": ("fold", "folds"), "period-doubling": ("period doubling", "period doublings"),
          "neimark-sacker": ("Neimark-Sacker point", "Neimark-Sacker points"),
          "branch-point": ("branch point", "branch points")}


@dataclass(frozen=True)
class ContinuationProgress:
    """Where a continuation is, as the ``progress`` callback of :func:`continue_orbit`,
    :func:`switch_branch` and :func:`follow_period_doublings` gets it (the library prints
    nothing; a command shows it).

    Attributes
    ----------
    branch, period : int
        The branch being followed (0: the continued one) and its n.
    parameter, unit : str
    start, stop : float
        The requested range [unit].
    value : float
        The parameter at the branch's last point [unit].
    points : int
        Points of the branch so far (0 while the first orbit is sought).
    step : float
        The arclength step tried next, in the norm of (q [b], s).
    failures : int
        Corrector failures so far (each halves the step).
    """

    branch: int
    period: int
    parameter: str
    unit: str
    start: float
    stop: float
    value: float
    points: int
    step: float
    failures: int

    @property
    def fraction(self) -> float:
        """The share of the requested range from its start to ``value``, in [0, 1]."""
        return min(1.0, max(0.0, (self.value - self.start) / (self.stop - self.start)))


def _engine_progress(progress, par: Parameter, branch_id: int, period: int):
    """The engine's ``progress(TraceProgress)`` as ``progress(ContinuationProgress)`` (None
    for none)."""
    if progress is None:
        return None

    def report(tp):
        progress(ContinuationProgress(branch_id, period, par.name, par.unit, par.start,
                                      par.stop, par.value(tp.s), tp.points, tp.step,
                                      tp.failures))
    return report


# ---- points and branches ------------------------------------------------------------------------
@dataclass
class BifurcationPoint:
    """A located bifurcation point of a branch.

    Attributes
    ----------
    kind : str
        ``fold``, ``period-doubling``, ``neimark-sacker``, ``branch-point`` or ``grazing`` (a
        mesh's y_min passes +1, where contact loss begins, or -1, where back-flank contact
        begins: ``mesh`` and ``flank`` say which).
    index : int
        Its index in the branch arrays.
    value : float
        Parameter value [parameter unit].
    omega : float
        w_bar there.
    speed_rpm : float or None
    state : (10,) array
        The orbit's state at the section [b].
    multipliers : (10,) complex array
    critical : complex or None
        The multiplier on the unit circle (+1, -1 or the complex pair member); None for a
        grazing.
    period : int
        Period of the branch it lies on.
    y_max, y_min : float
        Of the first mesh, or of the grazing mesh [b].
    located : bool
        False where the location failed: the test function jumped between the neighbouring
        points rather than passing zero (the multipliers of a non-smooth point, see
        :data:`LOCATED_TOL`); the point is then the nearer neighbour, its ``critical`` not at
        -1 or +1.
    mesh : str or None
        A train's mesh (the grazing mesh for ``grazing``; None for a pair).
    flank : str or None
        ``drive`` or ``back`` for a grazing.
    """

    kind: str
    index: int
    value: float
    omega: float
    speed_rpm: float | None
    state: np.ndarray
    multipliers: np.ndarray
    critical: complex | None
    period: int
    y_max: float
    y_min: float
    branch: int = 0
    located: bool = True
    mesh: str | None = None
    flank: str | None = None

    def to_dict(self, parameter: str = "omega") -> dict:
        c = self.critical
        return {"kind": self.kind, "branch": self.branch, "period": self.period,
                "parameter": parameter, "value": self.value, "omega": self.omega,
                "speed_rpm": self.speed_rpm, "index": self.index,
                "critical_multiplier": None if c is None else {
                    "re": c.real, "im": c.imag, "abs": abs(c),
                    "angle_rad": math.atan2(c.imag, c.real)},
                "located": self.located, "mesh": self.mesh, "flank": self.flank,
                "y_max": self.y_max, "y_min": self.y_min, "state": self.state.tolist()}

    def describe(self) -> str:
        """One line: what the point is, the multiplier or the grazing mesh and flank."""
        where = f"w_bar = {self.omega:.8g}"
        if self.kind == "grazing":
            mesh = f"mesh {self.mesh} " if self.mesh else ""
            what = ("the drive flank (contact loss where y_min < 1)" if self.flank == "drive"
                    else "the back flank (back-flank contact where y_min < -1)")
            return f"{where}; {mesh}y_min = {self.y_min:+.5g} b grazes {what}"
        c = self.critical
        out = f"{where}; multiplier {c.real:+.6f}{c.imag:+.6f}i; y_max = {self.y_max:.5g} b"
        if not self.located:
            out += ("; NOT LOCATED: the multipliers jump between the neighbouring points (a "
                    "non-smooth point such as a grazing?)")
        return out


@dataclass
class BifurcationGroup:
    """Dense bifurcation points next to a grazing (:func:`group_bifurcations`): where a mesh
    starts to lose contact (or to touch its back flank) the orbit is non-smooth, its
    multipliers change abruptly and the test functions change sign many times within a small
    range; these points mark one non-smooth transition, not separate bifurcations to read one
    by one.

    Attributes
    ----------
    points : list of BifurcationPoint
        The folds, period doublings, ... of the group, in branch order.
    grazings : list of BifurcationPoint
        The grazings among them (at least one).
    after, before : bool
        Every point of ``points`` comes after (before) the first grazing along the branch.
    parameter, unit : str
    """

    points: list
    grazings: list
    after: bool
    parameter: str = "omega"
    unit: str = "-"
    before: bool = False

    @property
    def counts(self) -> dict:
        """Points per kind, in the order they first occur."""
        out = {}
        for b in self.points:
            out[b.kind] = out.get(b.kind, 0) + 1
        return out

    @property
    def low(self) -> float:
        return min(b.value for b in self.points)

    @property
    def high(self) -> float:
        return max(b.value for b in self.points)

    def describe(self) -> str:
        """One line: how many points of which kinds, between which values, by which grazing,
        and what they mean together."""
        unit = "" if self.unit in ("-", "") else f" {self.unit}"
        parts = [f"{n} {_NAMES.get(k, (k, k))[n > 1]}" for k, n in self.counts.items()]
        what = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
        if len(parts) > 1:
            what += f" ({len(self.points)} points)"
        where = "after" if self.after else "before" if self.before else "around"
        g = self.grazings[0]
        mesh = f" of mesh {g.mesh}" if g.mesh else ""
        flank = ("drive flank, y_min = +1: the edge of contact loss and impacts"
                 if g.flank == "drive" else
                 "back flank, y_min = -1: the edge of back-flank impacts")
        more = "" if len(self.grazings) == 1 else \
            f"; {len(self.grazings) - 1} more grazing{'s' if len(self.grazings) > 2 else ''} " \
            "among them"
        return (f"{what} between {self.low:.6g} and {self.high:.6g}{unit}, {where} the grazing"
                f"{mesh} at {g.value:.6g}{unit} ({flank}{more}): the branch is non-smooth "
                "there, its multipliers change abruptly, and these points mark that one "
                "non-smooth transition rather than separate bifurcations")

    def to_dict(self) -> dict:
        g = self.grazings[0]
        return {"count": len(self.points), "kinds": self.counts, "from": self.low,
                "to": self.high, "indices": [b.index for b in self.points],
                "grazing": {"value": g.value, "mesh": g.mesh, "flank": g.flank,
                            "index": g.index},
                "grazings": len(self.grazings), "after": self.after, "before": self.before,
                "summary": self.describe()}


def group_bifurcations(bifurcations, span: float, *, fraction: float = GROUP_FRACTION,
                       min_points: int = GROUP_MIN_POINTS, parameter: str = "omega",
                       unit: str = "-") -> list[BifurcationGroup]:
    """The dense bifurcation points next to grazings, of one branch's located points in
    branch order.

    The rule: from each grazing (not already in a group), the located points next to it along
    the branch -- after it, and before it -- as long as each lies within ``fraction`` x
    |``span``| (``span``: the requested range) of the grazing's value; when at least
    ``min_points`` of them are not grazings, they are a group (:class:`BifurcationGroup`), the
    grazings among them with it. Isolated points, and dense points with no grazing next to
    them, are not grouped."""
    window = fraction * abs(float(span))
    pts = list(bifurcations)
    used: set[int] = set()
    groups = []
    for i, g in enumerate(pts):
        if g.kind != "grazing" or i in used:
            continue
        lo = hi = i
        while lo > 0 and lo - 1 not in used and abs(pts[lo - 1].value - g.value) <= window:
            lo -= 1
        while hi + 1 < len(pts) and abs(pts[hi + 1].value - g.value) <= window:
            hi += 1
        others = [k for k in range(lo, hi + 1) if pts[k].kind != "grazing"]
        if len(others) < min_points:
            continue
        used.update(range(lo, hi + 1))
        grazings = [g] + [pts[k] for k in range(lo, hi + 1)
                          if pts[k].kind == "grazing" and k != i]
        groups.append(BifurcationGroup([pts[k] for k in others], grazings,
                                       all(k > i for k in others), parameter, unit,
                                       before=all(k < i for k in others)))
    return groups


@dataclass
class Branch:
    """A branch of period-n orbits against a parameter.

    Arrays run along the branch (index ``point``), in continuation order; located bifurcation
    points are included (``kind`` names them).

    Attributes
    ----------
    parameter, unit : str
        ``omega`` (w_bar, -), ``speed`` (rpm) or the config key and its unit.
    values : (N,) parameter values
    omega : (N,) w_bar at each point
    speed_rpm : (N,) driving-gear speed [rpm] (nan for a nondimensional case)
    states : (N, 10) states at the Poincare section [b]
    y_max, y_min, y_rms : (N,) over the orbit's n mesh periods (dense-output samples); of the
        first mesh for a train
    mesh_y : dict or None
        A train's every mesh: ``{mesh name: {"y_max": (N,), "y_min": (N,), "y_rms": (N,)}}``
        (None for a pair), so that a second mesh's grazing is seen along the branch
    stable : (N,) bool
    multipliers : (N, 10) complex, largest modulus first
    kind : (N,) str, '' or the bifurcation kind of a located point
    arclength : (N,) cumulative arclength in (q [b], s)
    bifurcations : list of BifurcationPoint
    period : int
    minimal_period : int
        The smallest d dividing n with P^d(q) = q at the first point (equal to ``period``:
        :func:`continue_orbit` refuses a start on an orbit of lower period, and
        :func:`switch_branch` starts only on orbits of period 2n).
    stop_reason : str
    stop_kind : str
        How it ended: ``end`` or ``start`` (it left the range there), ``closed``,
        ``rejoined`` (a period-doubled branch met its parent again): :attr:`complete`; or
        ``min_step`` (the corrector failed down to the smallest step) or ``max_points``: it
        stopped short (:meth:`stop_line` says where and why).

    Notes
    -----
    Its files (:meth:`save`, :meth:`to_xarray`, :meth:`write_csv`, :meth:`report`) are those of
    a :class:`BranchSet` of this branch alone.
    """

    model: Model
    parameter: str
    unit: str
    period: int
    values: np.ndarray
    omega: np.ndarray
    speed_rpm: np.ndarray
    states: np.ndarray
    y_max: np.ndarray
    y_min: np.ndarray
    y_rms: np.ndarray
    stable: np.ndarray
    multipliers: np.ndarray
    kind: np.ndarray
    arclength: np.ndarray
    bifurcations: list
    stop_reason: str
    options: dict
    counters: dict
    wall_time_s: float
    branch_id: int = 0
    parent: dict | None = None
    minimal_period: int | None = None
    mesh_y: dict | None = None
    stop_kind: str = ""
    _par: Parameter | None = field(default=None, repr=False)
    _points: list | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.values)

    @property
    def spectral_radius(self) -> np.ndarray:
        return np.max(np.abs(self.multipliers), axis=1)

    @property
    def complete(self) -> bool:
        """Whether the branch ended where it should (it left the range, closed on itself or
        rejoined its parent), not stopped short by the corrector or by ``max_points``
        (:data:`~.engine.STOPPED_SHORT`)."""
        return self.stop_kind not in STOPPED_SHORT

    def _range(self) -> tuple[float, float]:
        o = self.options
        return float(o["start"]), float(o["stop"])

    def stop_line(self) -> str | None:
        """Where and why a branch stopped short, in one line (None for a complete branch):
        ``stopped at X of the requested A-B because Z``."""
        if self.complete or not len(self):
            return None  # (an empty branch has no point to stop at)
        a, b = self._range()
        unit = "" if self.unit in ("-", "") else f" {self.unit}"
        name = {"omega": "w_bar = "}.get(self.parameter, "")
        if self.parameter not in ("omega", "speed"):
            name = f"{self.parameter} = "
        last = float(self.values[-1])
        # the furthest the continued branch got towards the end of the range (a branch
        # switched onto starts inside it)
        far = float(self.values.max() if b > a else self.values.min())
        furthest = "" if abs(far - last) <= 1e-9 * abs(b - a) or self.parent is not None \
            else f" (furthest {far:.8g}{unit})"
        if self.stop_kind == "min_step":
            why = (f"the corrector did not converge with the step down to min_step = "
                   f"{self.options['min_step']:g}")
        else:
            why = f"the branch reached max_points = {self.options.get('max_points', len(self))}"
        return (f"stopped at {name}{last:.8g}{unit}{furthest} of the requested {a:g}-{b:g}"
                f"{unit} because {why}")

    def bifurcation_groups(self, fraction: float = GROUP_FRACTION,
                           min_points: int = GROUP_MIN_POINTS) -> list[BifurcationGroup]:
        """The dense bifurcation points next to grazings (:func:`group_bifurcations`, over
        the requested range)."""
        a, b = self._range()
        return group_bifurcations(self.bifurcations, b - a, fraction=fraction,
                                  min_points=min_points, parameter=self.parameter,
                                  unit=self.unit)

    def _model_at(self, value: float) -> Model:
        return self.model if self.parameter in ("omega", "speed") else \
            model_with_param(self.model, self.parameter, value)

    def orbit(self, i: int) -> PeriodicOrbit:
        """The orbit at branch point ``i`` as a :class:`PeriodicOrbit`."""
        p = self._points[i]
        sysm, w, sp = self._par.system(self._par.value(p.s))
        pm = PeriodMap(sysm, w, self.period, self.options["rtol"], self.options["atol"],
                       self.options["samples_per_period"])
        return orbit_from_eval(self._model_at(self.values[i]), w, sp, pm, p.data[0],
                               p.iterations, 0.0, self.options["tol"])

    def solutions_at(self, value: float) -> list[PeriodicOrbit]:
        """Every orbit of the branch at parameter ``value``: where consecutive points bracket
        the value, Newton at the fixed parameter from the interpolated state."""
        out = []
        v = self.values
        for i in range(len(v) - 1):
            lo, hi = v[i], v[i + 1]
            if (lo - value) * (hi - value) > 0 or lo == hi:
                continue
            if value == hi and i + 1 < len(v) - 1:
                continue  # counted with the next segment
            a = (value - lo) / (hi - lo)
            q0 = (1 - a) * self.states[i] + a * self.states[i + 1]
            sysm, w, sp = self._par.system(value)
            pm = PeriodMap(sysm, w, self.period, self.options["rtol"], self.options["atol"],
                           self.options["samples_per_period"])
            ev, its, ok = newton_fixed_point(pm, q0, self.options["tol"], DEFAULT_MAX_ITER)
            if ok:
                out.append(orbit_from_eval(self._model_at(value), w, sp, pm, ev, its, 0.0,
                                           self.options["tol"]))
        return out

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "unit": self.unit, "period": self.period,
                "minimal_period": self.minimal_period, "branch": self.branch_id,
                "points": len(self), "stop_reason": self.stop_reason,
                "stop_kind": self.stop_kind, "complete": self.complete,
                "stopped": self.stop_line(),
                "bifurcation_groups": [g.to_dict() for g in self.bifurcation_groups()],
                "parent": self.parent, "options": self.options, "counters": self.counters,
                "wall_time_s": self.wall_time_s,
                "bifurcations": [b.to_dict(self.parameter) for b in self.bifurcations]}

    # ---- the results' protocol (geardyn.continuation.output) ----
    def to_xarray(self):
        """The branch as an ``xarray.Dataset`` (see :meth:`BranchSet.to_xarray`)."""
        return BranchSet([self]).to_xarray()

    def write_csv(self, folder) -> list[str]:
        """branch.csv in ``folder`` (see :meth:`BranchSet.write_csv`)."""
        return BranchSet([self]).write_csv(folder)

    def report(self) -> dict:
        """What bifurcations.json holds (see :meth:`BranchSet.report`)."""
        return BranchSet([self]).report()

    def save(self, out_dir, fmt: str = "netcdf", plot: bool = True) -> list:
        """branch.nc (or branch.csv), bifurcations.json and branch.png into ``out_dir``."""
        return BranchSet([self]).save(out_dir, fmt=fmt, plot=plot)

    def plot(self, ax=None, sweep=None, quantity: str = "y_max"):
        """The branch (stable solid, unstable dashed) over an optional brute-force sweep."""
        from ..plots.continuation import plot_branches
        return plot_branches([self], ax=ax, sweep=sweep, quantity=quantity)


@dataclass
class BranchSet(SavedResult):
    """Branches of one continuation: the continued branch first (``branches[0]``, branch id 0),
    then those switched onto from its period-doubling points (:func:`follow_period_doublings`),
    with an optional up/down sweep to draw them over (:meth:`with_sweep`) and the notes of
    switches that found no branch. Iterates and indexes like the list of branches.

    Files (:meth:`save`): ``branch.nc`` (every branch along ``point``, see
    :meth:`to_xarray`) or ``branch.csv``, ``sweep.nc`` or ``sweep.csv`` (with a sweep),
    ``bifurcations.json`` (:meth:`report`) and ``branch.png`` (:meth:`plot`): what
    ``geardyn continue`` writes."""

    branches: list
    sweep: object = None
    notes: list = field(default_factory=list)

    _stem = "branch"
    _json_name = "bifurcations.json"
    _png_name = "branch.png"

    def __post_init__(self):
        if not self.branches:
            raise GeardynError("a BranchSet needs at least one branch")

    def __len__(self) -> int:
        return len(self.branches)

    def __iter__(self):
        return iter(self.branches)

    def __getitem__(self, i):
        return self.branches[i]

    @property
    def main(self) -> Branch:
        """The continued branch (branch id 0)."""
        return self.branches[0]

    @property
    def model(self) -> Model:
        return self.main.model

    @property
    def parameter(self) -> str:
        return self.main.parameter

    @property
    def unit(self) -> str:
        return self.main.unit

    @property
    def bifurcations(self) -> list[BifurcationPoint]:
        """The located points of every branch, branch by branch."""
        return [b for br in self.branches for b in br.bifurcations]

    def with_sweep(self, points: int = 60, transient: int = 300, periods: int = 16,
                   rtol: float = 1e-9, atol: float = 1e-12, progress=None) -> BranchSet:
        """The same branches with an up/down sweep of ``points`` values over the main branch's
        range (:func:`~geardyn.continuation.sweeps.project_sweep`: ``transient`` and ``periods``
        mesh periods per value); ``points = 0``: without a sweep. ``progress(done, total)``:
        the sweep's (:func:`geardyn.sweep`)."""
        if not (isinstance(points, (int, np.integer)) and points >= 0):
            raise ConfigError(f"sweep points must be a whole number >= 0, got {points!r}")
        if points == 0:
            return replace(self, sweep=None)
        from .sweeps import project_sweep
        return replace(self, sweep=project_sweep(self.model, self.main._par, int(points),
                                                 transient, periods, rtol, atol,
                                                 progress=progress))

    # ---- the results' protocol ----
    def to_xarray(self):
        """Every branch along the dimension ``point`` (``branch`` says which, ``period`` its n):
        ``value`` (the parameter), ``omega``, ``speed_rpm``, ``y_max``, ``y_min``, ``y_rms`` [b],
        ``stable``, ``kind``, ``multiplier_re/_im/_abs`` (point, multiplier), ``section_state``
        (point, state), ``arclength``; the provenance, the parameter and every branch's settings
        and bifurcations (``branches_json``) in ``attrs``. The sweep is a Dataset of its own
        (``self.sweep.to_xarray()``)."""
        return branches_to_xarray(self.branches)

    def _nc_names(self) -> list[str]:
        return ["branch.nc", "sweep.nc"]

    def _csv_names(self) -> list[str]:
        return ["branch.csv", "sweep.csv"]

    def _write_netcdf(self, folder) -> list[str]:
        self.to_xarray().to_netcdf(folder / "branch.nc", engine="h5netcdf")
        names = ["branch.nc"]
        if self.sweep is not None:
            self.sweep.to_xarray().to_netcdf(folder / "sweep.nc", engine="h5netcdf")
            names.append("sweep.nc")
        return names

    def write_csv(self, folder) -> list[str]:
        """branch.csv (one row per point of every branch: branch, period, the parameter (over
        omega: none of its own), omega, speed_rpm, y_max, y_min, y_rms, stable, kind,
        mu{k}_re/_im/_abs, the states) and, with a sweep, sweep.csv, in ``folder``. Returns the
        names written."""
        from pathlib import Path

        from .output import write_sweep_csv
        folder = Path(folder)
        write_branches_csv(self.branches, folder / "branch.csv")
        names = ["branch.csv"]
        if self.sweep is not None:
            write_sweep_csv(self.sweep, folder / "sweep.csv")
            names.append("sweep.csv")
        return names

    def report(self) -> dict:
        """What bifurcations.json holds: every located point, every branch (settings, counters,
        stop reason), the notes, the sweep's source and settings, and the provenance."""
        main = self.main
        sweep = self.sweep
        prov = provenance(main.model, json_config=False)
        return {"case": main.model.name, "parameter": main.parameter, "unit": main.unit,
                "bifurcations": [b.to_dict(main.parameter) for b in self.bifurcations],
                "branches": [br.to_dict() for br in self.branches],
                "notes": list(self.notes),
                "sweep": None if sweep is None else {"source": sweep.source,
                                                     "points": len(sweep.values),
                                                     "options": sweep.options,
                                                     "wall_time_s": sweep.wall_time_s},
                "geardyn_version": prov["geardyn_version"], "source": prov["source"],
                "config": prov["config"]}

    def plot(self, ax=None, quantity: str = "y_max"):
        """The branches (stable solid, unstable dashed, bifurcation markers) over the sweep.
        Returns the Figure."""
        from ..plots.continuation import plot_branches
        return plot_branches(self.branches, ax=ax, sweep=self.sweep, quantity=quantity)


# ---- shooting as a residual of the continuation engine ------------------------------------------
class ShootingResidual(Residual):
    """G(q, s) = P^n(q; lambda(s)) - q of the period-n orbits of ``par``'s systems, with
    dG/du = [M - I, dP/ds] and the Floquet multipliers' test functions (module docstring).
    A point's ``data`` is (MapEval, dP/ds); its ``info`` the multipliers and
    :func:`~geardyn.continuation.floquet.bifurcation_tests`."""

    corrector_iter = CORRECTOR_ITER
    contraction_from = 2
    fast_iterations = 2
    slow_iterations = 4
    tau_noise = TAU_NOISE
    locate_h_tol = 1e-9
    locate_g_tol = {"fold": 1e-9}
    failures = (IntegrationError, ConfigError)

    def __init__(self, par: Parameter, period: int, rtol, atol, tol, fd_step, samples):
        self.par, self.period = par, int(period)
        self.rtol, self.atol, self.tol = rtol, atol, tol
        self.fd_step, self.samples = fd_step, samples
        self.evaluations = 0

    def _map(self, s) -> PeriodMap:
        sysm, w, _ = self.par.system(self.par.value(s))
        return PeriodMap(sysm, w, self.period, self.rtol, self.atol, self.samples)

    @staticmethod
    def _jacobian(ev, dPds):
        return np.hstack([ev.monodromy - np.eye(ev.q.size), dPds[:, None]])

    def evaluate(self, u):
        q, s = u[:-1], u[-1]
        ev = self._map(s)(q, True)
        ev2 = self._map(s + self.fd_step)(q, False)
        self.evaluations += 2
        dPds = (ev2.image - ev.image) / self.fd_step
        return ev.residual, self._jacobian(ev, dPds), (ev, dPds)

    def solve_fixed(self, q0, s):
        """Newton on P^n(q) = q at the fixed parameter s, then dP/ds there."""
        pm = self._map(s)
        ev, its, ok = newton_fixed_point(pm, q0, self.tol, DEFAULT_MAX_ITER)
        self.evaluations += pm.evaluations
        if not ok:
            return None
        _, _, (_, dPds) = self.evaluate(np.append(ev.q, s))
        return np.append(ev.q, s), ev.residual, self._jacobian(ev, dPds), (ev, dPds), its

    def describe(self, data) -> dict:
        ev = data[0]
        lam = floquet_multipliers(ev.monodromy)
        return {"multipliers": lam, "tests": bifurcation_tests(lam),
                "y_min": [float(m["y_min"]) for m in ev.mesh_stats]}

    def where(self, s: float) -> str:
        return f"{self.par.name} = {self.par.value(s):.8g}"

    def detect(self, a: Point, b: Point) -> list[str]:
        """Folds, period doublings, Neimark-Sacker points (:func:`~.floquet.crossings`) and
        branch points (det(M - I) changes sign without a fold)."""
        fa, fb = a.info["tests"], b.info["tests"]
        kinds = crossings(fa, fb, a.tangent[-1], b.tangent[-1])
        if fa["fold"] * fb["fold"] < 0 and "fold" not in kinds and \
                min(abs(fa["fold"]), abs(fb["fold"])) > 1e-8 and \
                min(abs(a.tangent[-1]), abs(b.tangent[-1])) > 1e-7:
            kinds.append("branch-point")
        # grazings: a mesh's y_min passes a flank
        for mi, (ya, yb) in enumerate(zip(a.info["y_min"], b.info["y_min"])):
            for flank, edge in FLANKS:
                if (ya - edge) * (yb - edge) < 0:
                    kinds.append(_grazing_kind(mi, flank))
        return kinds

    def test_value(self, p: Point, kind: str) -> float:
        if kind == "fold":
            return float(p.tangent[-1])
        grazing = _grazing_of(kind)
        if grazing is not None:
            mi, flank = grazing
            return p.info["y_min"][mi] - dict(FLANKS)[flank]
        tests = p.info["tests"]
        if kind == "period-doubling":
            return tests["period_doubling"]
        if kind == "branch-point":
            return tests["fold"]
        return tests["neimark_sacker"]

    def nearest(self, a: Point, b: Point, kind: str) -> Point:
        if kind != "neimark-sacker":
            return super().nearest(a, b, kind)
        # the complex pair may be born on the real axis: the point whose pair is nearer the
        # circle
        def off(p):
            return abs(abs(critical_multiplier(p.info["multipliers"], kind)) - 1)
        return b if off(b) < off(a) else a

    def accept(self, p: Point, kind: str) -> bool:
        if kind in ("period-doubling", "branch-point"):
            # kept either way (the test function did change sign), marked where the location
            # ended on a jump of it rather than at a multiplier -1 / +1
            target = -1.0 if kind == "period-doubling" else 1.0
            mu = critical_multiplier(p.info["multipliers"],
                                     "period-doubling" if target < 0 else "fold")
            if abs(mu - target) > LOCATED_TOL:
                p.info = {**p.info, "unlocated": True}
            return True
        if kind != "neimark-sacker":
            return True
        # two real multipliers that meet and split into a complex pair change the count of
        # complex multipliers outside the circle without crossing it: not a Neimark-Sacker
        # point unless the pair is on the circle
        mu = critical_multiplier(p.info["multipliers"], kind)
        return not (abs(mu.imag) <= 1e-6 or abs(abs(mu) - 1.0) > 1e-5)

    def statistics(self, p: Point) -> dict:
        return p.data[0].stats

    def stable(self, p: Point) -> bool:
        return is_stable(p.info["multipliers"])


def _build_branch(eng: Engine, model, pts, stop, wall, opts, branch_id=0, parent=None):
    res = eng.residual
    par = res.par
    N = len(pts)
    values = np.array([par.value(p.s) for p in pts])
    sys = [par.system(v) for v in values]
    omega = np.array([w for _, w, _ in sys])
    speed = np.array([np.nan if sp is None else sp for _, _, sp in sys])
    states = np.array([p.x for p in pts])
    stats = [res.statistics(p) for p in pts]
    lam = np.array([p.info["multipliers"] for p in pts])
    du = np.diff(np.array([p.u for p in pts]), axis=0)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(du, axis=1))]) if N else np.zeros(0)
    kinds = np.array(["grazing" if _grazing_of(p.kind) else p.kind for p in pts], dtype=object)
    names = [m.name for m in model.system.meshes] if model.is_train else None
    # every mesh's y at every point (N, meshes): the first mesh's are the stats' own
    mesh_y = {k: np.array([[float(m[k]) for m in p.data[0].mesh_stats] for p in pts])
              for k in ("y_max", "y_min", "y_rms")}
    bifs = []
    for i, p in enumerate(pts):
        if p.kind:
            mult = p.info["multipliers"]
            kind, mesh, flank, crit = p.kind, None, None, None
            y_max, y_min = float(stats[i]["y_max"]), float(stats[i]["y_min"])
            grazing = _grazing_of(kind)
            if grazing is not None:
                (mi, flank), kind = grazing, "grazing"
                y_max, y_min = float(mesh_y["y_max"][i, mi]), float(mesh_y["y_min"][i, mi])
                mesh = None if names is None else names[mi]
            else:
                crit = critical_multiplier(mult, "fold" if (
                    kind == "branch-point" or p.info.get("rejoin")) else kind)
                if names is not None:
                    mesh = names[0]
            bifs.append(BifurcationPoint(
                kind=kind, index=i, value=float(values[i]), omega=float(omega[i]),
                speed_rpm=None if np.isnan(speed[i]) else float(speed[i]), state=p.x.copy(),
                multipliers=mult.copy(), critical=crit, period=res.period, y_max=y_max,
                y_min=y_min, branch=branch_id, located=not p.info.get("unlocated", False),
                mesh=mesh, flank=flank))
    return Branch(
        model=model, parameter=par.name, unit=par.unit, period=res.period, values=values,
        omega=omega, speed_rpm=speed, states=states,
        y_max=np.array([s["y_max"] for s in stats]), y_min=np.array([s["y_min"] for s in stats]),
        y_rms=np.array([s["y_rms"] for s in stats]),
        stable=np.array([res.stable(p) for p in pts], dtype=bool), multipliers=lam, kind=kinds,
        arclength=arc, bifurcations=bifs, stop_reason=stop, stop_kind=eng.stop_kind,
        options=opts,
        mesh_y=None if names is None else {
            name: {k: v[:, mi] for k, v in mesh_y.items()} for mi, name in enumerate(names)},
        counters={"map_evaluations": res.evaluations,
                  "corrector_failures": eng.corrector_failures},
        wall_time_s=wall, branch_id=branch_id, parent=parent, _par=par, _points=pts)


def _check_steps(max_step, min_step, max_points, period, tol, fd_step, max_param_step=None,
                 max_angle_deg=None):
    for name, v in (("max_step", max_step), ("min_step", min_step), ("tol", tol),
                    ("fd_step", fd_step)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be a number > 0, got {v!r}")
    if min_step > max_step:
        raise ConfigError(f"min_step ({min_step:g}) must not exceed max_step ({max_step:g})")
    if not (isinstance(max_points, (int, np.integer)) and max_points >= 2):
        raise ConfigError(f"max_points must be a whole number >= 2, got {max_points!r}")
    if not (isinstance(period, (int, np.integer)) and period >= 1):
        raise ConfigError(f"period must be a whole number >= 1, got {period!r}")
    if max_param_step is not None and \
            not (isinstance(max_param_step, (int, float)) and 0 < max_param_step <= 1):
        raise ConfigError(f"max_param_step must be in (0, 1], got {max_param_step!r}")
    if max_angle_deg is not None and \
            not (isinstance(max_angle_deg, (int, float)) and 0 < max_angle_deg < 180):
        raise ConfigError(f"max_angle_deg must be in (0, 180), got {max_angle_deg!r}")


def continue_orbit(model, *, omega=None, speed=None, param=None, at_omega=None, at_speed=None,
                   period: int = 1, guess=None, transient: int = DEFAULT_TRANSIENT,
                   max_step: float = DEFAULT_MAX_STEP, min_step: float = DEFAULT_MIN_STEP,
                   max_param_step: float = DEFAULT_MAX_PARAM_STEP,
                   initial_step: float | None = None, max_points: int = DEFAULT_MAX_POINTS,
                   rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
                   tol: float = DEFAULT_TOL, fd_step: float = DEFAULT_FD_STEP,
                   max_angle_deg: float = DEFAULT_MAX_ANGLE_DEG, locate: bool = True,
                   samples_per_period: int = DEFAULT_SAMPLES, progress=None) -> Branch:
    """Continue a branch of period-n orbits by pseudo-arclength, from start to stop.

    Parameters
    ----------
    model : Model, path, preset name or dict
    omega : (start, stop), optional
        Continue in w_bar [-].
    speed : (start, stop), optional
        Continue in the driving-gear speed [rpm] (physical cases).
    param : (name, start, stop), optional
        Continue in a numeric config key (SI for a physical case, see
        :func:`geardyn.model.config.numeric_keys`), at the operating point ``at_omega`` (w_bar) or
        ``at_speed`` [rpm] (default: ``[simulation] omega/speed`` of the config).
    period : int
        n of the period-n orbits. The orbit found at the start must have minimal period n:
        one that repeats after fewer periods (a period-1 orbit is a fixed point of every
        P^n) raises :class:`GeardynError`.
    guess, transient :
        Start of the first orbit at ``start`` (see :func:`geardyn.find_orbit`).
    max_step, min_step, initial_step : float
        Arclength step bounds in the norm of (q [b], s), s the parameter normalised to the range.
    max_param_step : float
        Largest change of s in one step (1/250, the default, gives at least 250 points over the
        range).
    max_points : int
        Points at most (the continuation stops there).
    rtol, atol, tol :
        Integrator tolerances, Newton tolerance on max |P^n(q) - q| [b].
    fd_step : float
        Forward-difference step in s for dP/ds.
    max_angle_deg : float
        Largest turn of the tangent between two points before the step is halved.
    locate : bool
        Locate the bifurcation points (otherwise only detect them at the next point).
    progress : callable(ContinuationProgress), optional
        Called while the first orbit is sought (``points`` 0), after every accepted point and
        after every failed corrector (:class:`ContinuationProgress`: the parameter reached of
        the range, the points, the step).

    Returns
    -------
    Branch
        ``stop_kind``, ``complete`` and :meth:`Branch.stop_line` say whether it reached the
        end of the range. The period-doubled branches from its period-doubling points:
        :func:`follow_period_doublings`.
    """
    t0 = time.perf_counter()
    from ..model.config import load
    if not isinstance(model, Model):
        model = load(model)
    given = [k for k, v in (("omega", omega), ("speed", speed), ("param", param)) if v is not None]
    if len(given) != 1:
        raise ConfigError("give exactly one of omega=(start, stop), speed=(start, stop) or "
                          "param=(name, start, stop)" + (f"; got {', '.join(given)}" if given
                                                          else ""))
    _check_steps(max_step, min_step, max_points, period, tol, fd_step, max_param_step,
                 max_angle_deg)
    if initial_step is not None and not (isinstance(initial_step, (int, float))
                                         and math.isfinite(initial_step) and initial_step > 0):
        raise ConfigError(f"initial_step must be a number > 0, got {initial_step!r}")
    if given[0] == "param":
        if not (isinstance(param, (tuple, list)) and len(param) == 3):
            raise ConfigError(f"param must be (name, start, stop), got {param!r}")
        par = make_parameter(model, str(param[0]), param[1], param[2], at_omega, at_speed)
    else:
        rng = omega if omega is not None else speed
        if not (isinstance(rng, (tuple, list)) and len(rng) == 2):
            raise ConfigError(f"{given[0]} must be (start, stop), got {rng!r}")
        par = make_parameter(model, given[0], rng[0], rng[1], at_omega, at_speed)
    res = ShootingResidual(par, period, rtol, atol, tol, fd_step, samples_per_period)
    eng = Engine(res, min_step=min_step, max_step=max_step, max_param_step=max_param_step,
                 max_angle_deg=max_angle_deg, max_points=max_points, locate=locate)
    report = _engine_progress(progress, par, 0, period)
    ds0 = initial_step if initial_step is not None else 0.5 * max_param_step
    if report is not None:  # the first orbit (a transient, then Newton) can take a while
        report(TraceProgress(0, 0.0, ds0, 0))
    sys0, w0, _ = par.system(par.start)
    q0 = initial_guess(model, w0, period, guess, transient, rtol, atol, system=sys0)
    first = eng.solve_fixed(q0, 0.0)
    if first is None:
        raise GeardynError(f"no period-{period} orbit found at the start, {par.name} = "
                           f"{par.start:g} (shooting did not converge); try another guess or a "
                           "longer transient")
    ev = first.data[0]
    d = minimal_period(ev, max(1.0, float(np.max(np.abs(ev.q)))))
    if d < period:
        # a fixed point of P^n that is one of P^d, d < n: the branch would be the period-d
        # branch under another name (multipliers the (n/d)-th powers of its own)
        raise GeardynError(
            f"the period-{period} orbit found at the start, {par.name} = {par.start:g}, is a "
            f"period-{d} orbit (minimal period {d}: it repeats after {d} mesh "
            f"period{'s' if d > 1 else ''}); continue with period {d}, or start on a "
            f"period-{period} orbit (a guess from a period-{period} response)")
    pts, stop = eng.trace(first, ds0, progress=report)
    opts = {"method": "pseudo-arclength continuation, shooting on the period-n map",
            "rtol": rtol, "atol": atol, "tol": tol, "max_step": max_step, "min_step": min_step,
            "max_param_step": max_param_step, "max_points": max_points,
            "fd_step": fd_step, "max_angle_deg": max_angle_deg,
            "samples_per_period": samples_per_period, "parameter_derivative":
            "forward finite difference in the normalised parameter",
            "start": par.start, "stop": par.stop, "at_omega": par.at_omega,
            "at_speed": par.at_speed}
    br = _build_branch(eng, model, pts, stop, time.perf_counter() - t0, opts)
    br.minimal_period = d
    return br


def switch_branch(branch: Branch, bifurcation: BifurcationPoint | int, *,
                  amplitude: float = DEFAULT_SWITCH_AMPLITUDE,
                  max_step: float | None = None, min_step: float | None = None,
                  max_points: int | None = None, branch_id: int | None = None,
                  progress=None) -> Branch:
    """Start the period-2n branch at a period-doubling point of a period-n branch.

    At the period-doubling point q* the monodromy M has the multiplier -1 with eigenvector v;
    for the period-2n map, whose monodromy is M^2, it is a pitchfork whose new branch leaves
    q* along v at fixed parameter. The first point is corrected from q* + amplitude v with the
    arclength condition along (v, 0), then continued as usual (both ways from that point is the
    same orbit shifted by n periods, so one way suffices). Returns the period-2n Branch: it
    starts at the period-doubling point (``values[0]``, ``states[0]``) and ends where it leaves
    the parameter range, meets the period-n branch again at another period-doubling point, or
    reaches ``max_points``. ``progress``: as in :func:`continue_orbit`.
    """
    if isinstance(bifurcation, (int, np.integer)):
        bifurcation = branch.bifurcations[int(bifurcation)]
    if bifurcation.kind != "period-doubling":
        raise GeardynError(f"branch switching needs a period-doubling point, got a "
                           f"{bifurcation.kind} point")
    t0 = time.perf_counter()
    o = branch.options
    par = branch._par
    max_step, min_step, max_points = _switch_settings(branch, amplitude, max_step, min_step,
                                                      max_points)
    n = branch.period
    res = ShootingResidual(par, 2 * n, o["rtol"], o["atol"], o["tol"], o["fd_step"],
                           o["samples_per_period"])
    eng = Engine(res, min_step=min_step, max_step=max_step, max_param_step=o["max_param_step"],
                 max_angle_deg=o["max_angle_deg"], max_points=max_points, locate=True)
    p = branch._points[bifurcation.index]
    v = eigenvector(p.data[0].monodromy, -1.0)
    t_ref = np.append(v, 0.0)
    s_star = p.s
    first = None
    for amp in (amplitude, 4 * amplitude, 0.25 * amplitude, 16 * amplitude):
        c = eng.correct(np.append(p.x + amp * v, s_star), t_ref, max_iter=12)
        if c is None:
            continue
        scale = max(1.0, float(np.max(np.abs(c.x))))
        if minimal_period(c.data[0], scale, rtol=1e-5) == 2 * n:
            first = c
            break
    bid = branch.branch_id + 1 if branch_id is None else branch_id
    parent = {"branch": branch.branch_id, "index": bifurcation.index, "value": bifurcation.value,
              "kind": "period-doubling"}
    if first is None:
        raise GeardynError(f"branch switching at the period-doubling point {par.name} = "
                           f"{bifurcation.value:.8g} found no period-{2 * n} orbit")
    # the period-doubling point itself starts the new branch (it is a point of both)
    start = eng.point_at(np.append(p.x, s_star), tangent=t_ref.copy())
    start.kind = "period-doubling"

    def rejoined(pts, n_before):
        # the period-2n branch ends where it meets the period-n branch again (another period
        # doubling of it): there P^n(q) = q, and the 2n-branch turns like a fold
        for k in range(n_before, len(pts)):
            c = pts[k]
            if c.kind in ("fold", "branch-point"):
                half = float(np.max(np.abs(c.data[0].poincare[n - 1] - c.x)))
                if half < 1e-2 * max(1.0, float(np.max(np.abs(c.x)))):
                    c.kind = "period-doubling"
                    c.info["rejoin"] = True
                    del pts[k + 1:]
                    return (f"rejoined the period-{n} branch at a period-doubling point, "
                            f"{par.name} = {par.value(c.s):.8g}")
        return None

    pts, stop = eng.trace(first, 0.5 * o["max_param_step"], stop_check=rejoined,
                          progress=_engine_progress(progress, par, bid, 2 * n))
    if eng.stop_kind == "check":
        eng.stop_kind = "rejoined"
    pts = [start] + pts
    opts = dict(o)
    opts["switched_amplitude"] = amplitude
    opts["max_points"] = max_points
    br = _build_branch(eng, branch.model, pts, stop, time.perf_counter() - t0, opts,
                       branch_id=bid, parent=parent)
    br.minimal_period = 2 * n  # the first corrected point's, checked above
    # the start point is the parent's bifurcation, listed there: drop it here
    br.bifurcations = [b for b in br.bifurcations if b.index != 0]
    br.kind[0] = ""
    return br


def _switch_settings(branch: Branch, amplitude, max_step, min_step, max_points):
    """(max_step, min_step, max_points) of a switch from ``branch`` (None: the branch's own,
    max_points 3000), checked with the amplitude."""
    o = branch.options
    max_step = o["max_step"] if max_step is None else max_step
    min_step = o["min_step"] if min_step is None else min_step
    max_points = DEFAULT_MAX_POINTS if max_points is None else max_points
    _check_steps(max_step, min_step, max_points, branch.period, o["tol"], o["fd_step"])
    if not (isinstance(amplitude, (int, float)) and math.isfinite(amplitude) and amplitude > 0):
        raise ConfigError(f"amplitude must be a number > 0 [b], got {amplitude!r}")
    return max_step, min_step, max_points


def _rejoins(branch: Branch, bif: BifurcationPoint) -> bool:
    """Whether ``bif`` is where a period-doubled branch met its parent branch again (listed as
    a period-doubling point of the parent's period, not a doubling of its own)."""
    pts = branch._points
    return pts is not None and bool(pts[bif.index].info.get("rejoin"))


def follow_period_doublings(branch: Branch, depth: int = 1, *,
                            amplitude: float = DEFAULT_SWITCH_AMPLITUDE,
                            max_step: float | None = None, min_step: float | None = None,
                            max_points: int | None = None, progress=None) -> BranchSet:
    """The branch and the period-doubled branches from its period-doubling points.

    At each period-doubling point of ``branch`` (in branch order) :func:`switch_branch` starts
    the period-2n branch. A period-2n branch often meets the period-n branch again at another of
    its period-doubling points; that point is not switched at again (it would give the same
    branch from its other end). With ``depth`` > 1 the same is done on the branches found, down
    to period 2^depth n (depth 0: the branch alone). A switch that finds no branch is recorded
    in ``notes``, not raised.

    Parameters
    ----------
    branch : Branch
        From :func:`continue_orbit`.
    depth : int
        Generations of period doubling to follow (1: the period-2n branches).
    amplitude, max_step, min_step, max_points :
        Of each :func:`switch_branch` (default: the parent branch's settings, max_points 3000).
    progress : callable(ContinuationProgress), optional
        Of each :func:`switch_branch` (``branch`` says which).

    Returns
    -------
    BranchSet
        ``branch`` (id 0, or its own id) first, then the new branches, ids counting on.
    """
    if not isinstance(branch, Branch):
        raise GeardynError(f"follow_period_doublings needs a Branch from continue_orbit, got "
                           f"{type(branch).__name__}")
    if not (isinstance(depth, (int, np.integer)) and not isinstance(depth, bool) and depth >= 0):
        raise ConfigError(f"depth must be a whole number >= 0, got {depth!r}")
    _switch_settings(branch, amplitude, max_step, min_step, max_points)  # bad input: raised
    branches = [branch]
    notes = []
    level = [branch]
    for _ in range(int(depth)):
        found = []
        for parent in level:
            tol = 1e-5 * abs(parent._par.span)
            children = []
            for bif in parent.bifurcations:
                if bif.kind != "period-doubling" or not bif.located or _rejoins(parent, bif):
                    continue
                ends = [c.bifurcations[-1].value for c in children if c.bifurcations
                        and c.stop_reason.startswith("rejoined")]
                if any(abs(bif.value - e) < tol for e in ends):
                    continue  # that period-doubled branch was followed from its other end
                try:
                    child = switch_branch(parent, bif, amplitude=amplitude, max_step=max_step,
                                          min_step=min_step, max_points=max_points,
                                          branch_id=branch.branch_id + len(branches),
                                          progress=progress)
                except GeardynError as e:
                    notes.append(str(e))
                    continue
                branches.append(child)
                children.append(child)
            found += children
        level = found
    return BranchSet(branches, notes=notes)
