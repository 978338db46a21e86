"""The ``gaitfd`` command line: one subcommand per stage, plus ``run`` for the whole pipeline.

Exit codes: 0 ok; 2 bad input or usage (one line naming the file or key); 3 a simulation failed
(partial results written); 130 interrupted; 1 anything else (a bug: please report it).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
import warnings
from pathlib import Path

from . import __version__
from .errors import SimulationFailed, UserError


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit 2
        sys.stderr.write(f"gaitfd: error: {message} (see 'gaitfd {self.prog.split()[-1]} --help')\n"
                         if " " in self.prog else f"gaitfd: error: {message} (see 'gaitfd --help')\n")
        raise SystemExit(2)


def _trial_arg(p):
    p.add_argument("trial", nargs="?", default=None,
                   help="trial file (TOML); default: the trial shipped with gaitfd (subject01_walk)")


def _common(p, out=True):
    if out:
        p.add_argument("--out", required=True, metavar="DIR", help="results folder (created)")
        p.add_argument("--force", action="store_true", help="write into an existing results folder")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def _cases(text: str) -> list[int]:
    try:
        cases = sorted({int(c) for c in text.split(",") if c.strip()})
    except ValueError:
        raise argparse.ArgumentTypeError(f"--cases {text!r}: give case numbers like 1,2,3") from None
    if not cases or any(c not in (1, 2, 3) for c in cases):
        raise argparse.ArgumentTypeError(f"--cases {text!r}: cases are 1, 2 and 3")
    return cases


def _sim_args(p):
    p.add_argument("--cases", type=_cases, default=[1, 2, 3], help="cases to run, e.g. 1,2,3 (default all)")
    p.add_argument("--feet", metavar="FILE", help="feet.toml (default: the trial's [calibration] feet)")
    p.add_argument("--weights", metavar="FILE", help="weights.toml for case 2 (default: the trial's)")
    p.add_argument("--step-ms", type=float, default=1.0, help="integration step in ms (default 1)")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="gaitfd", description="Underactuated control-based forward dynamics of captured gait.")
    ap.add_argument("--version", action="version", version=f"gaitfd {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("inverse", help="IK, inverse dynamics and motion-consistent ground reactions")
    _trial_arg(p)
    _common(p)

    p = sub.add_parser("simulate", help="forward dynamic analysis: cases 1-3 (CTC + contact)")
    _trial_arg(p)
    _common(p)
    _sim_args(p)

    p = sub.add_parser("report", help="rebuild figures and report.html from a results folder")
    p.add_argument("dir", metavar="DIR", help="a results folder written by simulate or run")
    _common(p, out=False)

    p = sub.add_parser("model", help="print the subject model's segment table")
    _trial_arg(p)
    _common(p, out=False)
    p.add_argument("--write", metavar="FILE", help="also write the model to a TOML file")
    return ap


def _load(trial_arg):
    from .io.trial import default_trial_path, load_trial, load_trial_spec

    path = Path(trial_arg) if trial_arg else default_trial_path()
    return load_trial(load_trial_spec(path))


def _subject(args, rep):
    from .subject import prepare_subject

    with rep.stage("loading the trial"):
        trial = _load(args.trial)
    with rep.stage("model and inverse kinematics"):
        subject = prepare_subject(trial)
    return subject


def cmd_model(args, rep) -> int:
    from .model.io import format_model_table, write_model_toml

    subject = _subject(args, rep)
    print(format_model_table(subject.model))
    if args.write:
        write_model_toml(args.write, subject.model)
        rep.info(f"model written to {args.write}")
    return 0


def cmd_inverse(args, rep) -> int:
    from . import outputs
    from .inverse import run_inverse

    out = outputs.prepare_out_dir(args.out, args.force)
    subject = _subject(args, rep)
    with rep.stage("inverse dynamics and consistent ground reactions"):
        inv = run_inverse(subject)
    summary = outputs.inverse_summary(subject, inv)
    with rep.stage("writing results"):
        outputs.make_out_dir(out)
        from .model.io import write_model_toml

        outputs.write_ik(out / "ik.sto", subject)
        outputs.write_id(out / "id.sto", inv, subject.model)
        outputs.write_grf(out / "grf.sto", inv)
        write_model_toml(out / "model.toml", subject.model)
        outputs.inverse_figures(out, subject, inv)
        outputs.write_json(out / "summary.json", summary)
    _print_inverse_summary(rep, summary, out)
    return 0


def _print_inverse_summary(rep, s, out):
    ik, idd = s["ik"], s["inverse_dynamics"]
    lines = [
        f"trial {s['trial']}: window {s['window']['start_s']:.3f}–{s['window']['end_s']:.3f} s, "
        f"belt speed {s['belt_speed_mps']:.3f} m/s",
        f"IK: mean marker RMSE {100 * ik['mean_marker_rmse_m']:.2f} cm, landmarks {100 * ik['mean_landmark_rmse_m']:.2f} cm",
        "ID residuals (RMS, measured forces): "
        f"x {idd['residual_rms']['x_force_N']:.1f} N, y {idd['residual_rms']['y_force_N']:.1f} N, "
        f"trunk {idd['residual_rms']['trunk_moment_Nm']:.1f} N·m; after correction "
        f"max {max(idd['residual_after_correction_max_abs'].values()):.1e}",
        "peak moments (N·m): " + ", ".join(f"{k} {v:.0f}" for k, v in idd["joint_moment_peak_Nm"].items()
                                         if k[2:] in ("hip", "knee", "ankle")),
    ]
    ref = s.get("reference", {})
    if ref.get("id_vs_reference_window"):
        lines.append("vs OpenSim ID (r): " + ", ".join(f"{k} {v['r']:.2f}" for k, v in ref["id_vs_reference_window"].items()))
    lines.append(f"results in {out}/")
    for line in lines:
        rep.info(line)


def _calibration(args, spec, rep):
    """Feet and weights: command-line file, else the trial's [calibration], else defaults (warned)."""
    from .contact.foot import read_feet_toml
    from .control.weights import read_weights_toml

    feet_path = Path(args.feet) if getattr(args, "feet", None) else spec.calibration_feet
    w_path = Path(args.weights) if getattr(args, "weights", None) else spec.calibration_weights
    feet = read_feet_toml(feet_path) if feet_path else None
    weights = read_weights_toml(w_path) if w_path else None
    if feet is None:
        rep.info("gaitfd: warning: no calibrated feet (trial [calibration] feet or --feet): using default soles")
    if weights is None:
        rep.info("gaitfd: warning: no case-2 weights (trial [calibration] weights or --weights): using uniform weights")
    return feet, feet_path, weights, w_path


def simulate_all(args, rep, out, subject, inv, feet, weights, settings, extra_summary=None):
    """Run the cases, write every file, figures and the report; returns the exit code."""
    from . import outputs
    from .analysis.metrics import case_metrics
    from .case_outputs import rebuild_report, write_case_files, write_reference_files
    from .contact.foot import default_feet, write_feet_toml
    from .control.weights import write_weights_toml
    from .model.io import write_model_toml
    from .simulate import CASES, build_reference, simulate_case

    model = subject.model
    if feet is None:
        feet = default_feet(model)
    h = args.step_ms / 1000.0
    if not (1e-5 <= h <= 0.02):
        raise UserError("--step-ms", f"{args.step_ms} ms is outside 0.01–20 ms", "the default is 1 ms")
    ref = build_reference(subject, inv, subject.window, h)
    results = {}
    t_wall = time.perf_counter()
    for k in args.cases:
        span = float(ref.t[-1] - ref.t[0])
        with rep.bar(f"case {k}: {CASES[k]}", span, "s") as update:
            res = simulate_case(subject, ref, feet, k, weights, progress=lambda t: update(t - ref.t[0]))
        results[k] = res
        tr = res.traj
        state = "completed" if tr.completed else f"FAILED at t = {tr.failure_time_s:.3f} s ({tr.failure_reason})"
        rep.info(f"  case {k}: {state}; loop {res.wall_s:.2f} s for {tr.t[-1] - tr.t[0]:.3f} s simulated")
    summary = outputs.inverse_summary(subject, inv)
    summary.update(extra_summary or {})
    summary["cases"] = {str(k): case_metrics(model, feet, ref, r, inv.measured, inv.consistent,
                                             inv.tau_consistent, inv.time) for k, r in results.items()}
    summary["settings"] = settings
    summary["process_wall_s"] = time.perf_counter() - t_wall
    with rep.stage("writing results, figures and report"):
        outputs.make_out_dir(out)
        outputs.write_ik(out / "ik.sto", subject)
        outputs.write_id(out / "id.sto", inv, model)
        outputs.write_grf(out / "grf.sto", inv)
        write_model_toml(out / "model.toml", model)
        write_feet_toml(out / "feet.toml", feet, ["the feet used by this run"])
        if weights is not None:
            write_weights_toml(out / "weights.toml", weights, comments=["the case-2 weights used by this run"])
        write_reference_files(out, model, ref)
        for r in results.values():
            write_case_files(out, model, r)
        outputs.inverse_figures(out, subject, inv)
        outputs.write_json(out / "summary.json", summary)
        rebuild_report(out)
    for k, c in summary["cases"].items():
        rep.info(f"case {k}: rmse {c['rmse_m'] * 100:.2f} cm, realtime ×{c['realtime_factor']:.1f}, "
                 f"max base residual {c['max_base_residual']:.1e}, vertical GRF RMSE "
                 f"{c['grf_rmse_per_foot_N']['measured']['r']['normal']:.0f}/{c['grf_rmse_per_foot_N']['measured']['l']['normal']:.0f} N (r/l)")
    rep.info(f"results in {out}/ (report.html)")
    return 0 if all(r.completed for r in results.values()) else 3


def cmd_simulate(args, rep) -> int:
    from . import outputs
    from .inverse import run_inverse

    out = outputs.prepare_out_dir(args.out, args.force)
    with rep.stage("loading the trial"):
        trial = _load(args.trial)
    feet, feet_path, weights, w_path = _calibration(args, trial.spec, rep)
    from .subject import prepare_subject

    with rep.stage("model and inverse kinematics"):
        subject = prepare_subject(trial)
    with rep.stage("inverse dynamics and consistent ground reactions"):
        inv = run_inverse(subject)
    settings = {"cases": args.cases, "step_ms": args.step_ms, "feet": str(feet_path) if feet_path else "default",
                "weights": str(w_path) if w_path else "uniform", "gains": {"cp": 1e3, "cv": 2 * 1e3 ** 0.5, "kp": 1e3},
                "trial_file": str(trial.spec.path)}
    return simulate_all(args, rep, out, subject, inv, feet, weights, settings)


def cmd_report(args, rep) -> int:
    from .case_outputs import rebuild_report

    d = Path(args.dir)
    if not d.is_dir():
        raise UserError(str(d), "is not a folder", "give a results folder written by 'gaitfd simulate' or 'gaitfd run'")
    with rep.stage("figures and report"):
        p = rebuild_report(d)
    rep.info(f"report written to {p}")
    return 0


COMMANDS = {"inverse": cmd_inverse, "simulate": cmd_simulate, "report": cmd_report, "model": cmd_model}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from .progress import Reporter

    rep = Reporter(quiet=getattr(args, "quiet", False))
    debug = getattr(args, "debug", False)
    if not debug:
        warnings.simplefilter("default")
        warnings.showwarning = lambda msg, *a, **k: rep.info(f"gaitfd: warning: {msg}")
    try:
        return COMMANDS[args.command](args, rep)
    except UserError as e:
        if debug:
            raise
        sys.stderr.write(f"gaitfd: error: {e.line()}\n")
        return 2
    except SimulationFailed as e:
        if debug:
            raise
        sys.stderr.write(f"gaitfd: simulation failed at t = {e.time_s:.3f} s: {e.reason} (partial results written)\n")
        return 3
    except KeyboardInterrupt:
        sys.stderr.write("gaitfd: interrupted (files already written are complete; nothing is half-written)\n")
        return 130
    except Exception as e:  # a bug
        if debug:
            raise
        sys.stderr.write(f"gaitfd: internal error: {type(e).__name__}: {e} (run with --debug for the traceback; please report it)\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
