"""Generic parts of the compiled kernels: source text that :mod:`geardyn.numerics.codegen` appends
to the physics it generates for one system structure (numerics layer).

This file is not imported: its text is compiled inside each generated module, after the
generated definitions it refers to: the sizes ``NS`` (states), ``NMESH``; ``MESH_Y`` (state
index of each mesh's deflection), ``MESH_P`` (p indices of each mesh block, see
:data:`geardyn.numerics.layout.MESH_FIELDS`), ``CHECK_IDX`` (state components checked for a
blow-up), and the generated ``rhs_mode(t, z, p, modes, sgns, nv, out)``. Every arithmetic
operation on one mesh is the one of the seed pair's kernels of geardyn 0.1 in the same order,
so a one-mesh system gives the same numbers bit for bit.
"""

# ---- contact modes and friction --------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def natural_mode(y):
    """Contact mode of a deflection y [units of b]: -1 back flank, 0 gap, +1 drive flank."""
    if y > 1.0:
        return 1
    if y < -1.0:
        return -1
    return 0


@nb.njit(cache=True, inline="always")
def mode_slope_offset(mode, g):
    """f(y) = slope*y + offset in contact mode -1 (back flank), 0 (gap) or +1 (drive flank)."""
    if mode == 0:
        return g, 0.0
    elif mode > 0:
        return 1.0, -(1.0 - g)
    else:
        return 1.0, 1.0 - g


@nb.njit(cache=True, inline="always")
def friction_sign(t, p, m):
    """+1, or with reversing friction -1 between the pitch phase and the end of mesh m's cycle."""
    b = MESH_P[m]
    if p[b[3]] < 0.5:
        return 1.0
    theta = (p[0] * p[b[5]] * t + p[b[6]]) % TWO_PI
    return 1.0 if theta < p[b[4]] else -1.0


@nb.njit(cache=True)
def natural_modes(q, modes):
    for m in range(NMESH):
        modes[m] = natural_mode(q[MESH_Y[m]])


@nb.njit(cache=True)
def friction_signs(t, p, sgns):
    for m in range(NMESH):
        sgns[m] = friction_sign(t, p, m)


@nb.njit(cache=True)
def next_friction_switch(t, p):
    """Next time > t at which some mesh's friction sign jumps (inf if none does)."""
    best = np.inf
    for m in range(NMESH):
        b = MESH_P[m]
        if p[b[3]] < 0.5:
            continue
        w = p[0] * p[b[5]]
        psi = p[b[6]]
        cyc = math.floor((w * t + psi) / TWO_PI)
        for k in range(int(cyc), int(cyc) + 3):
            for ph in (0.0, p[b[4]]):
                ts = (TWO_PI * k + ph - psi) / w
                if ts > t * (1.0 + 1e-14) + 1e-300 and ts < best:
                    best = ts
    return best


@nb.njit(cache=True)
def jacobian(t, q, p, J):
    """Exact Jacobian d(dq/dt)/dq of the piecewise-linear model at (t, q) into J (NS x NS).

    The model is linear inside each contact mode; on a kink |y| = 1 the gap side is taken."""
    modes = np.zeros(NMESH, dtype=np.int64)
    sgns = np.zeros(NMESH)
    natural_modes(q, modes)
    friction_signs(t, p, sgns)
    z = np.zeros(2 * NS)
    col = np.zeros(2 * NS)
    z[:NS] = q
    for k in range(NS):
        z[NS:] = 0.0
        z[NS + k] = 1.0
        rhs_mode(t, z, p, modes, sgns, 1, col)
        for i in range(NS):
            J[i, k] = col[NS + i]


# ---- RK4 across kinks ------------------------------------------------------------------------
@nb.njit(cache=True)
def hermite_crossing(y0, d0, y1, d1, B):
    """theta in [0, 1] where the cubic Hermite through (y0, d0 = h y0'), (y1, d1 = h y1')
    equals B; a sign change of y - B between the ends is assumed. Newton's method from the
    linear interpolation, kept inside the bracket (a bisection step where Newton leaves it)."""
    a = 2.0 * y0 + d0 - 2.0 * y1 + d1
    b = -3.0 * y0 - 2.0 * d0 + 3.0 * y1 - d1
    c = d0
    d = y0 - B
    lo = 0.0
    hi = 1.0
    g_lo = d
    th = d / (y0 - y1) if y0 != y1 else 0.5
    th = min(max(th, 0.0), 1.0)
    for _ in range(60):
        g = ((a * th + b) * th + c) * th + d
        if g == 0.0:
            return th
        if (g > 0.0) == (g_lo > 0.0):
            lo = th
        else:
            hi = th
        dg = (3.0 * a * th + 2.0 * b) * th + c
        nt = th - g / dg if dg != 0.0 else 0.5 * (lo + hi)
        if not (lo < nt < hi):
            nt = 0.5 * (lo + hi)
        if abs(nt - th) <= 1e-15 or hi - lo <= 1e-15:
            return nt
        th = nt
    return th


@nb.njit(cache=True)
def rk4_given_step(z, h, p, modes, mus, nv, kt0, Fe0, ktm, Fem, kt1, Fe1, k1, k2, k3, k4, tmp):
    """One classical RK4 step of size h in fixed contact modes, with the forcing given at its
    start (kt0, Fe0), midpoint and end."""
    n = NS * (nv + 1)
    rhs_given(z, p, kt0, Fe0, mus, modes, nv, k1)
    for i in range(n):
        tmp[i] = z[i] + 0.5 * h * k1[i]
    rhs_given(tmp, p, ktm, Fem, mus, modes, nv, k2)
    for i in range(n):
        tmp[i] = z[i] + 0.5 * h * k2[i]
    rhs_given(tmp, p, ktm, Fem, mus, modes, nv, k3)
    for i in range(n):
        tmp[i] = z[i] + h * k3[i]
    rhs_given(tmp, p, kt1, Fe1, mus, modes, nv, k4)
    for i in range(n):
        z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@nb.njit(cache=True)
def rk4_split_step(z, znew, t0, h, p, mus, nv, ktA, FeA, ktC, FeC, sw, sf, modes, done):
    """RK4 step of size h from state z (with nv tangent vectors) across gap crossings.

    ``znew`` is the unsplit step's end state; ktA, FeA and ktC, FeC the forcing at the step's
    start and end (from the tables). The first crossing (smallest theta on the cubic Hermite
    of the step, over the meshes whose mode changed) is located; the step goes to it in the
    old modes, then that mesh switches (into the gap, or from the gap onto the flank it
    reached) and the rest of the step follows. A mesh switches at most once per step, so a
    crossing of another mesh is located on the rest of the step in turn. The forcing is
    evaluated at the crossing and at the sub-steps' midpoints (three times for one crossing);
    the friction signs are the step's midpoint ones. Work arrays: sw (>= 5, n), sf (>= 6,
    max(NMESH, NEDGE)), modes and done (NMESH, int64).

    The block kernels run the generated ``split_step``/``split_step_t`` instead (this algorithm
    and arithmetic in straight-line code for the structure, much faster); this generic one is
    their reference (tests/test_split_step.py)."""
    n = NS * (nv + 1)
    k1, k2, k3, k4, tmp = sw[0], sw[1], sw[2], sw[3], sw[4]
    kta, Fea, ktm, Fem, ktb, Feb = sf[0], sf[1], sf[2], sf[3], sf[4], sf[5]
    for m in range(NMESH):
        modes[m] = natural_mode(z[MESH_Y[m]])
        done[m] = 0
        kta[m] = ktA[m]
    for e in range(NEDGE):
        Fea[e] = FeA[e]
    ta = t0
    hrem = h
    for it in range(NMESH):
        best = -1
        best_th = 2.0
        best_m1 = 0
        for m in range(NMESH):
            if done[m]:
                continue
            iy = MESH_Y[m]
            r0 = modes[m]
            r1 = natural_mode(znew[iy])
            if r1 == r0:
                continue
            if r0 == 1:
                B = 1.0
            elif r0 == -1:
                B = -1.0
            else:
                B = 1.0 if r1 == 1 else -1.0
            th = hermite_crossing(z[iy], hrem * z[iy + 1], znew[iy], hrem * znew[iy + 1], B)
            if th < best_th:
                best_th = th
                best = m
                best_m1 = 0 if r0 != 0 else r1
        if best < 0:
            break
        hs = best_th * hrem
        forcing_at(ta + 0.5 * hs, p, ktm, Fem)
        forcing_at(ta + hs, p, ktb, Feb)
        rk4_given_step(z, hs, p, modes, mus, nv, kta, Fea, ktm, Fem, ktb, Feb, k1, k2, k3, k4,
                       tmp)
        ta = ta + hs
        hrem = h - (ta - t0)
        modes[best] = best_m1
        done[best] = 1
        for m in range(NMESH):
            kta[m] = ktb[m]
        for e in range(NEDGE):
            Fea[e] = Feb[e]
        for i in range(n):
            znew[i] = z[i]
        forcing_at(ta + 0.5 * hrem, p, ktm, Fem)
        rk4_given_step(znew, hrem, p, modes, mus, nv, kta, Fea, ktm, Fem, ktC, FeC, k1, k2, k3,
                       k4, tmp)
    for i in range(n):
        z[i] = znew[i]


# ---- adaptive Dormand-Prince 5(4) with event location ------------------------------------------
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
])
_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
# dense output (continuous extension of order 4), as in Hairer & Wanner / scipy's RK45
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


@nb.njit(cache=True)
def dp_step(t, z, h, p, modes, sgns, nv, K, znew, tmp):
    """One Dormand-Prince step from (t, z) with K[0] = f(t, z) given; fills K[1:7], znew.
    The 5th-order weights are the last row of _A (first same as last)."""
    n = z.shape[0]
    for s in range(1, 7):
        for i in range(n):
            acc = 0.0
            for r in range(s):
                acc += _A[s, r] * K[r, i]
            tmp[i] = z[i] + h * acc
        if s < 6:
            rhs_mode(t + _C[s] * h, tmp, p, modes, sgns, nv, K[s])
        else:
            for i in range(n):
                znew[i] = tmp[i]
            rhs_mode(t + h, znew, p, modes, sgns, nv, K[6])


@nb.njit(cache=True)
def dense(z, h, K, theta, i):
    """Component i of the dense output at t + theta h."""
    acc = 0.0
    th = theta
    for c in range(4):
        col = 0.0
        for s in range(7):
            col += K[s, i] * _P[s, c]
        acc += col * th
        th *= theta
    return z[i] + h * acc


@nb.njit(cache=True, inline="always")
def event_value(mode, y):
    """Signed distance into the current mode's region (>= 0 inside)."""
    if mode > 0:
        return y - 1.0
    elif mode < 0:
        return -1.0 - y
    return 1.0 - abs(y)


@nb.njit(cache=True)
def locate_crossing(z, znew, h, K, mode, iy):
    """First crossing of a mesh's contact-mode boundary (its deflection at state index iy)
    inside an accepted step (z -> znew).

    The dense output is scanned at 8 points (a crossing and return can hide inside a step);
    the first crossing is located by Illinois-modified regula falsi on the dense output.
    Returns (new mode, theta in [0, 1] of the crossing); (mode, 1.0) when there is none, and
    theta = 0 when the step starts on the wrong side (grazing), with the mode of the sample.
    """
    th_lo = 0.0
    g_lo = event_value(mode, z[iy])
    for k in range(1, 9):
        th = k / 8.0
        yk = znew[iy] if k == 8 else dense(z, h, K, th, iy)
        gk = event_value(mode, yk)
        if gk < 0.0:
            if g_lo < 0.0:
                return natural_mode(yk), 0.0
            a, b = th_lo, th
            ga, gb = g_lo, gk
            side = 0
            for _ in range(100):
                c = (a * gb - b * ga) / (gb - ga)
                gc = event_value(mode, dense(z, h, K, c, iy))
                if gc * gb > 0.0:
                    b, gb = c, gc
                    if side == -1:
                        ga *= 0.5
                    side = -1
                elif gc * ga > 0.0:
                    a, ga = c, gc
                    if side == 1:
                        gb *= 0.5
                    side = 1
                else:
                    b = c
                    break
                if abs(b - a) < 1e-15:
                    break
            # from the gap onto a flank (the sign of the sample past the crossing), or from a
            # flank into the gap
            if mode == 0:
                return (1 if yk > 0.0 else -1), b
            return 0, b
        th_lo = th
        g_lo = gk
    return mode, 1.0


# carry: what one slice of dp45_run hands to the next, so a run in slices equals one run
C_T, C_H, C_NEXT_PERIOD, C_NEXT_GRID, C_LSUM, C_LACC, C_JUST, C_STEPS, C_STARTED = range(9)
C_DONE = 9  # 1.0 once the run has ended (its last period done, or failed)
C_MODES = 10


def carry_size(n):
    """Length of dp45_run's carry for a state of n values (states and tangent vectors)."""
    return C_MODES + 2 * NMESH + n


@nb.njit(cache=True)
def dp45_run(z0, p, n_transient, n_keep, M, store, rtol, atol, renorm, max_steps,
             poinc, grid, stats, counters, lyap_trace, carry, per_stop, store_from,
             max_slice):
    """Adaptive Dormand-Prince 5(4) over n_transient + n_keep periods T, events located.

    Parameters
    ----------
    z0 : (NS (1 + nv),) float array
        Initial state and nv tangent vectors at t_bar = 0; overwritten with the state reached.
    p : packed parameters.
    n_transient, n_keep : int
        Periods T discarded, then kept.
    M : int
        Output grid points per kept period (dense output), for the time series and statistics.
    store : bool
        Write the grid of the kept periods from ``store_from`` on ((n_keep - store_from) M + 1
        points, NS) into ``grid``.
    rtol, atol : float
        Tolerances on the NS physical states (the tangent vectors follow the same steps).
    renorm : bool
        Normalise each tangent vector at every period end and accumulate the log growth of the
        first over the kept periods (largest Lyapunov exponent) into ``lyap_trace``.
    poinc : (n_keep, NS)
        States at the kept period ends t_bar = (n_transient + k) T, k = 1..n_keep.
    stats : (NMESH, NSTAT_MESH) statistics over the kept grid, accumulated (initialised by the
        caller); the gap and back-flank entries hold exact times from the located events.
    counters : (6,) int64: accepted steps, rejected steps, rhs evaluations, events,
        status (0 ok, 1 blow-up, 2 too many steps), kept-grid samples.
    carry : float array of ``carry_size()``; carry[C_STARTED] = 0 on the first call.
    per_stop : int
        Return at the end of this period (a slice); the next call goes on from ``carry``.
    max_slice : int
        Return after this many steps (tried, accepted or not) at the latest (a slice that ends
        inside a period; <= 0: no bound); the next call goes on from ``carry`` with the step
        it would have taken, so a run in slices takes the steps of one run.
        ``carry[C_DONE]`` is 1.0 once the run has ended.

    Returns
    -------
    float : time of failure (0 if none).
    """
    n = z0.shape[0]
    nv = n // NS - 1
    w = p[0]
    T = TWO_PI * p[1] / w
    K = np.zeros((7, n))
    z = z0.copy()
    znew = np.zeros(n)
    tmp = np.zeros(n)
    modes = np.zeros(NMESH, dtype=np.int64)
    sgns = np.zeros(NMESH)
    new_modes = np.zeros(NMESH, dtype=np.int64)
    sg_new = np.zeros(NMESH)
    ktg = np.zeros(NMESH)
    evg = np.zeros(NMESH)
    total = n_transient + n_keep
    t_end = total * T
    t_keep = n_transient * T
    n_grid = n_keep * M + 1 if M > 0 else 0
    if carry[C_STARTED] == 0.0:
        t = 0.0
        for m in range(NMESH):
            iy = MESH_Y[m]
            mode = natural_mode(z[iy])
            if z[iy] == 1.0 or z[iy] == -1.0:
                mode = 0 if z[iy] * z[iy + 1] < 0 else (1 if z[iy] > 0 else -1)
            modes[m] = mode
            sgns[m] = friction_sign(1e-12 * T, p, m)
        h = T / 64.0
        rhs_mode(t, z, p, modes, sgns, nv, K[0])
        counters[2] += 1
        next_period = 1
        next_grid = 0
        lsum = 0.0
        lacc = 0.0
        steps = 0
        just_switched = False
        carry[C_STARTED] = 1.0
    else:
        t = carry[C_T]
        h = carry[C_H]
        next_period = int(carry[C_NEXT_PERIOD])
        next_grid = int(carry[C_NEXT_GRID])
        lsum = carry[C_LSUM]
        lacc = carry[C_LACC]
        just_switched = carry[C_JUST] != 0.0
        steps = int(carry[C_STEPS])
        for m in range(NMESH):
            modes[m] = int(carry[C_MODES + m])
            sgns[m] = carry[C_MODES + NMESH + m]
        for i in range(n):
            K[0, i] = carry[C_MODES + 2 * NMESH + i]
    status_t = 0.0
    done = False
    slice_steps = 0
    while True:
        t_stop = next_period * T
        if next_period == total and t >= t_stop * (1 - 1e-15):
            done = True
            break
        if max_slice > 0 and slice_steps >= max_slice:
            break
        slice_steps += 1
        t_fric = next_friction_switch(t, p)
        t_target = min(t_fric, t_stop)
        # mode consistency at the start of a step (guards against drift after grazing)
        if not just_switched:
            changed = False
            for m in range(NMESH):
                nm = natural_mode(z[MESH_Y[m]])
                if nm != modes[m]:
                    modes[m] = nm
                    counters[3] += 1
                    changed = True
            if changed:
                rhs_mode(t, z, p, modes, sgns, nv, K[0])
                counters[2] += 1
        steps += 1
        if steps > max_steps:
            counters[4] = 2
            status_t = t
            done = True
            break
        hit = False
        if t + h >= t_target - 1e-13 * T:
            h_try = t_target - t
            hit = True
        else:
            h_try = h
        dp_step(t, z, h_try, p, modes, sgns, nv, K, znew, tmp)
        counters[2] += 6
        # error estimate on the NS physical states
        err = 0.0
        for i in range(NS):
            e = 0.0
            for s in range(7):
                e += _E[s] * K[s, i]
            e *= h_try
            sc = atol + rtol * max(abs(z[i]), abs(znew[i]))
            err += (e / sc) ** 2
        err = math.sqrt(err / float(NS))
        if not (err <= 1.0):
            counters[1] += 1
            if math.isnan(err):
                fac = 0.1
            else:
                fac = max(0.2, 0.9 * err ** -0.2)
            h = h_try * fac
            if h < 1e-14 * T:
                counters[4] = 1
                status_t = t
                done = True
                break
            continue
        counters[0] += 1
        # ---- event location: the first crossing of |y_m| = 1 over the meshes ----
        theta_ev = 1.0
        ev_mesh = -1
        ev_mode = 0
        grazing = False
        for m in range(NMESH):
            nm, th = locate_crossing(z, znew, h_try, K, modes[m], MESH_Y[m])
            if nm != modes[m] and th == 0.0:
                modes[m] = nm
                counters[3] += 1
                grazing = True
            elif nm != modes[m] and th < theta_ev:
                theta_ev = th
                ev_mesh = m
                ev_mode = nm
        if grazing:
            rhs_mode(t, z, p, modes, sgns, nv, K[0])
            counters[2] += 1
            just_switched = True
            continue
        for m in range(NMESH):
            new_modes[m] = modes[m]
        if ev_mesh >= 0:
            new_modes[ev_mesh] = ev_mode
            # redo the step exactly to the crossing, in the old modes (smooth there)
            h_ev = theta_ev * h_try
            dp_step(t, z, h_ev, p, modes, sgns, nv, K, znew, tmp)
            counters[2] += 6
            h_done = h_ev
            hit = hit and theta_ev >= 1.0
        else:
            h_done = h_try
        t_new = t + h_done
        if hit:
            t_new = t_target
        # ---- outputs on the grid and statistics over the kept window ----
        if M > 0:
            while next_grid < n_grid:
                tg = t_keep + next_grid * (T / M)
                if next_grid == n_grid - 1:
                    tg = t_end
                if tg > t_new + 1e-12 * T:
                    break
                if tg < t - 1e-12 * T:
                    next_grid += 1
                    continue
                th = (tg - t) / h_done if h_done > 0 else 1.0
                th = min(th, 1.0)
                th = max(th, 0.0)
                if store and next_grid >= store_from * M:
                    for i in range(NS):
                        grid[next_grid - store_from * M, i] = dense(z, h_done, K, th, i)
                if next_grid > 0:
                    mesh_forcing(tg, p, ktg, evg)
                    for m in range(NMESH):
                        iy = MESH_Y[m]
                        yg = dense(z, h_done, K, th, iy)
                        ydg = dense(z, h_done, K, th, iy + 1)
                        accumulate_sample(stats, m, yg, ydg, ktg[m], evg[m], p)
                    counters[5] += 1
                next_grid += 1
        if t_new > t_keep:
            dt_in = t_new - max(t, t_keep)
            for m in range(NMESH):
                if modes[m] == 0:
                    stats[m, S_GAP] += dt_in
                elif modes[m] < 0:
                    stats[m, S_BACK] += dt_in
        if ev_mesh >= 0 and modes[ev_mesh] == 0 and t_new > t_keep:
            # an impact: re-contact from the gap onto a flank; |y'| at the located crossing
            vimp = abs(znew[MESH_Y[ev_mesh] + 1])
            if new_modes[ev_mesh] > 0:
                stats[ev_mesh, S_IMP_DRIVE] += 1.0
            else:
                stats[ev_mesh, S_IMP_BACK] += 1.0
            if vimp > stats[ev_mesh, S_IMP_VMAX]:
                stats[ev_mesh, S_IMP_VMAX] = vimp
        # accept
        for i in range(n):
            z[i] = znew[i]
        t = t_new
        ok = True
        for i in CHECK_IDX:
            if not (abs(z[i]) < 1e8):
                ok = False
        if not ok:
            counters[4] = 1
            status_t = t
            done = True
            break
        if renorm and nv > 0:
            # keep the tangent vectors representable within long periods (low w_bar):
            # renormalise when a norm leaves [1e-100, 1e100]; the log growth of the first is
            # kept in lacc and added at the period end
            rescaled = False
            for j in range(nv):
                nrm = 0.0
                for i in range(NS):
                    nrm += z[NS * (j + 1) + i] ** 2
                nrm = math.sqrt(nrm)
                if nrm > 1e100 or (0.0 < nrm < 1e-100):
                    for i in range(NS):
                        z[NS * (j + 1) + i] /= nrm
                    if j == 0:
                        lacc += math.log(nrm)
                    rescaled = True
            if rescaled:
                rhs_mode(t, z, p, modes, sgns, nv, K[6])
                counters[2] += 1
        just_switched = False
        switched = False
        for m in range(NMESH):
            sg_new[m] = friction_sign(t + 1e-9 * T, p, m)
            if new_modes[m] != modes[m] or sg_new[m] != sgns[m]:
                switched = True
        if switched:
            for m in range(NMESH):
                if new_modes[m] != modes[m]:
                    counters[3] += 1
                    just_switched = True
                modes[m] = new_modes[m]
                sgns[m] = sg_new[m]
            rhs_mode(t, z, p, modes, sgns, nv, K[0])
            counters[2] += 1
        else:
            for i in range(n):  # first same as last
                K[0, i] = K[6, i]
        # period end: Poincare sample, renormalisation
        at_end = False
        if abs(t - t_stop) <= 1e-12 * T:
            t = t_stop
            kidx = next_period - n_transient - 1
            if kidx >= 0:
                for i in range(NS):
                    poinc[kidx, i] = z[i]
            if renorm and nv > 0:
                # normalise every period (the transient too, against overflow); the log growth
                # of the first vector over the kept periods is the largest Lyapunov exponent
                bad = False
                for j in range(nv):
                    nrm = 0.0
                    for i in range(NS):
                        nrm += z[NS * (j + 1) + i] ** 2
                    nrm = math.sqrt(nrm)
                    if not (nrm > 0.0 and nrm < 1e300):
                        bad = True
                        break
                    for i in range(NS):
                        z[NS * (j + 1) + i] /= nrm
                    if j == 0:
                        if kidx >= 0:
                            lsum += math.log(nrm) + lacc
                            if lyap_trace.shape[0] > kidx:
                                lyap_trace[kidx] = lsum / ((kidx + 1) * T)
                        lacc = 0.0
                if bad:
                    counters[4] = 1
                    status_t = t
                    done = True
                    break
                rhs_mode(t, z, p, modes, sgns, nv, K[0])
                counters[2] += 1
            if next_period == total:
                done = True
                break
            at_end = next_period >= per_stop
            next_period += 1
        # next step size
        if not hit and not just_switched:
            if err == 0.0:
                fac = 5.0
            else:
                fac = min(5.0, max(0.2, 0.9 * err ** -0.2))
            h = h_try * fac
        if at_end:
            break
    for i in range(n):
        z0[i] = z[i]
    carry[C_T] = t
    carry[C_H] = h
    carry[C_NEXT_PERIOD] = next_period
    carry[C_NEXT_GRID] = next_grid
    carry[C_LSUM] = lsum
    carry[C_LACC] = lacc
    carry[C_JUST] = 1.0 if just_switched else 0.0
    carry[C_STEPS] = steps
    carry[C_DONE] = 1.0 if done else 0.0
    for m in range(NMESH):
        carry[C_MODES + m] = modes[m]
        carry[C_MODES + NMESH + m] = sgns[m]
    for i in range(n):
        carry[C_MODES + 2 * NMESH + i] = K[0, i]
    return status_t


# ---- forcing tables and statistics ------------------------------------------------------------
@nb.njit(cache=True)
def mesh_forcing(t, p, kt, ev):
    """k_m(t)/k_m and e_m(t)/b_m of every mesh at nondimensional time t."""
    w = p[0]
    for m in range(NMESH):
        b = MESH_P[m]
        wm = w * p[b[5]]
        nk = int(p[b[7]])
        ne = int(p[b[8]])
        hb = int(p[b[9]])
        k = 1.0
        for i in range(nk):
            j = hb + 3 * i
            k += p[j + 1] * math.cos(p[j] * wm * t + p[j + 2])
        e = 0.0
        for i in range(ne):
            j = hb + 3 * (nk + i)
            e += p[j + 1] * math.cos(p[j] * wm * t + p[j + 2])
        kt[m] = k
        ev[m] = e


@nb.njit(cache=True)
def accumulate_sample(stats, m, y, yd, kt, ev, p):
    """Add one sample (y, y' of mesh m at a time where k(t)/k_m = kt, e/b = ev) to its stats."""
    st = stats[m]
    st[S_SUM] += y
    st[S_SUM2] += y * y
    st[S_MAX] = max(st[S_MAX], y)
    st[S_MIN] = min(st[S_MIN], y)
    st[S_YDMAX] = max(st[S_YDMAX], yd)
    st[S_YDMIN] = min(st[S_YDMIN], yd)
    b = MESH_P[m]
    c = min(max(y, -1.0), 1.0)
    F = kt * (y - (1.0 - p[b[1]]) * c) + 2.0 * p[b[0]] * yd
    st[S_FSUM] += F
    st[S_FSUM2] += F * F
    st[S_FMAX] = max(st[S_FMAX], F)
    st[S_FMIN] = min(st[S_FMIN], F)
    C = (max(F, 0.0) if y > 1.0 else 0.0) + (min(F, 0.0) if y < -1.0 else 0.0)
    st[S_CSUM] += C
    st[S_CSUM2] += C * C
    st[S_CMAX] = max(st[S_CMAX], C)
    st[S_CMIN] = min(st[S_CMIN], C)
    st[S_PSUM] += y - c
    d = y + ev
    st[S_DSUM] += d
    st[S_DSUM2] += d * d
    st[S_DMAX] = max(st[S_DMAX], d)
    st[S_DMIN] = min(st[S_DMIN], d)


@nb.njit(cache=True)
def mesh_table(p, m, h, Nm, TB, off, W, l):
    """Rows kt, Ft, mus, sgn, ev of mesh m at the 2 Nm + 1 half steps of its own cycle (step h),
    for lane l of a block of W lanes, into TB[off + (j * 5 + r) * W + l]. Ft is the forcing of
    the mesh's own edge: its mean load plus the error forcing -e''/b."""
    b = MESH_P[m]
    w = p[0]
    wm = w * p[b[5]]
    nk = int(p[b[7]])
    ne = int(p[b[8]])
    hb = int(p[b[9]])
    for jj in range(2 * Nm + 1):
        tj = 0.5 * h * jj
        k55 = 1.0
        F = p[MESH_LOADP[m]]
        for i in range(nk):
            j = hb + 3 * i
            k55 += p[j + 1] * math.cos(p[j] * wm * tj + p[j + 2])
        e = 0.0
        for i in range(ne):
            j = hb + 3 * (nk + i)
            nw = p[j] * wm
            # -e''/b for e/b = a cos(n w t + ph)
            F += nw * nw * p[j + 1] * math.cos(nw * tj + p[j + 2])
            e += p[j + 1] * math.cos(p[j] * wm * tj + p[j + 2])
        # friction sign evaluated just inside each half interval, so a reversal at a step
        # boundary is seen by the stages that follow it
        s = friction_sign(tj + 1e-9 * h, p, m)
        o = off + jj * 5 * W + l
        TB[o] = k55
        TB[o + W] = F
        TB[o + 2 * W] = s * p[b[2]]
        TB[o + 3 * W] = s
        TB[o + 4 * W] = e


@nb.njit(cache=True)
def torque_table(p, k, h, Nt, TB, off, W, l):
    """cos(w_k t + phase_k) of torque source k at its 2 Nt + 1 half steps, into TB."""
    rho = p[TORQ_P[k]]
    ph = p[TORQ_P[k] + 1]
    wt = p[0] * rho
    for jj in range(2 * Nt + 1):
        tj = 0.5 * h * jj
        TB[off + jj * W + l] = math.cos(wt * tj + ph)
