"""The calibration commands and the whole pipeline (``gaitfd calibrate-feet``, ``tune-weights``,
``run``): the stage functions the CLI calls, each writing its own files into the results folder."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from . import outputs
from .errors import UserError
from .prep.events import longest_window

FEET_CHECKPOINT = "calibrate_feet.checkpoint.npz"
WEIGHTS_CHECKPOINT = "tune_weights.checkpoint.npz"


def _progress_logging(rep) -> None:
    """Optimiser progress lines (logger gaitfd.calibrate) go to the terminal unless quiet."""
    log = logging.getLogger("gaitfd.calibrate")
    if not rep.quiet and not log.handlers:
        h = logging.StreamHandler()
        h.setFormatter(logging.Formatter("  %(message)s"))
        log.addHandler(h)
        log.setLevel(logging.INFO)
        log.propagate = False


def tuning_windows(subject) -> list[tuple[float, float]]:
    """The case-2 weights are tuned on the analysis window and on the longest window the forces
    allow (several cycles), so they do not just fit one cycle."""
    lo = max(subject.forces.valid_start_s, float(subject.time[0]))
    hi = min(subject.forces.valid_end_s, float(subject.time[-1]))
    wins = [subject.window]
    try:
        lw = longest_window(subject.forces.events, lo, hi)
        if lw[1] - lw[0] > subject.window[1] - subject.window[0] + 0.05:
            wins.append(lw)
    except UserError:
        pass
    return wins


def calibrate_feet_stage(args, rep, out: Path, subject, inv, summary: dict):
    """GA over the sole ordinates; writes feet.toml, feet_boundaries.png, convergence_feet.png."""
    from .analysis.figures import plot_convergence, plot_feet_boundaries
    from .calibrate.feet import GENERATIONS, POPSIZE, calibrate_feet, write_feet_result

    _progress_logging(rep)
    gens = args.generations or GENERATIONS
    pop = args.popsize or POPSIZE
    rep.info(f"calibrating feet: GA (pymoo), {gens} generations × {pop}, seed {args.seed}")
    outputs.make_out_dir(out)
    cal = calibrate_feet(subject, inv, generations=gens, popsize=pop, seed=args.seed,
                         workers=args.workers, scheduler=args.scheduler,
                         checkpoint=out / FEET_CHECKPOINT, resume=args.resume, progress=rep.tty and not rep.quiet)
    data = write_feet_result(out, cal)
    pts = dict(zip(subject.model.point_names, subject.model.point_local))
    plot_feet_boundaries(out / "feet_boundaries.png",
                         {f: (data[f]["x"], data[f]["y"], data[f]["curve_x"], data[f]["curve_y"]) for f in ("r", "l")},
                         {f: {"heel": tuple(pts[f"{f}_heel"]), "toe": tuple(pts[f"{f}_toe"]), "ankle": (0.0, 0.0)}
                          for f in ("r", "l")})
    h = cal.optimize.history
    plot_convergence(out / "convergence_feet.png", np.c_[h["evaluations"], h["best"], h["gen_mean"]],
                     "cost (N; moment ×10)", title="Feet calibration (GA)")
    s = cal.summary()
    s.update({"wall_s": cal.wall_s, "backend": cal.backend, "resumed_from": cal.resumed_from})
    summary["feet"] = s
    r = cal.rmse
    rep.info(f"  feet: normal-force RMSE r {r['r']['normal_N']:.0f} N, l {r['l']['normal_N']:.0f} N "
             f"({s['normal_rmse_pct_bw']:.1f} % BW pooled), tangential {cal.grf_rmse_N['tangential']:.0f} N, "
             f"{cal.evaluations} evaluations in {cal.wall_s:.1f} s")
    return cal.feet


def tune_weights_stage(args, rep, out: Path, subject, inv, feet, summary: dict):
    """CMA-ES over the case-2 weights; writes weights.toml and convergence_weights.png."""
    from .analysis.figures import plot_convergence
    from .calibrate.weights import GENERATIONS, POPSIZE, tune_weights, write_weights_result
    from .simulate import build_reference

    _progress_logging(rep)
    gens = args.generations or GENERATIONS
    pop = args.popsize or POPSIZE
    wins = tuning_windows(subject)
    refs = [build_reference(subject, inv, w, 1e-3) for w in wins]
    rep.info(f"tuning case-2 weights: CMA-ES (pycma), {gens} generations × {pop}, seed {args.seed}, "
             f"windows " + ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in wins))
    outputs.make_out_dir(out)
    tw = tune_weights(subject.model, feet, refs, generations=gens, popsize=pop, seed=args.seed,
                      workers=args.workers, scheduler=args.scheduler, checkpoint=out / WEIGHTS_CHECKPOINT,
                      resume=args.resume, progress=rep.tty and not rep.quiet)
    write_weights_result(out / "weights.toml", tw, wins)
    h = tw.optimize.history
    plot_convergence(out / "convergence_weights.png", np.c_[h["evaluations"], h["best"], h["gen_mean"]],
                     "case-2 point RMSE (m)", title="Case-2 weights (CMA-ES)")
    from .calibrate.weights import WeightsObjective

    obj = WeightsObjective(subject.model, feet, refs)
    per_window = {f"{a:.3f}-{b:.3f}": {"tuned_rmse_m": obj.score(np.log(tw.weights), r),
                                       "uniform_rmse_m": obj.score(np.zeros(subject.model.ndof), r)}
                  for (a, b), r in zip(wins, refs)}
    summary["weights"] = {"weights": dict(zip(subject.model.coord_names, map(float, tw.weights))),
                          "objective_m": tw.cost_m, "uniform_objective_m": tw.uniform_cost_m,
                          "per_window": per_window, "generations": tw.generations, "popsize": tw.popsize,
                          "seed": tw.seed, "evaluations": tw.evaluations, "wall_s": tw.wall_s,
                          "backend": tw.backend, "resumed_from": tw.resumed_from}
    rep.info(f"  weights: objective {tw.cost_m * 100:.2f} cm (uniform {tw.uniform_cost_m * 100:.2f} cm), "
             f"{tw.evaluations} simulations in {tw.wall_s:.1f} s")
    return tw.weights


def load_checked(args, rep):
    """Load the trial and check every input (no work, no output yet)."""
    from .cli import _load
    from .subject import check_inputs

    with rep.stage("loading the trial"):
        trial = _load(args.trial)
        checked = check_inputs(trial)
    return trial, checked


def prepare(args, rep, trial, checked):
    from .inverse import run_inverse
    from .subject import prepare_subject

    with rep.stage("model and inverse kinematics"):
        subject = prepare_subject(trial, checked)
    with rep.stage("inverse dynamics and consistent ground reactions"):
        inv = run_inverse(subject)
    return subject, inv


def out_dir(args) -> Path:
    """--resume continues in an existing folder; otherwise the usual --force rule."""
    out = Path(args.out)
    if getattr(args, "resume", False) and out.is_dir():
        return out
    return outputs.prepare_out_dir(out, args.force)


def cmd_calibrate_feet(args, rep) -> int:
    out = out_dir(args)
    trial, checked = load_checked(args, rep)
    subject, inv = prepare(args, rep, trial, checked)
    summary = {"trial": trial.spec.name, "window": {"start_s": subject.window[0], "end_s": subject.window[1]}}
    calibrate_feet_stage(args, rep, out, subject, inv, summary)
    outputs.write_json(out / "summary.json", summary)
    rep.info(f"results in {out}/ (feet.toml)")
    return 0


def cmd_tune_weights(args, rep) -> int:
    from .contact.foot import default_feet, read_feet_toml

    out = out_dir(args)
    trial, checked = load_checked(args, rep)
    feet_path = Path(args.feet) if args.feet else trial.spec.calibration_feet
    feet = read_feet_toml(feet_path) if feet_path else None
    subject, inv = prepare(args, rep, trial, checked)
    if feet is None:
        rep.info("gaitfd: warning: no calibrated feet (--feet or the trial's [calibration] feet): using default soles")
        feet = default_feet(subject.model)
    summary = {"trial": trial.spec.name, "window": {"start_s": subject.window[0], "end_s": subject.window[1]},
               "feet_file": str(feet_path) if feet_path else "default"}
    tune_weights_stage(args, rep, out, subject, inv, feet, summary)
    outputs.write_json(out / "summary.json", summary)
    rep.info(f"results in {out}/ (weights.toml)")
    return 0


def cmd_run(args, rep) -> int:
    """The whole pipeline: inverse → feet (GA) → weights (CMA-ES) → cases → report."""
    from .cli import simulate_all

    t0 = time.perf_counter()
    out = out_dir(args)
    trial, checked = load_checked(args, rep)
    subject, inv = prepare(args, rep, trial, checked)
    extra: dict = {}
    args.generations = args.popsize = None  # each optimiser's default budget
    feet = calibrate_feet_stage(args, rep, out, subject, inv, extra)
    weights = tune_weights_stage(args, rep, out, subject, inv, feet, extra)
    from .simulate import GRF_WEIGHTS

    settings = {"cases": args.cases, "step_ms": args.step_ms, "seed": args.seed, "workers": args.workers,
                "case3_grf_weights": list(args.case3_grf_weights or GRF_WEIGHTS),
                "scheduler": args.scheduler, "feet": "calibrated (GA) in this run",
                "weights": "tuned (CMA-ES) in this run", "gains": {"cp": 1e3, "cv": 2 * 1e3 ** 0.5, "kp": 1e3},
                "trial_file": str(trial.spec.path)}
    code = simulate_all(args, rep, out, subject, inv, feet, weights, settings, extra, write_calibration=False)
    rep.info(f"gaitfd run: {time.perf_counter() - t0:.0f} s in all")
    return code
