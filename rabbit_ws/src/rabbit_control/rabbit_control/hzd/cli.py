"""``rabbit gait ...``: design, analyse and plot HZD gaits; rebuild the library; time the design.

    rabbit gait design --speed 0.75 --step-length 0.39 -o FILE [--mu 0.6 --max-torque 100 --name NAME]
    rabbit gait analyze FILE [--json OUT]     figures by re-analysis of the file on the model
    rabbit gait analyze FILE --closed-loop --law pd|iol [--feedforward]   + the closed loop's Poincare eigenvalues
    rabbit gait plot FILE -o DIR              PNGs (seed Figs. 12c-d, 14; hd, u*, contact)
    rabbit gait library [-o DIR]              rebuild the shipped library (rabbit_control/gaits)
    rabbit gait bench                         time the 0.75 m/s design from scratch
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters
from rabbit_control.errors import DesignError, GaitError
from rabbit_control.hzd.analysis import DEFAULT_GRID, VERIFY_GRID, analyze_gait, check_fingerprint, gait_problems
from rabbit_control.hzd.design import DesignSpec, design_gait, violations
from rabbit_control.hzd.gait import library_gait_path, load_gait


def register(subparsers) -> None:
    gait = subparsers.add_parser("gait", help="design, analyse and plot HZD gaits",
                                 description="Gait design and hybrid-zero-dynamics analysis (seed eq. 15-20).")
    gait.add_argument("--parameters", type=Path, default=None,
                      help="robot parameter file (default: rabbit_description's)")
    sub = gait.add_subparsers(dest="gait_command", metavar="SUBCOMMAND", required=True)

    d = sub.add_parser("design", help="optimise a gait (seed eq. 20) and write it to a gait file")
    d.add_argument("--speed", type=float, required=True, help="average walking speed [m/s]")
    d.add_argument("--step-length", type=float, default=None, help="step length [m] (default: free)")
    d.add_argument("-o", "--output", type=Path, required=True, help="gait file to write (YAML)")
    d.add_argument("--name", default=None, help="gait name (default: the output file's stem)")
    d.add_argument("--mu", type=float, default=0.6, help="ground friction coefficient (default 0.6)")
    d.add_argument("--friction-margin", type=float, default=0.1,
                   help="design |F_T/F_N| <= mu - margin (default 0.1)")
    d.add_argument("--max-torque", type=float, default=100.0, help="peak |u*| [N m] (default 100)")
    d.add_argument("--min-normal-force", type=float, default=60.0, help="F_N along the step [N] (default 60)")
    d.add_argument("--clearance", type=float, default=0.04, help="mid-step swing-foot clearance [m] (default 0.04)")
    d.add_argument("--start", default=None, help="start from this gait (library name or file) instead of the "
                                                 "hand-built guess")
    d.add_argument("--grid", type=int, default=DEFAULT_GRID,
                   help=f"Chebyshev intervals of the design quadrature (default {DEFAULT_GRID})")
    d.add_argument("-q", "--quiet", action="store_true",
                   help="no progress (on stderr: iterations of at most the optimiser's limit, J, worst "
                        "violation; a bar with ETA on a terminal, a line every few seconds off one)")
    d.set_defaults(func=_design)

    a = sub.add_parser("analyze", help="re-analyse a gait file: figures, verification, design constraints")
    a.add_argument("file", help="gait file or library name (walk_0p75)")
    a.add_argument("--json", type=Path, default=None, help="also write the figures as JSON to this file")
    a.add_argument("--closed-loop", action="store_true",
                   help="also the eigenvalues of the closed loop's full-order Poincare map (plant + controller + "
                        "1.5 ms sampling, offline loop, finite differences at its fixed point; rabbit_control.hzd."
                        "closed_loop), beside delta^2_zero as closed_loop: {law, eigenvalues_abs, dominant_abs, "
                        "dominant_abs_sd, reliable, problems, jacobian_fit, transient, fixed_point}")
    a.add_argument("--law", choices=("pd", "iol"), default="pd", help="--closed-loop: the controller's law")
    a.add_argument("--feedforward", action="store_true", help="--closed-loop, pd: add u* (seed eq. 13)")
    a.add_argument("--start", choices=("rest", "orbit"), default="rest",
                   help="--closed-loop: the walk whose fixed point is analysed: the push start (rest, default) or "
                        "on the gait's orbit (under PD the two can settle on different walks)")
    a.set_defaults(func=_analyze)

    p = sub.add_parser("plot", help="PNG figures of a gait's zero dynamics")
    p.add_argument("file", help="gait file or library name")
    p.add_argument("-o", "--output", type=Path, required=True, help="directory for the PNGs")
    p.set_defaults(func=_plot)

    lib = sub.add_parser("library", help="rebuild the shipped gait library by continuation in speed")
    lib.add_argument("-o", "--output", type=Path, default=None, help="directory (default: the package's gaits/)")
    lib.add_argument("-q", "--quiet", action="store_true",
                     help="no progress on stderr (gaits designed, the current one's iteration); the line per "
                          "gait written is still printed")
    lib.set_defaults(func=_library)

    b = sub.add_parser("bench", help="time the seed's gait (0.75 m/s, 0.39 m) designed from scratch")
    b.set_defaults(func=_bench)


def _model(args) -> RabbitModel:
    return RabbitModel(load_parameters(args.parameters)) if args.parameters else RabbitModel()


def _design(args) -> int:
    rabbit = _model(args)
    spec = DesignSpec(speed_mps=args.speed, step_length_m=args.step_length, name=args.name or args.output.stem,
                      mu=args.mu, friction_margin=args.friction_margin, max_torque_nm=args.max_torque,
                      min_normal_force_n=args.min_normal_force, clearance_m=args.clearance, n_grid=args.grid)
    start = load_gait(library_gait_path(args.start), model=rabbit) if args.start else None
    from rabbit_control.progress import ProgressLine
    meter = ProgressLine("gait design (ETA to the iteration limit)", spec.max_iterations, "iterations",
                         quiet=args.quiet)

    def on_iteration(k: int, J: float, worst: float, evaluations: int) -> None:
        meter.update(k, f"J {J:.2f}, worst violation {worst:.2e}, {evaluations} analyses")
    try:
        res = design_gait(spec, rabbit, start=start, on_iteration=on_iteration)
    finally:
        meter.close()
    if not res.feasible:
        bad = violations(spec, res.analysis, rabbit.params, tolerance=1e-5)
        raise DesignError(f"no feasible gait for {args.speed} m/s found ({res.message}); violated: "
                          f"{', '.join(f'{k} ({v:.3g})' for k, v in bad.items()) or 'stability'}; nothing written. "
                          f"Try --start with a nearby library gait, or relax a limit")
    res.gait.save(args.output)
    f = res.gait.figures
    print(f"{args.output}: {f['speed_mps']:.3f} m/s, step {f['step_length_m']:.3f} m, period "
          f"{f['step_period_s']:.3f} s, delta^2 {f['delta_zero_sq']:.3f}, J {f['cost_J']:.1f} N^2 m s, peak torque "
          f"{f['peak_torque_nm']:.1f} N m; {res.iterations} iterations, {res.elapsed_s:.1f} s")
    return 0


def analysis_report(path: str, rabbit: RabbitModel) -> dict:
    """The re-analysed figures of a gait file and what, if anything, is wrong with it."""
    gait = load_gait(library_gait_path(path))
    check_fingerprint(gait, rabbit)
    a = analyze_gait(gait, rabbit, n_grid=VERIFY_GRID)
    report = {"file": str(gait.source), "name": gait.name, "model_fingerprint": gait.model_fingerprint,
              "theta_plus_rad": gait.theta_plus, "theta_minus_rad": gait.theta_minus, **a.figures()}
    problems = gait_problems(a)
    design = {}
    if gait.design:
        spec = DesignSpec.from_mapping(gait.design, where=f"{gait.source}: design")
        design = violations(spec, a, rabbit.params, tolerance=1e-4)
    report.update(verified=not problems, problems=problems, design_violations=design)
    return report


def _analyze(args) -> int:
    report = analysis_report(args.file, _model(args))
    if args.closed_loop:
        from rabbit_control.hzd.closed_loop import closed_loop_analysis
        rabbit = _model(args)
        gait = load_gait(library_gait_path(args.file), model=rabbit)
        res = closed_loop_analysis(gait, args.law, feedforward=args.feedforward, params=rabbit.params,
                                   start=args.start)
        report["closed_loop"] = res.to_json()
    for key, value in report.items():
        if key == "closed_loop":
            print(f"{'closed_loop':28s} {closed_loop_line(value)}")
        elif isinstance(value, float):
            print(f"{key:28s} {value:.6g}")
        else:
            print(f"{key:28s} {value}")
    if args.json is not None:
        args.json.write_text(json.dumps({k: (None if isinstance(v, float) and math.isnan(v) else v)
                                         for k, v in report.items()}, indent=2) + "\n")
    return 0 if report["verified"] and not report["design_violations"] else 1


def closed_loop_line(value: dict) -> str:
    """One line of a closed_loop report: the dominant |lambda| with its uncertainty, the cross-check, the
    fit's and the fixed point's residuals, and why not to trust it (if so)."""
    tr, fit, fp = value["transient"], value["jacobian_fit"], value["fixed_point"]
    transient = "n/a" if tr["ratio"] is None else f"{tr['ratio']:.3f} +- {tr['sd']:.3f}"
    line = (f"law {value['law']}, dominant |lambda| {value['dominant_abs']:.3f} +- {value['dominant_abs_sd']:.3f} "
            f"(transient {transient}; fit residual {fit['residual_rms_h']:.2f} h, "
            f"fixed point residual {fp['residual']:.2f} h), |lambda| "
            f"{', '.join(f'{x:.3g}' for x in value['eigenvalues_abs'])}")
    if not value["reliable"]:
        line += "; UNRELIABLE: " + "; ".join(value["problems"])
    return line


def _plot(args) -> int:
    from rabbit_control.hzd.plots import plot_all  # matplotlib only when plotting
    rabbit = _model(args)
    gait = load_gait(library_gait_path(args.file), model=rabbit)
    a = analyze_gait(gait, rabbit, n_grid=VERIFY_GRID)
    limit = gait.design.get("max_torque_nm")
    mu = gait.design.get("mu")
    for path in plot_all(a, rabbit, args.output, limit_nm=limit, mu=mu):
        print(path)
    return 0


def _library(args) -> int:
    from rabbit_control.hzd.library import build_library
    from rabbit_control.hzd.library import LIBRARY
    from rabbit_control.progress import ProgressLine
    build_library(args.output, _model(args), progress=print,
                  meter=ProgressLine("gait library", len(LIBRARY), "gaits", quiet=args.quiet))
    return 0


def _bench(args) -> int:
    rabbit = _model(args)
    spec = DesignSpec(speed_mps=0.75, step_length_m=0.39, name="bench")
    t0 = time.perf_counter()
    res = design_gait(spec, rabbit)
    wall = time.perf_counter() - t0
    per_eval = res.elapsed_s / max(res.evaluations, 1)
    print(f"gait design from scratch, 0.75 m/s, 0.39 m: {wall:.2f} s wall ({res.elapsed_s:.2f} s in SLSQP), "
          f"{res.iterations} iterations, {res.evaluations} analyses ({1e3 * per_eval:.2f} ms each), "
          f"feasible={res.feasible}, J={res.analysis.cost_J:.2f}")
    if not res.feasible:
        raise GaitError("the benchmark design ended infeasible")
    return 0
