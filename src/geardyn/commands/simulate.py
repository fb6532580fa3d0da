"""``geardyn simulate``: one operating point, the paper's four diagrams, data and summary."""

from __future__ import annotations

import argparse
import sys

from .common import (add_integrator_args, add_operating_point_args, compile_notice,
                     operating_point, positive_int, state_vector)

#: the run's progress bar shows only once the run has taken this long [s] (and on a terminal)
PROGRESS_DELAY_S = 2.0


class PeriodsBar:
    """A tqdm bar over the periods T of one run on stderr (the library prints nothing): the
    integrator reports the periods done after each compiled slice (about a quarter second,
    fractions of a period T inside a long one). Shown on a terminal only, and only once the
    run has taken :data:`PROGRESS_DELAY_S`, so a short run prints no bar."""

    def __init__(self, desc: str):
        self.desc = desc
        self.bar = None

    def __call__(self, done, total) -> None:
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc=self.desc, file=sys.stderr, dynamic_ncols=True,
                            disable=None, delay=PROGRESS_DELAY_S,
                            bar_format="{l_bar}{bar}| {n:.2f}/{total_fmt} periods T "
                                       "[{elapsed}<{remaining}]")
        self.bar.update(done - self.bar.n)

    def close(self, clear: bool = False) -> None:
        if self.bar is not None:
            if clear:
                self.bar.leave = False
            self.bar.close()
            self.bar = None


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate one operating point (time history, spectrum, "
                       "phase portrait, Poincare map)",
                       description="Simulate one operating point and write response.png, "
                       "response.nc (or CSV) and summary.json.")
    p.add_argument("config", help="config file (.toml) or preset name (e.g. 'paper')")
    add_operating_point_args(p)
    add_integrator_args(p)
    p.add_argument("--initial", type=state_vector, default=None,
                   help="initial state: comma-separated values, one per state (a pair's 10: "
                        "x1,x1',y1,y1',x2,x2',y2,y2',y,y'; a train's states: `geardyn params`; "
                        "units of b; default: static equilibrium)")
    p.add_argument("--mesh", default=None, metavar="NAME",
                   help="a train's mesh to draw in response.png (default: a row per mesh)")
    p.add_argument("--samples-per-period", type=positive_int, default=None,
                   help="output samples per mesh period for the adaptive and scipy methods "
                        "(default 64); the statistics always use at least 64")
    p.add_argument("--series-periods", type=positive_int, default=None, metavar="N",
                   help="periods T of the time series kept for the files and the figure "
                        "(the last N; default: all --periods up to 1 GiB of series, else the "
                        "last periods that fit; a train's last max(10, ceil(200 / c)) periods "
                        "T, c the cycles of its fastest excitation (mesh or torque order) in T; "
                        "noted in summary.json); the statistics, Poincare map and Lyapunov "
                        "exponent cover all --periods")
    p.add_argument("--section", default=None, metavar="T|mesh:NAME",
                   help="where the Poincare section is taken: T (default), once per common "
                        "period T; mesh:NAME, once per cycle of that mesh (adaptive method), "
                        "for a train whose T spans thousands of cycles: --periods, "
                        "--transient and period-n then count its cycles (docs/trains.md)")
    p.add_argument("--lyapunov", action=argparse.BooleanOptionalAction, default=None,
                   help="compute the largest Lyapunov exponent (default: on, except for "
                        "--method scipy); --no-lyapunov skips it (about half the cost)")
    p.add_argument("--out", default="out/simulate", help="output folder (default out/simulate)")
    p.add_argument("--format", choices=("netcdf", "csv"), default="netcdf",
                   help="data format (default netcdf)")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import load, simulate
    model = load(args.config)
    op = operating_point(args)
    if args.mesh is not None and args.mesh not in model.system.mesh_names:
        from ..errors import ConfigError
        raise ConfigError(f"--mesh: unknown mesh '{args.mesh}' (meshes: "
                          f"{', '.join(model.system.mesh_names)})")
    if model.is_train:  # up front: what a period T is, before a run that counts them
        print(period_line(model, args.section), file=sys.stderr)
    bar = PeriodsBar(f"simulate {model.name}")
    try:
        with compile_notice():
            resp = simulate(model, **op, periods=args.periods, transient=args.transient,
                            method=args.method, steps_per_period=args.steps_per_period,
                            rtol=args.rtol, atol=args.atol, initial=args.initial,
                            samples_per_period=args.samples_per_period, lyapunov=args.lyapunov,
                            series_periods=args.series_periods, section=args.section,
                            progress=bar)
    except BaseException:
        bar.close(clear=True)
        raise
    finally:
        bar.close()
    paths = resp.save(args.out, fmt=args.format, mesh=args.mesh)
    s = resp.summary
    where = f"w_bar = {resp.omega:.6g}"
    if resp.speed_rpm is not None:
        where += f" ({resp.speed_rpm:.6g} rpm)"
    if model.is_train:
        T = s["period_T"]
        revs = f"{T['input_revolutions']:.4g}"
        sec = ("" if resp.section == "T" else
               f", sampled once per cycle of mesh {resp.section[5:]}")
        print(f"{model.name}: {where}: {resp.classification} (periods of T = {T['seconds']:.4g} s "
              f"= {revs} input revolution{'' if revs == '1' else 's'}{sec}; {resp.method}, "
              f"{resp.wall_time_s:.2f} s)")
        for row in s["meshes"]:  # the force range is on the engineering line
            print(f"  mesh {row['name']}: y rms {row['y_rms']:.4g} b, peak-to-peak "
                  f"{row['y_ptp']:.4g} b, contact loss {100 * row['contact_loss_fraction']:.1f}%, "
                  f"{row['impact_regime']}")
            print(f"    {_engineering_line(row)}")
    else:
        print(f"{model.name}: {where}: {resp.classification}; y rms {s['y_rms']:.4g} b, "
              f"peak-to-peak {s['y_ptp']:.4g} b, contact loss "
              f"{100 * s['contact_loss_fraction']:.1f}% of the time ({resp.method}, "
              f"{resp.wall_time_s:.2f} s)")
        if "dynamic_factor" in s:
            print(f"  {_engineering_line(s)}")
    diag = []
    if resp.lyapunov is not None:
        diag.append(f"largest Lyapunov exponent {resp.lyapunov:.4g} per unit t_bar "
                    f"({resp.lyapunov * resp.mesh_period:.4g} per "
                    f"{resp._period_word(one=True)})")
    k01 = resp.diagnostics.get("zero_one_K")
    if k01 is not None and k01 == k01:
        diag.append(f"0-1 test K = {k01:.3f}")
    elif resp.diagnostics.get("zero_one_K_note"):
        diag.append(f"0-1 test K {resp.diagnostics['zero_one_K_note']}")
    if diag:
        print("; ".join(diag))
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return 0


def period_line(model, section=None) -> str:
    """A train's common period T and its cycles, in one line (printed before a run)."""
    per = model.train.periods()
    revs = per["input_revolutions"]
    s = model.system
    cycles = [f"{m.name} {m.cycles:,}" for m in s.meshes] + [
        f"{t.label} {t.cycles:,}" for t in s.torques]
    where = ("the Poincare section, --periods and --transient count T" if section in (None, "T")
             else f"the section is taken once per cycle of mesh {section[5:]}, and --periods and "
                  "--transient count its cycles")
    return (f"{model.name}: common period T = {revs} = {float(revs):,.6g} input revolutions; "
            f"cycles per T: {', '.join(cycles)}; {where}")


def _engineering_line(q: dict) -> str:
    """Dynamic factor, DTE, the mesh and contact force ranges [um, N] and impacts of one mesh,
    in one line."""
    kv = q["dynamic_factor"]
    parts = [f"dynamic factor K_v = {kv:.4g}" if kv == kv else
             "dynamic factor K_v undefined (the mesh carries no mean load)"]
    if "dte_ptp_um" in q:
        parts.append(f"DTE peak-to-peak {q['dte_ptp_um']:.4g} um")
        parts.append(f"mesh force {q['force_min_N']:.4g}..{q['force_max_N']:.4g} N")
        parts.append(f"tooth contact force {q['contact_force_min_N']:.4g}.."
                     f"{q['contact_force_max_N']:.4g} N")
    imp = q["impacts_drive_per_cycle"] + q["impacts_back_per_cycle"]
    if imp > 0:
        v = (f", up to {q['impact_velocity_max_m_s']:.3g} m/s" if "impact_velocity_max_m_s" in q
             else "")
        parts.append(f"impacts {q['impacts_drive_per_cycle']:.3g} drive + "
                     f"{q['impacts_back_per_cycle']:.3g} back flank per mesh cycle{v}")
    return "; ".join(parts)
