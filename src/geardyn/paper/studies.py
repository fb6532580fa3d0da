"""The seed paper's parameter studies: the frequency-response curves of Figs. 7 and 8, the gap
study of Fig. 9 and the bifurcation diagram over the paper's speed range (all through
:mod:`geardyn.sweep` and :func:`geardyn.simulate`)."""

from __future__ import annotations

import numpy as np

from ..analysis.classify import impact_regime
from ..model.config import model_with_param
from ..model.params import Model
from .points import driving_speed, regime, zero_one_k

#: Fig. 7, 8, 9 parameter values
STIFFNESS_RATIOS = (0.0, 0.2, 0.4)
ERROR_RATIOS = (0.2, 2.0, 4.0)
GAPS_UM = (20.0, 125.0, 127.0)
#: paper speed [rpm, as printed] of the gap study (Fig. 9 does not say; we take Fig. 2's)
GAP_STUDY_PAPER_RPM = 3000.0
#: the range of b of the gap sweep at the gap-study speed [m]
GAP_SWEEP_M = (10e-6, 150e-6)
#: paper-speed ranges [rpm, as printed] of the curves of Figs. 7-8 and of the bifurcation diagram
CURVE_PAPER_RPM = (1500.0, 12000.0)
BIFURCATION_PAPER_RPM = (2500.0, 10000.0)

#: the report's wording of :func:`geardyn.analysis.classify.impact_regime`'s labels
IMPACT_WORDING = {"no-contact": "no impacts (no tooth contact)", "no-impact": "no impacts",
                  "single-sided": "single-sided impacts", "double-sided": "double-sided impacts",
                  "failed": "impact regime undetermined"}


def sweep_progress(progress, stage):
    """``progress(stage, done, total)`` as the ``progress(done, total)`` of a sweep."""
    if progress is None:
        return None
    return lambda done, total: progress(stage, done, total)


def speed_range(model, lo_paper_rpm, hi_paper_rpm, n):
    """``(lo, hi, n)`` driving-gear speeds [rpm] of a range of paper speeds [rpm, as printed]."""
    return (driving_speed(lo_paper_rpm, model), driving_speed(hi_paper_rpm, model), int(n))


def study_model(model: Model) -> Model:
    """The case whose keys the studies of Figs. 7-9 vary: ``ka`` [N/m], ``ea`` [m], ``b`` [m].

    A ``[physical]`` case is used as it is. A ``[geometry]`` case has no key for the stiffness
    fluctuation (its k(t) follows from the tooth geometry), so the studies vary its derived
    physical parameters (:attr:`Model.physical`, the same model): ``ka`` is then the amplitude
    of the first harmonic of k(t), the higher harmonics kept as derived.
    """
    from ..model.config import model_from_config, parameter_table
    if model.physical is None or parameter_table(model) == "physical":
        return model
    cfg = {"physical": model.physical.as_dict()}
    for table in ("case", "simulation"):
        if table in model.config:
            cfg[table] = dict(model.config[table])
    return model_from_config(cfg, source=f"{model.source} (derived [physical] parameters)",
                             name=model.name)


def study_values(model: Model) -> dict:
    """The values each study sets, per key: ``ka`` [N/m] (Fig. 7), ``ea`` [m] (Fig. 8) and
    ``b`` [m] (Fig. 9: the ends of the gap sweep and its three gaps)."""
    km, b = model.physical.km, model.physical.b
    return {"ka": [r * km for r in STIFFNESS_RATIOS], "ea": [e * b for e in ERROR_RATIOS],
            "b": list(GAP_SWEEP_M) + [g * 1e-6 for g in GAPS_UM]}


def curve_study(model, vary, values, speed, *, periods, transient, progress=None, stage=""):
    """Up and down frequency sweeps (``geardyn.study``) of ``model`` for each value of the
    physical key ``vary``; the dataset has dims (variant, direction, value, sample)."""
    from ..sweep import study
    return study(model, vary=vary, values=list(values), speed=speed, direction="both",
                 periods=periods, transient=transient, samples=min(periods, 32),
                 progress=sweep_progress(progress, stage))


def curve_amplitude(ds) -> np.ndarray:
    """Dynamic amplitude (y_max - y_min)/2 [b] of a study, the larger of the up and down
    sweeps at each speed (the envelope a design meets): shape (variant, value)."""
    return np.nanmax(0.5 * ds["y_ptp"].values, axis=1)


def _impact_label(stats) -> str:
    """The report's wording of :func:`geardyn.analysis.classify.impact_regime` for a response."""
    return IMPACT_WORDING[impact_regime(stats["contact_loss_fraction"],
                                        stats["back_contact_fraction"])]


def gap_study(model, *, periods, sweep_points, transient=500, progress=None):
    """Fig. 9: responses at b = 20, 125, 127 um at the gap-study speed (``simulate``, with the
    Lyapunov exponent), and a sweep of b from 10 to 150 um there (``geardyn.sweep``)."""
    from ..simulate import simulate
    from ..sweep import sweep
    n1 = driving_speed(GAP_STUDY_PAPER_RPM, model)
    rows = []
    for i, b_um in enumerate(GAPS_UM):
        m = model_with_param(model, "b", b_um * 1e-6)
        resp = simulate(m, speed=n1, periods=periods, transient=transient, lyapunov=True)
        rows.append({"b_um": b_um, "response": resp, "regime": regime(resp),
                     "lyapunov_per_period": resp.lyapunov * resp.mesh_period,
                     "zero_one_K": zero_one_k(resp), "impact": _impact_label(resp.stats)})
        if progress:
            progress("Fig. 9: gaps", i + 1, len(GAPS_UM))
    ds = sweep(model, param=("b", *GAP_SWEEP_M, sweep_points), at_speed=n1,
               direction="independent", periods=periods, transient=transient,
               samples=min(periods, 64), lyapunov=True,
               progress=sweep_progress(progress, "Fig. 9: sweep of b"))
    return rows, ds


def bifurcation_sweep(model, *, points, periods, transient, progress=None):
    """Up and down sweeps of the driving-gear speed over the paper speeds 2500-10000 rpm
    (fixed-step RK4, each point from the previous one's final state), ``periods`` Poincare
    samples kept per point."""
    from ..sweep import sweep
    return sweep(model, speed=speed_range(model, *BIFURCATION_PAPER_RPM, points),
                 direction="both", periods=periods, transient=transient, samples=periods,
                 progress=sweep_progress(progress, "bifurcation diagram"))


def mark_sweep_regimes(points, ds) -> None:
    """Add to each of :func:`~geardyn.paper.points.operating_points`' rows what the sweeps of
    ``ds`` give nearest its speed: ``sweep_speed_rpm`` and ``sweep_regimes`` (per direction)."""
    n_b = ds["speed_rpm"].values
    for p in points:
        i = int(np.argmin(np.abs(n_b - p["speed_rpm"])))
        p["sweep_speed_rpm"] = float(n_b[i])
        p["sweep_regimes"] = {str(d): str(ds["classification"].values[k, i])
                              for k, d in enumerate(ds["direction"].values)}
