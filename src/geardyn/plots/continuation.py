"""Figures of periodic orbits and continued branches (:mod:`geardyn.continuation`): shooting
orbits and branches, harmonic-balance solutions and branches (each result's ``.plot()``)."""

from __future__ import annotations

import numpy as np

from .common import new_figure

MARKERS = {"fold": ("o", "fold (+1)"), "period-doubling": ("s", "period doubling (-1)"),
           "neimark-sacker": ("D", "Neimark-Sacker"), "branch-point": ("X", "branch point"),
           "grazing": ("^", "grazing (y_min = +-1)")}


def _mesh_columns(system) -> tuple[int, int]:
    """State columns of the first mesh's deflection y and its rate y'."""
    dof = system.meshes[0].dof
    return 2 * dof, 2 * dof + 1


def _three_axes(ax, fig, figsize=(11, 4.2)):
    """(fig, three Axes): those given in ``ax``, or new ones in ``fig`` (or a new Figure)."""
    if ax is not None:
        axs = np.asarray(ax, dtype=object).ravel()
        if axs.size != 3:
            raise ValueError(f"this figure needs 3 Axes, got {axs.size}")
        return axs[0].figure, axs
    fig = new_figure(fig, figsize=figsize)
    return fig, fig.subplots(1, 3)


def _deflection_panels(axs, x, q, iy, iv, xlabel, title):
    """Panels (a) and (b) of an orbit's figure: y against ``x`` (time) and the phase portrait
    y-y', the flanks |y| = 1 dashed."""
    ax = axs[0]
    ax.plot(x, q[:, iy], color="C0", lw=1.2)
    for v in (-1, 1):
        ax.axhline(v, color="0.5", lw=0.7, ls="--")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("y / b")
    ax.set_title(title)
    ax = axs[1]
    ax.plot(q[:, iy], q[:, iv], color="C2", lw=1.0)
    for v in (-1, 1):
        ax.axvline(v, color="0.5", lw=0.7, ls="--")
    ax.set_xlabel("y / b")
    ax.set_ylabel("dy/dt_bar")
    ax.set_title("(b) phase portrait")


def plot_orbit(orbit, fig=None, ax=None):
    """(a) y over the orbit's n mesh periods, (b) phase portrait with the Poincare points,
    (c) Floquet multipliers and the unit circle; into three Axes ``ax`` or ``fig`` (default: a
    new Figure). Returns the Figure."""
    fig, axs = _three_axes(ax, fig)
    iy, iv = _mesh_columns(orbit.model.system)
    t, q = orbit.series(128)
    T = orbit.mesh_period
    _deflection_panels(axs, t / T, q, iy, iv, "time [mesh periods]",
                       f"(a) period-{orbit.period} orbit")
    axs[1].plot(orbit.poincare[:, iy], orbit.poincare[:, iv], "o", color="C3", ms=5,
                label="t = k T")
    axs[1].legend(loc="best", fontsize=8)
    ax = axs[2]
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), color="0.5", lw=0.8)
    lam = orbit.multipliers
    out = np.abs(lam) >= 1
    ax.plot(lam.real[~out], lam.imag[~out], "o", color="C0", ms=6, label="|mu| < 1")
    if np.any(out):
        ax.plot(lam.real[out], lam.imag[out], "x", color="C3", ms=8, mew=2, label="|mu| >= 1")
    r = max(1.1, 1.05 * float(np.max(np.abs(lam))))
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.set_xlabel("Re mu")
    ax.set_ylabel("Im mu")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"(c) Floquet multipliers ({'stable' if orbit.stable else 'unstable'})")
    where = f"w_bar = {orbit.omega:.6g}"
    if orbit.speed_rpm is not None:
        where += f", n1 = {orbit.speed_rpm:.6g} rpm"
    fig.suptitle(f"{orbit.model.name}: {where} -- period-{orbit.minimal_period} orbit, max |mu| "
                 f"= {orbit.spectral_radius:.4g}", fontsize=11)
    return fig


def plot_hb_solution(sol, fig=None, ax=None):
    """A harmonic-balance solution: (a) y over its n periods T from the series, (b) the phase
    portrait y-y', (c) the amplitude of y per harmonic of W = 2 pi / (n T) (log scale); into
    three Axes ``ax`` or ``fig`` (default: a new Figure). Returns the Figure."""
    fig, axs = _three_axes(ax, fig)
    system = sol.model.system
    iy, iv = _mesh_columns(system)
    t, q = sol.series(128)
    _deflection_panels(axs, t / sol.period_time, q, iy, iv, "time [periods T]",
                       f"(a) period-{sol.period} solution, H = {sol.harmonics}")
    ax = axs[2]
    amp = sol.amplitudes()[system.meshes[0].dof]
    k = np.arange(amp.size)
    shown = np.maximum(amp, 1e-16)
    ax.semilogy(k, shown, "o-", color="C1", ms=3.5, lw=0.8)
    ax.set_xlabel("harmonic k of W = 2 pi / (n T)")
    ax.set_ylabel("amplitude of y / b (k = 0: |mean|)")
    ax.set_title("(c) harmonics")
    where = f"w_bar = {sol.omega:.6g}"
    if sol.speed_rpm is not None:
        where += f", {sol.speed_rpm:.6g} rpm"
    fig.suptitle(f"{sol.model.name}: {where} -- harmonic balance, max |R| = {sol.residual:.2g}",
                 fontsize=11)
    return fig


def plot_hb_branch(branch, ax=None):
    """A harmonic-balance branch: y_max and y_min against w_bar, the located folds marked.
    (Harmonic balance gives no stability: one line style.) Returns the Figure."""
    if ax is None:
        fig = new_figure(figsize=(9, 5.5))
        ax = fig.subplots()
    else:
        fig = ax.figure
    ax.plot(branch.omega, branch.y_max, "-", color="C0", lw=1.3, label="y_max")
    ax.plot(branch.omega, branch.y_min, "-", color="C1", lw=1.3, label="y_min")
    mk, lab = MARKERS["fold"]
    for j, f in enumerate(branch.folds):
        ax.plot([f["omega"]], [f["y_max"]], mk, color="k", mfc="w", ms=7, zorder=3,
                label=lab if j == 0 else None)
    ax.set_xlabel("w_bar = w / wn")
    ax.set_ylabel("y_max and y_min / b")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{branch.model.name}: harmonic balance, period-{branch.period} orbits, "
                 f"H = {branch.harmonics}")
    return fig


def _segments(mask):
    """(start, stop) index pairs of runs of equal values in ``mask``, overlapping by one."""
    runs = []
    i = 0
    n = len(mask)
    while i < n:
        j = i
        while j + 1 < n and mask[j + 1] == mask[i]:
            j += 1
        runs.append((i, min(j + 2, n), bool(mask[i])))
        i = j + 1
    return runs


def _is_train(branch) -> bool:
    return bool(getattr(getattr(branch, "model", None), "is_train", False))


def branch_label(branch, branches) -> str:
    """Legend name of ``branch`` among ``branches``: ``period-n``, and where several branches
    have that period, where each one starts (its parent's bifurcation) or its branch number."""
    name = f"period-{branch.period}"
    if sum(b.period == branch.period for b in branches) < 2:
        return name
    parent = getattr(branch, "parent", None)
    if parent and parent.get("value") is not None:
        if branch.parameter == "speed" and _is_train(branch):
            return f"{name} from {parent['value']:.6g} rpm"
        par = {"omega": "w_bar", "speed": "n1"}.get(branch.parameter, branch.parameter)
        return f"{name} from {par} = {parent['value']:.6g}"
    return f"{name}, branch {getattr(branch, 'branch_id', 0)}"


def parameter_label(branch) -> str:
    """The x-axis label of a branch's parameter with its unit: a pair's driving-gear speed n1,
    a train's input speed, w_bar (a train's: of its reference mesh) or the config key."""
    unit = "" if branch.unit in ("-", "") else f" [{branch.unit}]"
    if branch.parameter == "speed":
        name = "input speed" if _is_train(branch) else "driving-gear speed n1"
    elif branch.parameter == "omega":
        meshes = list(getattr(branch, "mesh_y", None) or {})
        name = "w_bar = w / wn" + (f" of mesh {meshes[0]}" if _is_train(branch) and meshes
                                   else "")
    else:
        name = branch.parameter
    return name + unit


def branch_meshes(branches) -> list:
    """The meshes a figure of ``branches`` has a panel for: a train's (``Branch.mesh_y``), or
    [None] for a pair (its y)."""
    mesh_y = getattr(branches[0], "mesh_y", None)
    return list(mesh_y) if mesh_y else [None]


def _mesh_curve(obj, mesh, qn):
    """``qn`` (y_max, y_min, y_rms) of a branch or sweep, of ``mesh`` (None: the pair's, or
    the reference mesh's where ``obj`` has no curve of each mesh)."""
    mesh_y = getattr(obj, "mesh_y", None)
    if mesh is None or not mesh_y:
        return getattr(obj, qn)
    return mesh_y[mesh][qn]


def _grazing_label(b) -> str:
    edge = "-1" if b.flank == "back" else "+1"
    mesh = f" of mesh {b.mesh}" if b.mesh else ""
    return f"grazing{mesh} (y_min = {edge})"


def _branch_panel(ax, branches, sweep, quantities, mesh, first_mesh):
    """One panel of :func:`plot_branches`: the branches' ``quantities`` of ``mesh`` (None: a
    pair), the sweep's, and the located points: a grazing on the y_min curve of the mesh that
    grazes (only on that mesh's panel), the others on y_max."""
    if sweep is not None:
        sweep_mesh = mesh if getattr(sweep, "mesh_y", None) else None
        if sweep_mesh is not None or mesh == first_mesh:  # without every mesh's: the first's
            for d, (mk, lab) in enumerate((("^", "sweep up"), ("v", "sweep down"))):
                for qn in quantities:
                    ax.plot(sweep.values, _mesh_curve(sweep, sweep_mesh, qn)[d], mk, ms=3.5,
                            color="0.55", mfc="none", mew=0.7,
                            label=lab if qn == quantities[0] else None, zorder=1)
    seen = set()
    for bi, br in enumerate(branches):
        color = f"C{bi % 10}"
        x = br.values
        name = branch_label(br, branches)
        for qn in quantities:
            y = _mesh_curve(br, mesh, qn)
            for i, j, st in _segments(br.stable):
                lab = None
                key = (bi, st)  # one entry per branch and stability: each branch has a colour
                if qn == quantities[0] and key not in seen:
                    seen.add(key)
                    lab = f"{name}, {'stable' if st else 'unstable'}"
                ax.plot(x[i:j], y[i:j], "-" if st else "--", color=color, lw=1.5 if st else 1.1,
                        label=lab, zorder=2)
        y_max = _mesh_curve(br, mesh, "y_max")
        for b in br.bifurcations:
            mk, lab = MARKERS.get(b.kind, ("*", b.kind))
            if b.kind == "grazing":
                if mesh is not None and b.mesh is not None and b.mesh != mesh:
                    continue  # on the panel of the mesh that grazes
                # on that mesh's y_min curve: the grazing's own y_min
                yb, lab = b.y_min, _grazing_label(b)
            else:
                yb = y_max[b.index]
            key = ("bif", lab)
            ax.plot([b.value], [yb], mk, color="k", mfc="w", ms=7, zorder=3,
                    label=lab if key not in seen else None)
            seen.add(key)
    what = " and ".join(quantities) + " / b"
    ax.set_ylabel(what if mesh is None else f"mesh {mesh}: {what}")
    ax.legend(loc="best", fontsize=8)


def plot_branches(branches, ax=None, sweep=None, quantity: str = "y_max", both: bool = True,
                  mesh=None):
    """Branches against the parameter: stable solid, unstable dashed; ``quantity`` (and
    ``y_min`` when ``both``), the located bifurcation points, and an optional brute-force sweep
    (:class:`~geardyn.continuation.sweeps.SweepResult`) as markers. A train gets one panel per
    mesh (its y from ``Branch.mesh_y``), each grazing drawn on the y_min of the mesh that
    grazes; into ``ax`` (one Axes per mesh, or one Axes: the mesh ``mesh``, default the
    reference mesh). Returns the Figure."""
    meshes = branch_meshes(branches)
    if ax is None:
        fig = new_figure(figsize=(9, 5.5) if len(meshes) == 1 else (9, 1.5 + 3.4 * len(meshes)))
        axs = np.atleast_1d(fig.subplots(len(meshes), 1, sharex=True))
    else:
        axs = np.asarray(ax, dtype=object).ravel()
        fig = axs[0].figure
        if axs.size == 1 and len(meshes) > 1:
            if mesh is not None and mesh not in meshes:
                raise ValueError(f"mesh must be one of {', '.join(meshes)}, got {mesh!r}")
            meshes = [meshes[0] if mesh is None else mesh]
        elif axs.size != len(meshes):
            raise ValueError(f"this figure needs {len(meshes)} Axes (one per mesh), got "
                             f"{axs.size}")
    quantities = [quantity] + (["y_min"] if both and quantity == "y_max" else [])
    first = branch_meshes(branches)[0]
    for a, m in zip(axs, meshes):
        _branch_panel(a, branches, sweep, quantities, m, first)
    br0 = branches[0]
    axs[-1].set_xlabel(parameter_label(br0))
    title = (f"{br0.model.name}: continuation of period-{br0.period} orbits"
             + (" over a brute-force up/down sweep" if sweep is not None else ""))
    if len(axs) == 1:
        axs[0].set_title(title)
    else:
        fig.suptitle(title, fontsize=11)
    return fig
