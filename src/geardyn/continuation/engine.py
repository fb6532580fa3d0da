"""The continuation engine: one pseudo-arclength loop for every branch of periodic orbits.

A branch is the zero set of a residual G(x, s) = 0: x the unknowns of one orbit (the section
state of a shooting orbit, the Fourier coefficients of a harmonic-balance one) and
s = (lambda - start) / (stop - start) the parameter normalised to the range of interest, so that
the range is s in [0, 1] whatever the parameter's units. A :class:`Residual` says what G is (its
value and Jacobian [dG/dx, dG/ds] at u = (x, s)), which test functions mark its bifurcations and
what a point's statistics and stability are; :class:`Engine` follows the branch, the same way for
every residual (Keller's pseudo-arclength method):

* predictor: u_pred = u_k + ds t_k, t_k the unit tangent (null vector of [dG/dx, dG/ds]),
  oriented by the previous tangent so that the branch is followed through folds;
* corrector: Newton on [G(u); t_k . (u - u_pred)] = 0, given up after
  ``Residual.corrector_iter`` iterations or when a step stops contracting (from iteration
  ``Residual.contraction_from`` on, a step longer than half the one before);
* step-size control: ds x1.5 after at most ``Residual.fast_iterations`` corrector iterations,
  x0.7 after at least ``Residual.slow_iterations``, halved after a failed corrector, a turn of
  the tangent by more than ``max_angle_deg`` or a corrected point more than 3 ds away (accepted
  anyway at the smallest steps, 4 ``min_step``: a sharp corner such as a grazing orbit's), within
  [min_step, max_step] in the arclength norm of u, and no step changes s by more than
  ``max_param_step``;
* the branch ends where it leaves s in [0, 1] (the last point solved at exactly the end value by
  Newton at the fixed parameter), closes on itself, reaches ``max_points``, the step falls below
  ``min_step``, or a ``stop_check`` says so; :attr:`Engine.stop_kind` says which (the first
  three end a complete branch, the next two stop it short: :data:`STOPPED_SHORT`);
* progress: an optional ``progress(TraceProgress)`` after every accepted point and every failed
  corrector (the points so far, the last point's s, the next step, the failures);
* bifurcations: between consecutive points the residual's :meth:`Residual.detect` names what
  lies between them by sign changes of its test functions (a fold: the s-component of the
  tangent, for every residual); each is located by the Illinois-modified regula falsi on the
  predictor step from the first point (:func:`illinois_on_step`), every trial point corrected
  onto the branch, and inserted into the branch with its ``kind``.

Residuals: :class:`~geardyn.continuation.continuation.ShootingResidual` (the period-n map;
folds, period doublings, Neimark-Sacker and branch points from the Floquet multipliers) and
:class:`~geardyn.continuation.hb.HBResidual` (harmonic balance; folds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import GeardynError

#: |s-component of the unit tangent| below which it counts as zero (no fold on a vertical
#: segment)
TAU_NOISE = 1e-7
#: regula-falsi iterations at most when a bifurcation is located
LOCATE_ITER = 30
#: :attr:`Engine.stop_kind` of a branch that ended before it left the range or closed: the
#: corrector failed down to the smallest step, or the branch reached max_points
STOPPED_SHORT = ("min_step", "max_points")


def solve_or_lstsq(A, b) -> np.ndarray:
    """A x = b; the least-squares solution where A is singular (e.g. a multiplier exactly 1,
    as for a guess that stays inside the gap for a whole period, with no restoring force)."""
    try:
        x = np.linalg.solve(A, b)
        if np.all(np.isfinite(x)):
            return x
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(A, b, rcond=1e-12)[0]


@dataclass(eq=False)
class Point:
    """A point of a branch: u = (x, s), the unit tangent there, the corrector iterations it took,
    the residual's evaluation at u (``data``), what the residual derives from it (``info``:
    e.g. Floquet multipliers and test values) and ``kind``, '' or the bifurcation located
    there."""

    u: np.ndarray
    tangent: np.ndarray
    iterations: int
    data: object = None
    info: dict = field(default_factory=dict)
    kind: str = ""

    @property
    def s(self) -> float:
        return float(self.u[-1])

    @property
    def x(self) -> np.ndarray:
        return self.u[:-1]

    def copy(self) -> Point:
        """The same point, not marked (``kind`` '')."""
        return Point(self.u, self.tangent, self.iterations, self.data, dict(self.info))


class Residual:
    """What the engine needs of a branch: G(u) and its Jacobian at u = (x, s), Newton at a fixed
    s, the test functions of its bifurcations, and a point's statistics and stability.

    Subclasses implement :meth:`evaluate` and :meth:`solve_fixed`, and where they have more
    than folds :meth:`describe`, :meth:`detect` and :meth:`test_value`. The class attributes
    tune the corrector and the location to the cost and accuracy of each G."""

    #: Newton tolerance on max |G|
    tol: float = 1e-9
    #: corrector iterations at most
    corrector_iter: int = 8
    #: from this corrector iteration on, a Newton step longer than half the one before fails
    contraction_from: int = 2
    #: the step grows (x1.5) after at most this many corrector iterations ...
    fast_iterations: int = 2
    #: ... and shrinks (x0.7) after at least this many
    slow_iterations: int = 4
    #: |tangent s-component| below which no fold is reported
    tau_noise: float = TAU_NOISE
    #: location: bracket width in the step, relative to the step ...
    locate_h_tol: float = 1e-9
    #: ... and |test value| at which the search stops, per kind (0: by the bracket only)
    locate_g_tol: dict = {"fold": 1e-9}
    #: exceptions of :meth:`evaluate` that make the corrector fail (not the continuation)
    failures: tuple = (GeardynError,)

    def evaluate(self, u):
        """(G (N,), J = [dG/dx, dG/ds] (N, N+1), data) at u = (x, s); ``data`` is kept with the
        point. Raises one of :attr:`failures` where G cannot be evaluated."""
        raise NotImplementedError

    def solve_fixed(self, x0, s):
        """Newton at the fixed parameter s from x0: (u, G, J, data, iterations) or None."""
        raise NotImplementedError

    def describe(self, data) -> dict:
        """What a point derives from its evaluation (kept as ``Point.info``)."""
        return {}

    def where(self, s: float) -> str:
        """The parameter at s for messages, e.g. ``omega = 1.2``."""
        return f"s = {s:.8g}"

    # ---- bifurcations ----
    def detect(self, a: Point, b: Point) -> list[str]:
        """The bifurcation kinds between consecutive points a and b: here folds (the
        s-component of the tangent changes sign, and is not zero up to :attr:`tau_noise`)."""
        ta, tb = float(a.tangent[-1]), float(b.tangent[-1])
        if ta * tb < 0 and min(abs(ta), abs(tb)) > self.tau_noise:
            return ["fold"]
        return []

    def test_value(self, p: Point, kind: str) -> float:
        """The test function of ``kind`` at p, zero at the bifurcation."""
        if kind == "fold":
            return float(p.tangent[-1])
        raise ValueError(f"unknown bifurcation kind {kind!r}")

    def nearest(self, a: Point, b: Point, kind: str) -> Point:
        """Where the test function does not bracket a zero: the better of the two points."""
        ga, gb = (abs(self.test_value(p, kind)) for p in (a, b))
        return b if (np.isfinite(gb) and not gb >= ga) or not np.isfinite(ga) else a

    def accept(self, p: Point, kind: str) -> bool:
        """Whether the located point p is a bifurcation of ``kind`` after all."""
        return True

    # ---- what a point is ----
    def statistics(self, p: Point) -> dict:
        """y_max, y_min, y_rms ... of the orbit at p."""
        raise NotImplementedError

    def stable(self, p: Point):
        """Whether the orbit at p is stable (None where the residual cannot tell)."""
        return None


def illinois_on_step(evaluate, h_b: float, g_lo: float, g_hi: float, *, max_iter: int = 30,
                     h_tol: float, g_tol: float = 0.0):
    """Illinois-modified regula falsi for the zero of a test function g along a predictor step
    h in (0, h_b), with g(0) = ``g_lo`` and g(h_b) = ``g_hi`` of opposite signs.

    ``evaluate(h)`` corrects the predictor at h and returns ``(g, point)``, or None when the
    corrector fails (the search stops). Stops when the bracket is narrower than ``h_tol`` or
    |g| <= ``g_tol``. Returns the last corrected point, or None if none was corrected."""
    lo, hi = 0.0, h_b
    glo, ghi = g_lo, g_hi
    best = None
    side = 0
    for _ in range(max_iter):
        h = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < h < hi):
            h = 0.5 * (lo + hi)
        r = evaluate(h)
        if r is None:
            break
        gc, best = r
        if gc * ghi > 0:
            hi, ghi = h, gc
            if side == -1:
                glo *= 0.5
            side = -1
        else:
            lo, glo = h, gc
            if side == 1:
                ghi *= 0.5
            side = 1
        if hi - lo < h_tol or abs(gc) <= g_tol:
            break
    return best


@dataclass(frozen=True)
class TraceProgress:
    """Where :meth:`Engine.trace` is, as its ``progress`` callback gets it: the points of the
    branch so far (located bifurcations included), the normalised parameter s of the last one,
    the arclength step tried next and the corrector failures so far."""

    points: int
    s: float
    step: float
    failures: int


def _angle_cos(a, b) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


class Engine:
    """Pseudo-arclength continuation of one :class:`Residual` (module docstring).

    Parameters
    ----------
    residual : Residual
    min_step, max_step : float
        Arclength step bounds in the norm of u = (x, s).
    max_param_step : float, optional
        Largest change of s in one step (default: ``max_step``).
    max_angle_deg : float
        Largest turn of the tangent between two points before the step is halved.
    max_points : int
        Points at most (located bifurcations included).
    detect : bool
        Watch the test functions between points.
    locate : bool
        Locate what is detected (otherwise the next point is marked).
    """

    def __init__(self, residual: Residual, *, min_step: float, max_step: float,
                 max_param_step: float | None = None, max_angle_deg: float = 20.0,
                 max_points: int = 3000, detect: bool = True, locate: bool = True):
        self.residual = residual
        self.min_step, self.max_step = float(min_step), float(max_step)
        self.max_param_step = self.max_step if max_param_step is None else float(max_param_step)
        self.max_angle_deg = float(max_angle_deg)
        self.max_points = int(max_points)
        self.detect, self.locate = bool(detect), bool(locate)
        self.corrector_failures = 0
        #: how the last :meth:`trace` ended: ``end`` / ``start`` (it left the range at s = 1 /
        #: s = 0), ``closed`` (back at its first point), ``check`` (``stop_check``),
        #: ``max_points`` or ``min_step`` (stopped short, :data:`STOPPED_SHORT`)
        self.stop_kind = ""

    # ---- points ----
    @staticmethod
    def tangent(J, t_ref) -> np.ndarray:
        """The unit null vector t of J (N, N+1) with t_ref . t > 0."""
        A = np.vstack([J, t_ref[None, :]])
        rhs = np.zeros(A.shape[0])
        rhs[-1] = 1.0
        t = solve_or_lstsq(A, rhs)
        return t / np.linalg.norm(t)

    def point(self, u, J, data, iterations: int, *, t_ref=None, tangent=None) -> Point:
        """A :class:`Point` at u from its evaluation (J, data): the tangent oriented by
        ``t_ref`` (default: increasing s), or the ``tangent`` given."""
        if tangent is None:
            if t_ref is None:
                t_ref = np.zeros(np.size(u))
                t_ref[-1] = 1.0
            tangent = self.tangent(J, t_ref)
        return Point(np.asarray(u, dtype=float), tangent, iterations, data,
                     self.residual.describe(data))

    def point_at(self, u, *, t_ref=None, tangent=None, iterations: int = 0) -> Point:
        """Evaluate the residual at u (on the branch) and make it a :class:`Point`."""
        _, J, data = self.residual.evaluate(np.asarray(u, dtype=float))
        return self.point(u, J, data, iterations, t_ref=t_ref, tangent=tangent)

    def solve_fixed(self, x0, s, t_ref=None) -> Point | None:
        """Newton at the fixed parameter s from x0, as a :class:`Point` (None if it fails)."""
        r = self.residual.solve_fixed(x0, s)
        if r is None:
            return None
        u, _, J, data, its = r
        return self.point(u, J, data, its, t_ref=t_ref)

    def correct(self, u_pred, t_ref, max_iter: int | None = None) -> Point | None:
        """Newton on [G(u); t_ref . (u - u_pred)] = 0 from u_pred: a :class:`Point` with the
        tangent oriented by t_ref, or None when it does not converge."""
        res_ = self.residual
        max_iter = res_.corrector_iter if max_iter is None else max_iter
        u = np.array(u_pred, dtype=float)
        step_prev = math.inf
        for it in range(max_iter + 1):
            try:
                G, J, data = res_.evaluate(u)
            except res_.failures:
                return None
            res = float(np.max(np.abs(G)))
            if not np.isfinite(res):
                return None
            if res <= res_.tol:
                try:
                    return self.point(u, J, data, it, t_ref=t_ref)
                except np.linalg.LinAlgError:
                    return None
            if it == max_iter:
                return None
            A = np.vstack([J, t_ref[None, :]])
            rhs = -np.append(G, t_ref @ (u - u_pred))
            try:
                du = solve_or_lstsq(A, rhs)
            except np.linalg.LinAlgError:
                return None
            nrm = float(np.linalg.norm(du))
            if it >= res_.contraction_from and nrm > 0.5 * step_prev:  # no contraction
                return None
            step_prev = nrm
            u = u + du
        return None

    # ---- the loop ----
    def trace(self, first: Point, ds0: float, s_bounds=(0.0, 1.0), stop_check=None,
              progress=None):
        """Follow the branch from ``first`` along its tangent. Returns (points, stop reason);
        :attr:`stop_kind` says how it ended.

        ``stop_check(points, n_before)``, called after each accepted step with the number of
        points before it, returns a reason to stop (the points may be trimmed) or None.
        ``progress(TraceProgress)`` is called at the start, after each accepted step and after
        each failed corrector (the library prints nothing itself)."""
        res_ = self.residual
        pts = [first]
        ds = ds0
        travelled = 0.0
        ds_min, ds_max = self.min_step, self.max_step
        cmin = math.cos(math.radians(self.max_angle_deg))
        lo, hi = s_bounds
        stop = f"reached max_points = {self.max_points}"
        self.stop_kind = "max_points"

        def report(step):
            if progress is not None:
                progress(TraceProgress(len(pts), pts[-1].s, float(step), self.corrector_failures))

        report(ds)
        while len(pts) < self.max_points:
            a = pts[-1]
            # at most max_param_step of the (normalised) parameter per step
            ds = min(ds, self.max_param_step / max(abs(float(a.tangent[-1])), 1e-12), ds_max)
            ds = max(ds, ds_min)
            b = self.correct(a.u + ds * a.tangent, a.tangent)
            bad = b is None
            if not bad:
                dist = float(np.linalg.norm(b.u - a.u))
                bad = _angle_cos(a.tangent, b.tangent) < cmin or dist > 3 * ds
                if bad and ds <= 4 * ds_min:
                    bad = False  # accept at the smallest steps (a sharp corner, e.g. grazing)
            if bad:
                self.corrector_failures += 1
                ds *= 0.5
                report(ds)
                if ds < ds_min:
                    stop = (f"step size fell below min_step = {ds_min:g} at "
                            f"{res_.where(a.s)} (the corrector did not converge)")
                    self.stop_kind = "min_step"
                    break
                continue
            if not (lo <= b.s <= hi):
                # end exactly on the boundary crossed: Newton at the fixed parameter
                sb = hi if b.s > hi else lo
                frac = (sb - a.s) / (b.s - a.s)
                xg = a.x + frac * (b.x - a.x)
                end = self.solve_fixed(xg, sb, t_ref=a.tangent)
                if end is not None:
                    self._append(pts, end, (sb - a.s) / a.tangent[-1]
                                 if a.tangent[-1] != 0 else ds)
                stop = f"left the range at {res_.where(sb)}"
                self.stop_kind = "end" if sb == hi else "start"
                report(ds)
                break
            n_before = len(pts)
            self._append(pts, b, ds)
            if stop_check is not None:
                why = stop_check(pts, n_before)
                if why:
                    stop = why
                    self.stop_kind = "check"
                    report(ds)
                    break
            travelled += float(np.linalg.norm(b.u - a.u))
            if travelled > 10 * ds_max and len(pts) > 10 and \
                    float(np.linalg.norm(b.u - first.u)) < 0.75 * ds and \
                    float(b.tangent @ first.tangent) > 0:
                stop = (f"closed loop: back at the first point after {len(pts)} points "
                        f"({res_.where(b.s)})")
                self.stop_kind = "closed"
                report(ds)
                break
            if b.iterations <= res_.fast_iterations:
                ds = min(1.5 * ds, ds_max)
            elif b.iterations >= res_.slow_iterations:
                ds = max(0.7 * ds, ds_min)
            report(ds)
        return pts, stop

    # ---- bifurcations ----
    def locate_on_step(self, a: Point, b: Point, h_b: float, kind: str) -> Point:
        """The point of ``kind`` between a and b: regula falsi (Illinois) on the predictor step
        h in (0, h_b) from a for the zero of the residual's test function (a new, unmarked
        point; the better end point where the search cannot start)."""
        res_ = self.residual
        ga, gb = res_.test_value(a, kind), res_.test_value(b, kind)
        if not (np.isfinite(ga) and np.isfinite(gb) and ga * gb < 0):
            return res_.nearest(a, b, kind).copy()

        def evaluate(h):
            c = self.correct(a.u + h * a.tangent, a.tangent)
            return None if c is None else (res_.test_value(c, kind), c)

        found = illinois_on_step(evaluate, h_b, ga, gb, max_iter=LOCATE_ITER,
                                 h_tol=res_.locate_h_tol * max(h_b, 1e-12),
                                 g_tol=res_.locate_g_tol.get(kind, 0.0))
        return found if found is not None else (b if abs(gb) < abs(ga) else a).copy()

    def _append(self, pts, b: Point, h_b: float) -> None:
        """Append b to the branch, after the bifurcation points between the last point and b."""
        a = pts[-1]
        found = []
        for kind in (self.residual.detect(a, b) if self.detect else []):
            if self.locate and 0 < h_b:
                c = self.locate_on_step(a, b, h_b, kind)
                if not self.residual.accept(c, kind):
                    continue
            else:
                c = b.copy()
            c.kind = kind
            found.append(c)
        # order the located points along the branch (projection on a's tangent)
        found.sort(key=lambda c: float(a.tangent @ (c.u - a.u)))
        pts.extend(found)
        pts.append(b)
