"""Multi-start sweeps (``geardyn.sweep(..., starts=K)``): K initial states per point, the
distinct attractors of each point with their basin share, followed along the sweep.

The starts of a point (:func:`start_states`): start 0 is the sweep's own initial state (the
static equilibrium, or ``[simulation] initial``), so its numbers are those of a plain sweep;
starts 1..K-1 are the first K-1 points of the two-dimensional Halton sequence (bases 2 and 3,
no randomness: the same starts on every run and machine) mapped onto the rectangle of the
first mesh's (y, y') around the static equilibrium that :func:`geardyn.basins` uses by default
(y +- 3 b, y' +- 3 w_bar b wn, w_bar of the point), every other state at the static
equilibrium. The lanes (point, start) run in the sweep's chunks; each point's starts are then
identified by :func:`geardyn.analysis.attractors.identify`, and :func:`tracks` follows each
attractor from one point to the next by the distance of their Poincare sets.
"""

from __future__ import annotations

import math

import numpy as np

from .. import settings
from ..analysis import attractors as AT
from ..analysis.classify import classify, impact_regime, zero_one_K
from ..numerics import integrators
from . import engine as E
from .dataset import assemble as assemble_plain
from .dataset import write_attractors_csv  # noqa: F401  (multistart.write_attractors_csv)

#: two attractors of neighbouring points are one when their Poincare sets lie within this
#: fraction of the amplitude (:func:`geardyn.analysis.attractors.set_distance`)
TRACK_RTOL = 0.15
#: names of the plane the starts are spread over (the first mesh's deflection and velocity)
START_DOC = ("start 0: the sweep's initial state; starts 1..K-1: Halton points (bases 2, 3) "
             "of y in y_static +- 3 b and y' in +- 3 w_bar b wn (first mesh), the other "
             "states at the static equilibrium")


def halton(i: int, base: int) -> float:
    """The i-th element (i >= 1) of the van der Corput sequence in ``base``, in [0, 1)."""
    f, r = 1.0, 0.0
    while i > 0:
        f /= base
        r += f * (i % base)
        i //= base
    return r


def start_states(system, omega: float, initial, K: int) -> np.ndarray:
    """(K, n_state) starts of one point (module docstring)."""
    q0 = np.asarray(system.static_equilibrium(), dtype=float)
    iy = system.mesh_state_index(0)
    hy = settings.BASINS["position_half_width"]
    hv = settings.BASINS["velocity_half_width"] * float(omega)
    Q = np.tile(q0, (K, 1))
    if initial is not None:
        Q[0] = np.asarray(initial, dtype=float)
    for k in range(1, K):
        Q[k, iy] = q0[iy] - hy + 2 * hy * halton(k, 2)
        Q[k, iy + 1] = -hv + 2 * hv * halton(k, 3)
    return Q


def plan(axis, st) -> list[list[E.ChunkSpec]]:
    """Chunks of ``CHUNK_LANES`` lanes over (point, start), in that order (lane p K + k)."""
    K = st["starts"]
    n = len(axis["values"])
    systems = [m.system for m in axis["models"]]
    oms = [float(w) for w in axis["omegas"]]
    Q = [start_states(systems[p], oms[p], st["initial"], K) for p in range(n)]
    common = {"method": st["method"], "periods": st["periods"], "transient": st["transient"],
              "samples": st["samples"], "steps_per_period": st["steps_per_period"],
              "rtol": st["rtol"], "atol": st["atol"], "lyapunov": st["lyapunov"],
              "initial": None}
    size = E.CHUNK_LANES if integrators.runs_lanes(st["method"]) else E.ADAPTIVE_CHUNK_POINTS
    groups = []
    for c, a in enumerate(range(0, n * K, size)):
        idx = tuple(range(a, min(n * K, a + size)))
        groups.append([E.ChunkSpec(
            key=f"independent-{c:04d}", direction="independent", indices=idx,
            systems=tuple(systems[i // K] for i in idx), omegas=tuple(oms[i // K] for i in idx),
            chained=False, initials=tuple(tuple(float(v) for v in Q[i // K][i % K])
                                          for i in idx), **common)])
    return groups


def _lanes(results, n_lanes):
    first = next(iter(results.values()))
    out = {k: np.empty((n_lanes,) + first[k].shape[1:], dtype=first[k].dtype)
           for k in ("poincare", "stats", "final", "failed", "reason", "lyapunov")}
    for res in results.values():
        idx = np.asarray(res["indices"], dtype=np.int64)
        for k in out:
            out[k][idx] = res[k]
    return out


def _point_attractors(P, stats, failed, lyap, st, omega, ref_cycles):
    """The attractors of one point's K lanes: (labels, list of dicts)."""
    ident = AT.identify(P, E.column_ptp(stats), failed)
    col = {n: i for i, n in enumerate(E.STAT_NAMES)}
    out = []
    kept = st["periods"] * 2 * math.pi * ref_cycles / omega
    for a in ident.attractors:
        r = a.representative
        if a.kind == "periodic":
            klass = f"period-{a.period}"
        else:
            lam = float(lyap[r]) if st["lyapunov"] else None
            y = P[r, :, 0]
            klass = classify(None, lam, zero_one_K(y), kept_time=kept, samples=y.size)
        s0 = stats[r, 0]
        out.append({"share": a.fraction, "classification": klass,
                    "period": a.period if a.kind == "periodic" else -1,
                    "y_max": s0[col["y_max"]], "y_min": s0[col["y_min"]],
                    "y_rms": s0[col["y_rms"]], "y_ptp": s0[col["y_ptp"]],
                    "impact_regime": impact_regime(s0[col["contact_loss_fraction"]],
                                                   s0[col["back_contact_fraction"]]),
                    "start": r, "poincare": P[r, :, :2], "scale": a.scale,
                    "points": P[r, -a.period:, :2] if a.kind == "periodic" else P[r, :, :2]})
    return ident.labels, out, ident.diverged_fraction


def tracks(per_point) -> list[list[int]]:
    """Track ids of each point's attractors: an attractor continues the track of the
    previous point's attractor whose Poincare set is nearest (set distance <= TRACK_RTOL of the
    larger amplitude), nearest pairs first; one not matched starts a new track."""
    out = []
    prev = []
    nxt = 0
    for atts in per_point:
        ids = [-1] * len(atts)
        pairs = []
        for i, a in enumerate(atts):
            for j, (b, tid) in enumerate(prev):
                d = AT.set_distance(a["points"], b["points"], 1.0)
                sc = max(a["scale"], b["scale"], 1e-12)
                if d <= TRACK_RTOL * sc:
                    pairs.append((d / sc, i, j, tid))
        used_i, used_j = set(), set()
        for _, i, j, tid in sorted(pairs):
            if i in used_i or j in used_j:
                continue
            ids[i] = tid
            used_i.add(i)
            used_j.add(j)
        for i in range(len(atts)):
            if ids[i] < 0:
                ids[i] = nxt
                nxt += 1
            else:
                nxt = max(nxt, ids[i] + 1)
        out.append(ids)
        prev = list(zip(atts, ids))
    return out


#: the attractors' amplitudes are of the first mesh (a train's: its first [[mesh]])
FIRST_MESH = " (the first mesh's)"


def assemble(axis, st, results, meta):
    """The sweep Dataset of a multi-start sweep: the plain sweep's variables from start 0 of
    every point, and the attractors (dimension ``attractor``, NaN-padded) and the starts'
    labels (dimension ``start``)."""
    K = st["starts"]
    n = len(axis["values"])
    L = _lanes(results, n * K)
    first = np.arange(n) * K
    plain = {"start-0": {"key": "start-0", "indices": np.arange(n),
                         **{k: L[k][first] for k in ("poincare", "final", "stats", "lyapunov",
                                                     "failed", "reason")}}}
    ds = assemble_plain(axis, ["independent"], st, plain,
                        {**meta, "chunk_direction": {"start-0": "independent"}})
    ref_cycles = float(st.get("ref_cycles", 1))
    labels = np.full((n, K), AT.DIVERGED, dtype=np.int64)
    per_point, diverged = [], np.zeros(n)
    for p in range(n):
        sl = slice(p * K, (p + 1) * K)
        lab, atts, div = _point_attractors(L["poincare"][sl], L["stats"][sl], L["failed"][sl],
                                           L["lyapunov"][sl], st, float(axis["omegas"][p]),
                                           ref_cycles)
        labels[p] = lab
        per_point.append(atts)
        diverged[p] = div
    track = tracks(per_point)
    A = max([len(a) for a in per_point] + [1])
    S = st["samples"]
    f = {k: np.full((n, A), np.nan) for k in ("share", "y_max", "y_min", "y_rms", "y_ptp")}
    klass = np.full((n, A), "", dtype=object)
    regime = np.full((n, A), "", dtype=object)
    period = np.full((n, A), -1, dtype=np.int64)
    start = np.full((n, A), -1, dtype=np.int64)
    tr = np.full((n, A), -1, dtype=np.int64)
    py = np.full((n, A, S), np.nan)
    pyd = np.full((n, A, S), np.nan)
    for p, atts in enumerate(per_point):
        for i, a in enumerate(atts):
            for k in f:
                f[k][p, i] = a[k]
            klass[p, i] = a["classification"]
            regime[p, i] = a["impact_regime"]
            period[p, i] = a["period"]
            start[p, i] = a["start"]
            tr[p, i] = track[p][i]
            py[p, i] = a["poincare"][:, 0]
            pyd[p, i] = a["poincare"][:, 1]
    d2 = ("direction", "value")
    d3 = d2 + ("attractor",)
    new = {
        "n_attractors": (d2, np.array([[len(a) for a in per_point]], dtype=np.int64), {
            "long_name": "distinct attractors reached from the starts (diverged starts not "
                         "counted)"}),
        "diverged_share": (d2, diverged[None], {"units": "1", "long_name": "share of the "
                                                 "starts that blew up"}),
        "attractor_share": (d3, f["share"][None], {"units": "1", "long_name": "basin share: "
                                                   "fraction of the starts that reach it"}),
        "attractor_classification": (d3, klass[None], {"long_name": "response type ('' : "
                                                       "padding)"}),
        "attractor_period": (d3, period[None], {"units": "mesh periods",
                                                "long_name": "-1: not periodic or padding"}),
        "attractor_y_max": (d3, f["y_max"][None], {"units": "b", "long_name": "largest y"
                                                   + FIRST_MESH}),
        "attractor_y_min": (d3, f["y_min"][None], {"units": "b", "long_name": "smallest y"
                                                   + FIRST_MESH}),
        "attractor_y_rms": (d3, f["y_rms"][None], {"units": "b", "long_name": "rms of y"
                                                   + FIRST_MESH}),
        "attractor_y_ptp": (d3, f["y_ptp"][None], {"units": "b", "long_name": "peak-to-peak "
                                                   "of y" + FIRST_MESH}),
        "attractor_impact_regime": (d3, regime[None], {"long_name": "contact regime"
                                                       + FIRST_MESH}),
        "attractor_start": (d3, start[None], {"long_name": "a start that reaches it (its "
                                              "representative; -1: padding)"}),
        "attractor_track": (d3, tr[None], {"long_name": "the same attractor along the sweep "
                                           "(matched between neighbouring points by the "
                                           "distance of their Poincare sets; -1: padding)"}),
        "attractor_poincare_y": (d3 + ("sample",), py[None], {
            "units": "b", "long_name": "y at the Poincare section (its representative start)"}),
        "attractor_poincare_y_dot": (d3 + ("sample",), pyd[None], {
            "units": "b wn (d/dt_bar)", "long_name": "dy/dt_bar at the Poincare section"}),
        "start_attractor": (d2 + ("start",), labels[None], {
            "long_name": "the attractor each start reaches (index along 'attractor'; -1: "
                         "diverged)"}),
    }
    Qs = np.array([start_states(axis["models"][p].system, float(axis["omegas"][p]),
                                st["initial"], K) for p in range(n)])
    iy = axis["models"][0].system.mesh_state_index(0)
    ds = ds.assign(new)
    ds = ds.assign_coords(
        start=("start", np.arange(K), {"long_name": START_DOC}),
        start_y=(("value", "start"), Qs[:, :, iy], {"units": "b", "long_name": "initial y"}),
        start_y_dot=(("value", "start"), Qs[:, :, iy + 1],
                     {"units": "b wn", "long_name": "initial y'"}))
    ds.attrs["starts"] = K
    return ds
