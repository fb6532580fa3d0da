"""Gear trains (geardyn.model.train) against formulations written out here, independently of the
assembly: the seed's pair, a series spring, the steady state of M, C, K in absolute coordinates
solved in the frequency domain, the energy of an undamped train, limits of stiff shafts and
heavy idlers, and natural frequencies by hand."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import geardyn
from conftest import BASE, physical_table
from geardyn.cli import main
from geardyn.errors import ConfigError
from geardyn.model.params import PhysicalParams


def _gear(name, z, r, inertia, support=None):
    g = {"name": name, "teeth": z, "base_radius": r, "inertia": inertia}
    if support:
        g.update(support)
    return g


def _pair_as_train(t: dict, friction="constant", pitch=math.pi, g=0.0) -> dict:
    """The [physical] pair t as a one-mesh train (line of action along y)."""
    sup1 = {"mass": t["m1"], "kx": t["k1x"], "ky": t["k1y"], "cx": t["c1x"], "cy": t["c1y"]}
    sup2 = {"mass": t["m2"], "kx": t["k2x"], "ky": t["k2y"], "cx": t["c2x"], "cy": t["c2y"]}
    return {"train": {"input": "pinion", "output": "wheel", "input_torque": t["T1"]},
            "gear": [_gear("pinion", t["z1"], t["r1"], t["I1"], sup1),
                     _gear("wheel", t["z2"], t["r2"], t["I2"], sup2)],
            "mesh": [{"name": "m1", "driving": "pinion", "driven": "wheel", "km": t["km"],
                      "ka": t["ka"], "phi": t["phi"], "c": t["c"], "b": t["b"], "ea": t["ea"],
                      "eb": t["eb"], "phia": t["phia"], "phib": t["phib"], "mu": t["mu"],
                      "beta": t["beta"], "H": t["H"], "friction": friction,
                      "pitch_phase": pitch, "gap_stiffness_ratio": g,
                      "line_of_action_deg": 90.0}]}


def _compare_pair_and_train(pair_model, train_model, omega, periods=30, transient=40):
    kw = dict(omega=omega, periods=periods, transient=transient, lyapunov=False)
    a = geardyn.simulate(pair_model, **kw)
    b = geardyn.simulate(train_model, **kw)
    assert a.states.shape == b.states.shape
    return a, b


# ---- the pair is a one-mesh train ----------------------------------------------------------------
@pytest.mark.parametrize("friction,g", [("constant", 0.0), ("reversing", 0.1)])
def test_physical_pair_as_a_train_gives_the_pair(friction, g):
    t = physical_table(T2=93.73 * 67 / 21, mu=0.05)  # the load that balances T1 through 67/21
    pair = geardyn.load({"physical": dict(t, friction=friction, pitch_phase=2.0,
                                          gap_stiffness_ratio=g)})
    train = geardyn.load(_pair_as_train(t, friction, 2.0, g))
    w = pair.omega_from_speed(24000)
    assert abs(train.omega_from_speed(24000) - w) < 1e-12 * w
    a, b = _compare_pair_and_train(pair, train, w)
    assert a.counters["events"] > 50  # the gap is crossed
    assert np.max(np.abs(a.poincare - b.poincare)) < 1e-10
    assert np.max(np.abs(a.states - b.states)) < 1e-10
    for k in ("y_rms", "y_max", "y_min", "contact_loss_fraction"):
        assert abs(a.stats[k] - b.stats[k]) < 1e-10


def test_geometry_pair_as_a_train_gives_the_pair():
    pair = geardyn.load("examples/geometry.toml")
    t = {k: getattr(pair.physical, k) for k in PhysicalParams.REQUIRED}
    assert abs(t["T2"] - t["T1"] * t["z2"] / t["z1"]) < 1e-9 * t["T2"]  # balanced torques
    ph = pair.physical
    cfg = _pair_as_train(t, ph.friction, ph.pitch_phase, ph.gap_stiffness_ratio)
    cfg["mesh"][0]["stiffness_harmonics"] = [list(h) for h in ph.stiffness_harmonics]
    cfg["mesh"][0]["error_harmonics"] = [list(h) for h in ph.error_harmonics]
    train = geardyn.load(cfg)
    a, b = _compare_pair_and_train(pair, train, pair.omega_from_speed(6000.0), 20, 20)
    assert np.max(np.abs(a.poincare - b.poincare)) < 1e-10


def test_nondimensional_pair_as_a_train_gives_the_pair():
    """SI values chosen to give BASE's groups exactly (beta = H = 0: no friction arms)."""
    nd = BASE
    km, b, r1, r2, I1, I2, z1, z2 = 2e8, 1e-5, 0.02, 0.06, 2e-4, 6e-3, 20, 60
    m = 1.0 / (r1 ** 2 / I1 + r2 ** 2 / I2)
    wn = math.sqrt(km / m)
    m1, m2 = m / nd["k25"], m / nd["k45"]
    T1 = nd["Fm"] * km * b / (m * (r1 / I1 + r2 * (z2 / z1) / I2))
    t = dict(z1=z1, z2=z2, r1=r1, r2=r2, m1=m1, m2=m2, I1=I1, I2=I2,
             k1x=nd["k11"] * m1 * wn ** 2, k1y=nd["k22"] * m1 * wn ** 2,
             k2x=nd["k33"] * m2 * wn ** 2, k2y=nd["k44"] * m2 * wn ** 2,
             c1x=2 * nd["xi11"] * m1 * wn, c1y=2 * nd["xi22"] * m1 * wn,
             c2x=2 * nd["xi33"] * m2 * wn, c2y=2 * nd["xi44"] * m2 * wn, km=km,
             ka=nd["ka"] * km, phi=nd["phi"], c=2 * nd["xi55"] * m * wn, b=b, T1=T1,
             T2=T1 * z2 / z1, ea=nd["ea"] * b, eb=nd["eb"] * b, phia=nd["phia"], phib=nd["phib"],
             mu=nd["mu"], beta=0.0, H=0.0)
    pair = geardyn.load({"nondimensional": nd})
    train = geardyn.load(_pair_as_train(t))
    a, b_ = _compare_pair_and_train(pair, train, 1.2)
    assert np.max(np.abs(a.poincare - b_.poincare)) < 1e-10


# ---- an absolute-coordinate reference: M, C, K of the elements, written out here ----------------
def _absolute(cfg):
    """(M, C, K, T0, meshes, shafts, body index) in absolute coordinates (lateral x, y of the
    supported gears, then each body's rotation), linear in contact (mean stiffness, no friction).
    Each mesh: (G row, k, c, b, error harmonics, psi, cycles per input revolution)."""
    gears = {g["name"]: g for g in cfg["gear"]}
    bodies = [g["name"] for g in cfg["gear"]] + [r["name"] for r in cfg.get("rotor", [])]
    inertia = {g["name"]: g["inertia"] for g in cfg["gear"]}
    inertia.update({r["name"]: r["inertia"] for r in cfg.get("rotor", [])})
    lat = {}
    for g in cfg["gear"]:
        if "mass" in g:
            lat[g["name"]] = len(lat) * 2
    nl = 2 * len(lat)
    idx = {b: nl + i for i, b in enumerate(bodies)}
    n = nl + len(bodies)
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    for name, i in lat.items():
        g = gears[name]
        M[i, i] = M[i + 1, i + 1] = g["mass"]
        K[i, i], K[i + 1, i + 1] = g["kx"], g["ky"]
        C[i, i], C[i + 1, i + 1] = g.get("cx", 0.0), g.get("cy", 0.0)
    for b in bodies:
        M[idx[b], idx[b]] = inertia[b]
    # nominal speeds from the input (exact ratios of teeth)
    speed = {cfg["train"]["input"]: 1.0}
    for _ in range(len(bodies)):
        for m in cfg["mesh"]:
            a, b = m["driving"], m["driven"]
            if a in speed and b not in speed:
                speed[b] = speed[a] * gears[a]["teeth"] / gears[b]["teeth"]
            if b in speed and a not in speed:
                speed[a] = speed[b] * gears[b]["teeth"] / gears[a]["teeth"]
        for s in cfg.get("shaft", []):
            a, b = s["between"]
            if a in speed and b not in speed:
                speed[b] = speed[a]
            if b in speed and a not in speed:
                speed[a] = speed[b]
    meshes = []
    for m in cfg["mesh"]:
        a, b = gears[m["driving"]], gears[m["driven"]]
        G = np.zeros(n)
        G[idx[a["name"]]] += a["base_radius"]
        G[idx[b["name"]]] -= b["base_radius"]
        al = math.radians(m.get("line_of_action_deg", 90.0))
        nvec = (math.cos(al), math.sin(al))
        for gear, sign in ((a, 1.0), (b, -1.0)):
            if gear["name"] in lat:
                i = lat[gear["name"]]
                G[i] += sign * nvec[0]
                G[i + 1] += sign * nvec[1]
        K += m["km"] * np.outer(G, G)
        C += m["c"] * np.outer(G, G)
        harm = [(1, m.get("ea", 0.0), m.get("phia", 0.0))]
        meshes.append((G, m["km"], m["c"], m["b"], harm, m.get("phase", 0.0),
                       speed[a["name"]] * a["teeth"]))
    shafts = []
    for s in cfg.get("shaft", []):
        S = np.zeros(n)
        S[idx[s["between"][0]]] += 1.0
        S[idx[s["between"][1]]] -= 1.0
        K += s["k"] * np.outer(S, S)
        C += s.get("c", 0.0) * np.outer(S, S)
        shafts.append((S, s["k"]))
    T0 = np.zeros(n)
    tr = cfg["train"]
    T0[idx[tr["input"]]] += tr.get("input_torque", 0.0)
    T0[idx[tr["output"]]] -= tr.get("input_torque", 0.0) * speed[tr["input"]] / speed[tr["output"]]
    return M, C, K, T0, meshes, shafts, idx, speed


def _steady_state(cfg, speed_rpm, t):
    """(deflections (n_mesh, len t) [m], their rates [m/s], shaft twists [rad], their rates,
    lateral positions [m], their rates) of the linear steady state (drive-flank contact)."""
    M, C, K, T0, meshes, shafts, idx, speed = _absolute(cfg)
    f0 = T0.copy()
    for G, k, c, b, harm, psi, cpr in meshes:
        f0 += G * k * b          # the dead zone's offset f = delta - b
    p0 = np.linalg.lstsq(K, f0, rcond=None)[0]  # K is singular (the rigid rotation)
    Om = 2 * math.pi * speed_rpm / 60.0
    P = np.tile(p0, (t.size, 1)).astype(complex)
    V = np.zeros_like(P)
    for G, k, c, b, harm, psi, cpr in meshes:
        w = cpr * Om
        for order, a, ph in harm:
            ww = order * w
            F = G * (k + 1j * ww * c) * a * np.exp(1j * (order * psi + ph))
            X = np.linalg.solve(-ww * ww * M + 1j * ww * C + K, F)
            P += np.outer(np.exp(1j * ww * t), X)
            V += np.outer(1j * ww * np.exp(1j * ww * t), X)
    P, V = P.real, V.real
    d, dd = [], []
    for G, k, c, b, harm, psi, cpr in meshes:
        w = cpr * Om
        e = sum(a * np.cos(order * (w * t + psi) + ph) for order, a, ph in harm)
        de = sum(-a * order * w * np.sin(order * (w * t + psi) + ph) for order, a, ph in harm)
        d.append(P @ G - e)
        dd.append(V @ G - de)
    phi = [P @ S for S, _ in shafts]
    dphi = [V @ S for S, _ in shafts]
    nl = min(idx.values())
    return (np.array(d), np.array(dd), np.array(phi), np.array(dphi), P[:, :nl].T,
            V[:, :nl].T)


def _idler_cfg(ea1=6e-6, ea2=4e-6, idler_inertia=2.34e-3, torque=400.0, psi2=1.3):
    return {"train": {"input": "pinion", "output": "wheel", "input_torque": torque},
            "gear": [_gear("pinion", 23, 0.032421, 3.5e-4),
                     _gear("idler", 37, 0.052156, idler_inertia,
                           {"mass": 1.52, "kx": 1.5e8, "ky": 1.5e8, "cx": 600.0, "cy": 600.0}),
                     _gear("wheel", 51, 0.07189, 8.45e-3)],
            "mesh": [{"name": "m1", "driving": "pinion", "driven": "idler", "km": 4e8, "c": 650.0,
                      "b": 20e-6, "ea": ea1, "phia": 0.3, "line_of_action_deg": 70.0},
                     {"name": "m2", "driving": "idler", "driven": "wheel", "km": 4.2e8, "c": 700.0,
                      "b": 20e-6, "ea": ea2, "phase": psi2, "line_of_action_deg": 110.0}]}


def _two_stage_cfg(k_int=2.5e5, rigid=False):
    shaft = {"name": "intermediate", "between": ["gear1", "pinion2"]}
    shaft.update({"rigid": True} if rigid else {"k": k_int, "c": 10.0})
    return {"train": {"input": "motor", "output": "gear2", "input_torque": 300.0},
            "rotor": [{"name": "motor", "inertia": 0.012}],
            "gear": [_gear("pinion1", 21, 0.024667, 1.2e-4), _gear("gear1", 67, 0.078697, 1.2e-2),
                     _gear("pinion2", 23, 0.032421, 3.5e-4), _gear("gear2", 71, 0.100082, 3.2e-2)],
            "shaft": [{"name": "input_shaft", "between": ["motor", "pinion1"], "k": 4e4, "c": 4.0},
                      shaft],
            "mesh": [{"name": "stage1", "driving": "pinion1", "driven": "gear1", "km": 4e8,
                      "c": 800.0, "b": 20e-6, "ea": 4e-6},
                     {"name": "stage2", "driving": "pinion2", "driven": "gear2", "km": 5e8,
                      "c": 1100.0, "b": 25e-6, "ea": 5e-6, "phase": 0.4}]}


@pytest.mark.parametrize("cfg,speed", [(_idler_cfg(), 3000.0), (_two_stage_cfg(), 1500.0)],
                         ids=["idler", "two-stage"])
def test_linear_regime_matches_the_frequency_domain_solution(cfg, speed):
    """No contact loss: the response is the steady state of M q'' + C q' + K q = f(t) in
    absolute coordinates, solved harmonic by harmonic. Started on that steady state (its
    deflections, twists and lateral positions at t = 0), the run stays on it."""
    m = geardyn.load(cfg)
    sysm = m.system
    wn = sysm.omega_n
    d, dd, phi, dphi, u, du = _steady_state(cfg, speed, np.array([0.0]))
    q0 = np.zeros(sysm.n_state)
    scale = np.array(sysm.dof_scale)
    nl = len(sysm.lateral)
    pos = np.concatenate([u[:, 0], d[:, 0], phi[:, 0] if phi.size else []])
    vel = np.concatenate([du[:, 0], dd[:, 0], dphi[:, 0] if dphi.size else []])
    q0[0::2], q0[1::2] = pos / scale, vel / (scale * wn)
    assert nl == u.shape[0]
    r = geardyn.simulate(m, speed=speed, periods=3, transient=2, lyapunov=False, initial=q0,
                         rtol=1e-11, atol=1e-13)
    assert all(row["contact_loss_fraction"] == 0 for row in r.summary["meshes"])
    ref = _steady_state(cfg, speed, r.time / wn)[0]       # t_bar = wn t
    for i, mesh in enumerate(cfg["mesh"]):
        y = r.states[:, sysm.mesh_state_index(i)]
        yr = ref[i] / mesh["b"]
        assert np.ptp(yr) > 1e-3
        assert np.max(np.abs(y - yr)) < 1e-6 * max(1.0, np.max(np.abs(yr))), i


def test_vanishing_idler_inertia_makes_a_series_spring():
    """Permanent contact, constant stiffness, c1/k1 = c2/k2: an idler without inertia (and
    without support) makes its two meshes one spring-damper k1 k2 / (k1 + k2) between pinion
    and wheel, with backlash b1 + b2 and error e1 + e2."""
    k1, k2, c1 = 4e8, 6e8, 600.0
    c2 = c1 * k2 / k1
    b1, b2, ea = 20e-6, 15e-6, 3e-6
    pin, whl = _gear("pinion", 23, 0.032421, 3.5e-4), _gear("wheel", 51, 0.07189, 8.45e-3)

    def train(I_idler):
        return geardyn.load({
            "train": {"input": "pinion", "output": "wheel", "input_torque": 300.0},
            "gear": [pin, _gear("idler", 37, 0.052156, I_idler), whl],
            "mesh": [{"name": "m1", "driving": "pinion", "driven": "idler", "km": k1, "c": c1,
                      "b": b1, "ea": ea},
                     {"name": "m2", "driving": "idler", "driven": "wheel", "km": k2, "c": c2,
                      "b": b2, "ea": ea}]})
    keq, ceq = k1 * k2 / (k1 + k2), c1 * c2 / (c1 + c2)
    pair = geardyn.load({"train": {"input": "pinion", "output": "wheel", "input_torque": 300.0},
                         "gear": [pin, whl],
                         "mesh": [{"name": "m", "driving": "pinion", "driven": "wheel",
                                   "km": keq, "c": ceq, "b": b1 + b2, "ea": 2 * ea}]})
    speed = 2500.0
    ref = geardyn.simulate(pair, speed=speed, periods=10, transient=200, lyapunov=False)
    F_ref = ref.mesh_force()
    errs = []
    for I_idler in (1e-5, 1e-6):
        r = geardyn.simulate(train(I_idler), speed=speed, periods=10, transient=200,
                             lyapunov=False)
        assert r.summary["meshes"][0]["contact_loss_fraction"] == 0
        # the same force passes both meshes; the pair's force at the same instants
        F = r.mesh_force(mesh=0)
        Fi = np.interp(r.time / r.model.system.omega_n, ref.time / pair.system.omega_n, F_ref)
        errs.append(np.max(np.abs(F - Fi)) / np.ptp(F_ref))
    assert errs[1] < 2e-3
    assert errs[1] < 0.3 * errs[0]  # converges as the idler's inertia vanishes


def test_undamped_train_with_backlash_conserves_energy():
    """No damping, no excitation, no load: the energy of the motion relative to the train's
    rigid rotation (kinetic, with zero momentum of that rotation, plus the strain energy of the
    meshes' dead zones, the shaft and the support) stays constant through many impacts."""
    cfg = {"train": {"input": "motor", "output": "wheel", "input_torque": 0.0},
           "rotor": [{"name": "motor", "inertia": 2e-3}],
           "gear": [_gear("pinion", 23, 0.032421, 3.5e-4),
                    _gear("idler", 37, 0.052156, 2.34e-3, {"mass": 1.5, "kx": 1e8, "ky": 2e8}),
                    _gear("wheel", 51, 0.07189, 8.45e-3)],
           "shaft": [{"name": "s", "between": ["motor", "pinion"], "k": 5e4}],
           "mesh": [{"name": "m1", "driving": "pinion", "driven": "idler", "km": 4e8, "c": 0.0,
                     "b": 20e-6, "line_of_action_deg": 70.0},
                    {"name": "m2", "driving": "idler", "driven": "wheel", "km": 4e8, "c": 0.0,
                     "b": 20e-6, "line_of_action_deg": 110.0}]}
    model = geardyn.load(cfg)
    sysm = model.system
    names = sysm.state_names
    q0 = np.zeros(sysm.n_state)
    q0[names.index("y_m1")], q0[names.index("y_dot_m1")] = 2.5, 0.3
    q0[names.index("y_m2")], q0[names.index("y_dot_m2")] = -1.8, -0.2
    q0[names.index("ux_idler")], q0[names.index("uy_dot_idler")] = 0.4, 0.1
    q0[names.index("phi_s")] = 0.5
    r = geardyn.simulate(model, omega=1.0, periods=60, transient=0, initial=q0,
                         lyapunov=False, rtol=1e-12, atol=1e-14, samples_per_period=32)
    assert r.counters["events"] > 50
    M, C, K, T0, meshes, shafts, idx, speed = _absolute(cfg)
    scale = np.array(sysm.dof_scale)            # meters (rad) per unit of each coordinate
    wn = sysm.omega_n
    rig = np.zeros(len(M))
    for b_, i in idx.items():
        rig[i] = speed[b_]                      # the rigid rotation at the nominal ratios
    th = [idx[b_] for b_ in idx]
    nl = min(th)
    E = []
    for row in r.states:
        pos = row[0::2] * scale
        vel = row[1::2] * scale * wn
        u, du = pos[:nl], vel[:nl]
        # rotation rates with the deflection rates and zero momentum of the rigid rotation
        A = np.vstack([np.array([G[nl:] for G, *_ in meshes]),
                       np.array([S[nl:] for S, _ in shafts]).reshape(-1, len(th)),
                       (rig[nl:] * np.diag(M)[nl:])[None, :]])
        d = [vel[nl + i] for i in range(len(meshes))]      # the meshes come first
        d = np.array(d) - np.array([G[:nl] @ du for G, *_ in meshes])
        rhs = np.concatenate([d, [vel[nl + len(meshes) + i] for i in range(len(shafts))], [0.0]])
        dth = np.linalg.solve(A, rhs)
        pv = np.concatenate([du, dth])
        kin = 0.5 * pv @ M @ pv
        pot = 0.5 * (1e8 * u[0] ** 2 + 2e8 * u[1] ** 2)  # the idler's support: kx, ky
        for i, (G, k, c, b, *_) in enumerate(meshes):
            delta = pos[nl + i]
            pot += 0.5 * k * max(abs(delta) - b, 0.0) ** 2
        for i, (S, k) in enumerate(shafts):
            pot += 0.5 * k * pos[nl + len(meshes) + i] ** 2
        E.append(kin + pot)
    E = np.array(E)
    assert np.max(np.abs(E - E[0])) < 1e-9 * E[0]


@pytest.mark.slow
def test_stiff_shaft_converges_to_the_rigid_shaft_like_one_over_k():
    rigid = geardyn.simulate(geardyn.load(_two_stage_cfg(rigid=True)), speed=1500.0, periods=2,
                             transient=60, lyapunov=False, rtol=1e-11, atol=1e-13)
    ref = np.array([rigid.mesh_stats[m]["y_rms"] for m in range(2)])
    d = []
    for k in (2e7, 2e8):
        r = geardyn.simulate(geardyn.load(_two_stage_cfg(k_int=k)), speed=1500.0, periods=2,
                             transient=60, lyapunov=False, rtol=1e-11, atol=1e-13)
        d.append(np.max(np.abs(np.array([r.mesh_stats[m]["y_rms"] for m in range(2)]) - ref)))
    assert d[1] < 1e-3
    assert 5 < d[0] / d[1] < 20  # ten times stiffer, ten times closer


def test_a_heavy_idler_decouples_the_meshes():
    """With the idler's inertia huge (and its centre fixed: the lateral support would couple
    the meshes through the pin), mesh 1 does not feel mesh 2's error."""
    def y1(I_idler, ea2):
        cfg = _idler_cfg(ea2=ea2, idler_inertia=I_idler)
        for key in ("mass", "kx", "ky", "cx", "cy"):
            cfg["gear"][1].pop(key)
        m = geardyn.load(cfg)
        r = geardyn.simulate(m, speed=3000.0, periods=2, transient=200, lyapunov=False)
        return r.states[:, m.system.mesh_state_index(0)]
    base = np.max(np.abs(y1(2.34e-3, 0.0) - y1(2.34e-3, 12e-6)))
    heavy = np.max(np.abs(y1(2.34e3, 0.0) - y1(2.34e3, 12e-6)))
    assert base > 1e-2
    assert heavy < 1e-3 * base


# ---- modes --------------------------------------------------------------------------------------
def test_modes_of_a_torsional_pair_and_a_three_inertia_chain_by_hand():
    from geardyn.modes import modes
    r1, r2, I1, I2, k = 0.03, 0.09, 4e-4, 2e-2, 3e8
    pair = {"train": {"input": "a"},
            "gear": [_gear("a", 20, r1, I1), _gear("b", 60, r2, I2)],
            "mesh": [{"name": "m", "driving": "a", "driven": "b", "km": k, "c": 0.0, "b": 1e-5}]}
    f = modes(geardyn.load(pair)).frequency_hz
    assert f.size == 1 and abs(f[0] - math.sqrt(k * (r1 ** 2 / I1 + r2 ** 2 / I2)) / (2 * math.pi)) \
        < 1e-9 * f[0]
    # three bodies on two meshes (torsional): in the deflections d1, d2,
    # d'' = -A d with A = [[k1 (ra^2/Ia + rb^2/Ib), -k2 rb rb2/Ib], [-k1 rb rb2/Ib, k2 (rb2^2/Ib
    # + rc^2/Ic)]], its eigenvalues by the quadratic formula
    ra, rb, rb2, rc = 0.03, 0.05, 0.05, 0.08
    Ia, Ib, Ic, k1, k2 = 3e-4, 2e-3, 9e-3, 3e8, 4e8
    chain = {"train": {"input": "a"},
             "gear": [_gear("a", 20, ra, Ia), _gear("b", 33, rb, Ib), _gear("c", 53, rc, Ic)],
             "mesh": [{"name": "m1", "driving": "a", "driven": "b", "km": k1, "c": 0.0, "b": 1e-5},
                      {"name": "m2", "driving": "b", "driven": "c", "km": k2, "c": 0.0,
                       "b": 1e-5}]}
    a11, a22 = k1 * (ra ** 2 / Ia + rb ** 2 / Ib), k2 * (rb2 ** 2 / Ib + rc ** 2 / Ic)
    a12, a21 = -k2 * rb * rb2 / Ib, -k1 * rb * rb2 / Ib
    tr, det = a11 + a22, a11 * a22 - a12 * a21
    lam = np.array([tr / 2 - math.sqrt(tr ** 2 / 4 - det), tr / 2 + math.sqrt(tr ** 2 / 4 - det)])
    f = modes(geardyn.load(chain)).frequency_hz
    assert np.allclose(f, np.sqrt(lam) / (2 * math.pi), rtol=1e-9)


def test_modes_energy_shares_and_campbell(tmp_path):
    from geardyn.modes import modes
    res = modes(geardyn.load("examples/two_stage.toml"), speed=(0.0, 3000.0))
    total = sum(res.energy_shares.values())
    assert np.allclose(total, 1.0)
    # the lowest mode lives in the soft input shaft
    assert res.energy_shares["shaft input_shaft"][0] > 0.5
    # a resonance: an order's frequency equals a natural frequency at the listed speed
    for r in res.resonances:
        o = next(o for o in res.orders if o["name"] == r["order"])
        assert abs(o["cycles_per_rev"] * r["speed_rpm"] / 60 - r["frequency_hz"]) < 1e-6
    assert main(["modes", "examples/two_stage.toml", "--speed", "1500", "--out",
                 str(tmp_path / "m")]) == 0
    assert (tmp_path / "m" / "modes.json").exists() and (tmp_path / "m" / "campbell.png").exists()


def test_modes_of_an_idler_train_list_each_crossing_once(tmp_path, capsys):
    """Both meshes of a simple (idler) train pass z_pinion teeth per pinion revolution: one
    excitation frequency per harmonic, so one crossing per mode and harmonic, naming both meshes
    (and a torque order at the same frequency); modes.json keeps one resonance per order."""
    from geardyn.modes import modes
    cfg = dict(_idler_cfg(), train=dict(_idler_cfg()["train"], torque_harmonics=[[23, 1.0, 0.0]]))
    res = modes(geardyn.load(cfg), speed=(0.0, 25000.0))
    f = res.frequency_hz
    assert [(o["name"], o["cycles_per_rev"]) for o in res.rays] == [
        ("1 x meshes m1, m2, torque order 23", 23.0), ("2 x meshes m1, m2", 46.0),
        ("3 x meshes m1, m2", 69.0)]
    want = sorted((60 * f[i] / c, i + 1) for i in range(f.size) for c in (23, 46, 69)
                  if 60 * f[i] / c <= 25000.0)
    assert [(pytest.approx(c["speed_rpm"], rel=1e-9), c["mode"]) for c in res.crossings] == want
    # each crossing is the resonances (one per order) at its mode and speed
    for c in res.crossings:
        same = [r["order"] for r in res.resonances if r["mode"] == c["mode"]
                and math.isclose(r["speed_rpm"], c["speed_rpm"], rel_tol=1e-9)]
        assert sorted(same) == sorted(c["orders"]) and len(same) >= 2
    assert len(res.resonances) == sum(len(c["orders"]) for c in res.crossings)
    ax = res.plot()
    assert len([ln for ln in ax.lines if ln.get_marker() == "o"]) == len(want)
    assert [ln.get_label() for ln in ax.lines if not ln.get_label().startswith("_")] == \
        [o["name"] for o in res.rays]                     # one line per ray, named
    # the command prints each crossing once; modes.json keeps its per-order resonances
    out = tmp_path / "m"
    assert main(["modes", "examples/idler_train.toml", "--out", str(out)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if " rpm  mode " in ln]
    rep = json.loads((out / "modes.json").read_text())
    assert set(rep) >= {"orders", "resonances", "speed_range_rpm"}
    keys = {(round(r["speed_rpm"], 6), r["mode"]) for r in rep["resonances"]}
    assert len(lines) == len(keys) == len(rep["resonances"]) // 2
    assert all(ln.split("  (")[0].endswith(" x meshes m1, m2") for ln in lines)
    assert len({ln.split("  (")[0] for ln in lines}) == len(lines)
    # a two-stage train's orders are all distinct: a ray and a crossing each
    two = modes(geardyn.load("examples/two_stage.toml"), speed=(0.0, 3000.0))
    assert [o["name"] for o in two.rays] == [o["name"] for o in two.orders]
    assert [(c["mode"], c["order"]) for c in two.crossings] == \
        [(r["mode"], r["order"]) for r in two.resonances]


def test_modes_refuses_a_speed_without_rpm_and_names_the_mesh_sensibly(tmp_path, capsys):
    """A nondimensional pair has no rpm: --speed is refused (one line, exit 2, nothing written),
    not ignored; the energy labels read 'the mesh' for a pair, 'mesh m1' for a train's."""
    from geardyn.modes import modes
    nondim = "examples/nondimensional.toml"
    out = tmp_path / "m"
    assert main(["modes", nondim, "--speed", "1000", "--out", str(out)]) == 2
    cap = capsys.readouterr()
    assert cap.err.startswith("geardyn: error: --speed 1000: a Campbell diagram needs speeds "
                              "in rpm") and cap.err.count("\n") == 1
    assert "[physical], [geometry] or [train]" in cap.err and nondim in cap.err
    assert cap.out == "" and not out.exists()
    with pytest.raises(ConfigError, match=r"speed 1000\.0: a Campbell diagram"):
        modes(geardyn.load(nondim), speed=1000.0)
    # the element holding most of each mode's energy, in words
    for cfg, mesh in ((nondim, "the mesh"), ("examples/physical.toml", "the mesh"),
                      ("examples/idler_train.toml", None)):
        res = modes(geardyn.load(cfg))
        assert main(["modes", cfg, "--out", str(tmp_path / "ok")]) == 0
        lines = [ln for ln in capsys.readouterr().out.splitlines() if "energy mostly in" in ln]
        assert len(lines) == len(res.w_over_wn) and not any("mesh mesh" in ln for ln in lines)
        for i, ln in enumerate(lines):
            top = max(res.energy_shares, key=lambda k: res.energy_shares[k][i])
            words = top if not top.startswith("mesh ") or mesh is None else mesh
            assert ln.endswith(f"energy mostly in {words} "
                               f"({100 * res.energy_shares[top][i]:.0f} %)")
        # a mode of each mesh (the stiff mesh spring's highest modes): named as such
        for words in ([mesh] if mesh else ["mesh m1", "mesh m2"]):
            assert any(f"in {words} (" in ln for ln in lines)


# ---- periods, sweeps ----------------------------------------------------------------------------
def test_the_common_period_of_a_two_stage_gearbox():
    m = geardyn.load("examples/two_stage.toml")
    per = m.train.periods()
    assert per["mesh"] == [67, 23] and float(per["input_revolutions"]) == pytest.approx(67 / 21)
    assert m.system.period(1.0) == pytest.approx(2 * math.pi * 67)


def test_train_sweep_points_equal_single_runs(tmp_path):
    """Every mesh of a train in a sweep: its own variables (``<name>_<mesh>``, the reference
    mesh's also under the pair's names, which say whose they are) are each run's per-mesh
    statistics and Poincare samples; the CSV files and the figures carry every mesh."""
    from geardyn.analysis.classify import impact_regime
    from geardyn.sweep.dataset import save
    m = geardyn.load(_idler_cfg())
    ds = geardyn.sweep(m, speed=(2000, 4000, 3), periods=6, transient=20, samples=6)
    meshes = list(m.system.mesh_names)
    assert meshes == ["m1", "m2"] and ds["y_rms"].attrs["mesh"] == "m1"
    assert "of mesh 'm1' (the reference mesh" in ds["impact_regime"].attrs["long_name"]
    for i, sp in enumerate(ds["value"].values):
        r = geardyn.simulate(m, speed=float(sp), periods=6, transient=20, method="rk4",
                             steps_per_period=128, lyapunov=False)
        assert ds["y_rms"].values[0, i] == r.stats["y_rms"]
        for k, mesh in enumerate(meshes):
            st = r.mesh_stats[k]
            for name in ("y_rms", "y_ptp", "y_max", "y_min", "y_mean", "contact_loss_fraction",
                         "back_contact_fraction"):
                assert ds[f"{name}_{mesh}"].values[0, i] == st[name], (mesh, name)
            assert ds[f"impact_regime_{mesh}"].values[0, i] == impact_regime(
                st["contact_loss_fraction"], st["back_contact_fraction"])
            iy = m.system.mesh_state_index(k)
            assert np.array_equal(ds[f"poincare_y_{mesh}"].values[0, i], r.poincare[:, iy])
            assert np.array_equal(ds[f"poincare_y_dot_{mesh}"].values[0, i],
                                  r.poincare[:, iy + 1])
    assert np.array_equal(ds["poincare_y"].values, ds["poincare_y_m1"].values)
    assert not np.array_equal(ds["y_rms_m1"].values, ds["y_rms_m2"].values)
    save(ds, tmp_path / "csv", fmt="csv")
    with open(tmp_path / "csv" / "sweep.csv") as f:
        head = next(csv.reader(f))
    assert {"y_rms_m1", "y_rms_m2", "impact_regime_m2", "force_max_N_m2"} <= set(head)
    with open(tmp_path / "csv" / "poincare.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 * 6 and float(rows[7]["y_m2"]) == ds["poincare_y_m2"].values[0, 1, 1]
    from geardyn.plots.sweep import plot_bifurcation, plot_frequency_response
    assert len(plot_bifurcation(ds).axes) == 2  # a panel per mesh
    labels = [ln.get_label() for ln in plot_frequency_response(ds).axes[0].get_lines()]
    assert labels == ["mesh m1", "mesh m2"]
    ds = geardyn.sweep(m, param=("mesh.m2.km", 3e8, 5e8, 3), at_speed=3000.0, periods=4,
                       transient=10, samples=4)
    assert ds["value"].attrs["units"] == "N/m"


# ---- bad input: one line, exit 2, nothing written ----------------------------------------------
BAD = [
    (lambda c: c["mesh"][0].update(driven="idlr"), "unknown body 'idlr'; did you mean 'idler'"),
    (lambda c: c["gear"].append(_gear("spare", 30, 0.04, 1e-3)), "'spare' is in no [[mesh]]"),
    (lambda c: c["mesh"].append({"name": "m3", "driving": "pinion", "driven": "wheel",
                                 "km": 4e8, "c": 1.0, "b": 1e-5}), "closes a loop"),
    (lambda c: c["mesh"].append({"name": "m3", "driving": "idler", "driven": "pinion",
                                 "km": 4e8, "c": 1.0, "b": 1e-5}), "two meshes between"),
    (lambda c: c["gear"][0].update(inertia=0.0), "'inertia' must be > 0"),
    (lambda c: c["mesh"][0].update(b=-1e-6), "'b' must be > 0"),
    (lambda c: c["mesh"][1].update(km=0.0), "'km' must be > 0"),
    (lambda c: c.update(rotor=[{"name": "lonely", "inertia": 1.0}]), "not connected"),
]


@pytest.mark.parametrize("edit,msg", BAD)
def test_bad_trains_are_one_line_errors(tmp_path, capsys, edit, msg):
    import tomllib  # noqa: F401  (the config is written as TOML by hand below)
    cfg = _idler_cfg()
    edit(cfg)
    with pytest.raises(ConfigError, match=None) as e:
        geardyn.load(cfg)
    assert msg in str(e.value)
    path = tmp_path / "bad.toml"
    path.write_text(_toml(cfg))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--speed", "3000", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and msg in err and not out.exists()


def test_speed_without_input_and_unknown_key_path(tmp_path, capsys):
    cfg = _idler_cfg()
    del cfg["train"]["input"], cfg["train"]["output"], cfg["train"]["input_torque"]
    with pytest.raises(ConfigError, match="a speed needs the train's input"):
        geardyn.simulate(cfg, speed=3000.0)
    m = geardyn.load(_idler_cfg())
    with pytest.raises(ConfigError, match="did you mean 'mesh.m1.km'"):
        geardyn.sweep(m, param=("mesh.m1.kmm", 1e8, 2e8, 3), at_speed=3000.0)


def _toml(cfg) -> str:
    lines = []

    def val(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)
    for table in ("train",):
        if table in cfg:
            lines.append(f"[{table}]")
            lines += [f"{k} = {val(v)}" for k, v in cfg[table].items()]
    for table in ("gear", "rotor", "shaft", "mesh"):
        for el in cfg.get(table, []):
            lines.append(f"[[{table}]]")
            lines += [f"{k} = {val(v)}" for k, v in el.items()]
    return "\n".join(lines) + "\n"


def test_params_of_a_train(capsys):
    """``geardyn params`` on a train: at each mode's critical input speed for the reference
    mesh, that mesh's w_bar is the mode's w/wn; the other mesh's critical speed scales with the
    mesh-frequency ratio; the static mesh forces are those of the system at rest."""
    from geardyn.cli import main
    from geardyn.commands.params import train_report
    m = geardyn.load("examples/two_stage.toml")
    rep = train_report(m)
    r = m.train.mesh_frequency_ratios()
    for md in rep["natural_frequencies"]:
        crit = md["critical_input_speed_rpm"]
        assert m.omega_from_speed(crit["stage1"]) == pytest.approx(md["w_over_wn"], rel=1e-12)
        assert crit["stage2"] == pytest.approx(crit["stage1"] * float(r[0] / r[1]), rel=1e-12)
    F = m.system.static_forces()
    for row, law in zip(rep["meshes"], m.system.meshes):
        want = F[m.system.edge_position(law.dof)] * law.km * law.b
        assert row["static_force"]["value"] == pytest.approx(want, rel=1e-12)
    assert rep["period_T"]["mesh_cycles"] == {"stage1": 67, "stage2": 23}
    assert main(["params", "examples/two_stage.toml"]) == 0
    assert "common period T = 67/21 input revolutions" in capsys.readouterr().out


def test_one_input_revolution_is_singular(tmp_path, capsys):
    """The idler train's once-per-revolution torque makes T one input revolution (60/3000 s at
    3000 rpm): simulate and params say '1 input revolution'; the two-stage train's 67/21 stay
    plural."""
    from geardyn.cli import main
    cfg = "examples/idler_train.toml"
    assert main(["simulate", cfg, "--speed", "3000", "--periods", "2", "--transient", "2",
                 "--no-lyapunov", "--out", str(tmp_path / "s")]) == 0
    out = capsys.readouterr().out
    assert f"periods of T = {60 / 3000:.4g} s = 1 input revolution;" in out
    assert main(["params", cfg]) == 0
    assert "common period T = 1 input revolution (m1 23, m2 23 mesh cycles)" in \
        capsys.readouterr().out
    assert main(["params", "examples/two_stage.toml"]) == 0
    assert "common period T = 67/21 input revolutions (" in capsys.readouterr().out


def test_too_few_steps_for_a_slow_train_names_the_speed_and_the_steps_needed(tmp_path):
    """At a low input speed the mesh period is long against the stiffest mode: the refusal
    names the lowest speed of the sweep in rpm, its w_bar, and a step count that the check
    then accepts (one fewer it refuses)."""
    import re

    from geardyn.numerics.integrators.rk4 import check_steps
    model = geardyn.load("examples/two_stage.toml")
    with pytest.raises(ConfigError) as e:
        geardyn.sweep(model, speed=(500.0, 3000.0, 3), periods=2, transient=0)
    msg = str(e.value)
    w = model.omega_from_speed(500.0)
    assert f"w_bar = {w:g} (500 rpm)" in msg
    need = int(re.search(r"needs at least (\d+) steps", msg).group(1))
    assert need > 128
    check_steps(model.system, w, need)
    with pytest.raises(ConfigError):
        check_steps(model.system, w, need - 1)
    # simulate refuses the same before any work, naming the speed
    with pytest.raises(ConfigError, match=r"\(500 rpm\)"):
        geardyn.simulate(model, speed=500.0, method="rk4", periods=2, transient=0)


def test_train_simulate_defaults_count_cycles_of_the_fastest_mesh():
    """A train's default transient is as many stage-1 cycles as a pair's 500 (ceil(500 / 67) =
    8 periods T of the 21/67 x 23/71 gearbox, not 500 T = 33,500 cycles), long enough that
    the response has settled (the statistics agree with a 100 T transient), and its default
    stored series the last max(10, ceil(200 / 67)) = 10 periods T, said in summary.json; a
    pair keeps 500 and every period."""
    model = geardyn.load("examples/two_stage.toml")
    r = geardyn.simulate(model, speed=1500.0, method="rk4", periods=12, lyapunov=False)
    assert r.transient == math.ceil(500 / 67) == 8
    assert r.series_periods == 10
    s = r.summary
    assert s["series_periods"] == 10 and "last 10 of the 12 kept periods T" in s["series_note"]
    long = geardyn.simulate(model, speed=1500.0, method="rk4", periods=12, transient=100,
                            lyapunov=False)
    for a, b in zip(s["meshes"], long.summary["meshes"]):
        for k in ("y_rms", "y_max", "y_min"):
            assert a[k] == pytest.approx(b[k], abs=1e-6)
    pair = geardyn.simulate({"nondimensional": BASE}, omega=1.0, method="rk4", periods=20, lyapunov=False)
    assert pair.transient == 500 and pair.series_periods is None


def test_base_radii_out_of_the_teeth_ratio_are_warned_about():
    """r_b = m z cos(alpha) / 2 for both gears of a mesh: radii off the teeth's ratio by more
    than 1e-4 are warned about (naming the mesh, the gear and the radius the teeth give), since
    the static torques then miss the balance; the examples are consistent (no warning)."""
    import tomllib
    import warnings
    for f in ("examples/two_stage.toml", "examples/idler_train.toml"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            geardyn.load(f)
    cfg = tomllib.loads(open("examples/two_stage.toml").read())
    g1 = next(g for g in cfg["gear"] if g["name"] == "gear1")
    g1["base_radius"] *= 1.001
    with pytest.warns(UserWarning, match=r"\[\[mesh\]\] 'stage1': the base radii of 'pinion1' "
                                          r"and 'gear1'.*67/21: 0\.07869\d+ m for 'gear1'"):
        geardyn.load(cfg)


def test_train_branch_carries_every_meshs_y(tmp_path):
    """A continued branch of a train has each mesh's y_max, y_min, y_rms (branch.nc variables,
    branch.csv columns after the states), the first mesh's equal to the pair-named ones, the
    second mesh's equal to a simulation of the same (stable) orbit."""
    from geardyn.continuation import continue_orbit
    m = geardyn.load("examples/idler_train.toml")
    br = continue_orbit(m, speed=(1500.0, 1505.0), max_param_step=0.5)
    ds = br.to_xarray()
    np.testing.assert_array_equal(ds["y_min_m1"].values, ds["y_min"].values)
    assert ds["y_min_m2"].attrs["mesh"] == "m2" and br.stable[-1]
    r = geardyn.simulate(m, speed=float(br.values[-1]), periods=10, transient=100,
                         lyapunov=False)
    s2 = next(row for row in r.summary["meshes"] if row["name"] == "m2")
    for k in ("y_max", "y_min", "y_rms"):
        assert float(ds[f"{k}_m2"].values[-1]) == pytest.approx(s2[k], abs=1e-6)
    tmp_path.mkdir(exist_ok=True)
    br.write_csv(tmp_path)
    with open(tmp_path / "branch.csv") as f:
        rows = list(csv.DictReader(f))
    assert float(rows[-1]["y_min_m2"]) == pytest.approx(float(ds["y_min_m2"].values[-1]),
                                                        rel=1e-11)


def test_train_sweep_and_map_defaults_count_cycles_of_the_fastest_mesh(capsys):
    """sweep, map and study count periods T; a train's default kept periods and transient are
    as many cycles of its fastest excitation as a pair's 800 and 200 mesh periods, max(100,
    ceil(800 / 67)) = 100 and ceil(200 / 67) = 3 periods T for the 21/67 x 23/71 gearbox (not
    1000 T = 67,000 stage-1 cycles a point), with the verdicts and amplitudes of a longer run;
    a pair keeps 800 and 200; the help says periods T."""
    from geardyn.sweep import api
    from geardyn.sweep.maps import regime_map
    model = geardyn.load("examples/two_stage.toml")
    assert api.default_periods(model.system) == (100, 3)
    pair = geardyn.load("examples/physical.toml")
    assert api.default_periods(pair.system) == (800, 200)
    ds = geardyn.sweep(model, speed=(1500.0, 3000.0, 2))
    assert (ds.attrs["periods"], ds.attrs["transient"]) == (100, 3)
    assert ds.sizes["sample"] == 100
    long = geardyn.sweep(model, speed=(1500.0, 3000.0, 2), periods=120, transient=20)
    assert list(ds["classification"].values.ravel()) == list(long["classification"].values.ravel())
    np.testing.assert_allclose(ds["y_rms"].values, long["y_rms"].values, rtol=1e-3)
    mp = regime_map(model, speed=(1500.0, 3000.0, 2), param=("mesh.stage1.c", 800.0, 1000.0, 2))
    assert (mp.attrs["periods"], mp.attrs["transient"]) == (100, 3)
    for command in ("sweep", "map", "study"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "periods T kept per point (default 800;" in text
        assert "a train keeps max(100, ceil(800 / c)) periods T" in text


def _hunting_tooth_train(order=1.0) -> dict:
    """A three-stage train 19/61 x 22/67 x 25/73 (rigid shafts between the stages) with a torque
    ripple of ``order`` per input revolution."""
    gears, meshes, shafts = [], [], []
    teeth = [(19, 61), (22, 67), (25, 73)]
    for i, (zp, zg) in enumerate(teeth, start=1):
        gears += [_gear(f"p{i}", zp, 0.0013 * zp, 1e-4 * i), _gear(f"g{i}", zg, 0.0013 * zg,
                                                                    1e-3 * i)]
        meshes.append({"name": f"s{i}", "driving": f"p{i}", "driven": f"g{i}", "km": 4e8,
                       "c": 800.0, "b": 20e-6, "ea": 10e-6})
        if i > 1:
            shafts.append({"name": f"sh{i}", "between": [f"g{i - 1}", f"p{i}"], "rigid": True})
    return {"train": {"input": "p1", "output": "g3", "input_torque": 50.0,
                      "torque_harmonics": [[order, 2.0, 0.0]]},
            "gear": gears, "mesh": meshes, "shaft": shafts}


def test_a_long_common_period_is_stated_and_warned_about():
    """T of 19/61 x 22/67 x 25/73 with a torque order 1 is 61 x 67 = 4087 input revolutions,
    77,653 stage-1 cycles (19 x 4087; stage 2 418/61 and stage 3 10450/4087 cycles per
    revolution): warned about at load, with the cycles, beyond LONG_PERIOD_CYCLES = 1000;
    the examples (23 and 67 cycles) load silently. `params` states T and its cycles."""
    import warnings

    from geardyn import settings
    with pytest.warns(UserWarning, match=r"common period T of its excitations is 4087 = 4,087 "
                                         r"input revolutions, 77,653 cycles of s1 \(s1 77,653, "
                                         r"s2 28,006, s3 10,450, torque order 1 4,087") as rec:
        model = geardyn.load(_hunting_tooth_train())
    assert len(rec) == 1 and "--section mesh:NAME" in str(rec[0].message)
    per = model.train.periods()
    assert per["input_revolutions"] == 4087 and per["mesh"] == [19 * 4087, 28006, 10450]
    assert per["mesh"][1] * 61 == 418 * 4087 and per["mesh"][2] == 10450
    assert settings.LONG_PERIOD_CYCLES < 10450 < 77653
    for f in ("examples/two_stage.toml", "examples/idler_train.toml"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            geardyn.load(f)


def test_torque_orders_are_exact_fractions():
    """A torque order "22/7" is taken exactly (T = 7 input revolutions of a 19-tooth input
    with torque order 22/7, gcd(19, 22/7) = 1/7); a float within 1e-9 of a fraction with a
    denominator <= 1000 is that fraction (0.5, 1/3); a rounded irrational 3.14159 (the nearest
    such fraction, 355/113, is 2.9e-6 off) and "314159/100000" are refused naming the key and
    the value, not turned into a T of 203,948 revolutions."""
    from geardyn.model.train import torque_order
    from fractions import Fraction
    cfg = _hunting_tooth_train(order="22/7")
    cfg["mesh"], cfg["gear"], cfg["shaft"] = cfg["mesh"][:1], cfg["gear"][:2], []
    cfg["train"]["output"] = "g1"
    tr = geardyn.load(cfg).train
    assert tr.periods() == {"mesh": [133], "torque": [22], "input_revolutions": Fraction(7)}
    assert torque_order(0.5) == Fraction(1, 2) and torque_order(1 / 3) == Fraction(1, 3)
    assert torque_order(22 / 7) == Fraction(22, 7)
    for bad, msg in ((3.14159, r"'torque_harmonics\[0\] order' = 3\.14159 is not a fraction "
                               r"with a denominator of at most 1000 \(the nearest, 355/113"),
                     ("314159/100000", r"'torque_harmonics\[0\] order' = '314159/100000' has "
                                       r"the denominator 100000"),
                     ("pi", r"'torque_harmonics\[0\] order' must be a number or a fraction"),
                     (-2.0, r"'torque_harmonics\[0\] order' must be > 0")):
        cfg["train"]["torque_harmonics"] = [[bad, 2.0, 0.0]]
        with pytest.raises(ConfigError, match=msg):
            geardyn.load(cfg)


def test_a_mesh_section_samples_once_per_cycle_of_that_mesh(tmp_path, capsys):
    """section = "mesh:stage1" takes the Poincare section once per stage-1 cycle (T / 67 of the
    two-stage example): its samples 67, 134 and 201 after a transient of 536 cycles are the
    T-section's samples 1, 2, 3 after 8 T (the same instants), and the statistics over the same
    201 cycles agree; periods and transient count stage-1 cycles (the default transient
    ceil(500 x 67 / 67) = 500 cycles); rk4 and unknown meshes are refused, each naming what."""
    model = geardyn.load("examples/two_stage.toml")
    a = geardyn.simulate(model, speed=1500.0, periods=3, transient=8, lyapunov=False)
    b = geardyn.simulate(model, speed=1500.0, periods=201, transient=536, lyapunov=False,
                         section="mesh:stage1")
    np.testing.assert_allclose(b.poincare[[66, 133, 200]], a.poincare, atol=1e-8)
    np.testing.assert_allclose(b.poincare_time[[66, 133, 200]], a.poincare_time, rtol=1e-12)
    assert b.mesh_period == pytest.approx(a.mesh_period / 67, rel=1e-14)
    # the figure's time history: the last 10 cycles of each mesh (not of "periods" of T / 67)
    panels = [ax for ax in b.plot().axes if "(a) time history" in ax.get_title()]
    assert len(panels) == 2
    for ax in panels:
        assert ax.lines[0].get_xdata()[-1] == pytest.approx(10, rel=0.02)
        assert ax.get_title().endswith("last 10 mesh cycles")
    for ra, rb in zip(a.mesh_table(), b.mesh_table()):
        for k in ("y_rms", "y_max", "y_min", "force_mean_N", "dte_ptp_um"):
            assert rb[k] == pytest.approx(ra[k], rel=1e-8, abs=1e-9), k
    s = b.summary
    assert s["section"] == "mesh:stage1" and s["cycles_run"]["kept"] == {"stage1": 201,
                                                                         "stage2": 69}
    assert "once per cycle of mesh 'stage1' (67 per T" in s["period_T"]["note"]
    assert a.summary["cycles_run"]["transient"] == {"stage1": 536, "stage2": 184}
    from geardyn.simulate import default_transient
    assert default_transient(model.system, 67) == 500 and default_transient(model.system) == 8
    with pytest.raises(ConfigError, match="needs the adaptive method: rk4 restarts"):
        geardyn.simulate(model, speed=1500.0, method="rk4", section="mesh:stage1")
    with pytest.raises(ConfigError, match=r"unknown mesh 'stage3' \(meshes: stage1, stage2\)"):
        geardyn.simulate(model, speed=1500.0, section="mesh:stage3")
    # the command line states T before the run and takes --section
    assert main(["simulate", "examples/two_stage.toml", "--speed", "1500", "--periods", "67",
                 "--transient", "536", "--no-lyapunov", "--section", "mesh:stage1", "--out",
                 str(tmp_path / "sec")]) == 0
    out = capsys.readouterr()
    assert ("two-stage: common period T = 67/21 = 3.19048 input revolutions; cycles per T: "
            "stage1 67, stage2 23; the section is taken once per cycle of mesh stage1") in out.err
    summary = json.loads((tmp_path / "sec" / "summary.json").read_text())
    assert summary["periods"] == 67 and summary["section"] == "mesh:stage1"
    assert main(["simulate", "examples/two_stage.toml", "--speed", "1500", "--section", "m1",
                 "--out", str(tmp_path / "bad")]) == 2
    assert "--section must be 'T'" in capsys.readouterr().err


def test_a_memory_refusal_counts_periods_T(monkeypatch):
    """A default simulate of the hunting-tooth train (77,653 stage-1 cycles per T) is refused on
    memory before any work, saying "200 kept periods T" (not mesh periods) and offering the
    mesh section; with it the same run plans a pair's size."""
    from geardyn.numerics import memory
    monkeypatch.setattr(memory, "physical_memory", lambda: 4 * 2 ** 30)  # a 4 GiB machine
    with pytest.warns(UserWarning, match="common period T"):
        model = geardyn.load(_hunting_tooth_train())
    with pytest.raises(ConfigError, match=r"simulate \(200 kept periods T, a time series of 10 "
                                          r"of them x 4969792 samples each\).*--section "
                                          r"mesh:NAME"):
        geardyn.simulate(model, speed=1000.0)
    from geardyn.simulate import memory_estimate
    assert memory_estimate("adaptive", 200, 200, 64, True, model.system.n_state) < 2 ** 28


def test_a_sweep_takes_the_mesh_section_with_the_adaptive_method():
    """sweep(section="mesh:stage1", method="adaptive") samples once per stage-1 cycle: samples
    67, 134, 201 after 536 cycles are the once-per-T sweep's 3 samples after 8 T, and the
    statistics over the same kept time agree; the dataset says so; rk4 is refused."""
    model = geardyn.load("examples/two_stage.toml")
    kw = dict(speed=(1500.0, 2500.0, 2), method="adaptive", lyapunov=False)
    a = geardyn.sweep(model, periods=3, transient=8, samples=3, **kw)
    b = geardyn.sweep(model, periods=201, transient=536, samples=201, section="mesh:stage1",
                      **kw)
    np.testing.assert_allclose(b["poincare_y"].values[..., [66, 133, 200]],
                               a["poincare_y"].values, atol=1e-6)
    np.testing.assert_allclose(b["y_rms"].values, a["y_rms"].values, rtol=1e-6)
    np.testing.assert_allclose(b["force_mean_N"].values, a["force_mean_N"].values, rtol=1e-6)
    assert b.attrs["section"].startswith("mesh:stage1: the Poincare samples once per cycle")
    assert b["period"].attrs["units"] == "cycles of mesh 'stage1'"
    with pytest.raises(ConfigError, match="needs method 'adaptive': rk4 restarts"):
        geardyn.sweep(model, speed=(1500.0, 2500.0, 2), section="mesh:stage1")
