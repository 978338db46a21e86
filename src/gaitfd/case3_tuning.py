"""``gaitfd tune-weights --case 3``: case 3's 20 row weights by CMA-ES against tracking and
vertical-GRF error (gaitfd.calibrate.weights), compared with case 2 and the derived weights."""

from __future__ import annotations

from pathlib import Path

import numpy as np

CHECKPOINT = "tune_weights_case3.checkpoint.npz"


def _measured_normal(inv, ref) -> np.ndarray:
    return np.column_stack([np.interp(ref.t, inv.time, inv.measured[f][:, 1]) for f in ("r", "l")])


def tune_case3_stage(args, rep, out: Path, subject, inv, feet, weights2, windows, summary: dict):
    """Writes weights_case3.toml and convergence_weights_case3.png; fills summary["weights_case3"]."""
    from . import results
    from .analysis.figures import history_rows, plot_convergence
    from .analysis.metrics import point_rmse
    from .calibrate.weights import (GENERATIONS_CASE3, POPSIZE, Case3Objective, normal_grf_rmse,
                                    tune_case3_weights, write_case3_weights_result)
    from .calibration_stages import generations
    from .control.weights import REACTION_ROWS
    from .simulate import N_GRF, build_reference, derive_grf_weights, simulate_case

    model = subject.model
    gens = generations(args, GENERATIONS_CASE3)
    pop = args.popsize or POPSIZE
    refs = [build_reference(subject, inv, w, 1e-3) for w in windows]
    measured = [_measured_normal(inv, r) for r in refs]
    with rep.stage("case 3: reaction weights derived from the rows' magnitudes"):
        der = derive_grf_weights(model, refs[0], feet)
    grf0 = np.tile(der.weights, 2)
    base = []
    for r, m in zip(refs, measured):
        res = simulate_case(model, r, feet, 2, weights2, warmup=False)
        base.append((point_rmse(model, r.z, res.traj.z), normal_grf_rmse(res, m), res.completed))
    obj = Case3Objective(model, feet, refs, measured, grf0, [b[:2] for b in base])
    x0 = np.r_[np.log(weights2) if weights2 is not None else np.zeros(model.ndof), np.zeros(N_GRF)]
    rep.info(f"tuning case-3 weights: CMA-ES (pycma), {gens} generations × {pop}, seed {args.seed}, "
             "windows " + ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in windows))
    results.make_out_dir(out)
    tw = tune_case3_weights(obj, x0, generations=gens, popsize=pop, seed=args.seed, workers=args.workers,
                            scheduler=args.scheduler, checkpoint=out / CHECKPOINT, resume=args.resume,
                            progress=rep.tty and not rep.quiet)
    write_case3_weights_result(out / "weights_case3.toml", tw, windows)
    h = tw.optimize.history
    plot_convergence(out / "convergence_weights_case3.png", history_rows(h),
                     "tracking / case 2 + vertical GRF / case 2", title="Case-3 weights (CMA-ES)")
    x_tuned = np.log(tw.weights[:model.ndof]).tolist() + np.log(tw.weights[model.ndof:] / grf0).tolist()
    entry = lambda rmse, grf, ok: {"rmse_m": rmse, "vertical_grf_rmse_N": grf, "completed": bool(ok)}
    per_window = {}
    for i, ((a, b), bs) in enumerate(zip(windows, base)):
        d = obj.metrics(np.zeros(model.ndof + N_GRF), i)
        t = obj.metrics(np.array(x_tuned), i)
        per_window[f"{a:.3f}-{b:.3f}"] = {"case2": entry(*bs), "case3_derived": entry(*d[:3]),
                                          "case3_tuned": entry(*t[:3])}
    names = list(model.coord_names) + list(REACTION_ROWS)
    summary["weights_case3"] = {
        "weights": dict(zip(names, map(float, tw.weights))), "derived_grf_weights": list(der.weights),
        "derivation": {"kinematic_rms": der.kinematic_rms, "reaction_rms": der.reaction_rms,
                       "converged": der.converged},
        "objective": tw.cost_m, "start_objective": tw.uniform_cost_m,
        "objective_note": "mean over windows of rmse / case 2's + vertical GRF RMSE (vs measured) / case 2's",
        "per_window": per_window, "generations": tw.generations, "popsize": tw.popsize, "seed": tw.seed,
        "evaluations": tw.evaluations, "wall_s": tw.wall_s, "backend": tw.backend,
        "resumed_from": tw.resumed_from}
    for win, c in per_window.items():
        rep.info(f"  {win} s: " + "; ".join(f"{k} {v['rmse_m'] * 100:.2f} cm, vertical GRF {v['vertical_grf_rmse_N']:.1f} N"
                                            for k, v in c.items()))
    rep.info(f"  objective {tw.cost_m:.4f} (start {tw.uniform_cost_m:.4f}), {tw.evaluations} simulations "
             f"in {tw.wall_s:.1f} s")
    return tw.weights
