"""The calibration stages of a run (feet by the GA, case-2 weights by CMA-ES) as the commands run
them: progress, checkpoints in the results folder, the files they write and their summary.json
entries; and the windows the weights are tuned on."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from . import results
from .errors import UserError
from .prep.events import longest_window

FEET_CHECKPOINT = "calibrate_feet.checkpoint.npz"
FEET_LOOP_CHECKPOINT = "calibrate_feet_loop.checkpoint.npz"
WEIGHTS_LOOP_CHECKPOINT = "refine_weights_loop.checkpoint.npz"
WEIGHTS_CHECKPOINT = "tune_weights.checkpoint.npz"


def budgeted(args, default: int) -> int:
    """An optimiser's default generations × --budget (``gaitfd run``; at least 2)."""
    return max(2, round(default * getattr(args, "budget", 1.0)))


def generations(args, default: int) -> int:
    """--generations when given, else ``budgeted``."""
    return getattr(args, "generations", None) or budgeted(args, default)


def _progress_logging(rep) -> None:
    """Optimiser progress lines (logger gaitfd.calibrate) go to the terminal unless quiet."""
    log = logging.getLogger("gaitfd.calibrate")
    if not rep.quiet and not log.handlers:
        h = logging.StreamHandler()
        h.setFormatter(logging.Formatter("  %(message)s"))
        log.addHandler(h)
        log.setLevel(logging.INFO)
        log.propagate = False


#: s: the longest window the calibrations simulate per candidate (a long treadmill record holds
#: dozens of measured cycles; three are enough for the weights not to fit one cycle).
MAX_TUNING_S = 4.0


def tuning_windows(subject) -> list[tuple[float, float]]:
    """The case-2 weights are tuned on the analysis window and on the longest window in which every
    foot on the ground has measured force (several cycles; its first ``MAX_TUNING_S`` at most), so
    they do not just fit one cycle."""
    lo = max(subject.forces.valid_start_s, float(subject.time[0]))
    hi = min(subject.forces.valid_end_s, float(subject.time[-1]))
    wins = [subject.window]
    measured = subject.inputs.get("window", {}).get("longest_measured_s")
    try:
        lw = tuple(measured) if measured else longest_window(subject.forces.events, lo, hi)
        lw = (lw[0], min(lw[1], lw[0] + MAX_TUNING_S))
        if lw[1] - lw[0] > subject.window[1] - subject.window[0] + 0.05:
            wins.append(lw)
    except UserError:
        pass
    return wins


def calibrate_feet_stage(args, rep, out: Path, subject, inv, summary: dict):
    """GA over the sole ordinates; writes feet.toml, feet_boundaries.png, convergence_feet.png."""
    from .analysis.figures import history_rows, plot_convergence
    from .calibrate.feet import GENERATIONS, POPSIZE, calibrate_feet, write_feet_result
    from .contact.foot import FRICTION_LAWS, ContactParams

    _progress_logging(rep)
    gens = generations(args, GENERATIONS)
    pop = args.popsize or POPSIZE
    rep.info(f"calibrating feet: GA (pymoo), {gens} generations × {pop}, seed {args.seed}, "
             f"{args.friction} friction")
    results.make_out_dir(out)
    cal = calibrate_feet(subject, inv, generations=gens, popsize=pop, seed=args.seed,
                         params=ContactParams(stiction_m=FRICTION_LAWS[args.friction]),
                         workers=args.workers, scheduler=args.scheduler,
                         checkpoint=out / FEET_CHECKPOINT, resume=args.resume, progress=rep.tty and not rep.quiet)
    write_feet_result(out, cal)
    results.feet_figure(out / "feet_boundaries.png", subject.model, cal.feet)
    h = cal.optimize.history
    plot_convergence(out / "convergence_feet.png", history_rows(h),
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
    from .analysis.figures import history_rows, plot_convergence
    from .calibrate.weights import GENERATIONS, POPSIZE, tune_weights, write_weights_result
    from .simulate import build_reference

    _progress_logging(rep)
    gens = generations(args, GENERATIONS)
    pop = args.popsize or POPSIZE
    wins = tuning_windows(subject)
    refs = [build_reference(subject, inv, w, 1e-3) for w in wins]
    rep.info(f"tuning case-2 weights: CMA-ES (pycma), {gens} generations × {pop}, seed {args.seed}, "
             f"windows " + ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in wins))
    results.make_out_dir(out)
    tw = tune_weights(subject.model, feet, refs, generations=gens, popsize=pop, seed=args.seed,
                      workers=args.workers, scheduler=args.scheduler, checkpoint=out / WEIGHTS_CHECKPOINT,
                      resume=args.resume, progress=rep.tty and not rep.quiet)
    write_weights_result(out / "weights.toml", tw, wins)
    h = tw.optimize.history
    plot_convergence(out / "convergence_weights.png", history_rows(h),
                     "case-2 point RMSE (m)", title="Case-2 weights (CMA-ES)")
    from .calibrate.weights import WeightsObjective

    obj = WeightsObjective(subject.model, feet, refs)
    tuned, uniform = obj.scores(np.log(tw.weights)), obj.scores(np.zeros(subject.model.ndof))
    per_window = {f"{a:.3f}-{b:.3f}": {"tuned_rmse_m": t, "uniform_rmse_m": u}
                  for (a, b), t, u in zip(wins, tuned, uniform)}
    summary["weights"] = {"weights": dict(zip(subject.model.coord_names, map(float, tw.weights))),
                          "objective_m": tw.cost_m, "uniform_objective_m": tw.uniform_cost_m,
                          "per_window": per_window, "generations": tw.generations, "popsize": tw.popsize,
                          "seed": tw.seed, "evaluations": tw.evaluations, "wall_s": tw.wall_s,
                          "backend": tw.backend, "resumed_from": tw.resumed_from}
    rep.info(f"  weights: objective {tw.cost_m * 100:.2f} cm (uniform {tw.uniform_cost_m * 100:.2f} cm), "
             f"{tw.evaluations} simulations in {tw.wall_s:.1f} s")
    return tw.weights


def loop_objective(subject, inv, feet, weights, windows, replay: bool = True):
    """The in-loop objective (gaitfd.calibrate.feet_loop) from ``feet`` with case-2 ``weights`` on
    ``windows`` (s), against the plates; with the captured motion's replay when ``replay`` (the
    soles' terms: the weights' refinement, whose soles are fixed, has no use for them)."""
    from .analysis.contact_timing import replay_inputs
    from .calibrate.feet_loop import LoopFeetObjective
    from .simulate import build_reference

    refs = [build_reference(subject, inv, w, 1e-3) for w in windows]
    meas = [np.stack([np.column_stack([np.interp(r.t, inv.time, inv.measured[f][:, c]) for c in (0, 1)])
                      for f in ("r", "l")], axis=1) for r in refs]
    return LoopFeetObjective(subject.model, feet, refs, meas, weights,
                             replay=replay_inputs(subject, inv.time, inv.measured) if replay else None)


def loop_feet_stage(args, rep, out: Path, subject, inv, feet, weights, summary: dict):
    """CMA-ES over the soles and contact parameters on simulated case-2 runs (gaitfd.calibrate.
    feet_loop) from ``feet``; writes feet.toml (over the GA's), feet_boundaries.png and
    convergence_feet_loop.png; summary.json ``feet_loop``."""
    from .analysis.figures import history_rows, plot_convergence
    from .calibrate.feet_loop import GENERATIONS, POLISH_EVALS, POPSIZE, calibrate_feet_loop
    from .contact.feet_toml import write_feet_toml

    _progress_logging(rep)
    wins = tuning_windows(subject)
    gens = budgeted(args, GENERATIONS)     # --generations is the first stage's
    rep.info(f"calibrating feet in the loop: CMA-ES (pycma), {gens} generations × {POPSIZE}, seed "
             f"{args.seed}, simulated case 2 against the plates on " + ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in wins))
    obj = loop_objective(subject, inv, feet, weights, wins)
    cal = calibrate_feet_loop(obj, gens, POPSIZE, seed=args.seed, workers=args.workers,
                              scheduler=args.scheduler,
                              checkpoint=out / FEET_LOOP_CHECKPOINT, resume=args.resume,
                              progress=rep.tty and not rep.quiet, polish_evals=budgeted(args, POLISH_EVALS))
    p = cal.feet.params
    write_feet_toml(out / "feet.toml", cal.feet, [
        f"calibrated by gaitfd (GA along the captured motion, then CMA-ES in the loop: seed {cal.seed}, "
        f"popsize {cal.popsize}, generations {cal.generations}, evaluations {cal.evaluations}"
        + (f", of which {cal.polish['evaluations']} polishing k_h, a_h and mu" if cal.polish else "") + ")",
        f"in-loop objective ({cal.summary()['objective_terms']}): {cal.start_cost:.4f} -> {cal.cost:.4f}"])
    results.feet_figure(out / "feet_boundaries.png", subject.model, cal.feet)
    h = cal.optimize.history
    plot_convergence(out / "convergence_feet_loop.png", history_rows(h),
                     "in-loop cost (-)", title="Feet calibration in the loop (CMA-ES)")
    summary["feet_loop"] = {**cal.summary(), "windows_s": [list(w) for w in wins]}
    a, b = cal.start_metrics[0], cal.metrics[0]
    rep.info(f"  feet in the loop: case 2 on {wins[0][0]:.3f}–{wins[0][1]:.3f} s: RMSE {100 * a['rmse_m']:.2f} → "
             f"{100 * b['rmse_m']:.2f} cm, vertical GRF {a['vertical_pct_bw']:.1f} → {b['vertical_pct_bw']:.1f} % BW, "
             f"horizontal {a['horizontal_pct_bw']:.1f} → {b['horizontal_pct_bw']:.1f} % BW; k_h {p.k_h:.3g}, "
             f"a_h {p.a_h:.3g}, mu {p.mu_f:.2f}"
             + (f" (the law polished: cost {cal.polish['from']:.2f} → {cal.polish['to']:.2f})" if cal.polish else "")
             + f"; {cal.evaluations} simulations in {cal.wall_s:.1f} s")
    return cal.feet


def loop_weights_stage(args, rep, out: Path, subject, inv, feet, weights, summary: dict):
    """CMA-ES over the case-2 weights on the in-loop objective with ``feet`` fixed
    (gaitfd.calibrate.weights_loop); writes weights.toml (over the first tuning's) and
    convergence_weights_loop.png; summary.json ``weights_loop``."""
    from .analysis.figures import history_rows, plot_convergence
    from .calibrate.weights_loop import GENERATIONS, POPSIZE, LoopWeightsObjective, refine_weights_loop
    from .control.weights import write_weights_toml

    _progress_logging(rep)
    gens = budgeted(args, GENERATIONS)     # --generations is the first stage's
    rep.info(f"refining case-2 weights in the loop: CMA-ES (pycma), {gens} generations × {POPSIZE}, "
             f"seed {args.seed}, the in-loop objective with the calibrated feet")
    wins = tuning_windows(subject)
    obj = LoopWeightsObjective(loop_objective(subject, inv, feet, weights, wins, replay=False), feet)
    tw = refine_weights_loop(obj, weights, gens, POPSIZE, seed=args.seed, workers=args.workers,
                             scheduler=args.scheduler,
                             checkpoint=out / WEIGHTS_LOOP_CHECKPOINT, resume=args.resume,
                             progress=rep.tty and not rep.quiet)
    write_weights_toml(out / "weights.toml", tw.weights, comments=[
        f"tuned by gaitfd run (CMA-ES, pycma, seed {tw.seed}): point RMSE over "
        + ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in wins) + f" ({summary['weights']['objective_m']:.5f} m), "
        f"then refined in the loop on the calibrated feet (popsize {tw.popsize}, generations "
        f"{tw.generations}, evaluations {tw.evaluations})",
        f"in-loop objective: {tw.start_cost:.4f} -> {tw.cost:.4f}"])
    plot_convergence(out / "convergence_weights_loop.png", history_rows(tw.optimize.history),
                     "in-loop cost (-)", title="Case-2 weights refined in the loop (CMA-ES)")
    summary["weights_loop"] = {**tw.summary(), "weights": dict(zip(subject.model.coord_names, map(float, tw.weights))),
                               "windows_s": [list(w) for w in wins]}
    a, b = tw.start_metrics[0], tw.metrics[0]
    rep.info(f"  weights in the loop: objective {tw.start_cost:.2f} → {tw.cost:.2f}; case 2 on "
             f"{wins[0][0]:.3f}–{wins[0][1]:.3f} s: RMSE {100 * a['rmse_m']:.2f} → {100 * b['rmse_m']:.2f} cm, "
             f"vertical GRF {a['vertical_pct_bw']:.1f} → {b['vertical_pct_bw']:.1f} % BW; "
             f"{tw.evaluations} simulations in {tw.wall_s:.1f} s")
    return tw.weights
