"""Harmonic balance with the alternating frequency-time method (AFT): periodic orbits as Fourier
series, a second way to the branches that :mod:`.shooting` / :mod:`.continuation` find.

The equations are those of the assembled system (:class:`~geardyn.model.system.GearSystem`,
see its module docstring), not written again here: any system with **one mesh** (the seed's
pair, or a ``[train]`` with one mesh and any lateral supports, shafts and rotors). A period-n
orbit is written as truncated Fourier series in the base frequency W = 2 pi / (n T)
(T = 2 pi ref_cycles / w_bar the common period of the excitations; W = w_bar / n for the pair)
of the n_dof displacements z (the system's DOFs, in its order)::

    z(t) = a_0 + sum_{k=1..H} a_k cos(k W t) + b_k sin(k W t)

The system's equations in second-order form, row by row (F_m = k_m(t) f(y_m) + 2 xi_m y_m' the
mesh force, F_s = z_s + 2 xi_s z_s' the shaft forces, s(t) the friction sign)::

    lateral i:  z_i'' + 2 xi_i z_i' + k_i z_i - (N[m, i] + s mu FR[m, i]) F_m = 0
    edge e:     z_e'' - sum_i G[e, i] z_i'' - sum_e' H[e, e'] F_e' = f_e(t)

(f_e: the load, the mesh's error forcing -e''/b and the torque harmonics) are split into

* a linear part M z'' + C z' + K z: M = I with -G in the edge rows' lateral columns; the
  supports; the shafts (-H[e, s] (z_s + 2 xi_s z_s') in K and C); and the mesh in contact at
  mean stiffness and friction sign +1 (F_m -> y + 2 xi_m y'), the damping factors of 2
  included. In the frequency domain it is the block matrix L(w) = M (x) (W D)^2 + C (x) W D +
  K (x) I (D: d/dphase on the real coefficients), exact;
* the rest, r(t) = b(s) F_m - b(+1) (y + 2 xi_m y') - f(t), where b(s) says how the mesh force
  enters each row: b_r(s) = -(N[m, r] + s mu FR[m, r]) in the lateral rows, -H[e, m] in the edge
  rows (for the pair b(s) = (-s mu k25, k25, s mu k45, -k45, 1), the seed's Eq. (9)): the dead
  zone, the stiffness fluctuation, the friction reversal and the forcing. AFT: the coefficients
  of y go to N_t >= 4 (2H + 1) equally spaced times of the period n T by the inverse (real)
  Fourier transform, r is evaluated there (the :class:`~geardyn.model.system.MeshLaw`'s own
  methods), and transformed back (the discrete projection onto the same harmonics).

The residual R(X) = L X + Gamma^+ r(Gamma X) (X: the n_dof (2H + 1) coefficients) is solved by
Newton's method with the **analytic AFT Jacobian**: dr/dy = b(s) k(t) f'(y) - b(+1) with the
piecewise slope f' (1 in contact, g in the gap), dr/dy' = 2 xi_m (b(s) - b(+1)), so
J = L + Gamma^+ diag(dr/dy) Gamma + W Gamma^+ diag(dr/dy') Gamma D (in the y column of blocks).
It is the exact derivative of the discrete residual except where a grid time sits exactly on
|y| = 1.

**Quadrature correction at the kinks.** The projection back to the coefficients is the
trapezoidal rule of r(t) cos(k W t) over the period, spectrally accurate for smooth r but only
O(h^2) (h = 2 pi / N_t) where r has a kink (f's slope jump at a crossing of |y| = 1) and O(h) at
a jump (the friction reversal). The error of each event is known in closed form
(Euler-Maclaurin for piecewise smooth periodic integrands): (h^2/2) Delta B2(theta) for a slope
jump Delta, -h J (theta - 1/2) for a jump J, theta the event's place in its grid interval. The
crossings are located on the series (Newton from the interpolated grid values) and these terms
added, with their derivatives in the Jacobian. Without them (``correction=False``) the grid error
~ N_t^-2 dominates the truncation error from H ~ 16 on at N_t = 4 (2H + 1), and the discrete
residual is only piecewise smooth in X (each grid point crossing |y| = 1 bends it), which puts
spurious small folds on the branch near the real ones.

:func:`hb_branch` follows a branch in w_bar with the continuation engine of :mod:`.engine`, the
one the shooting branches use (:class:`HBResidual`): unknowns (X, s),
s = (w - start) / (stop - start), tangent = null vector of [J, dR/ds] (dR/ds analytic),
corrector Newton on [R; t . (u - u_pred)] = 0, folds located where the s-component of the
tangent changes sign (by the same regula falsi on the step as the shooting folds).

The statistics y_max, y_min, y_rms are taken on the same samples as the shooting orbits: the
Fourier series of the mesh deflection y evaluated at t_bar = j T / M, j = 1 .. n M, with M =
samples_per_period times the cycles of the fastest excitation per T (one for the pair).

A system with several meshes is refused (:class:`~geardyn.errors.ConfigError`): the mesh law,
its kinks and friction jumps are handled for one mesh; shooting covers any train.

Stability is not computed here (no Hill's method): use the shooting orbit for the Floquet
multipliers (:meth:`HBSolution.state` is a good Newton guess for :func:`.find_orbit`).
See ``docs/continuation.md``, section "Harmonic balance (AFT)".
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import settings
from ..errors import ConfigError, GeardynError
from ..model import operating_point
from ..model.system import GearSystem, as_system
from ..model.params import Model
from .engine import Engine, Residual
from .output import SavedResult, provenance, series_variables, write_series_csv

DEFAULT_HARMONICS = settings.HB["harmonics"]
DEFAULT_TOL = settings.HB["tol"]
DEFAULT_MAX_ITER = settings.HB["max_iter"]
DEFAULT_SAMPLES = settings.HB["samples"]
DEFAULT_MAX_STEP = settings.HB["max_step"]
DEFAULT_MAX_PARAM_STEP = settings.HB["max_param_step"]
DEFAULT_MIN_STEP = settings.HB["min_step"]
DEFAULT_MAX_POINTS = settings.HB["max_points"]
CORRECTOR_ITER = 10


# ---- the discretised system ---------------------------------------------------------------------
def _trig_matrix(phase: np.ndarray, H: int) -> np.ndarray:
    """Gamma (len(phase), 2H+1): columns 1, cos(k phase), sin(k phase), k = 1..H."""
    k = np.arange(1, H + 1)
    G = np.empty((phase.size, 2 * H + 1))
    G[:, 0] = 1.0
    G[:, 1::2] = np.cos(np.outer(phase, k))
    G[:, 2::2] = np.sin(np.outer(phase, k))
    return G


def _derivative_matrix(H: int) -> np.ndarray:
    """D (2H+1, 2H+1): d/dphase on [a0, a1, b1, ...] (a_k cos + b_k sin -> k b_k cos - k a_k sin)."""
    D = np.zeros((2 * H + 1, 2 * H + 1))
    for k in range(1, H + 1):
        D[2 * k - 1, 2 * k] = k
        D[2 * k, 2 * k - 1] = -k
    return D


def coefficients_from_samples(x: np.ndarray, H: int) -> np.ndarray:
    """Real Fourier coefficients [a0, a1, b1, ..., aH, bH] of samples ``x`` (..., N) taken at
    the N equally spaced phases 2 pi j / N, j = 0..N-1 (the discrete projection, N > 2H)."""
    x = np.asarray(x, dtype=float)
    N = x.shape[-1]
    if N <= 2 * H:
        raise ConfigError(f"{N} samples cannot carry {H} harmonics (need more than {2 * H})")
    c = np.fft.rfft(x, axis=-1) / N
    out = np.empty(x.shape[:-1] + (2 * H + 1,))
    out[..., 0] = c[..., 0].real
    out[..., 1::2] = 2 * c[..., 1:H + 1].real
    out[..., 2::2] = -2 * c[..., 1:H + 1].imag
    return out


def one_mesh_system(system) -> GearSystem:
    """The :class:`GearSystem` of ``system`` (anything :func:`as_system` takes), refused with one
    line unless it has exactly one mesh (what harmonic balance covers)."""
    sysm = as_system(system)
    if len(sysm.meshes) != 1:
        names = ", ".join(sysm.mesh_names)
        label = system.name if isinstance(system, Model) else sysm.label
        raise ConfigError(f"harmonic balance covers one-mesh systems; '{label}' has "
                          f"{len(sysm.meshes)} meshes ({names}): for trains with several meshes "
                          "use shooting (geardyn.find_orbit / continue_orbit)")
    return sysm


class HBSystem:
    """The harmonic-balance residual of one system for period-n orbits with ``harmonics`` = H
    harmonics of W = 2 pi / (n T) on an AFT grid of ``nt`` times.

    ``system``: a one-mesh :class:`~geardyn.model.system.GearSystem`, a case
    (:class:`~geardyn.model.params.Model`) or the pair's NondimensionalParams. The matrices M, C, K
    (n_dof, n_dof) and the mesh-force vector :meth:`b_vector` are built from its fields (module
    docstring)."""

    def __init__(self, system, period: int = 1, harmonics: int = DEFAULT_HARMONICS,
                 nt: int | None = None, corrected: bool = True):
        sysm = one_mesh_system(system)
        if not (isinstance(period, (int, np.integer)) and period >= 1):
            raise ConfigError(f"period must be a whole number >= 1, got {period!r}")
        if not (isinstance(harmonics, (int, np.integer)) and harmonics >= 1):
            raise ConfigError(f"harmonics must be a whole number >= 1, got {harmonics!r}")
        H = int(harmonics)
        fastest = int(period) * sysm.max_cycles
        if H < fastest:
            raise ConfigError(f"harmonics = {H} cannot carry the excitation: its fastest "
                              f"component is harmonic {fastest} of 2 pi / (n T) (period n = "
                              f"{int(period)}, {sysm.max_cycles} cycles per T); give harmonics "
                              f">= {fastest}")
        nt_min = 4 * (2 * H + 1)
        if nt is None:
            nt = nt_min
        if not (isinstance(nt, (int, np.integer)) and nt >= nt_min):
            raise ConfigError(f"nt (AFT time points) must be a whole number >= 4 (2H + 1) = "
                              f"{nt_min}, got {nt!r}")
        self.system = sysm
        self.mesh = mesh = sysm.meshes[0]
        self.n = n = sysm.n_dof
        self.ym = mesh.dof                       # the mesh deflection's DOF (row/column)
        self.period, self.H, self.nt = int(period), H, int(nt)
        #: W = omega / cycles: T spans ref_cycles reference-mesh cycles, the series n T
        self.cycles = self.period * sysm.ref_cycles
        #: mesh cycles over n T (the mesh phase is w_m t + psi = n_mesh tau + psi)
        self.n_mesh = self.period * mesh.cycles
        self.corrected = bool(corrected)
        self.m = 2 * H + 1
        self.size = n * self.m
        self.phase = 2 * math.pi * np.arange(self.nt) / self.nt   # W t over one period n T
        self.G = _trig_matrix(self.phase, H)                     # (nt, m) inverse transform
        w = np.full(self.m, 2.0 / self.nt)
        w[0] = 1.0 / self.nt
        self.Gp = (self.G * w).T                                 # (m, nt) forward (projection)
        self.D = _derivative_matrix(H)
        self.GD = self.G @ self.D
        self.g = mesh.gap_ratio
        # how the mesh force enters each row: b(s) = bn + s bf
        nl = len(sysm.lateral)
        Nm = np.asarray(sysm.N, float).reshape(len(sysm.meshes), nl)[0]
        FRm = np.asarray(sysm.FR, float).reshape(len(sysm.meshes), nl)[0]
        Hs = np.asarray(sysm.H, float).reshape(len(sysm.edges), len(sysm.edges))
        Gs = np.asarray(sysm.G, float).reshape(len(sysm.edges), nl)
        em = sysm.edge_position(mesh.dof)
        self._bn = np.zeros(n)
        self._bf = np.zeros(n)
        for i, dof in enumerate(sysm.lateral):
            self._bn[dof] = -Nm[i]
            self._bf[dof] = -(mesh.mu * FRm[i])
        for e, dof in enumerate(sysm.edges):
            self._bn[dof] = -Hs[e, em]
        # linear part: supports, shafts, and the mesh in contact (mean stiffness, sign +1)
        b0 = self.b_vector(1.0)
        self.b0 = b0
        self.M = np.eye(n)
        self.C = np.zeros((n, n))
        self.K = np.zeros((n, n))
        for i, dof in enumerate(sysm.lateral):
            self.C[dof, dof] = 2 * sysm.xi_lat[i]
            self.K[dof, dof] = sysm.k_lat[i]
        for e, dof in enumerate(sysm.edges):
            for i, ldof in enumerate(sysm.lateral):
                self.M[dof, ldof] -= Gs[e, i]
            for shaft in sysm.shafts:
                es = sysm.edge_position(shaft.dof)
                self.K[dof, shaft.dof] -= Hs[e, es]
                self.C[dof, shaft.dof] -= 2 * shaft.xi * Hs[e, es]
        self.C[:, self.ym] += 2 * mesh.xi * b0
        self.K[:, self.ym] += b0
        self._A = (np.kron(self.M, self.D @ self.D), np.kron(self.C, self.D),
                   np.kron(self.K, np.eye(self.m)))
        self._grid_cache = {}

    # ---- pieces ----
    def b_vector(self, s):
        """b(s) (n_dof,) or (n_dof, len(s)): how the mesh force enters each row (s: friction
        sign): -(N[m, r] + s mu FR[m, r]) in the lateral rows, -H[e, m] in the edge rows."""
        s = np.asarray(s, dtype=float)
        if s.ndim == 0:
            return self._bn + float(s) * self._bf
        return self._bn[:, None] + s[None, :] * self._bf[:, None]

    def _times(self, phase, omega: float):
        """t_bar and the mesh frequency w_m at the phases W t = ``phase``."""
        return (np.asarray(phase, dtype=float) * self.cycles / omega,
                self.system.mesh_omega(0, omega))

    def forcing(self, phase, omega: float, error_only: bool = False):
        """k(t)/k_m, the forcing f (n_dof, len(phase)) of every row and the friction sign at the
        phases W t = ``phase`` (w_bar = ``omega``). f: zero in the lateral rows; in the edge rows
        the load, the mesh's error forcing -e''/b and the torque harmonics (with
        ``error_only``: the error forcing alone)."""
        sysm, mesh = self.system, self.mesh
        t, wm = self._times(phase, omega)
        k = mesh.stiffness_ratio(t, wm)
        s = mesh.friction_sign(t, wm)
        F = np.zeros((self.n,) + t.shape)
        if not error_only:
            for e, dof in enumerate(sysm.edges):
                F[dof] = sysm.load[e]
        F[self.ym] += mesh.error_forcing(t, wm)
        if not error_only:
            for tq in sysm.torques:
                c = np.cos(omega * (tq.cycles / sysm.ref_cycles) * t + tq.phase)
                for e, dof in enumerate(sysm.edges):
                    if tq.amplitude[e] != 0.0:
                        F[dof] += tq.amplitude[e] * c
        return k, F, s

    def _k_and_sign(self, tau: float, omega: float):
        """k(t)/k_m and the friction sign at one phase ``tau`` (the events' corrections)."""
        t, wm = self._times(np.array([tau]), omega)
        return float(self.mesh.stiffness_ratio(t, wm)[0]), float(self.mesh.friction_sign(t, wm)[0])

    def _k_dphase(self, tau: float, omega: float) -> float:
        """d k(t)/k_m / d phase at the phase ``tau``."""
        mesh = self.mesh
        t, wm = self._times(tau, omega)
        return float(sum(-a * h * self.n_mesh * math.sin(h * wm * float(t) + (h * mesh.psi + ph))
                         for h, a, ph in mesh.stiffness))

    def grid(self, omega: float):
        """k(t)/k_m, the forcing, friction sign and b(s) on the AFT grid at w_bar = ``omega``
        (and the friction jumps)."""
        hit = self._grid_cache.get(omega)
        if hit is not None:
            return hit
        k, F, s = self.forcing(self.phase, omega)
        Ferr = self.forcing(self.phase, omega, error_only=True)[1][self.ym]
        out = (k, F, s, self.b_vector(s), self._friction_jumps(s), Ferr)
        if len(self._grid_cache) > 64:
            self._grid_cache.clear()
        self._grid_cache[omega] = out
        return out

    def _friction_jumps(self, s_grid):
        """Jumps of the friction sign (reversing friction) as (phase, theta, db) per jump:
        db = b(s+) - b(s-), theta = position in its grid interval in (0, 1] when the grid point
        on the jump sampled the right limit, [0, 1) otherwise. The sign is +1 for mesh phases
        w_m t + psi (mod 2 pi) below the pitch phase, -1 above."""
        mesh = self.mesh
        two_pi = 2 * math.pi
        pitch = mesh.pitch_phase % two_pi
        if mesh.friction != "reversing" or pitch == 0.0 or mesh.mu == 0.0:
            return []
        h = two_pi / self.nt
        dbp = self.b_vector(-1.0) - self.b_vector(1.0)   # at the pitch point: +1 -> -1
        out = []
        for mm in range(self.n_mesh):
            for mesh_phase, db, s_right in ((pitch, dbp, -1.0), (0.0, -dbp, 1.0)):
                tau = (two_pi * mm + (mesh_phase - mesh.psi) % two_pi) / self.n_mesh
                u = tau / h
                j = int(math.floor(u + 1e-9))
                theta = u - j
                if abs(theta) < 1e-9:   # on a grid point: which side did the grid sample?
                    theta = 1.0 if s_grid[j % self.nt] == s_right else 0.0
                out.append((tau, theta, db))
        return out

    def _kinks(self, Y, y):
        """Crossings of |y| = 1 between grid points: (phase, theta, level, y_phase, row, drow)
        with y_phase = dy/dphase there and row, drow = Gamma, Gamma D at the crossing."""
        h = 2 * math.pi / self.nt
        out = []
        DY = self.D @ Y
        for level in (1.0, -1.0):
            out_side = (y > 1.0) if level > 0 else (y < -1.0)
            idx = np.nonzero(out_side != np.roll(out_side, -1))[0]
            for j in idx:
                d0, d1 = y[j] - level, y[(j + 1) % self.nt] - level
                theta = d0 / (d0 - d1) if d0 != d1 else 0.5
                for _ in range(3):   # Newton on the series from the linear interpolation
                    row = _trig_matrix(np.array([(j + theta) * h]), self.H)[0]
                    val, slope = row @ Y - level, row @ DY
                    if slope == 0.0:
                        break
                    theta = min(max(theta - val / (slope * h), 0.0), 1.0)
                tau = (j + theta) * h
                row = _trig_matrix(np.array([tau]), self.H)[0]
                drow = row @ self.D
                out.append((tau, theta, level, float(drow @ Y), row, drow))
        return out

    def linear_matrix(self, omega: float) -> np.ndarray:
        """L(w) = M (x) (W D)^2 + C (x) W D + K (x) I, W = 2 pi / (n T)."""
        W = omega / self.cycles
        A2, A1, A0 = self._A
        return (W * W) * A2 + W * A1 + A0

    def _linear_times(self, X, omega, dw: bool = False):
        """L(w) X, or with ``dw`` dL/dw X, without building L."""
        W = omega / self.cycles
        Xm = X.reshape(self.n, self.m)
        XD = Xm @ self.D.T
        XDD = XD @ self.D.T
        if dw:
            return ((2 * W * W) * (self.M @ XDD) + W * (self.C @ XD)).reshape(-1) / omega
        return ((W * W) * (self.M @ XDD) + W * (self.C @ XD) + self.K @ Xm).reshape(-1)

    def _mesh_coefficients(self, X):
        return X[self.ym * self.m:(self.ym + 1) * self.m]

    def _time_domain(self, X, omega):
        W = omega / self.cycles
        k, F, s, b, jumps, Ferr = self.grid(omega)
        Y = self._mesh_coefficients(X)
        y = self.G @ Y
        yd = W * (self.GD @ Y)
        xi = self.mesh.xi
        Fmesh = k * self.mesh.dead_zone(y) + 2 * xi * yd
        b0 = self.b0[:, None]
        r = b * Fmesh - b0 * (y + 2 * xi * yd)
        r -= F
        return Y, y, yd, k, Ferr, b, r, jumps

    def _corrections(self, Y, y, omega, jumps, jacobian):
        """Quadrature corrections of the projection (Euler-Maclaurin for piecewise smooth
        periodic integrands): at a kink of r (a crossing of |y| = 1, slope jump Delta of
        r phi_k in the phase) the grid sum misses (h^2 / 2) Delta B2(theta); at a jump J (the
        friction reversal) it misses -h J (theta - 1/2) + (h^2 / 2) J' B2(theta), J' the jump of
        the slope there; theta: the event's place in its grid
        interval, B2(x) = x^2 - x + 1/6. Returns the (n_dof, m) residual correction, its
        (n_dof, m, m) derivative with respect to y's coefficients, and its (n_dof, m) derivative
        in w."""
        n = self.n
        h = 2 * math.pi / self.nt
        wk = np.full(self.m, 1.0 / math.pi)
        wk[0] = 0.5 / math.pi
        W = omega / self.cycles
        g, xi = self.g, self.mesh.xi
        dR = np.zeros((n, self.m))
        dRw = np.zeros((n, self.m))
        dJ = np.zeros((n, self.m, self.m)) if jacobian else None
        if g < 1.0:
            for tau, th, level, ytau, row, drow in self._kinks(Y, y):
                kc, sc = self._k_and_sign(tau, omega)
                bc = self.b_vector(sc) * (1.0 - g) * level
                phi = (0.5 * h * h) * wk * row
                B2 = th * th - th + 1.0 / 6.0
                dR += np.outer(bc * (kc * abs(ytau) * B2), phi)
                if jacobian and ytau != 0.0:
                    # d/dY of phi(tau_c) k(tau_c) |y'(tau_c)| B2(theta_c), tau_c moving with
                    # dtau_c/dY = -row / y'(tau_c)
                    sg = math.copysign(1.0, ytau)
                    ytt = float(drow @ self.D @ Y)
                    dk = self._k_dphase(tau, omega)
                    dphi = (0.5 * h * h) * wk * drow
                    a = np.outer(phi, kc * sg * (B2 * drow - (2 * th - 1) * row / h))
                    a -= B2 * np.outer(sg * (dphi * kc + phi * dk) + phi * kc * ytt
                                       / abs(ytau), row)
                    dJ += bc[:, None, None] * a[None]
        for tau, th, db in jumps:
            row = _trig_matrix(np.array([tau]), self.H)[0]
            drow = row @ self.D
            ddrow = drow @ self.D
            yc, ytau, ytt = float(row @ Y), float(drow @ Y), float(ddrow @ Y)
            kc = self._k_and_sign(tau, omega)[0]
            dk = self._k_dphase(tau, omega)
            fc = yc - (1.0 - g) * min(max(yc, -1.0), 1.0)
            sl = 1.0 if abs(yc) > 1.0 else g
            Fm_c = kc * fc + 2 * xi * W * ytau
            dFm_c = dk * fc + kc * sl * ytau + 2 * xi * W * ytt     # d Fmesh / d phase
            # jump J = db Fmesh phi: -h J B1(theta); its slope jump db (Fmesh phi)': h^2/2 B2
            c1 = (-h * (th - 0.5)) * wk * row
            c2 = (0.5 * h * h * (th * th - th + 1.0 / 6.0)) * wk
            dR += np.outer(db, Fm_c * c1 + c2 * (dFm_c * row + Fm_c * drow))
            dRw += np.outer(db, (2 * xi / self.cycles) * (ytau * c1 + c2 * (ytt * row
                                                                            + ytau * drow)))
            if jacobian:
                vF = kc * sl * row + 2 * xi * W * drow                  # d Fmesh / dY
                vdF = dk * sl * row + kc * sl * drow + 2 * xi * W * ddrow
                a = np.outer(c1 + c2 * drow, vF) + np.outer(c2 * row, vdF)
                dJ += db[:, None, None] * a[None]
        return dR, dJ, dRw

    def residual(self, X, omega: float, jacobian: bool = True):
        """R(X) (n_dof m,) and, if ``jacobian``, dR/dX (n_dof m, n_dof m)."""
        X = np.asarray(X, dtype=float)
        W = omega / self.cycles
        Y, y, yd, k, _, b, r, jumps = self._time_domain(X, omega)
        b0 = self.b0[:, None]
        R = self._linear_times(X, omega) + (r @ self.Gp.T).reshape(-1)
        if self.corrected:
            cR, cJ, _ = self._corrections(Y, y, omega, jumps, jacobian)
            R += cR.reshape(-1)
        if not jacobian:
            return R, None
        L = self.linear_matrix(omega)
        dr_dy = b * (k * self.mesh.dead_zone_slope(y)) - b0      # (n_dof, nt)
        dr_dyd = 2 * self.mesh.xi * (b - b0)          # (n_dof, nt), zero with constant friction
        J = L
        cols = slice(self.ym * self.m, (self.ym + 1) * self.m)
        for i in range(self.n):
            blk = 0.0
            if np.any(dr_dy[i]):
                blk = self.Gp @ (dr_dy[i][:, None] * self.G)
            if np.any(dr_dyd[i]):
                blk = blk + W * (self.Gp @ (dr_dyd[i][:, None] * self.GD))
            if self.corrected:
                blk = blk + cJ[i]
            J[i * self.m:(i + 1) * self.m, cols] += blk
        return R, J

    def omega_derivative(self, X, omega: float) -> np.ndarray:
        """dR/dw at fixed coefficients (analytic): the linear part through W, y' = W dy/dphase
        in the friction-reversal damping term, and the error forcing (h w_m)^2 e_h (k(t), the
        phases of the forcing and s are fixed functions of the phase W t; the load and the
        torque harmonics do not depend on w at a fixed phase)."""
        X = np.asarray(X, dtype=float)
        Y, y, yd, k, Ferr, b, r, jumps = self._time_domain(X, omega)
        drdw = 2 * self.mesh.xi * (b - self.b0[:, None]) * (yd / omega)
        drdw[self.ym] -= 2.0 * Ferr / omega
        out = self._linear_times(X, omega, dw=True) + (drdw @ self.Gp.T).reshape(-1)
        if self.corrected and jumps:
            out += self._corrections(Y, y, omega, jumps, False)[2].reshape(-1)
        return out

    def linear_guess(self, omega: float) -> np.ndarray:
        """The steady state of the linear part in contact on the drive flank (f = y - (1 - g)),
        at mean stiffness and friction sign +1: L X = projection of f(t) + b(+1) (1 - g)."""
        F = self.grid(omega)[1]
        rhs = F + self.b0[:, None] * (1.0 - self.g)
        return np.linalg.solve(self.linear_matrix(omega), (rhs @ self.Gp.T).reshape(-1))

    def resample(self, coeffs: np.ndarray, from_period: int = None) -> np.ndarray:
        """Coefficients (n_dof, 2H'+1) of period ``from_period`` (dividing this period) as the
        (n_dof, 2H+1) coefficients of this system (harmonic k of W' is k n/n' of W)."""
        coeffs = np.asarray(coeffs, dtype=float)
        from_period = self.period if from_period is None else int(from_period)
        if self.period % from_period:
            raise ConfigError(f"a period-{from_period} guess does not fit a period-{self.period} "
                              "orbit (its period must divide it)")
        r = self.period // from_period
        out = np.zeros((self.n, self.m))
        out[:, 0] = coeffs[:, 0]
        Hg = (coeffs.shape[1] - 1) // 2
        for k in range(1, Hg + 1):
            kk = k * r
            if kk <= self.H:
                out[:, 2 * kk - 1] = coeffs[:, 2 * k - 1]
                out[:, 2 * kk] = coeffs[:, 2 * k]
        return out

    # ---- series -> states and statistics ----
    def states(self, coeffs, omega: float, t) -> np.ndarray:
        """q(t) (len(t), n_state) from the coefficients (n_dof, 2H+1): positions and velocities
        interleaved, in the system's state order."""
        return _states(coeffs, omega / self.cycles, t)

    def stats(self, coeffs, omega: float, samples: int) -> dict:
        """Statistics of the mesh deflection on the shooting orbits' samples (``samples`` per
        shortest excitation period, as the adaptive integrator samples)."""
        samples = samples * self.system.max_cycles
        T = self.system.period(omega)
        t = np.arange(1, self.period * samples + 1) * T / samples
        return _stats(coeffs[self.ym], omega / self.cycles, t)


def _newton(sysm: HBSystem, X0, omega, tol, max_iter):
    X = np.array(X0, dtype=float)
    R, J = sysm.residual(X, omega)
    res = float(np.max(np.abs(R)))
    it = 0
    for it in range(max_iter + 1):
        if res <= tol:
            return X, R, it, True
        if it == max_iter or not np.isfinite(res):
            break
        try:
            dX = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            dX = np.linalg.lstsq(J, -R, rcond=1e-12)[0]
        lam = 1.0
        nrm = float(np.linalg.norm(R))
        for _ in range(12):
            Xt = X + lam * dX
            Rt, Jt = sysm.residual(Xt, omega)
            if np.linalg.norm(Rt) < nrm or lam < 1e-3:
                break
            lam *= 0.5
        X, R, J = Xt, Rt, Jt
        res = float(np.max(np.abs(R)))
    return X, R, it, False


# ---- solutions ----------------------------------------------------------------------------------
@dataclass
class HBSolution(SavedResult):
    """A period-n orbit from harmonic balance.

    Attributes
    ----------
    model : Model
    omega : float
        w_bar [-].
    speed_rpm : float or None
    period : int
        n: the series is in harmonics of W = 2 pi / (n T) (w_bar / n for the pair).
    harmonics : int
        H.
    nt : int
        AFT time points per period n T.
    coefficients : (n_dof, 2H+1) array
        [a0, a1, b1, ..., aH, bH] of each DOF of the system, in its order (the pair: x1, y1,
        x2, y2, y) [units of each DOF, see ``model.system.dof_units``].
    residual : float
        max |R| of the harmonic-balance equations at the solution.
    iterations : int
        Newton iterations.
    stats : dict
        y_max, y_min, y_rms, y_mean, contact_loss_fraction, back_contact_fraction of the mesh
        deflection on ``samples_per_period`` samples per period T (t = j T / samples,
        j = 1..n samples, the samples of the shooting orbits).

    Notes
    -----
    Files (:meth:`save`): hb_solution.json (:meth:`report`), hb_solution.nc
    (:meth:`to_xarray`) or hb_solution.csv (the orbit over its n periods), hb_solution.png
    (:meth:`plot`).
    """

    _stem = "hb_solution"
    _json_name = "hb_solution.json"
    _png_name = "hb_solution.png"

    model: Model
    omega: float
    speed_rpm: float | None
    period: int
    harmonics: int
    nt: int
    coefficients: np.ndarray
    residual: float
    iterations: int
    stats: dict
    options: dict = field(default_factory=dict)
    wall_time_s: float = 0.0

    @property
    def system(self) -> GearSystem:
        return self.model.system

    @property
    def mesh_period(self) -> float:
        """2 pi / w_bar: the reference mesh's period [t_bar]."""
        return 2 * math.pi / self.omega

    @property
    def period_time(self) -> float:
        """T: the common period of the excitations [t_bar] (the mesh period for the pair)."""
        return self.system.period(self.omega)

    def evaluate(self, t) -> np.ndarray:
        """States q(t) (len(t), n_state) from the series: positions and velocities interleaved
        in the system's state order (``model.system.state_names``), velocities d/dt_bar."""
        W = self.omega / (self.period * self.system.ref_cycles)
        return _states(self.coefficients, W, t)

    def state(self, t: float = 0.0) -> np.ndarray:
        """The state at t_bar = ``t`` (n_state,); at 0 it is the Poincare-section state of the
        shooting orbit (a Newton guess for :func:`geardyn.find_orbit`)."""
        return self.evaluate([t])[0]

    def series(self, samples_per_period: int = 128):
        """(t, states) over the n periods T, t = 0 .. n T inclusive."""
        n = self.period * int(samples_per_period)
        t = np.arange(n + 1) * self.period_time / samples_per_period
        return t, self.evaluate(t)

    def amplitudes(self) -> np.ndarray:
        """(n_dof, H+1): |mean| and sqrt(a_k^2 + b_k^2) of each DOF per harmonic of W."""
        c = self.coefficients
        return np.hstack([np.abs(c[:, :1]), np.hypot(c[:, 1::2], c[:, 2::2])])

    def to_dict(self) -> dict:
        return {"method": "harmonic balance (AFT)", "omega": self.omega,
                "speed_rpm": self.speed_rpm, "period": self.period, "harmonics": self.harmonics,
                "nt": self.nt, "residual": self.residual, "iterations": self.iterations,
                "coefficients": {n: self.coefficients[i].tolist() for i, n in
                                 enumerate(self.system.dof_names)},
                "state": self.state().tolist(), "stats": dict(self.stats),
                "options": dict(self.options), "wall_time_s": self.wall_time_s}

    # ---- the results' protocol (geardyn.continuation.output) ----
    def to_xarray(self, samples_per_period: int = 128):
        """The solution as an ``xarray.Dataset``: the Fourier coefficients (``dof``,
        ``coefficient``: a0, a1, b1, ..., aH, bH), each state over the n periods from the series
        (``t``, ``samples_per_period`` per period T, both ends); the provenance, the statistics
        and the settings in ``attrs``."""
        import xarray as xr
        t, q = self.series(samples_per_period)
        system = self.system
        data, coords = series_variables(system, t, q)
        data["coefficients"] = (("dof", "coefficient"), self.coefficients,
                                {"units": "units of each DOF (model.system.dof_units)",
                                 "long_name": "Fourier coefficients in harmonics of "
                                              "W = 2 pi / (n T)"})
        coords["dof"] = ("dof", list(system.dof_names))
        coords["coefficient"] = ("coefficient", _coefficient_names(self.harmonics))
        attrs = {**provenance(self.model, self.options),
                 "method": "harmonic balance (AFT)", "omega": self.omega,
                 "period": self.period, "harmonics": self.harmonics, "nt": self.nt,
                 "residual": self.residual, "iterations": self.iterations,
                 "stats_json": json.dumps(self.stats)}
        if self.speed_rpm is not None:
            attrs["speed_rpm"] = self.speed_rpm
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def write_csv(self, folder, samples_per_period: int = 128) -> list[str]:
        """hb_solution.csv in ``folder``: t and the states over the n periods (the
        coefficients are in hb_solution.json)."""
        t, q = self.series(samples_per_period)
        write_series_csv(Path(folder) / "hb_solution.csv", t, q, self.system.state_names)
        return ["hb_solution.csv"]

    def report(self) -> dict:
        """What hb_solution.json holds: :meth:`to_dict`, the case and its config."""
        return {**self.to_dict(), **provenance(self.model, json_config=False)}

    def plot(self, ax=None):
        """y over the n periods, the phase portrait y-y' and the amplitude of y per harmonic,
        into three Axes ``ax`` (default: a new Figure). Returns the Figure."""
        from ..plots.continuation import plot_hb_solution
        return plot_hb_solution(self, ax=ax)


def _coefficient_names(H: int) -> list[str]:
    return ["a0"] + [f"{c}{k}" for k in range(1, H + 1) for c in ("a", "b")]


def _states(coeffs, W, t) -> np.ndarray:
    """q(t) (len(t), 2 n_dof) from the coefficients (n_dof, 2H+1) in harmonics of W:
    positions at the even, velocities at the odd indices."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    H = (coeffs.shape[1] - 1) // 2
    G = _trig_matrix(W * t, H)
    q = np.empty((t.size, 2 * coeffs.shape[0]))
    q[:, 0::2] = G @ coeffs.T
    q[:, 1::2] = W * (G @ (_derivative_matrix(H) @ coeffs.T))
    return q


def _stats(ycoeffs, W, t) -> dict:
    """Statistics of the series ``ycoeffs`` (2H+1,) in harmonics of W at the times ``t``."""
    H = (ycoeffs.shape[0] - 1) // 2
    y = _trig_matrix(W * t, H) @ ycoeffs
    return {"y_max": float(y.max()), "y_min": float(y.min()),
            "y_rms": float(np.sqrt(np.mean(y * y))), "y_mean": float(ycoeffs[0]),
            "y_ptp": float(y.max() - y.min()),
            "contact_loss_fraction": float(np.mean(np.abs(y) <= 1.0)),
            "back_contact_fraction": float(np.mean(y < -1.0))}


def _guess_coefficients(sysm: HBSystem, omega: float, guess, samples_guess: int = None):
    """(n_dof, 2H+1) starting coefficients from ``guess``."""
    shape = f"({sysm.n}, 2H+1) coefficients (one row per DOF: {', '.join(sysm.system.dof_names)})"
    if guess is None or (isinstance(guess, str) and guess == "linear"):
        return sysm.linear_guess(omega).reshape(sysm.n, sysm.m)
    if isinstance(guess, str):
        raise ConfigError(f"unknown guess '{guess}' (give 'linear', an HBSolution, a "
                          f"PeriodicOrbit or {shape})")
    if isinstance(guess, HBSolution):
        if guess.coefficients.shape[0] != sysm.n:
            nd = guess.coefficients.shape[0]
            raise ConfigError(f"the guess is an orbit of another system ({nd} DOFs, this one "
                              f"has {sysm.n})")
        return sysm.resample(guess.coefficients, guess.period)
    from .shooting import PeriodicOrbit
    if isinstance(guess, PeriodicOrbit):
        if np.size(guess.state) != sysm.system.n_state:
            raise ConfigError(f"the guess is an orbit of another system ({np.size(guess.state)} "
                              f"states, this one has {sysm.system.n_state})")
        if sysm.period % guess.period:
            raise ConfigError(f"a period-{guess.period} orbit does not fit a period-"
                              f"{sysm.period} search (its period must divide it)")
        spp = max(64, int(math.ceil(sysm.nt / guess.period)))
        _, q = guess.series(spp)
        c = coefficients_from_samples(q[:-1, 0::2].T,
                                      min(sysm.H // (sysm.period // guess.period),
                                          (spp * guess.period - 1) // 2))
        return sysm.resample(c, guess.period)
    c = np.asarray(guess, dtype=float)
    if c.ndim != 2 or c.shape[0] != sysm.n or c.shape[1] % 2 != 1:
        raise ConfigError(f"guess coefficients must have the shape of {shape}, got {c.shape}")
    return sysm.resample(c, sysm.period)


def _resolve(model, omega=None, speed=None):
    """(Model, OperatingPoint) from the shared resolver; a case with several meshes is refused
    here, before any work."""
    model, point = operating_point.resolve(model, omega, speed)
    one_mesh_system(model)
    return model, point


def _solution(model, sysm, X, R, omega, its, samples, tol, wall, speed_rpm=None):
    c = X.reshape(sysm.n, sysm.m).copy()
    if speed_rpm is None:
        speed_rpm = model.speed_from_omega(omega)
    return HBSolution(model=model, omega=float(omega), speed_rpm=speed_rpm,
                      period=sysm.period, harmonics=sysm.H, nt=sysm.nt, coefficients=c,
                      residual=float(np.max(np.abs(R))), iterations=its,
                      stats=sysm.stats(c, omega, samples),
                      options={"method": "harmonic balance (AFT), analytic Jacobian",
                               "tol": tol, "samples_per_period": samples,
                               "correction": sysm.corrected},
                      wall_time_s=wall)


def harmonic_balance(model, omega: float | None = None, *, speed: float | None = None,
                     harmonics: int = DEFAULT_HARMONICS,
                     period: int = 1, guess=None, nt: int | None = None,
                     tol: float = DEFAULT_TOL, max_iter: int = DEFAULT_MAX_ITER,
                     samples_per_period: int = DEFAULT_SAMPLES,
                     correction: bool = True) -> HBSolution:
    """A period-n orbit by harmonic balance with AFT (Newton, analytic AFT Jacobian).

    Parameters
    ----------
    model : Model, path, preset name or dict
        A case with one mesh (the pair, or a train with one mesh); several meshes are refused.
    omega : float, optional
        w_bar [-] of the mesh.
    speed : float, optional
        Input speed [rpm] instead of omega (physical cases and trains); with neither, the
        config's ``[simulation]`` omega or speed.
    harmonics : int
        H, harmonics of W = 2 pi / (n T) kept (the pair's period-1 orbits: H harmonics of the
        mesh frequency; when T spans several mesh cycles, e.g. a train's torque orders, the
        mesh frequency is harmonic n ref_cycles and H must be at least the fastest
        excitation's harmonic).
    period : int
        n: the series has the period n T, T = 2 pi ref_cycles / w_bar (2 pi / w_bar for the
        pair).
    guess : None, "linear", HBSolution, PeriodicOrbit, or (n_dof, 2H'+1) coefficients
        Newton's start: the linear steady state in contact (default), or an orbit found before
        (another H or a period dividing n is resampled; a shooting orbit is sampled).
    nt : int, optional
        AFT time points over n T (default and minimum 4 (2H + 1)).
    correction : bool
        Add the quadrature corrections at the crossings of |y| = 1 and the friction reversals
        (see :meth:`HBSystem._corrections`); without them the projection errs by O(nt^-2) at
        each kink and Newton sees a residual that is only piecewise smooth.
    tol : float
        Newton tolerance on max |R| (the harmonic-balance equations, nondimensional force).
    samples_per_period : int
        Samples per period T for y_max, y_min, y_rms.

    Raises
    ------
    ConfigError
        Bad input, or a system with several meshes.
    GeardynError
        When Newton does not converge.
    """
    t0 = time.perf_counter()
    model, point = _resolve(model, omega, speed)
    omega = point.omega
    sysm = HBSystem(model.system, period, harmonics, nt, correction)
    X0 = _guess_coefficients(sysm, omega, guess).reshape(-1)
    X, R, its, ok = _newton(sysm, X0, omega, tol, max_iter)
    if not ok:
        raise GeardynError(
            f"harmonic balance did not converge at w_bar = {omega:g} (period {period}, H = "
            f"{harmonics}) after {its} Newton iterations (max |R| = "
            f"{float(np.max(np.abs(R))):.3g} > tol {tol:g}); try a guess near the orbit "
            "(an HBSolution or a PeriodicOrbit)")
    return _solution(model, sysm, X, R, omega, its, samples_per_period, tol,
                     time.perf_counter() - t0, point.speed_rpm)


# ---- continuation ------------------------------------------------------------------------------
@dataclass
class HBBranch(SavedResult):
    """A branch of harmonic-balance solutions against w_bar (continuation order).

    Attributes
    ----------
    omega : (N,) w_bar
    coefficients : (N, n_dof, 2H+1)
    states : (N, n_state) q(0) of each orbit (the system's state order)
    y_max, y_min, y_rms : (N,) (samples as in :class:`HBSolution`)
    kind : (N,) str, '' or 'fold' at a located fold
    folds : list of dict (omega, y_max, y_min, index)

    Notes
    -----
    Files (:meth:`save`): hb_branch.nc (:meth:`to_xarray`) or hb_branch.csv, hb_branch.json
    (:meth:`report`), hb_branch.png (:meth:`plot`).
    """

    _stem = "hb_branch"
    _json_name = "hb_branch.json"
    _png_name = "hb_branch.png"

    model: Model
    period: int
    harmonics: int
    nt: int
    omega: np.ndarray
    coefficients: np.ndarray
    states: np.ndarray
    y_max: np.ndarray
    y_min: np.ndarray
    y_rms: np.ndarray
    kind: np.ndarray
    folds: list
    stop_reason: str
    options: dict
    counters: dict
    wall_time_s: float

    def __len__(self) -> int:
        return len(self.omega)

    @property
    def speed_rpm(self) -> np.ndarray:
        """(N,) input speed [rpm] at each point (nan for a nondimensional case)."""
        sp = [self.model.speed_from_omega(float(w)) for w in self.omega]
        return np.array([np.nan if v is None else v for v in sp], dtype=float)

    def solution(self, i: int) -> HBSolution:
        sysm = HBSystem(self.model.system, self.period, self.harmonics, self.nt,
                        self.options["correction"])
        X = self.coefficients[i].reshape(-1)
        R, _ = sysm.residual(X, float(self.omega[i]), False)
        return _solution(self.model, sysm, X, R, float(self.omega[i]), 0,
                         self.options["samples_per_period"], self.options["tol"], 0.0)

    def solutions_at(self, omega: float) -> list[HBSolution]:
        """Every solution of the branch at w_bar = ``omega`` (Newton from the interpolated
        coefficients wherever consecutive points bracket it)."""
        out = []
        v = self.omega
        sysm = HBSystem(self.model.system, self.period, self.harmonics, self.nt,
                        self.options["correction"])
        for i in range(len(v) - 1):
            lo, hi = v[i], v[i + 1]
            if (lo - omega) * (hi - omega) > 0 or lo == hi:
                continue
            if omega == hi and i + 1 < len(v) - 1:
                continue
            a = (omega - lo) / (hi - lo)
            X0 = ((1 - a) * self.coefficients[i] + a * self.coefficients[i + 1]).reshape(-1)
            X, R, its, ok = _newton(sysm, X0, omega, self.options["tol"], DEFAULT_MAX_ITER)
            if ok:
                out.append(_solution(self.model, sysm, X, R, omega, its,
                                     self.options["samples_per_period"], self.options["tol"],
                                     0.0))
        return out

    def to_dict(self) -> dict:
        return {"method": "harmonic balance (AFT)", "period": self.period,
                "harmonics": self.harmonics, "nt": self.nt, "points": len(self),
                "stop_reason": self.stop_reason, "folds": self.folds, "options": self.options,
                "counters": self.counters, "wall_time_s": self.wall_time_s}

    # ---- the results' protocol (geardyn.continuation.output) ----
    def to_xarray(self):
        """The branch as an ``xarray.Dataset`` along ``point``: ``omega``, ``speed_rpm``,
        ``y_max``, ``y_min``, ``y_rms`` [b], ``kind``, ``coefficients`` (point, dof,
        coefficient), ``section_state`` (point, state: q(0)); the provenance, the folds and
        the settings in ``attrs``."""
        import xarray as xr
        system = self.model.system
        data = {
            "omega": (("point",), self.omega, {"units": "-", "long_name": "w_bar = w / wn"}),
            "speed_rpm": (("point",), self.speed_rpm, {"units": "rpm",
                                                       "long_name": "input speed"}),
            "y_max": (("point",), self.y_max, {"units": "b",
                                               "long_name": "max of y over the orbit"}),
            "y_min": (("point",), self.y_min, {"units": "b",
                                               "long_name": "min of y over the orbit"}),
            "y_rms": (("point",), self.y_rms, {"units": "b",
                                               "long_name": "rms of y over the orbit"}),
            "kind": (("point",), np.array([str(k) for k in self.kind], dtype=str),
                     {"long_name": "'fold' at a located fold ('' for none)"}),
            "coefficients": (("point", "dof", "coefficient"), self.coefficients,
                             {"units": "units of each DOF (model.system.dof_units)",
                              "long_name": "Fourier coefficients in harmonics of "
                                           "W = 2 pi / (n T)"}),
            "section_state": (("point", "state"), self.states,
                              {"units": "b (velocities d/dt_bar)",
                               "long_name": "state at t_bar = 0 (mod T)"}),
        }
        coords = {"dof": ("dof", list(system.dof_names)),
                  "coefficient": ("coefficient", _coefficient_names(self.harmonics)),
                  "state": ("state", list(system.state_names))}
        attrs = {**provenance(self.model, self.options), "method": "harmonic balance (AFT)",
                 "parameter": "omega", "parameter_unit": "-", "period": self.period,
                 "harmonics": self.harmonics, "nt": self.nt, "stop_reason": self.stop_reason,
                 "folds_json": json.dumps(self.folds), "counters_json": json.dumps(self.counters)}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def write_csv(self, folder) -> list[str]:
        """hb_branch.csv in ``folder``: one row per point: omega, speed_rpm, y_max, y_min,
        y_rms, kind, then q(0) (the coefficients are in hb_branch.nc only)."""
        names = list(self.model.system.state_names)
        lines = [",".join(["omega", "speed_rpm", "y_max", "y_min", "y_rms", "kind"] + names)]
        sp = self.speed_rpm
        for i in range(len(self)):
            row = [f"{self.omega[i]:.12g}", "" if np.isnan(sp[i]) else f"{sp[i]:.12g}",
                   f"{self.y_max[i]:.12g}", f"{self.y_min[i]:.12g}", f"{self.y_rms[i]:.12g}",
                   str(self.kind[i])]
            row += [f"{v:.12g}" for v in self.states[i]]
            lines.append(",".join(row))
        (Path(folder) / "hb_branch.csv").write_text("\n".join(lines) + "\n")
        return ["hb_branch.csv"]

    def report(self) -> dict:
        """What hb_branch.json holds: :meth:`to_dict`, the case and its config."""
        return {**self.to_dict(), **provenance(self.model, json_config=False)}

    def plot(self, ax=None):
        """y_max and y_min against w_bar with the folds marked. Returns the Figure."""
        from ..plots.continuation import plot_hb_branch
        return plot_hb_branch(self, ax=ax)


class HBResidual(Residual):
    """The harmonic-balance residual R(X, s) of :class:`HBSystem` on the branch's range,
    s = (w - start) / (stop - start), with the analytic Jacobian [dR/dX, dR/ds], for the
    continuation engine of :mod:`.engine` (its test function: folds)."""

    corrector_iter = CORRECTOR_ITER
    contraction_from = 3
    fast_iterations = 3
    slow_iterations = 6
    tau_noise = 0.0
    locate_h_tol = 1e-12
    locate_g_tol = {"fold": 1e-10}
    failures = (GeardynError,)

    def __init__(self, sysm: HBSystem, start, stop, tol, samples: int = DEFAULT_SAMPLES):
        self.sysm, self.start, self.span = sysm, float(start), float(stop) - float(start)
        self.tol, self.samples = tol, samples
        self.evaluations = 0

    def omega(self, s):
        return self.start + s * self.span

    def evaluate(self, u):
        """R (N,), [dR/dX, dR/ds] (N, N+1)."""
        X, s = u[:-1], float(u[-1])
        w = self.omega(s)
        if not w > 0:
            raise GeardynError(f"the continuation reached w_bar = {w:g} <= 0")
        R, J = self.sysm.residual(X, w)
        self.evaluations += 1
        return R, np.hstack([J, (self.span * self.sysm.omega_derivative(X, w))[:, None]]), None

    def solve_fixed(self, X0, s):
        X, R, its, ok = _newton(self.sysm, X0, self.omega(s), self.tol, DEFAULT_MAX_ITER)
        if not ok:
            return None
        u = np.append(X, s)
        R, J, data = self.evaluate(u)
        return u, R, J, data, its

    def where(self, s: float) -> str:
        return f"w_bar = {self.omega(s):.8g}"

    def statistics(self, p) -> dict:
        return self.sysm.stats(p.x.reshape(self.sysm.n, self.sysm.m), self.omega(p.s),
                               self.samples)


def _check_branch_steps(max_step, min_step, max_param_step, max_points):
    for name, v in (("max_step", max_step), ("min_step", min_step)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be a number > 0, got {v!r}")
    if min_step > max_step:
        raise ConfigError(f"min_step ({min_step:g}) must not exceed max_step ({max_step:g})")
    if not (isinstance(max_param_step, (int, float)) and 0 < max_param_step <= 1):
        raise ConfigError(f"max_param_step must be in (0, 1], got {max_param_step!r}")
    if not (isinstance(max_points, (int, np.integer)) and max_points >= 2):
        raise ConfigError(f"max_points must be a whole number >= 2, got {max_points!r}")


def hb_branch(model, omega=(None, None), *, harmonics: int = DEFAULT_HARMONICS,
              period: int = 1, guess=None, nt: int | None = None, tol: float = DEFAULT_TOL,
              max_step: float = DEFAULT_MAX_STEP, max_param_step: float = DEFAULT_MAX_PARAM_STEP,
              min_step: float = DEFAULT_MIN_STEP, max_points: int = DEFAULT_MAX_POINTS,
              locate_folds: bool = True, samples_per_period: int = DEFAULT_SAMPLES,
              correction: bool = True) -> HBBranch:
    """Continue a harmonic-balance branch in w_bar from ``omega[0]`` to ``omega[1]``.

    The continuation engine of :mod:`.engine` (the one of the shooting branches) on
    (X, s), s = (w - start)/(stop - start): predictor along the unit tangent, corrector Newton
    with the arclength condition (at most 10 iterations), steps x1.5 after <= 3 corrector
    iterations, x0.7 after >= 6, halved after a failure or a turn by more than 20 degrees, at
    most ``max_step`` in the norm of (X [b], s) and ``max_param_step`` in s. Folds (the
    s-component of the tangent changes sign) are located by regula falsi on the step and
    inserted (``kind == 'fold'``); ``locate_folds=False``: not looked for. The branch ends when
    it leaves the range (the last point solved at exactly the end value), closes on itself or
    after ``max_points``.

    ``guess`` starts the first point at ``omega[0]`` as in :func:`harmonic_balance`.
    """
    t0 = time.perf_counter()
    try:
        start, stop = (float(v) for v in omega)
    except (TypeError, ValueError):
        raise ConfigError(f"omega must be (start, stop), got {omega!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop) and min(start, stop) > 0
            and start != stop):
        raise ConfigError(f"the omega range must be two different numbers > 0, got {omega!r}")
    _check_branch_steps(max_step, min_step, max_param_step, max_points)
    model, _ = _resolve(model, start)
    first = harmonic_balance(model, start, harmonics=harmonics, period=period, guess=guess,
                             nt=nt, tol=tol, samples_per_period=samples_per_period,
                             correction=correction)
    sysm = HBSystem(model.system, period, harmonics, nt, correction)
    res = HBResidual(sysm, start, stop, tol, samples_per_period)
    eng = Engine(res, min_step=min_step, max_step=max_step, max_param_step=max_param_step,
                 max_angle_deg=20.0, max_points=max_points, detect=locate_folds)
    p0 = eng.point_at(np.append(first.coefficients.reshape(-1), 0.0))
    pts, stop_reason = eng.trace(p0, 0.2 * max_step)
    N = len(pts)
    U = np.array([p.u for p in pts])
    om = res.omega(U[:, -1])
    coeffs = U[:, :-1].reshape(N, sysm.n, sysm.m)
    states = np.empty((N, sysm.system.n_state))
    ym, yn, yr = np.empty(N), np.empty(N), np.empty(N)
    for i, p in enumerate(pts):
        st = res.statistics(p)
        ym[i], yn[i], yr[i] = st["y_max"], st["y_min"], st["y_rms"]
        states[i] = sysm.states(coeffs[i], om[i], np.zeros(1))[0]
    kinds = np.array([p.kind for p in pts])
    folds = [{"omega": float(om[i]), "y_max": float(ym[i]), "y_min": float(yn[i]),
              "index": int(i)} for i in range(N) if kinds[i] == "fold"]
    return HBBranch(model=model, period=int(period), harmonics=int(harmonics), nt=sysm.nt,
                    omega=om, coefficients=coeffs, states=states, y_max=ym, y_min=yn, y_rms=yr,
                    kind=kinds, folds=folds, stop_reason=stop_reason,
                    options={"tol": tol, "max_step": max_step, "max_param_step": max_param_step,
                             "min_step": min_step, "max_points": max_points,
                             "samples_per_period": samples_per_period,
                             "correction": bool(correction)},
                    counters={"residual_evaluations": res.evaluations,
                              "corrector_failures": eng.corrector_failures},
                    wall_time_s=time.perf_counter() - t0)
