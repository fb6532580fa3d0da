"""Up/down sweeps by :func:`geardyn.sweep`: the reference the continued branches are drawn over.

:func:`project_sweep` runs :func:`geardyn.sweep` with ``direction="both"`` and the adaptive
integrator (gap crossings located): ``up`` integrates the values in increasing order, ``down``
in decreasing order, every point started from the final state of the one before. After
``transient`` mesh periods, ``periods`` more are kept: their Poincare samples give the period of
the steady state and the statistics y_max, y_min, y_rms. A descending range (START > STOP) is
swept as the ascending one and handed back in the order asked for.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..sweep.schema import train_meshes
from .parameter import Parameter

DIRECTIONS = ("up", "down")


@dataclass
class SweepResult:
    """Steady states of an up and a down sweep; arrays (2, n) ordered like ``values`` (row 0:
    up, the values integrated in increasing order; row 1: down, in decreasing order)."""

    parameter: str
    unit: str
    values: np.ndarray
    omega: np.ndarray
    y_max: np.ndarray
    y_min: np.ndarray
    y_rms: np.ndarray
    period: np.ndarray          # 0 where the Poincare sequence did not repeat
    final: np.ndarray           # (2, n, 10) state at the end of each point (a section t = kT)
    poincare: np.ndarray        # (2, n, periods, 10)
    options: dict
    wall_time_s: float
    source: str = "geardyn.sweep"
    #: a train's every mesh: ``{mesh: {"y_max": (2, n), "y_min": ..., "y_rms": ...}}`` (None
    #: for a pair; ``y_max`` ... above are the reference mesh's)
    mesh_y: dict | None = None

    def to_xarray(self):
        import xarray as xr
        pn = {"direction": list(DIRECTIONS), "value": self.values}
        data = {q: (("direction", "value"), getattr(self, q), {"units": "b"})
                for q in ("y_max", "y_min", "y_rms")}
        for mesh, ys in (self.mesh_y or {}).items():  # a train: every mesh's
            for q, v in ys.items():
                data[f"{q}_{mesh}"] = (("direction", "value"), v, {"units": "b", "mesh": mesh})
        data["period"] = (("direction", "value"), self.period,
                          {"long_name": "period of the steady state (0: not periodic)"})
        data["poincare_y"] = (("direction", "value", "sample"), self.poincare[..., 8],
                              {"units": "b"})
        data["omega"] = (("value",), self.omega, {"long_name": "w_bar"})
        return xr.Dataset(data, coords=pn, attrs={"parameter": self.parameter,
                                                  "unit": self.unit, "source": self.source})


def _from_project_sweep(ds, par: Parameter, flip: bool) -> SweepResult:
    """A :func:`geardyn.sweep` Dataset (dims direction, value, sample; ``direction="both"``)
    as a :class:`SweepResult`; ``flip``: reverse the value axis (a descending range)."""
    dirs = [str(x) for x in ds["direction"].values]
    rows = [dirs.index("up"), dirs.index("down")]
    order = slice(None, None, -1) if flip else slice(None)

    def arr(name, *dims):
        return np.asarray(ds[name].transpose("direction", "value", *dims).values)[rows][:, order]

    values = np.asarray(ds["value"].values, dtype=float)[order]
    poinc = np.full(arr("poincare_y", "sample").shape + (10,), np.nan)
    poinc[..., 8] = arr("poincare_y", "sample")
    poinc[..., 9] = arr("poincare_y_dot", "sample")
    period = np.nan_to_num(arr("period").astype(float), nan=0).astype(int)
    period[period < 0] = 0  # geardyn.sweep: -1 = no period found
    final = np.full((2, values.size, 10), np.nan)
    final[..., 8:10] = poinc[:, :, -1, 8:10]
    meshes = train_meshes(ds, "y_max")
    mesh_y = {m: {k: arr(f"{k}_{m}").astype(float) for k in ("y_max", "y_min", "y_rms")}
              for m in meshes} or None
    return SweepResult(parameter=par.name, unit=par.unit, values=values,
                       omega=np.array([par.system(v)[1] for v in values]),
                       y_max=arr("y_max").astype(float), y_min=arr("y_min").astype(float),
                       y_rms=arr("y_rms").astype(float), period=period, final=final,
                       poincare=poinc, options=dict(ds.attrs), wall_time_s=0.0,
                       source="geardyn.sweep", mesh_y=mesh_y)


def project_sweep(model, par: Parameter, points: int, transient: int, periods: int,
                  rtol: float = 1e-9, atol: float = 1e-12, progress=None) -> SweepResult:
    """An up/down sweep over ``par``'s range by :func:`geardyn.sweep` (adaptive method), as a
    :class:`SweepResult` ordered from ``par.start`` to ``par.stop`` (see the module
    docstring). Errors of :func:`geardyn.sweep` propagate; ``progress(done, total)`` is its."""
    from ..sweep import sweep
    lo, hi = sorted((par.start, par.stop))
    if par.name in ("omega", "speed"):
        kw = {par.name: (lo, hi, int(points))}
    else:
        kw = {"param": (par.name, lo, hi, int(points)), "at_omega": par.at_omega,
              "at_speed": par.at_speed}
    t0 = time.perf_counter()
    ds = sweep(model, **kw, direction="both", periods=periods, transient=transient,
               samples=periods, method="adaptive", rtol=rtol, atol=atol, progress=progress)
    res = _from_project_sweep(ds, par, flip=par.start > par.stop)
    res.wall_time_s = time.perf_counter() - t0
    return res


def sweep_for_figure(model, par: Parameter, points: int, transient: int, periods: int,
                     rtol: float = 1e-9, atol: float = 1e-12) -> SweepResult:
    """The up/down sweep drawn under a branch (:func:`project_sweep`)."""
    return project_sweep(model, par, points, transient, periods, rtol, atol)
