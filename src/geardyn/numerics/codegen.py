"""Kernels generated once per system structure (numerics layer).

:func:`generate` writes the Python source of a numba module for one
:class:`~geardyn.model.system.GearSystem` structure: the right-hand side in a fixed contact mode
(with tangent vectors), the right-hand side with the natural dead zone, the RK4 step across the
crossings of |y| = 1 (``split_step``, ``split_step_t``), and fixed-step RK4 over blocks of lanes,
followed by the generic integrator code of ``_kernel_template.py`` (the adaptive Dormand-Prince
with events, the Jacobian, and the generic ``rk4_split_step`` that the generated split step is
tested against).

Why generated: the physics is written once, in :mod:`geardyn.model.system`; the generator turns
it into straight-line code with only the structural terms, so a block of lanes runs as a loop
whose body holds the whole RK4 step with the state in registers and every lane-varying number
at a constant stride. LLVM vectorises that loop across lanes (packed SIMD), which no kernel
written over general arrays achieves (runtime alias checks defeat the vectoriser).

The terms are emitted in the order the seed pair's hand-written kernels used (supports, then
the mesh force; the mesh equation as forcing - F + lateral terms), so the pair's numbers are
bit-identical to geardyn 0.1's (tests/test_model_layer.py).
"""

from __future__ import annotations

import hashlib
from importlib import resources

from . import stats_layout as SL
from .layout import MESH_FIELDS, Layout

#: lanes per block of the vectorised RK4 kernel
BLOCK = 16
#: RK4 kernel variants: (lanes per block, with tangent vector for the Lyapunov exponent)
RK4_VARIANTS = ((BLOCK, False), (BLOCK, True), (1, False), (1, True))

_TEMPLATE_MARK = "# ---- contact modes and friction"


def _num(v: float) -> str:
    return repr(float(v))


class _Lines:
    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, text: str, indent: int = 0):
        self.lines.append("    " * indent + text)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


class _Terms:
    """Names/expressions of one evaluation of the accelerations.

    ``X``/``V``: position and velocity of each DOF; ``kt``/``mus``: each mesh's k(t)/k_m and
    s mu; ``Fe``: each edge's forcing; ``coef(kind, key)``: the expression of a coefficient
    (``kind`` in nk, txi, omg, txm, txs, N, FR, H, G)."""

    def __init__(self, X, V, kt, mus, Fe, coef):
        self.X, self.V, self.kt, self.mus, self.Fe, self.coef = X, V, kt, mus, Fe, coef


class Generator:
    """Source of the generated module for one system structure."""

    def __init__(self, system):
        self.s = system
        self.L = Layout(system)
        s = system
        self.n = s.n_dof
        self.ns = 2 * s.n_dof
        self.lat = list(s.lateral)
        self.edges = list(s.edges)
        self.edge_pos = {d: i for i, d in enumerate(self.edges)}
        self.mesh_edge = [self.edge_pos[m.dof] for m in s.meshes]
        self.shaft_edge = [self.edge_pos[sh.dof] for sh in s.shafts]
        self.edge_force = {}
        for mi, m in enumerate(s.meshes):
            self.edge_force[self.edge_pos[m.dof]] = f"Fm{mi}"
        for si, sh in enumerate(s.shafts):
            self.edge_force[self.edge_pos[sh.dof]] = f"Fs{si}"

    # ---- the accelerations ---------------------------------------------------------------
    def _fixed(self, name, a, b):
        return name in self.s.fixed

    def _term(self, name, a, b, coef, factor):
        """' + c * x' for one coefficient (fixed ones written as numbers, +-1 folded)."""
        if self._fixed(name, a, b):
            v = getattr(self.s, name)[a][b]
            if v == 1.0:
                return f" + {factor}"
            if v == -1.0:
                return f" - {factor}"
            return f" + {_num(v)} * {factor}"
        return f" + {coef(name, (a, b))} * {factor}"

    def accel_lines(self, T: _Terms, out: list[str], deadzone: str, emit, indent, prefix="",
                    slope=None):
        """Assignments of the accelerations of every DOF into the names ``out``.

        ``deadzone``: ``clip`` (natural dead zone, RK4 and rhs), ``mode`` (fixed contact mode:
        slope*y + offset, with ``slope``/``offset`` names per mesh) or ``tangent`` (slope*v,
        no offset, forcing 0)."""
        s = self.s
        for mi, m in enumerate(s.meshes):
            y, yd = T.X[m.dof], T.V[m.dof]
            if deadzone == "clip":
                emit(f"c = min(max({y}, -1.0), 1.0)", indent)
                emit(f"fv{mi} = {y} - {T.coef('omg', mi)} * c", indent)
            elif deadzone == "mode":
                emit(f"fv{mi} = {slope[mi][0]} * {y} + {slope[mi][1]}", indent)
            else:  # tangent
                emit(f"fv{mi} = {slope[mi]} * {y}", indent)
            emit(f"{prefix}Fm{mi} = {T.kt[mi]} * fv{mi} + {T.coef('txm', mi)} * {yd}", indent)
        for si, sh in enumerate(s.shafts):
            emit(f"{prefix}Fs{si} = {T.X[sh.dof]} + {T.coef('txs', si)} * {T.V[sh.dof]}", indent)
        # lateral DOFs first (the edges use their accelerations)
        for li, dof in enumerate(self.lat):
            expr = (f"{T.coef('nk', li)} * {T.X[dof]} - {T.coef('txi', li)} * {T.V[dof]}")
            for mi in range(len(s.meshes)):
                if s.N_mask[mi][li]:
                    expr += self._term("N", mi, li, lambda k, ab: T.coef("N", ab),
                                       f"{prefix}Fm{mi}")
                if s.FR_mask[mi][li]:
                    if self._fixed("FR", mi, li):
                        v = s.FR[mi][li]
                        expr += f" + {T.mus[mi]} * {_num(v)} * {prefix}Fm{mi}"
                    else:
                        expr += f" + {T.mus[mi]} * {T.coef('FR', (mi, li))} * {prefix}Fm{mi}"
            emit(f"{out[dof]} = {expr}", indent)
        for e, dof in enumerate(self.edges):
            expr = T.Fe[e]
            for e2 in range(len(self.edges)):
                if s.H_mask[e][e2]:
                    expr += self._term("H", e, e2, lambda k, ab: T.coef("H", ab),
                                       prefix + self.edge_force[e2])
            for li, ldof in enumerate(self.lat):
                if s.G_mask[e][li]:
                    expr += self._term("G", e, li, lambda k, ab: T.coef("G", ab), out[ldof])
            emit(f"{out[dof]} = {expr}", indent)

    # ---- scalar right-hand sides ---------------------------------------------------------
    def _p_coef(self, kind, key):
        L = self.L
        if kind == "nk":
            return f"-p[{L.k_lat[key]}]"
        if kind == "txi":
            return f"2.0 * p[{L.xi_lat[key]}]"
        if kind == "omg":
            return f"(1.0 - p[{L.mesh[key]['g']}])"
        if kind == "txm":
            return f"2.0 * p[{L.mesh[key]['xi']}]"
        if kind == "txs":
            return f"2.0 * p[{L.shaft_xi[key]}]"
        return f"p[{getattr(L, kind)[key]}]"

    def _forcing_lines(self, emit, indent, t="t", kt="k{}", fe="F{}e"):
        """k(t) of every mesh (names ``kt``, k{m}) and the forcing of every edge (names ``fe``,
        F{e}e) at time t."""
        s, L = self.s, self.L
        emit("w = p[0]", indent)
        for e in range(len(self.edges)):
            emit(f"{fe.format(e)} = p[{L.load[e]}]", indent)
        for mi in range(len(s.meshes)):
            b = L.mesh[mi]
            e = self.mesh_edge[mi]
            emit(f"wm = w * p[{b['rho']}]", indent)
            emit(f"{kt.format(mi)} = 1.0", indent)
            emit(f"nk = int(p[{b['nk']}])", indent)
            emit(f"ne = int(p[{b['ne']}])", indent)
            emit(f"hb = int(p[{b['hoff']}])", indent)
            emit("for i in range(nk):", indent)
            emit("j = hb + 3 * i", indent + 1)
            emit(f"{kt.format(mi)} += p[j + 1] * math.cos(p[j] * wm * {t} + p[j + 2])",
                 indent + 1)
            emit("for i in range(ne):", indent)
            emit("j = hb + 3 * (nk + i)", indent + 1)
            emit("nw = p[j] * wm", indent + 1)
            emit(f"{fe.format(e)} += nw * nw * p[j + 1] * math.cos(nw * {t} + p[j + 2])",
                 indent + 1)
        for ti, tq in enumerate(L.torque):
            emit(f"ct = math.cos(w * p[{tq['rho']}] * {t} + p[{tq['phase']}])", indent)
            for e in range(len(self.edges)):
                emit(f"{fe.format(e)} += p[{tq['amp'][e]}] * ct", indent)

    def rhs_mode(self) -> str:
        s, L = self.s, self.L
        o = _Lines()
        o("@nb.njit(cache=True)")
        o("def rhs_mode(t, z, p, modes, sgns, nv, out):")
        o('"""Right-hand side in fixed contact modes and friction signs (one per mesh), with nv '
          'tangent vectors\n    z[NS (j + 1):NS (j + 2)] obeying v\' = J v (the modes\' exact '
          'Jacobian)."""', 1)
        self._forcing_lines(o, 1)
        for mi in range(len(s.meshes)):
            b = L.mesh[mi]
            o(f"sl{mi}, of{mi} = mode_slope_offset(modes[{mi}], p[{b['g']}])", 1)
            o(f"mus{mi} = sgns[{mi}] * p[{b['mu']}]", 1)
        o("for jv in range(nv + 1):", 1)
        o("o = NS * jv", 2)
        X = [f"z[o + {2 * i}]" for i in range(self.n)]
        V = [f"z[o + {2 * i + 1}]" for i in range(self.n)]
        nm, ne = len(s.meshes), len(self.edges)
        kt = [f"k{m}" for m in range(nm)]
        mus = [f"mus{m}" for m in range(nm)]
        acc = [f"a{i}" for i in range(self.n)]
        # the state: f = slope*y + offset and the forcing; a tangent vector: f = slope*v, no
        # forcing (the variational equation)
        o("if jv == 0:", 2)
        self.accel_lines(_Terms(X, V, kt, mus, [f"F{e}e" for e in range(ne)], self._p_coef),
                         acc, "mode", o, 3, slope=[(f"sl{m}", f"of{m}") for m in range(nm)])
        o("else:", 2)
        self.accel_lines(_Terms(X, V, kt, mus, ["0.0"] * ne, self._p_coef), acc, "tangent", o,
                         3, slope=[f"sl{m}" for m in range(nm)])
        for i in range(self.n):
            o(f"out[o + {2 * i}] = {V[i]}", 2)
            o(f"out[o + {2 * i + 1}] = a{i}", 2)
        return o.text()

    def rhs(self) -> str:
        o = _Lines()
        o("@nb.njit(cache=True)")
        o("def rhs(t, q, p, out):")
        o('"""dq/dt_bar of the full piecewise-linear model (natural dead zone) into out."""', 1)
        self._forcing_lines(o, 1)
        s, L = self.s, self.L
        for mi in range(len(s.meshes)):
            o(f"mus{mi} = friction_sign(t, p, {mi}) * p[{L.mesh[mi]['mu']}]", 1)
        X = [f"q[{2 * i}]" for i in range(self.n)]
        V = [f"q[{2 * i + 1}]" for i in range(self.n)]
        T = _Terms(X, V, [f"k{m}" for m in range(len(s.meshes))],
                   [f"mus{m}" for m in range(len(s.meshes))],
                   [f"F{e}e" for e in range(len(self.edges))], self._p_coef)
        self.accel_lines(T, [f"a{i}" for i in range(self.n)], "clip", o, 1)
        for i in range(self.n):
            o(f"out[{2 * i}] = {V[i]}", 1)
            o(f"out[{2 * i + 1}] = a{i}", 1)
        return o.text()

    # ---- RK4 over blocks of lanes ----------------------------------------------------------
    def block_rows(self, tangent: bool) -> tuple[dict, int]:
        """Row numbers of the per-block work array (each row holds W lanes)."""
        s = self.s
        rows: dict = {}
        r = 0

        def add(name, count=1):
            nonlocal r
            rows[name] = r
            r += count

        add("S0", self.ns)      # the state, in two buffers that take turns (the one a step
        add("S1", self.ns)      # reads keeps its start for a split step)
        if tangent:
            add("V0", self.ns)  # the tangent vector, likewise
            add("V1", self.ns)
            add("lsum")
            add("lacc")
            add("g", len(s.meshes))
        add("X")                # 1.0 where the lane's step crossed |y| = 1
        add("nk", len(self.lat))
        add("txi", len(self.lat))
        add("omg", len(s.meshes))
        add("txm", len(s.meshes))
        add("txs", len(s.shafts))
        coef = {}
        for name in ("N", "FR", "H", "G"):
            for key, pidx in getattr(self.L, name).items():
                coef[(name, key)] = (r, pidx)
                r += 1
        rows["coef"] = coef
        add("load", len(self.edges))
        tq = {}
        for ti in range(len(s.torques)):
            for e in range(len(self.edges)):
                tq[(ti, e)] = r
                r += 1
        rows["tq"] = tq
        for name in ("h", "h2", "h6", "T", "split", "status", "tfail", "alive", "cur"):
            add(name)
        add("acc", SL.NSTAT_MESH * len(s.meshes))
        return rows, r

    def sources(self):
        """Tabulated excitations: (kind, index, cycles per T, rows): each mesh (k, F, s mu, s, e)
        and each torque source (cos)."""
        out = []
        for mi, m in enumerate(self.s.meshes):
            out.append(("mesh", mi, m.cycles, 5))
        for ti, t in enumerate(self.s.torques):
            out.append(("torque", ti, t.cycles, 1))
        return out

    def _block_coef(self, kind, key):
        if kind in ("nk", "txi", "omg", "txm", "txs"):
            return f"c_{kind}{key}"
        a, b = key
        return f"c_{kind}{a}_{b}"

    def _stage(self, o, I, tag, Xs, Vs, kt, mu, fe):
        nm = len(self.s.meshes)
        T = _Terms(Xs, Vs, [f"{kt}{m}" for m in range(nm)], [f"{mu}{m}" for m in range(nm)],
                   [f"{fe}{e}" for e in range(len(self.edges))], self._block_coef)
        self.accel_lines(T, [f"{tag}{i}" for i in range(self.n)], "clip", o, I)

    def _tangent_stage(self, o, I, tag, U, ystage, kt, mu):
        """J u at a stage (slopes from the base step's stage deflections ``ystage``)."""
        s = self.s
        nm = len(s.meshes)
        for mi, m in enumerate(s.meshes):
            y = ystage[m.dof]
            o(f"sl{mi} = 1.0 if ({y} > 1.0 or {y} < -1.0) else c_g{mi}", I)
        X = [U[2 * i] for i in range(self.n)]
        V = [U[2 * i + 1] for i in range(self.n)]
        T = _Terms(X, V, [f"{kt}{m}" for m in range(nm)], [f"{mu}{m}" for m in range(nm)],
                   ["0.0" for _ in self.edges], self._block_coef)
        self.accel_lines(T, [f"{tag}a{i}" for i in range(self.n)], "tangent", o, I, prefix="T",
                         slope=[f"sl{m}" for m in range(nm)])
        for i in range(self.n):
            o(f"{tag}_{2 * i} = {V[i]}", I)
            o(f"{tag}_{2 * i + 1} = {tag}a{i}", I)

    def _stats_lines(self, o, I, R, mi, y, yd, yo, ok, ktc, evc, omg, txm):
        """Accumulate one kept step's statistics of mesh mi (new y, y', old y) where ``ok``."""
        a0 = R["acc"] + SL.NSTAT_MESH * mi

        def A(k):
            return f"WK[{a0 + k} * W + l]"

        o(f"okf = 1.0 if {ok} else 0.0", I)
        o(f"{A(SL.S_SUM)} += okf * {y}", I)
        o(f"{A(SL.S_SUM2)} += okf * ({y} * {y})", I)
        for k, fn, v in ((SL.S_MAX, "max", y), (SL.S_MIN, "min", y), (SL.S_YDMAX, "max", yd),
                         (SL.S_YDMIN, "min", yd)):
            o(f"{A(k)} = {fn}({A(k)}, {v}) if {ok} else {A(k)}", I)
        o(f"{A(SL.S_GAP)} += okf * (1.0 if (({y} <= 1.0) & ({y} >= -1.0)) else 0.0)", I)
        o(f"{A(SL.S_BACK)} += okf * (1.0 if {y} < -1.0 else 0.0)", I)
        o(f"cc = min(max({y}, -1.0), 1.0)", I)
        o(f"fd = {ktc} * ({y} - {omg} * cc) + {txm} * {yd}", I)
        o(f"{A(SL.S_FSUM)} += okf * fd", I)
        o(f"{A(SL.S_FSUM2)} += okf * (fd * fd)", I)
        o(f"{A(SL.S_FMAX)} = max({A(SL.S_FMAX)}, fd) if {ok} else {A(SL.S_FMAX)}", I)
        o(f"{A(SL.S_FMIN)} = min({A(SL.S_FMIN)}, fd) if {ok} else {A(SL.S_FMIN)}", I)
        # the tooth contact force: the mesh force where a flank touches and pushes
        o(f"cf = (max(fd, 0.0) if {y} > 1.0 else 0.0) + (min(fd, 0.0) if {y} < -1.0 else 0.0)", I)
        o(f"{A(SL.S_CSUM)} += okf * cf", I)
        o(f"{A(SL.S_CSUM2)} += okf * (cf * cf)", I)
        o(f"{A(SL.S_CMAX)} = max({A(SL.S_CMAX)}, cf) if {ok} else {A(SL.S_CMAX)}", I)
        o(f"{A(SL.S_CMIN)} = min({A(SL.S_CMIN)}, cf) if {ok} else {A(SL.S_CMIN)}", I)
        o(f"{A(SL.S_PSUM)} += okf * ({y} - cc)", I)
        o(f"dv = {y} + {evc}", I)
        o(f"{A(SL.S_DSUM)} += okf * dv", I)
        o(f"{A(SL.S_DSUM2)} += okf * (dv * dv)", I)
        o(f"{A(SL.S_DMAX)} = max({A(SL.S_DMAX)}, dv) if {ok} else {A(SL.S_DMAX)}", I)
        o(f"{A(SL.S_DMIN)} = min({A(SL.S_DMIN)}, dv) if {ok} else {A(SL.S_DMIN)}", I)
        o(f"idr = okf * (1.0 if (({yo} <= 1.0) & ({y} > 1.0)) else 0.0)", I)
        o(f"ibk = okf * (1.0 if (({yo} >= -1.0) & ({y} < -1.0)) else 0.0)", I)
        o(f"{A(SL.S_IMP_DRIVE)} += idr", I)
        o(f"{A(SL.S_IMP_BACK)} += ibk", I)
        o(f"{A(SL.S_IMP_VMAX)} = max({A(SL.S_IMP_VMAX)}, abs({yd}) * (idr + ibk))", I)

    def _vector_step(self, o, I, W, tangent, R, src, dst, srcv, dstv, mesh_src, tq_src):
        """The lane loop of one RK4 step, reading the state from rows ``src`` and writing it
        to ``dst`` (constant offsets: the loop is vectorised across lanes)."""
        s = self.s
        nm = len(s.meshes)
        o("for l in range(W):", I)
        I += 1
        X = [f"x{i}" for i in range(self.n)]
        V = [f"v{i}" for i in range(self.n)]
        for i in range(self.n):
            o(f"x{i} = WK[{src + 2 * i} * W + l]", I)
            o(f"v{i} = WK[{src + 2 * i + 1} * W + l]", I)
        if tangent:
            for i in range(self.ns):
                o(f"u{i} = WK[{srcv + i} * W + l]", I)
            for mi in range(nm):
                o(f"c_g{mi} = WK[{R['g'] + mi} * W + l]", I)
        for li in range(len(self.lat)):
            o(f"c_nk{li} = WK[{R['nk'] + li} * W + l]", I)
            o(f"c_txi{li} = WK[{R['txi'] + li} * W + l]", I)
        for mi in range(nm):
            o(f"c_omg{mi} = WK[{R['omg'] + mi} * W + l]", I)
            o(f"c_txm{mi} = WK[{R['txm'] + mi} * W + l]", I)
        for si in range(len(s.shafts)):
            o(f"c_txs{si} = WK[{R['txs'] + si} * W + l]", I)
        for (name, (a, b)), (r, _) in R["coef"].items():
            o(f"c_{name}{a}_{b} = WK[{r} * W + l]", I)
        o(f"hh = WK[{R['h']} * W + l]", I)
        o(f"hh2 = WK[{R['h2']} * W + l]", I)
        o(f"hh6 = WK[{R['h6']} * W + l]", I)
        # table values at the stage times (A: step start, B: midpoint, C: step end)
        for mi in range(nm):
            si = mesh_src[mi]
            for st, j in (("A", "ja"), ("B", "jb"), ("C", "jc")):
                o(f"kt{st}{mi} = TB[{j}{si} + l]", I)
                o(f"Ft{st}{mi} = TB[{j}{si} + W + l]", I)
            o(f"evC{mi} = TB[jc{si} + 4 * W + l]", I)
            o(f"muA{mi} = TB[ja{si} + 2 * W + l]", I)
            o(f"muB{mi} = TB[jb{si} + 2 * W + l]", I)
        for ti in range(len(s.torques)):
            si = tq_src[ti]
            for st, j in (("A", "ja"), ("B", "jb"), ("C", "jc")):
                o(f"tq{st}{ti} = TB[{j}{si} + l]", I)
        for st in ("A", "B", "C"):
            for e in range(len(self.edges)):
                if e in self.mesh_edge:
                    o(f"Fe{st}{e} = Ft{st}{self.mesh_edge.index(e)}", I)
                else:
                    o(f"Fe{st}{e} = WK[{R['load'] + e} * W + l]", I)
            for (ti, e), r in R["tq"].items():
                o(f"Fe{st}{e} += WK[{r} * W + l] * tq{st}{ti}", I)
        # the four stages of the step
        self._stage(o, I, "aa", X, V, "ktA", "muA", "FeA")
        for i in range(self.n):
            o(f"xb{i} = x{i} + hh2 * v{i}", I)
            o(f"vb{i} = v{i} + hh2 * aa{i}", I)
        self._stage(o, I, "ba", [f"xb{i}" for i in range(self.n)],
                    [f"vb{i}" for i in range(self.n)], "ktB", "muB", "FeB")
        for i in range(self.n):
            o(f"xc{i} = x{i} + hh2 * vb{i}", I)
            o(f"vc{i} = v{i} + hh2 * ba{i}", I)
        self._stage(o, I, "ca", [f"xc{i}" for i in range(self.n)],
                    [f"vc{i}" for i in range(self.n)], "ktB", "muB", "FeB")
        for i in range(self.n):
            o(f"xd{i} = x{i} + hh * vc{i}", I)
            o(f"vd{i} = v{i} + hh * ca{i}", I)
        # the fourth stage takes the friction sign of the step's midpoint
        self._stage(o, I, "da", [f"xd{i}" for i in range(self.n)],
                    [f"vd{i}" for i in range(self.n)], "ktC", "muB", "FeC")
        if tangent:
            U = [f"u{i}" for i in range(self.ns)]
            self._tangent_stage(o, I, "t1", U, X, "ktA", "muA")
            for i in range(self.ns):
                o(f"ut{i} = u{i} + hh2 * t1_{i}", I)
            self._tangent_stage(o, I, "t2", [f"ut{i}" for i in range(self.ns)],
                                [f"xb{i}" for i in range(self.n)], "ktB", "muB")
            for i in range(self.ns):
                o(f"ut{i} = u{i} + hh2 * t2_{i}", I)
            self._tangent_stage(o, I, "t3", [f"ut{i}" for i in range(self.ns)],
                                [f"xc{i}" for i in range(self.n)], "ktB", "muB")
            for i in range(self.ns):
                o(f"ut{i} = u{i} + hh * t3_{i}", I)
            self._tangent_stage(o, I, "t4", [f"ut{i}" for i in range(self.ns)],
                                [f"xd{i}" for i in range(self.n)], "ktC", "muB")
        for i in range(self.n):
            o(f"nx{i} = x{i} + hh6 * (v{i} + 2.0 * vb{i} + 2.0 * vc{i} + vd{i})", I)
            o(f"nv{i} = v{i} + hh6 * (aa{i} + 2.0 * ba{i} + 2.0 * ca{i} + da{i})", I)
            o(f"WK[{dst + 2 * i} * W + l] = nx{i}", I)
            o(f"WK[{dst + 2 * i + 1} * W + l] = nv{i}", I)
        if tangent:
            for i in range(self.ns):
                o(f"WK[{dstv + i} * W + l] = u{i} + hh6 * (t1_{i} + 2.0 * t2_{i} + "
                  f"2.0 * t3_{i} + t4_{i})", I)
        # bitwise operators on the comparisons: no short circuit, so no branch in the loop
        cross = " | ".join(f"((x{m.dof} > 1.0) != (nx{m.dof} > 1.0)) | ((x{m.dof} < -1.0) != "
                           f"(nx{m.dof} < -1.0))" for m in s.meshes)
        o(f"crossed = split & ({cross})", I)
        o(f"WK[{R['X']} * W + l] = 1.0 if crossed else 0.0", I)
        o("ncross += 1 if crossed else 0", I)
        # the statistics of a kept step that did not cross (a crossing lane's are taken after
        # its split step), one lane loop per mesh after the step's loop: in the step's loop
        # the accumulators of two meshes are more memory accesses than LLVM's dependence
        # analysis follows, and it then leaves the whole loop scalar (a two-mesh train ran
        # 2.5x slower per step than the pair)
        I -= 1
        o("if keep:", I)
        for mi, m in enumerate(s.meshes):
            si = mesh_src[mi]
            o("for l in range(W):", I + 1)
            J = I + 2
            o(f"syo = WK[{src + 2 * m.dof} * W + l]", J)
            o(f"sy = WK[{dst + 2 * m.dof} * W + l]", J)
            o(f"syd = WK[{dst + 2 * m.dof + 1} * W + l]", J)
            o(f"sok = WK[{R['X']} * W + l] == 0.0", J)
            self._stats_lines(o, J, R, mi, "sy", "syd", "syo", "sok", f"TB[jc{si} + l]",
                              f"TB[jc{si} + 4 * W + l]", f"WK[{R['omg'] + mi} * W + l]",
                              f"WK[{R['txm'] + mi} * W + l]")

    def _split_fixup(self, o, I, tangent, R, src, dst, srcv, dstv, mesh_src, tq_src):
        """Redo the steps that crossed |y| = 1, split at the crossing (rare: scalar, by the
        generated split_step), and take their statistics."""
        s = self.s
        nm = len(s.meshes)
        o("if ncross > 0:", I)
        o("for l in range(W):", I + 1)
        o(f"if WK[{R['X']} * W + l] == 0.0:", I + 2)
        o("continue", I + 3)
        J = I + 2
        o("for i in range(NS):", J)
        o(f"zs[i] = WK[({src} + i) * W + l]", J + 1)
        o(f"zn[i] = WK[({dst} + i) * W + l]", J + 1)
        if tangent:
            o(f"zs[NS + i] = WK[({srcv} + i) * W + l]", J + 1)
            o(f"zn[NS + i] = WK[({dstv} + i) * W + l]", J + 1)
        for mi in range(nm):
            si = mesh_src[mi]
            o(f"smu[{mi}] = TB[jb{si} + 2 * W + l]", J)
            o(f"sktA[{mi}] = TB[ja{si} + l]", J)
            o(f"sktC[{mi}] = TB[jc{si} + l]", J)
        for e in range(len(self.edges)):
            for st, j in (("A", "ja"), ("C", "jc")):
                if e in self.mesh_edge:
                    mi = self.mesh_edge.index(e)
                    expr = f"TB[{j}{mesh_src[mi]} + W + l]"
                else:
                    expr = f"WK[{R['load'] + e} * W + l]"
                terms = "".join(f" + WK[{r} * W + l] * TB[{j}{tq_src[ti]} + l]"
                                for (ti, ee), r in R["tq"].items() if ee == e)
                o(f"sFe{st}[{e}] = {expr}{terms}", J)
        o(f"split_step{'_t' if tangent else ''}(zs, zn, per * WK[{R['T']} * W + l] + "
          f"n * WK[{R['h']} * W + l], WK[{R['h']} * W + l], P[l0 + l], smu, sktA, sFeA, sktC, "
          "sFeC)", J)
        o("for i in range(NS):", J)
        o(f"WK[({dst} + i) * W + l] = zs[i]", J + 1)
        if tangent:
            o(f"WK[({dstv} + i) * W + l] = zs[NS + i]", J + 1)
        o(f"WK[{R['split']} * W + l] += 1.0", J)
        o("if keep:", J)
        for mi, m in enumerate(s.meshes):
            si = mesh_src[mi]
            iy = 2 * m.dof
            self._stats_lines(o, J + 1, R, mi, f"zs[{iy}]", f"zs[{iy + 1}]",
                              f"WK[({src} + {iy}) * W + l]", "True", f"TB[jc{si} + l]",
                              f"TB[jc{si} + 4 * W + l]", f"WK[{R['omg'] + mi} * W + l]",
                              f"WK[{R['txm'] + mi} * W + l]")

    def rk4_block(self, W: int, tangent: bool) -> str:
        """One block of W lanes over a range of steps, which may start and end inside a period
        (the lane loop is the inner loop)."""
        s = self.s
        R, NR = self.block_rows(tangent)
        suffix = f"w{W}{'t' if tangent else ''}"
        nm = len(s.meshes)
        srcs = self.sources()
        mesh_src = {idx: si for si, (kind, idx, _, _) in enumerate(srcs) if kind == "mesh"}
        tq_src = {idx: si for si, (kind, idx, _, _) in enumerate(srcs) if kind == "torque"}
        o = _Lines()
        o(f"NR_{suffix.upper()} = {NR}")
        o(f"TB_{suffix.upper()} = {tuple(nrow for (_, _, _, nrow) in srcs)!r}")
        o("")
        o("")
        # ---- setup: constants, tables, state -------------------------------------------
        o("@nb.njit(cache=True)")
        o(f"def rk4_setup_{suffix}(WK, TB, toff, P, Q, l0, N):")
        o('"""Fill the work array and the excitation tables of the block at lane l0."""', 1)
        o(f"W = {W}", 1)
        o("for l in range(W):", 1)
        I = 2
        o("p = P[l0 + l]", I)
        o("T = TWO_PI * p[1] / p[0]", I)
        o("h = T / N", I)
        for li in range(len(self.lat)):
            o(f"WK[{R['nk'] + li} * W + l] = -p[{self.L.k_lat[li]}]", I)
            o(f"WK[{R['txi'] + li} * W + l] = 2.0 * p[{self.L.xi_lat[li]}]", I)
        for mi in range(nm):
            b = self.L.mesh[mi]
            o(f"WK[{R['omg'] + mi} * W + l] = 1.0 - p[{b['g']}]", I)
            o(f"WK[{R['txm'] + mi} * W + l] = 2.0 * p[{b['xi']}]", I)
            if tangent:
                o(f"WK[{R['g'] + mi} * W + l] = p[{b['g']}]", I)
        for si in range(len(s.shafts)):
            o(f"WK[{R['txs'] + si} * W + l] = 2.0 * p[{self.L.shaft_xi[si]}]", I)
        for (name, key), (r, pidx) in R["coef"].items():
            o(f"WK[{r} * W + l] = p[{pidx}]", I)
        for e in range(len(self.edges)):
            o(f"WK[{R['load'] + e} * W + l] = p[{self.L.load[e]}]", I)
        for (ti, e), r in R["tq"].items():
            o(f"WK[{r} * W + l] = p[{self.L.torque[ti]['amp'][e]}]", I)
        o(f"WK[{R['h']} * W + l] = h", I)
        o(f"WK[{R['h2']} * W + l] = 0.5 * h", I)
        o(f"WK[{R['h6']} * W + l] = h / 6.0", I)
        o(f"WK[{R['T']} * W + l] = T", I)
        for name, v in (("alive", "1.0"), ("status", "0.0"), ("tfail", "0.0"), ("split", "0.0"),
                        ("cur", "0.0"), ("X", "0.0")):
            o(f"WK[{R[name]} * W + l] = {v}", I)
        o("for i in range(NS):", I)
        o(f"WK[({R['S0']} + i) * W + l] = Q[l0 + l, i]", I + 1)
        o(f"WK[({R['S1']} + i) * W + l] = Q[l0 + l, i]", I + 1)
        if tangent:
            o(f"WK[({R['V0']} + i) * W + l] = 1.0 / math.sqrt(float(NS))", I + 1)
            o(f"WK[({R['V1']} + i) * W + l] = 1.0 / math.sqrt(float(NS))", I + 1)
            o(f"WK[{R['lsum']} * W + l] = 0.0", I)
            o(f"WK[{R['lacc']} * W + l] = 0.0", I)
        o(f"for k in range({SL.NSTAT_MESH * nm}):", I)
        o(f"WK[({R['acc']} + k) * W + l] = 0.0", I + 1)
        for mi in range(nm):
            for k in SL.MAX_ENTRIES:
                o(f"WK[{R['acc'] + SL.NSTAT_MESH * mi + k} * W + l] = -np.inf", I)
            for k in SL.MIN_ENTRIES:
                o(f"WK[{R['acc'] + SL.NSTAT_MESH * mi + k} * W + l] = np.inf", I)
        for si, (kind, idx, cyc, nrow) in enumerate(srcs):
            if kind == "mesh":
                o(f"mesh_table(p, {idx}, h, N // {cyc}, TB, toff[{si}], W, l)", I)
            else:
                o(f"torque_table(p, {idx}, h, N // {cyc}, TB, toff[{si}], W, l)", I)
        o("")
        o("")
        # ---- the block kernel -----------------------------------------------------------
        o("@nb.njit(cache=True, boundscheck=False)")
        o(f"def rk4_block_{suffix}(WK, TB, toff, P, Q, l0, N, s0, s1, n_transient, n_keep, "
          "n_poinc, store, series, poinc, lyap_trace, split, store_from):")
        o(f'"""RK4 steps s0..s1-1 of the run (N per period; a slice may start and end inside a '
          f'period) for the block of {W} lanes at l0 (module docstring)."""', 1)
        o(f"W = {W}", 1)
        # a block whose lanes have all blown up stays stopped (as within one call)
        o("anyalive = False", 1)
        o("for l in range(W):", 1)
        o(f"if WK[{R['alive']} * W + l] != 0.0:", 2)
        o("anyalive = True", 3)
        o("if not anyalive:", 1)
        o("return", 2)
        o("zs = np.zeros(2 * NS)", 1)
        o("zn = np.zeros(2 * NS)", 1)
        o("smu = np.zeros(NMESH)", 1)
        o("sktA = np.zeros(NMESH)", 1)
        o("sktC = np.zeros(NMESH)", 1)
        o("sFeA = np.zeros(NEDGE)", 1)
        o("sFeC = np.zeros(NEDGE)", 1)
        o(f"cur = int(WK[{R['cur']} * W])", 1)
        o("per0 = s0 // N", 1)
        o("per1 = (s1 + N - 1) // N", 1)
        o("for per in range(per0, per1):", 1)
        o("n_lo = s0 - per * N if per == per0 else 0", 2)
        o("n_hi = s1 - per * N if per == per1 - 1 else N", 2)
        o("keep = per >= n_transient", 2)
        o("kidx = per - n_transient", 2)
        o(f"base = {R['S0']} if cur == 0 else {R['S1']}", 2)
        o("if n_lo == 0 and keep and store and kidx == store_from:", 2)
        o("for l in range(W):", 3)
        o("if l0 + l < series.shape[0]:", 4)
        o("for i in range(NS):", 5)
        o("series[l0 + l, 0, i] = WK[(base + i) * W + l]", 6)
        # each source's step within its own cycle (n mod N / cycles), counted rather than
        # divided: a 64-bit division per step costs as much as a lane's arithmetic
        for si, (kind, idx, cyc, nrow) in enumerate(srcs):
            o(f"nc{si} = N // {cyc}", 2)
            o(f"jn{si} = n_lo % nc{si}", 2)
        o("for n in range(n_lo, n_hi):", 2)
        for si, (kind, idx, cyc, nrow) in enumerate(srcs):
            o(f"ja{si} = toff[{si}] + 2 * jn{si} * {nrow} * W", 3)
            o(f"jn{si} = 0 if jn{si} + 1 == nc{si} else jn{si} + 1", 3)
            o(f"jb{si} = ja{si} + {nrow} * W", 3)
            o(f"jc{si} = jb{si} + {nrow} * W", 3)
        o("ncross = 0", 3)
        V0, V1 = (R["V0"], R["V1"]) if tangent else (0, 0)
        for c, (src, dst, sv, dv) in enumerate(((R["S0"], R["S1"], V0, V1),
                                                (R["S1"], R["S0"], V1, V0))):
            o(f"{'if' if c == 0 else 'else'}{' cur == 0' if c == 0 else ''}:", 3)
            self._vector_step(o, 4, W, tangent, R, src, dst, sv, dv, mesh_src, tq_src)
            self._split_fixup(o, 4, tangent, R, src, dst, sv, dv, mesh_src, tq_src)
        o("cur = 1 - cur", 3)
        o(f"base = {R['S0']} if cur == 0 else {R['S1']}", 3)
        if tangent:
            o(f"vbase = {R['V0']} if cur == 0 else {R['V1']}", 3)
            # renormalise within long periods too (low w_bar), keeping the log growth
            o("for l in range(W):", 3)
            o("nrm2 = 0.0", 4)
            o("for i in range(NS):", 4)
            o("nrm2 += WK[(vbase + i) * W + l] * WK[(vbase + i) * W + l]", 5)
            o("if nrm2 > 1e200 or (0.0 < nrm2 < 1e-200):", 4)
            o("nrm = math.sqrt(nrm2)", 5)
            o("for i in range(NS):", 5)
            o("WK[(vbase + i) * W + l] /= nrm", 6)
            o(f"WK[{R['lacc']} * W + l] += math.log(nrm)", 5)
        o("if store and keep and kidx >= store_from:", 3)
        o("r = (kidx - store_from) * N + n + 1", 4)
        o("for l in range(W):", 4)
        o("if l0 + l < series.shape[0]:", 5)
        o("for i in range(NS):", 6)
        o("series[l0 + l, r, i] = WK[(base + i) * W + l]", 7)
        o("if n_hi < N:  # the slice ends inside this period: the next one goes on from here", 2)
        o("break", 3)
        # end of a period: blow-up check, Poincare sample, tangent normalisation
        if tangent:
            o(f"vbase = {R['V0']} if cur == 0 else {R['V1']}", 2)
        o("anyalive = False", 2)
        o("for l in range(W):", 2)
        o(f"if WK[{R['alive']} * W + l] == 0.0:", 3)
        o("continue", 4)
        o("ok = True", 3)
        o("for i in CHECK_IDX:", 3)
        o("if not (abs(WK[(base + i) * W + l]) < 1e8):", 4)
        o("ok = False", 5)
        o("if not ok:", 3)
        o(f"WK[{R['alive']} * W + l] = 0.0", 4)
        o(f"WK[{R['status']} * W + l] = 1.0", 4)
        o(f"WK[{R['tfail']} * W + l] = (per + 1) * WK[{R['T']} * W + l]", 4)
        o("if l0 + l < Q.shape[0]:", 4)
        o("for i in range(NS):", 5)
        o("Q[l0 + l, i] = WK[(base + i) * W + l]", 6)
        o("continue", 4)
        o("anyalive = True", 3)
        o("if keep and l0 + l < poinc.shape[0]:", 3)
        o("jp = kidx - (n_keep - n_poinc)", 4)
        o("if jp >= 0:", 4)
        o("for i in range(NS):", 5)
        o("poinc[l0 + l, jp, i] = WK[(base + i) * W + l]", 6)
        if tangent:
            o("nrm = 0.0", 3)
            o("for i in range(NS):", 3)
            o("nrm += WK[(vbase + i) * W + l] * WK[(vbase + i) * W + l]", 4)
            o("nrm = math.sqrt(nrm)", 3)
            o("if not (nrm > 0.0 and nrm < 1e300):", 3)
            o(f"WK[{R['alive']} * W + l] = 0.0", 4)
            o(f"WK[{R['status']} * W + l] = 2.0", 4)
            o(f"WK[{R['tfail']} * W + l] = (per + 1) * WK[{R['T']} * W + l]", 4)
            o("continue", 4)
            o("for i in range(NS):", 3)
            o("WK[(vbase + i) * W + l] /= nrm", 4)
            o("if keep:", 3)
            o(f"WK[{R['lsum']} * W + l] += math.log(nrm) + WK[{R['lacc']} * W + l]", 4)
            o("if l0 + l < lyap_trace.shape[0] and kidx < lyap_trace.shape[1]:", 4)
            o(f"lyap_trace[l0 + l, kidx] = WK[{R['lsum']} * W + l] / ((kidx + 1) * "
              f"WK[{R['T']} * W + l])", 5)
            o(f"WK[{R['lacc']} * W + l] = 0.0", 3)
        o("if not anyalive:", 2)
        o("break", 3)
        o("for l in range(W):  # a blown-up lane is frozen at zero (its result is discarded)", 2)
        o(f"if WK[{R['alive']} * W + l] == 0.0:", 3)
        o("for i in range(NS):", 4)
        o(f"WK[({R['S0']} + i) * W + l] = 0.0", 5)
        o(f"WK[({R['S1']} + i) * W + l] = 0.0", 5)
        if tangent:
            o(f"WK[({R['V0']} + i) * W + l] = 0.0", 5)
            o(f"WK[({R['V1']} + i) * W + l] = 0.0", 5)
        o("for l in range(W):", 1)
        o(f"WK[{R['cur']} * W + l] = cur", 2)
        o("")
        o("")
        # ---- over all blocks, in parallel -------------------------------------------------
        o("@nb.njit(cache=True, parallel=True)")
        o(f"def rk4_run_{suffix}(WKs, TBs, toff, P, Q, N, s0, s1, n_transient, n_keep, "
          "n_poinc, store, series, poinc, lyap_trace, split, setup, store_from):")
        o('"""All blocks (rows of WKs, TBs) over steps s0..s1-1 (N per period); with ``setup`` '
          'fill them instead."""', 1)
        o("for bi in nb.prange(WKs.shape[0]):", 1)
        o("if setup:", 2)
        o(f"rk4_setup_{suffix}(WKs[bi], TBs[bi], toff, P, Q, bi * {W}, N)", 3)
        o("else:", 2)
        o(f"rk4_block_{suffix}(WKs[bi], TBs[bi], toff, P, Q, bi * {W}, N, s0, s1, "
          "n_transient, n_keep, n_poinc, store, series, poinc, lyap_trace, split, store_from)", 3)
        return o.text()

    # ---- forcing and accelerations with the forcing given (the split step) ------------------
    def forcing_at(self) -> str:
        o = _Lines()
        o("@nb.njit(cache=True)")
        o("def forcing_at(t, p, kt, Fe):")
        o('"""k(t)/k_m of every mesh into kt, the forcing of every edge into Fe, at time t."""',
          1)
        self._forcing_lines(o, 1)
        for m in range(len(self.s.meshes)):
            o(f"kt[{m}] = k{m}", 1)
        for e in range(len(self.edges)):
            o(f"Fe[{e}] = F{e}e", 1)
        return o.text()

    def rhs_given(self) -> str:
        s = self.s
        o = _Lines()
        o("@nb.njit(cache=True)")
        o("def rhs_given(z, p, kt, Fe, mus, modes, nv, out):")
        o('"""rhs_mode with the forcing given (kt, Fe at the time, mus = s mu of each mesh)."""',
          1)
        for mi in range(len(s.meshes)):
            o(f"sl{mi}, of{mi} = mode_slope_offset(modes[{mi}], p[{self.L.mesh[mi]['g']}])", 1)
        o("for jv in range(nv + 1):", 1)
        o("o = NS * jv", 2)
        X = [f"z[o + {2 * i}]" for i in range(self.n)]
        V = [f"z[o + {2 * i + 1}]" for i in range(self.n)]
        nm, ne = len(s.meshes), len(self.edges)
        kt = [f"kt[{m}]" for m in range(nm)]
        mus = [f"mus[{m}]" for m in range(nm)]
        acc = [f"a{i}" for i in range(self.n)]
        o("if jv == 0:", 2)
        self.accel_lines(_Terms(X, V, kt, mus, [f"Fe[{e}]" for e in range(ne)], self._p_coef),
                         acc, "mode", o, 3, slope=[(f"sl{m}", f"of{m}") for m in range(nm)])
        o("else:", 2)
        self.accel_lines(_Terms(X, V, kt, mus, ["0.0"] * ne, self._p_coef), acc, "tangent", o,
                         3, slope=[f"sl{m}" for m in range(nm)])
        for i in range(self.n):
            o(f"out[o + {2 * i}] = {V[i]}", 2)
            o(f"out[o + {2 * i + 1}] = a{i}", 2)
        return o.text()

    # ---- the split step, specialised to the structure ---------------------------------------
    # A step that crosses |y| = 1 is redone split at the crossing (about 1 step in 100 in a
    # sweep). The generic rk4_split_step of the template takes ~25 unsplit steps' time for it
    # (loops over arrays, calls with array arguments); the generated one is the same algorithm
    # and arithmetic in straight-line code on scalars, the forcing evaluated where the generic
    # one does (the tables hold only the step's ends and midpoint): the same numbers.
    def _mode_stage(self, o, I, nv, Z, K, kt, fe, mu):
        """Derivative names ``K`` (NS (nv + 1)) of the state and tangent vectors ``Z`` in the
        contact modes (slopes q_sl{m}, offsets q_of{m}), with the forcing names ``kt``/``fe``:
        rhs_given's arithmetic in its order."""
        nm, ne = len(self.s.meshes), len(self.edges)
        for jv in range(nv + 1):
            off = self.ns * jv
            X = [Z[off + 2 * i] for i in range(self.n)]
            V = [Z[off + 2 * i + 1] for i in range(self.n)]
            acc = [K[off + 2 * i + 1] for i in range(self.n)]
            if jv == 0:
                T = _Terms(X, V, [kt.format(m) for m in range(nm)],
                           [mu.format(m) for m in range(nm)],
                           [fe.format(e) for e in range(ne)], self._p_coef)
                self.accel_lines(T, acc, "mode", o, I,
                                 slope=[(f"q_sl{m}", f"q_of{m}") for m in range(nm)])
            else:
                T = _Terms(X, V, [kt.format(m) for m in range(nm)],
                           [mu.format(m) for m in range(nm)], ["0.0"] * ne, self._p_coef)
                self.accel_lines(T, acc, "tangent", o, I, slope=[f"q_sl{m}" for m in range(nm)])
            for i in range(self.n):
                o(f"{K[off + 2 * i]} = {V[i]}", I)

    def _mode_rk4(self, o, I, nv, S, hname, A, M, B):
        """One classical RK4 step of size ``hname`` of the names ``S`` in fixed contact modes,
        forcing names (kt, Fe) ``A`` at its start, ``M`` at its midpoint, ``B`` at its end:
        rk4_given_step's arithmetic in its order."""
        n = self.ns * (nv + 1)
        mu = "q_mu{}"
        o(f"q_h2 = 0.5 * {hname}", I)
        o(f"q_h6 = {hname} / 6.0", I)
        K = [[f"q_k{s}_{i}" for i in range(n)] for s in range(4)]
        self._mode_stage(o, I, nv, S, K[0], *A, mu)
        for s, (fac, frc) in enumerate((("q_h2", M), ("q_h2", M), (hname, B))):
            Zs = [f"q_s{s}_{i}" for i in range(n)]
            for i in range(n):
                o(f"{Zs[i]} = {S[i]} + {fac} * {K[s][i]}", I)
            self._mode_stage(o, I, nv, Zs, K[s + 1], *frc, mu)
        for i in range(n):
            o(f"q_n{i} = {S[i]} + q_h6 * ({K[0][i]} + 2.0 * {K[1][i]} + 2.0 * {K[2][i]} + "
              f"{K[3][i]})", I)
        for i in range(n):
            o(f"{S[i]} = q_n{i}", I)

    def _split_body(self, o, I, nv):
        """The RK4 step of size q_h from time q_t0 and state q_z* across the crossings of
        |y| = 1, given the unsplit step's end q_e*, the forcing at the start (q_ka*, q_fa*)
        and end (q_kc*, q_fc*) and s mu (q_mu*), with p the lane's parameters: the end state
        into q_e*. rk4_split_step's algorithm and arithmetic, in straight-line code on
        scalars (the generic one is the reference of the tests)."""
        s = self.s
        nm, ne = len(s.meshes), len(self.edges)
        n = self.ns * (nv + 1)
        Z = [f"q_z{i}" for i in range(n)]
        E = [f"q_e{i}" for i in range(n)]
        for mi, m in enumerate(s.meshes):
            o(f"q_md{mi} = natural_mode(q_z{2 * m.dof})", I)
            o(f"q_dn{mi} = False", I)
        o("q_ta = q_t0", I)
        o("q_hr = q_h", I)
        o("for q_it in range(NMESH):", I)
        J = I + 1
        o("q_best = -1", J)
        o("q_bth = 2.0", J)
        o("q_bm1 = 0", J)
        for mi, m in enumerate(s.meshes):
            iy = 2 * m.dof
            o(f"if not q_dn{mi}:", J)
            o(f"q_r1 = natural_mode(q_e{iy})", J + 1)
            o(f"if q_r1 != q_md{mi}:", J + 1)
            K2 = J + 2
            o(f"if q_md{mi} == 1:", K2)
            o("q_B = 1.0", K2 + 1)
            o(f"elif q_md{mi} == -1:", K2)
            o("q_B = -1.0", K2 + 1)
            o("else:", K2)
            o("q_B = 1.0 if q_r1 == 1 else -1.0", K2 + 1)
            o(f"q_th = hermite_crossing(q_z{iy}, q_hr * q_z{iy + 1}, q_e{iy}, "
              f"q_hr * q_e{iy + 1}, q_B)", K2)
            o("if q_th < q_bth:", K2)
            o("q_bth = q_th", K2 + 1)
            o(f"q_best = {mi}", K2 + 1)
            o(f"q_bm1 = 0 if q_md{mi} != 0 else q_r1", K2 + 1)
        o("if q_best < 0:", J)
        o("break", J + 1)
        o("q_hs = q_bth * q_hr", J)
        self._mode_substep(o, J, nv, Z, "q_hs", ("q_kb{}", "q_fb{}"), end_time="q_ta + q_hs")
        o("q_ta = q_ta + q_hs", J)
        o("q_hr = q_h - (q_ta - q_t0)", J)
        for mi in range(nm):
            o(f"if q_best == {mi}:", J)
            o(f"q_md{mi} = q_bm1", J + 1)
            o(f"q_dn{mi} = True", J + 1)
        for mi in range(nm):
            o(f"q_ka{mi} = q_kb{mi}", J)
        for e in range(ne):
            o(f"q_fa{e} = q_fb{e}", J)
        for i in range(n):
            o(f"q_e{i} = q_z{i}", J)
        self._mode_substep(o, J, nv, E, "q_hr", ("q_kc{}", "q_fc{}"))

    def _mode_substep(self, o, I, nv, S, h, end, end_time=None):
        """An RK4 step of size ``h`` from q_ta in the meshes' current contact modes q_md*: the
        forcing at its midpoint (and, given ``end_time``, at its end into ``end``), each mesh's
        mode slope and offset, then :meth:`_mode_rk4` from the forcing at q_ta (q_ka*, q_fa*)
        to ``end``."""
        o(f"q_tm = q_ta + 0.5 * {h}", I)
        self._forcing_lines(o, I, "q_tm", "q_km{}", "q_fm{}")
        if end_time is not None:
            o(f"q_tb = {end_time}", I)
            self._forcing_lines(o, I, "q_tb", *end)
        for mi in range(len(self.s.meshes)):
            o(f"q_sl{mi}, q_of{mi} = mode_slope_offset(q_md{mi}, p[{self.L.mesh[mi]['g']}])", I)
        self._mode_rk4(o, I, nv, S, h, ("q_ka{}", "q_fa{}"), ("q_km{}", "q_fm{}"), end)

    def split_step(self, nv: int) -> str:
        """Source of split_step (nv = 0) / split_step_t (nv = 1, with the tangent vector):
        rk4_split_step for this structure, its arrays read into scalars and written back."""
        nm, ne = len(self.s.meshes), len(self.edges)
        n = self.ns * (nv + 1)
        name = "split_step_t" if nv else "split_step"
        o = _Lines()
        o("@nb.njit(cache=True)")
        o(f"def {name}(z, znew, t0, h, p, mus, ktA, FeA, ktC, FeC):")
        o(f'"""rk4_split_step(z, znew, t0, h, p, mus, {nv}, ktA, FeA, ktC, FeC, ...) in '
          'straight-line code on scalars (the same numbers): z becomes the end of the step\n    '
          'split at its crossings. The block kernels call it for the steps that cross."""', 1)
        o("q_t0 = t0", 1)
        o("q_h = h", 1)
        for i in range(n):
            o(f"q_z{i} = z[{i}]", 1)
            o(f"q_e{i} = znew[{i}]", 1)
        for mi in range(nm):
            o(f"q_mu{mi} = mus[{mi}]", 1)
            o(f"q_ka{mi} = ktA[{mi}]", 1)
            o(f"q_kc{mi} = ktC[{mi}]", 1)
        for e in range(ne):
            o(f"q_fa{e} = FeA[{e}]", 1)
            o(f"q_fc{e} = FeC[{e}]", 1)
        self._split_body(o, 1, nv)
        for i in range(n):
            o(f"z[{i}] = q_e{i}", 1)
        return o.text()

    # ---- the module ------------------------------------------------------------------------
    def header(self) -> str:
        s, L = self.s, self.L
        o = _Lines()
        o(f'"""Generated by geardyn.numerics.codegen for system structure {L.system_key} '
          f'({s.label}). Do not edit."""')
        o("import math")
        o("")
        o("import numba as nb")
        o("import numpy as np")
        o("")
        o("TWO_PI = 2.0 * math.pi")
        o(f"NS = {self.ns}")
        o(f"NMESH = {len(s.meshes)}")
        o(f"NEDGE = {len(self.edges)}")
        o(f"MESH_Y = {tuple(2 * m.dof for m in s.meshes)!r}")
        o(f"MESH_P = {tuple(tuple(L.mesh[i][f] for f in MESH_FIELDS) for i in range(len(s.meshes)))!r}")
        o(f"MESH_LOADP = {tuple(L.load[e] for e in self.mesh_edge)!r}")
        o(f"TORQ_P = {tuple(t['rho'] for t in L.torque) + (0,)!r}")
        check = sorted(set([2 * i for i in range(self.n)] + [2 * d + 1 for d in self.edges]))
        o(f"CHECK_IDX = {tuple(check)!r}")
        for i, name in enumerate(SL.NAMES):
            o(f"{name} = {i}")
        o(f"NSTAT_MESH = {SL.NSTAT_MESH}")
        return o.text()

    def module(self) -> str:
        tmpl = resources.files("geardyn.numerics").joinpath("_kernel_template.py").read_text()
        tmpl = tmpl[tmpl.index(_TEMPLATE_MARK):]
        parts = [self.header(), "", tmpl, "", "# ---- generated physics " + "-" * 60, "",
                 self.rhs_mode(), "", self.rhs(), "", self.forcing_at(), "", self.rhs_given(), "",
                 self.split_step(0), "", self.split_step(1)]
        for W, tangent in RK4_VARIANTS:
            parts += ["", "", self.rk4_block(W, tangent)]
        return "\n".join(parts)


def generate(system) -> tuple[str, str]:
    """(source, content hash) of the generated module for ``system``'s structure."""
    src = Generator(system).module()
    return src, hashlib.sha256(src.encode()).hexdigest()[:20]
