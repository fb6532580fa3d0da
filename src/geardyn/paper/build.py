"""The seed-paper report: every computation in order (:func:`compute_report`), then the files
(:func:`build_report`, which writes them through the interface layer's
:mod:`geardyn.report.paper`)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from ..model.config import load, model_with_param
from ..model.params import Model
from .eq14 import eq14_discrepancies, printed_eq14_at_points
from .points import Progress, operating_points
from .studies import (CURVE_PAPER_RPM, bifurcation_sweep, curve_study, gap_study,
                      mark_sweep_regimes, speed_range, study_model, study_values)
from .verdicts import all_verdicts


@dataclass
class PaperReport:
    """Result of :func:`build_report`: the files written and what was found."""

    out_dir: Path
    files: list
    points: list
    verdicts: dict
    discrepancies: list
    timings: dict
    reduced: bool


@dataclass
class PaperResults:
    """Everything :func:`compute_report` computed, before anything is written.

    ``points``: the five speeds (:func:`~geardyn.paper.points.operating_points`, with the
    bifurcation sweeps' regimes nearest each); ``curves_stiffness``, ``curves_error``: the
    studies of Figs. 7 and 8; ``gap_rows``, ``gap_sweep``: Fig. 9; ``bifurcation``: the sweeps
    of the bifurcation diagram; ``eq14``: the printed Eq. (14) at the five speeds;
    ``discrepancies``: its entries that differ from Eq. (9); ``verdicts`` by key; ``settings``:
    :func:`stage_settings`; ``timings`` [s] per stage; ``started``: ``time.perf_counter()`` at the
    start (the writer adds ``timings["total_s"]``)."""

    model: Model
    reduced: bool
    settings: dict
    points: list
    curves_stiffness: object
    curves_error: object
    gap_rows: list
    gap_sweep: object
    bifurcation: object
    eq14: list
    discrepancies: list
    verdicts: dict
    timings: dict
    started: float


def stage_settings(reduced: bool) -> dict:
    """Points and periods of each stage: the full report's, or the reduced (quick) one's."""
    if reduced:
        return {"point_periods": 200, "point_transient": 500, "curve_points": 24,
                "curve_periods": 32, "curve_transient": 150, "bif_points": 40,
                "bif_periods": 32, "bif_transient": 150, "gap_sweep_points": 8,
                "gap_periods": 200, "eq14_periods": 40}
    return {"point_periods": 300, "point_transient": 500, "curve_points": 200,
            "curve_periods": 64, "curve_transient": 200, "bif_points": 500, "bif_periods": 100,
            "bif_transient": 200, "gap_sweep_points": 36, "gap_periods": 300,
            "eq14_periods": 200}


def _check_case(model: Model | str) -> tuple[Model, Model]:
    """The case as a Model and the case the studies vary (:func:`study_model`), every value
    the studies set checked on it, before any work."""
    if not isinstance(model, Model):
        model = load(model)
    if model.physical is None:
        raise ConfigError(f"case '{model.name}' ({model.source}): the paper report needs a "
                          "physical case (a [physical] or [geometry] table: it works in rpm, N "
                          "and m), got a nondimensional one")
    studied = study_model(model)
    for key, values in study_values(model).items():
        for v in values:
            try:
                model_with_param(studied, key, v)
            except ConfigError as e:
                raise ConfigError(f"case '{model.name}': the paper report's study of '{key}' "
                                  f"needs {key} = {v:g} {model.physical.UNITS[key]}: {e}") from None
    return model, studied


def compute_report(model: Model | str = "paper", *, reduced: bool = False,
                   progress: Progress | None = None) -> PaperResults:
    """Every computation of the report, in order (nothing is written): the five speeds, the
    studies of Figs. 7-9, the bifurcation diagram, the printed Eq. (14) and the verdicts.
    Arguments as :func:`build_report`'s."""
    model, studied = _check_case(model)
    cfg = stage_settings(reduced)
    values = study_values(model)
    timings = {}
    t_all = time.perf_counter()

    t0 = time.perf_counter()
    points = operating_points(model, periods=cfg["point_periods"],
                              transient=cfg["point_transient"], progress=progress)
    timings["five_speeds_s"] = time.perf_counter() - t0

    # Figs. 7 and 8: frequency-response curves over the paper-speed range 1500-12000 rpm
    t0 = time.perf_counter()
    curve_speed = speed_range(model, *CURVE_PAPER_RPM, cfg["curve_points"])
    ds7 = curve_study(studied, "ka", values["ka"], curve_speed,
                      periods=cfg["curve_periods"], transient=cfg["curve_transient"],
                      progress=progress, stage="Fig. 7: stiffness fluctuation")
    timings["fig7_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    ds8 = curve_study(studied, "ea", values["ea"], curve_speed,
                      periods=cfg["curve_periods"], transient=cfg["curve_transient"],
                      progress=progress, stage="Fig. 8: error amplitude")
    timings["fig8_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    gap_rows, ds9 = gap_study(studied, periods=cfg["gap_periods"],
                              sweep_points=cfg["gap_sweep_points"], progress=progress)
    timings["fig9_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    dsb = bifurcation_sweep(model, points=cfg["bif_points"], periods=cfg["bif_periods"],
                            transient=cfg["bif_transient"], progress=progress)
    timings["bifurcation_s"] = time.perf_counter() - t0
    mark_sweep_regimes(points, dsb)

    t0 = time.perf_counter()
    eq14 = printed_eq14_at_points(model.nondim, points, cfg["eq14_periods"], progress=progress)
    timings["eq14_s"] = time.perf_counter() - t0

    return PaperResults(
        model=model, reduced=reduced, settings=cfg, points=points, curves_stiffness=ds7,
        curves_error=ds8, gap_rows=gap_rows, gap_sweep=ds9, bifurcation=dsb, eq14=eq14,
        discrepancies=eq14_discrepancies(model.nondim),
        verdicts=all_verdicts(points, ds7, ds8, gap_rows, ds9), timings=timings, started=t_all)


def build_report(out_dir="out/paper", *, reduced: bool = False, progress: Progress | None = None,
                 model: Model | str = "paper") -> PaperReport:
    """Compute everything the report needs and write it into ``out_dir`` (all or nothing).

    Parameters
    ----------
    out_dir : path
        Output folder: report.html (self-contained, figures embedded as base64 PNG), fig2.png ...
        fig9.png, fig9_gap_sweep.png, bifurcation.png, fig2.nc ... fig6.nc, fig7.nc, fig8.nc,
        fig9_b20um.nc, fig9_b125um.nc, fig9_b127um.nc, fig9_gap_sweep.nc, bifurcation.nc,
        summary.json.
    reduced : bool
        Fewer sweep points and periods (the test's version; the five speeds keep the full
        transient so their regimes still hold).
    progress : callable(stage, done, total), optional
        Called as each stage advances.
    model : Model or preset name
        The case (default the ``paper`` preset).

    Returns
    -------
    PaperReport
    """
    results = compute_report(model, reduced=reduced, progress=progress)
    # the figures, the HTML and the files are the interface layer's; imported here, as the
    # results' .plot() and .save() methods import theirs
    from ..report.paper import write_report
    files = write_report(results, out_dir, progress=progress)
    return PaperReport(out_dir=Path(out_dir), files=files, points=results.points,
                       verdicts=results.verdicts, discrepancies=results.discrepancies,
                       timings=results.timings, reduced=reduced)
