"""The commands behind the CLI, one function per subcommand (``cmd_<name>(args, rep)``, returning
the exit code): loading and checking the trial, running the stages, writing every file into the
results folder. ``gaitfd.cli`` only parses arguments and turns errors into exit codes."""

from __future__ import annotations

import time
from pathlib import Path


from . import results
from .calibration_stages import (  # noqa: F401  (tuning_windows: part of the API)
    _progress_logging, calibrate_feet_stage, loop_feet_stage, loop_weights_stage, tune_weights_stage,
    tuning_windows,
)
from .errors import UserError


def load_checked(args, rep):
    """Load the trial and check every input (no work, no output yet)."""
    from .subject import check_inputs

    with rep.stage("loading the trial"):
        trial = _load(args.trial)
        checked = check_inputs(trial)
    for line in checked.info:
        rep.info("  " + line)
    return trial, checked


def subject_stage(rep, trial, checked):
    """The subject (model, IK), saying which feet the walk gave a toe or a rounded heel."""
    from .subject import prepare_subject

    with rep.stage("model and inverse kinematics"):
        subject = prepare_subject(trial, checked)
    for f, e in subject.sole_ends.items():
        rep.info(f"  {'right' if f == 'r' else 'left'} foot, from the walk: {e.describe()}")
    toes = subject.inputs.get("toes", {})
    if toes.get("toes") is False:
        rep.info(f"  no toes: {toes['why']}")
    return subject


def prepare(args, rep, trial, checked):
    """The subject (model, IK) and the inverse stage."""
    from .inverse import run_inverse

    subject = subject_stage(rep, trial, checked)
    with rep.stage("inverse dynamics and consistent ground reactions"):
        inv = run_inverse(subject)
    return subject, inv


def out_dir(args) -> Path:
    """--resume continues in an existing folder; otherwise the usual --force rule."""
    out = Path(args.out)
    if getattr(args, "resume", False) and out.is_dir():
        return out
    return results.prepare_out_dir(out, args.force)


def cmd_calibrate_feet(args, rep) -> int:
    out = out_dir(args)
    trial, checked = load_checked(args, rep)
    subject, inv = prepare(args, rep, trial, checked)
    summary = {"trial": trial.spec.name, "window": {"start_s": subject.window[0], "end_s": subject.window[1]}}
    feet = calibrate_feet_stage(args, rep, out, subject, inv, summary)
    if args.feet_method == "loop":
        from .control.weights import read_weights_toml

        w_path = Path(args.weights) if args.weights else trial.spec.calibration_weights
        weights = read_weights_toml(w_path) if w_path else None
        loop_feet_stage(args, rep, out, subject, inv, feet, weights, summary)
    results.write_json(out / "summary.json", summary)
    rep.info(f"results in {out}/ (feet.toml)")
    return 0


def cmd_tune_weights(args, rep) -> int:
    from .contact.foot import default_feet
    from .contact.feet_toml import read_feet_toml

    if getattr(args, "weights", None) and getattr(args, "case", 2) != 3:
        raise UserError("--weights", "is the starting point of --case 3 only", "add --case 3, or drop --weights")
    out = out_dir(args)
    trial, checked = load_checked(args, rep)
    feet_path = Path(args.feet) if args.feet else trial.spec.calibration_feet
    feet = read_feet_toml(feet_path) if feet_path else None
    subject, inv = prepare(args, rep, trial, checked)
    if feet is None:
        rep.info("gaitfd: warning: no calibrated feet (--feet or the trial's [calibration] feet): using default soles")
        feet = default_feet(subject.model, ends=subject.sole_ends)
    summary = {"trial": trial.spec.name, "window": {"start_s": subject.window[0], "end_s": subject.window[1]},
               "feet_file": str(feet_path) if feet_path else "default"}
    if getattr(args, "case", 2) == 3:
        from .case3_tuning import tune_case3_stage
        from .control.weights import read_weights_toml

        _progress_logging(rep)
        w_path = Path(args.weights) if args.weights else trial.spec.calibration_weights
        summary["case2_weights_file"] = str(w_path) if w_path else "uniform"
        tune_case3_stage(args, rep, out, subject, inv, feet, read_weights_toml(w_path) if w_path else None,
                         tuning_windows(subject), summary)
    else:
        tune_weights_stage(args, rep, out, subject, inv, feet, summary)
    results.write_json(out / "summary.json", summary)
    rep.info(f"results in {out}/ ({'weights_case3.toml' if getattr(args, 'case', 2) == 3 else 'weights.toml'})")
    return 0


def cmd_run(args, rep) -> int:
    """The whole pipeline: inverse → feet (GA) → weights (CMA-ES) → feet in the loop → weights in the
    loop → case 3's weights (CMA-ES, when case 3 runs) → cases → report."""
    t0 = time.perf_counter()
    out = out_dir(args)
    trial, checked = load_checked(args, rep)
    subject, inv = prepare(args, rep, trial, checked)
    extra: dict = {}
    args.generations = args.popsize = None  # each optimiser's default budget
    feet = calibrate_feet_stage(args, rep, out, subject, inv, extra)
    weights = tune_weights_stage(args, rep, out, subject, inv, feet, extra)
    if args.feet_method == "loop":
        feet = loop_feet_stage(args, rep, out, subject, inv, feet, weights, extra)
        weights = loop_weights_stage(args, rep, out, subject, inv, feet, weights, extra)
    weights3 = None
    if args.feet_method == "loop" and 3 in args.cases and not args.case3_grf_weights:
        from .case3_tuning import tune_case3_stage

        weights3 = tune_case3_stage(args, rep, out, subject, inv, feet, weights, tuning_windows(subject), extra)
    settings = {"cases": args.cases, "step_ms": args.step_ms, "seed": args.seed, "budget": args.budget,
                "workers": args.workers,
                "case3_grf_weights": list(args.case3_grf_weights or ()) or "derived",
                "case1_outputs": args.case1_outputs,
                "scheduler": args.scheduler,
                "feet": "calibrated in this run: " + ("GA, then in the loop (CMA-ES)" if args.feet_method == "loop" else "GA (the paper)"),
                "weights": "tuned (CMA-ES) in this run" + (", then refined in the loop" if args.feet_method == "loop" else ""),
                "case3_weights": "tuned (CMA-ES) in this run: weights_case3.toml" if weights3 is not None else None,
                "gains": {"cp": 1e3, "cv": 2 * 1e3 ** 0.5, "kp": 1e3},
                "trial_file": str(trial.spec.path)}
    code = simulate_all(args, rep, out, subject, inv, feet, weights, settings, extra, write_calibration=False,
                        case3_weights=weights3)
    rep.info(f"gaitfd run: {time.perf_counter() - t0:.0f} s in all")
    return code


def _load(trial_arg):
    from .io.trial import default_trial_path, load_trial, load_trial_spec

    path = Path(trial_arg) if trial_arg else default_trial_path()
    return load_trial(load_trial_spec(path))


def cmd_model(args, rep) -> int:
    from .model.io import format_model_table, write_model_toml

    trial, checked = load_checked(args, rep)
    subject = subject_stage(rep, trial, checked)
    print(format_model_table(subject.model))
    if args.write:
        write_model_toml(args.write, subject.model)
        rep.info(f"model written to {args.write}")
    return 0


def cmd_inverse(args, rep) -> int:
    out = results.prepare_out_dir(args.out, args.force)
    trial, checked = load_checked(args, rep)
    subject, inv = prepare(args, rep, trial, checked)
    summary = results.inverse_summary(subject, inv)
    with rep.stage("writing results"):
        results.make_out_dir(out)
        from .model.io import write_model_toml

        results.write_ik(out / "ik.sto", subject)
        results.write_id(out / "id.sto", inv, subject.model)
        results.write_grf(out / "grf.sto", inv)
        write_model_toml(out / "model.toml", subject.model)
        results.inverse_figures(out, subject, inv)
        results.write_json(out / "summary.json", summary)
    _print_inverse_summary(rep, summary, out)
    return 0


def _print_inverse_summary(rep, s, out):
    ik, idd = s["ik"], s["inverse_dynamics"]
    lines = [
        f"trial {s['trial']}: window {s['window']['start_s']:.3f}–{s['window']['end_s']:.3f} s, "
        f"belt speed {s['belt_speed_mps']:.3f} m/s",
        "IK: " + ", ".join(f"{label} {100 * ik[key]:.2f} cm" for key, label in
                        (("mean_marker_rmse_m", "mean marker RMSE"), ("mean_landmark_rmse_m", "landmarks"))
                        if ik[key] is not None),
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
    from .contact.feet_toml import read_feet_toml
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


def run_cases(rep, subject, inv, feet, weights, cases, step_ms=1.0, grf_weights=None, settings=None,
              extra_summary=None, case1_outputs="joints", case3_weights=None, lost=None):
    """Run the cases (feet: a Feet; weights: case 2's or None for uniform; case3_weights: case 3's
    tuned weights or None; lost: a LossLimits, default the defaults) and build summary.json;
    returns (reference, {case: CaseResult}, summary)."""
    from .analysis.metrics import captured_markers, captured_stance_slip, case_metrics, grf_problems
    from .analysis.contact_timing import replay_timing, timing_problems
    from .simulate import CASES, LossLimits, build_reference, simulate_case
    from .variants import add_variants

    lost = LossLimits() if lost is None else lost
    model = subject.model
    h = step_ms / 1000.0
    if not (1e-5 <= h <= 0.02):
        raise UserError("--step-ms", f"{step_ms} ms is outside 0.01–20 ms", "the default is 1 ms")
    ref = build_reference(subject, inv, subject.window, h)
    done = {}
    t_wall = time.perf_counter()
    for k in cases:
        span = float(ref.t[-1] - ref.t[0])
        with rep.bar(f"case {k}: {CASES[k]}", span, "s") as update:
            w_k = case3_weights if k == 3 and case3_weights is not None and grf_weights is None else weights
            res = simulate_case(subject.model, ref, feet, k, w_k, progress=lambda t: update(t - ref.t[0]),
                                grf_weights=grf_weights, case1_outputs=case1_outputs, lost=lost)
        done[k] = res
        tr = res.traj
        word = "LOST" if res.lost else "FAILED"
        state = "completed" if tr.completed else f"{word} at t = {tr.failure_time_s:.3f} s ({tr.failure_reason})"
        rep.info(f"  case {k}: {state}; loop {res.wall_s:.2f} s for {tr.t[-1] - tr.t[0]:.3f} s simulated")
    summary = results.inverse_summary(subject, inv)
    summary.update(extra_summary or {})
    if "feet" not in summary:  # how well the soles used reproduce the consistent reactions along the captured motion
        from .calibrate.feet_objective import feet_objective, feet_report, feet_vector

        bw = model.total_mass * model.gravity
        fit = feet_report(feet_objective(subject, inv, params=feet.params), feet_vector(feet), bw)
        summary["feet"] = {**fit, "normal_rmse_pct_bw": 100 * fit["grf_rmse_N"]["normal"] / bw,
                           "note": "contact model along the captured motion vs the motion-consistent reactions"}
    summary["contact_timing"] = {"note": "the contact model along the captured motion (kinematic replay) vs the "
                                         "plates: heel strike / toe-off errors, s, model minus plates",
                                 **replay_timing(subject, feet, inv.time, inv.measured)}
    slips = captured_stance_slip(subject, feet, inv.time, inv.measured)
    summary["contact_timing"]["captured_stance_slip_m"] = {f: max(v, default=0.0) for f, v in slips.items()}
    summary["contact_timing"]["captured_stance_slip_per_stance_m"] = slips
    problems = timing_problems(summary["contact_timing"])
    if problems:
        rep.info("gaitfd: warning: along the captured motion the feet do not meet the ground when the plates "
                 "say: " + "; ".join(problems))
    markers = captured_markers(subject)
    summary["cases"] = {str(k): case_metrics(model, feet, ref, r, inv.measured, inv.consistent,
                                             inv.tau_consistent, inv.time, markers) for k, r in done.items()}
    for k, c in summary["cases"].items():
        problems = timing_problems(c["contact_timing"])
        if problems:
            rep.info(f"gaitfd: warning: case {k}: the simulated feet do not meet the ground when the plates "
                     "say: " + "; ".join(problems))
        problems = grf_problems(c)
        if problems:
            rep.info(f"gaitfd: warning: case {k}: the simulated ground reactions do not match the plates: "
                     + "; ".join(problems))
    add_variants(summary, model, feet, ref, inv, done, case1_outputs)
    summary["settings"] = {**(settings or {}), "lost_when": lost.as_dict()}
    summary["process_wall_s"] = time.perf_counter() - t_wall
    return ref, done, summary


def write_results(out: Path, subject, inv, feet, weights, ref, done, summary, write_calibration=True,
                  figures=True):
    """Every file of a simulation run into ``out``, then the figures (unless not ``figures``) and
    report.html."""
    from .contact.feet_toml import write_feet_toml
    from .control.weights import write_weights_toml
    from .model.io import write_model_toml
    from .opensim_export import export_opensim
    from .results import rebuild_report, write_case_files, write_reference_files
    from .variants import write_variant_files

    model = subject.model
    results.make_out_dir(out)
    results.write_ik(out / "ik.sto", subject)
    results.write_id(out / "id.sto", inv, model)
    results.write_grf(out / "grf.sto", inv)
    write_model_toml(out / "model.toml", model)
    if write_calibration:
        write_feet_toml(out / "feet.toml", feet, ["the feet used by this run"])
        if weights is not None:
            write_weights_toml(out / "weights.toml", weights, comments=["the case-2 weights used by this run"])
    write_reference_files(out, model, ref)
    for r in done.values():
        write_case_files(out, model, r)
    write_variant_files(out, model, done)
    if figures:
        results.inverse_figures(out, subject, inv)
    results.write_json(out / "summary.json", summary)
    rebuild_report(out, figures)
    export_opensim(out)


def simulate_all(args, rep, out, subject, inv, feet, weights, settings, extra_summary=None,
                 write_calibration=True, case3_weights=None):
    """Run the cases, write every file, figures and the report; returns the exit code."""
    from .contact.foot import default_feet

    if feet is None:
        feet = default_feet(subject.model, ends=subject.sole_ends)
    from .simulate import LossLimits

    lost = LossLimits(args.lost_trunk_deg, args.lost_base_m, args.lost_force_bw)
    ref, done, summary = run_cases(rep, subject, inv, feet, weights, args.cases, args.step_ms,
                                   args.case3_grf_weights, settings, extra_summary,
                                   getattr(args, "case1_outputs", "joints"), case3_weights, lost)
    with rep.stage("writing results, figures and report"):
        write_results(out, subject, inv, feet, weights, ref, done, summary, write_calibration)
    for k, c in summary["cases"].items():
        rep.info(f"case {k}: rmse {c['rmse_m'] * 100:.2f} cm, realtime ×{c['realtime_factor']:.1f}, "
                 f"max base residual {c['max_base_residual']:.1e}, vertical GRF RMSE "
                 f"{c['grf_rmse_per_foot_N']['measured']['r']['normal']:.0f}/{c['grf_rmse_per_foot_N']['measured']['l']['normal']:.0f} N (r/l)")
    rep.info(f"results in {out}/ (report.html)")
    return 0 if all(r.completed for r in done.values()) else 3


def cmd_simulate(args, rep) -> int:
    from .control.weights import read_case3_weights

    out = results.prepare_out_dir(args.out, args.force)
    trial, checked = load_checked(args, rep)
    feet, feet_path, weights, w_path = _calibration(args, trial.spec, rep)
    w3_path = Path(args.case3_weights) if args.case3_weights else w_path
    w3 = read_case3_weights(w3_path, required=bool(args.case3_weights)) if w3_path else None
    subject, inv = prepare(args, rep, trial, checked)
    settings = {"cases": args.cases, "step_ms": args.step_ms, "feet": str(feet_path) if feet_path else "default",
                "case3_grf_weights": list(args.case3_grf_weights or ()) or "derived",
                "case3_weights": str(w3_path) if w3 is not None else None, "case1_outputs": args.case1_outputs,
                "weights": str(w_path) if w_path else "uniform", "gains": {"cp": 1e3, "cv": 2 * 1e3 ** 0.5, "kp": 1e3},
                "trial_file": str(trial.spec.path)}
    return simulate_all(args, rep, out, subject, inv, feet, weights, settings, case3_weights=w3)


def cmd_report(args, rep) -> int:
    from .results import rebuild_report

    d = Path(args.dir)
    if not d.is_dir():
        raise UserError(str(d), "is not a folder", "give a results folder written by 'gaitfd simulate' or 'gaitfd run'")
    with rep.stage("figures and report"):
        p = rebuild_report(d)
    rep.info(f"report written to {p}")
    return 0

