"""Feet calibration: fit the 20 sole ordinates with a seeded GA to the motion-consistent ground
reactions (the cost: ``gaitfd.calibrate.feet_objective``), and write the result (feet.toml and the
feet-boundary figure's data).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitfd.contact.feet_toml import write_feet_toml
from gaitfd.contact.foot import N_KNOTS, SIDES, ContactParams, Feet

from .feet_objective import WEIGHTS, FeetBounds, feet_objective, feet_report
from .ga import GAConfig, GeneticAlgorithm
from .optimize import OptimizeResult, minimize
from .parallel import Evaluator

log = logging.getLogger("gaitfd.calibrate")

# default budget: GENERATIONS × POPSIZE evaluations
GENERATIONS = 100
POPSIZE = 100


# --------------------------------------------------------------------------------------------
# the calibration
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FeetCalibration:
    """Result of ``calibrate_feet``.

    feet: the calibrated soles (+ contact parameters); x (20,) their ordinates; cost; history
    (generations,) best cost per generation; rmse: side → {"normal_N", "tangential_N",
    "moment_Nm" (about the ankle), "normal_pct_bw"}; grf_rmse_N {"normal", "tangential"} and
    moment_rmse_Nm pooled over both feet (the summary.json "feet" entry); body_weight_N;
    time (m,) s, model_wrench and target_wrench (m, 2, 4) [fx, fy, px, mz about the CoP] per
    foot (row 0 right) along the window; bounds; seed, popsize, generations, evaluations,
    wall_s, backend; resumed_from (generation, 0: fresh run).
    """

    feet: Feet
    x: np.ndarray
    cost: float
    history: np.ndarray
    rmse: dict
    grf_rmse_N: dict
    moment_rmse_Nm: float
    body_weight_N: float
    time: np.ndarray
    model_wrench: np.ndarray
    target_wrench: np.ndarray
    bounds: FeetBounds
    seed: int
    popsize: int
    generations: int
    evaluations: int
    wall_s: float
    backend: str = "serial"
    resumed_from: int = 0
    optimize: OptimizeResult | None = field(default=None, repr=False)

    def summary(self) -> dict:
        """The ``feet`` entry of summary.json."""
        return {"grf_rmse_N": dict(self.grf_rmse_N), "moment_rmse_Nm": self.moment_rmse_Nm,
                "normal_rmse_pct_bw": 100.0 * self.grf_rmse_N["normal"] / self.body_weight_N,
                "per_foot": {s: dict(v) for s, v in self.rmse.items()},
                "cost": self.cost, "generations": self.generations, "popsize": self.popsize,
                "seed": self.seed, "evaluations": self.evaluations}



def calibrate_feet(subject, inverse, generations: int = GENERATIONS, popsize: int = POPSIZE,
                   seed: int = 0, workers: int | None = None, scheduler: str | None = None,
                   checkpoint: str | Path | None = None, resume: bool = False,
                   progress: bool | None = None, *, params: ContactParams | None = None,
                   weights=WEIGHTS, bounds: FeetBounds | None = None,
                   target: dict[str, np.ndarray] | None = None,
                   evaluator: Evaluator | None = None) -> FeetCalibration:
    """Fit the 20 sole ordinates with a GA (pymoo, seeded) to the motion-consistent reactions.

    generations × popsize evaluations (default GENERATIONS × POPSIZE); workers / scheduler:
    see ``Evaluator`` (default: all local cores); checkpoint / resume: see ``minimize`` (same seed
    and settings ⇒ the same result, whether interrupted or not, on every backend). ``target``
    replaces the consistent wrenches (foot → (m, 4) on the inverse stage's samples), ``evaluator``
    an existing Evaluator (then workers / scheduler are ignored and it is not closed). Local
    worker processes are spawned: call it from a script under ``if __name__ == "__main__":``.
    """
    t0 = time.perf_counter()
    model = subject.model
    params = params if params is not None else ContactParams()
    objective = feet_objective(subject, inverse, params=params, weights=weights, bounds=bounds,
                               target=target)
    b = objective.bounds
    config = GAConfig(lower=b.lower, upper=b.upper, popsize=popsize, generations=generations,
                      seed=seed)
    own = evaluator is None
    ev = Evaluator(workers=workers, scheduler=scheduler) if own else evaluator
    try:
        res = minimize(objective, GeneticAlgorithm, config, evaluator=ev, checkpoint=checkpoint,
                       resume=resume, progress=progress, label="calibrating feet")
    finally:
        if own:
            ev.close()
    bw = float(model.mass.sum() * model.gravity)
    rep = feet_report(objective, res.x, bw)
    feet = b.feet(res.x, params)
    cal = FeetCalibration(
        feet=feet, x=res.x, cost=res.f, history=res.history["best"], rmse=rep["per_foot"],
        grf_rmse_N=rep["grf_rmse_N"], moment_rmse_Nm=rep["moment_rmse_Nm"], body_weight_N=bw,
        time=objective.time, model_wrench=objective.wrenches(res.x),
        target_wrench=objective.target_wrench, bounds=b, seed=seed, popsize=popsize,
        generations=res.generations, evaluations=res.evaluations,
        wall_s=time.perf_counter() - t0, backend=ev.backend, resumed_from=res.resumed_from,
        optimize=res)
    r = cal.rmse
    log.info("feet calibrated: cost %.4g; normal RMSE r %.1f N, l %.1f N (%.1f %% BW pooled); "
             "tangential r %.1f N, l %.1f N; ankle moment r %.2f N·m, l %.2f N·m; %.1f s",
             cal.cost, r["r"]["normal_N"], r["l"]["normal_N"],
             100 * cal.grf_rmse_N["normal"] / bw, r["r"]["tangential_N"], r["l"]["tangential_N"],
             r["r"]["moment_Nm"], r["l"]["moment_Nm"], cal.wall_s)
    return cal


# --------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------

def write_feet_result(out_dir: str | Path, calibration: FeetCalibration, *,
                      filename: str = "feet.toml", n_curve: int = 200) -> dict:
    """Write ``out_dir/filename`` (atomic) and return the feet-boundary figure's data.

    Returns {"path": Path, "r"/"l": {"x": x̄ (10,), "y": ȳ (10,), "curve_x": (n_curve,),
    "curve_y": (n_curve,) the sole spline, "lower"/"upper": (10,) the bounds}} (foot frame, m).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    c = calibration
    r = c.rmse
    comments = [
        "calibrated by gaitfd (GA, pymoo) against the motion-consistent ground reactions",
        f"seed {c.seed}, popsize {c.popsize}, generations {c.generations}, "
        f"evaluations {c.evaluations}, cost {c.cost:.6g}",
        f"RMSE normal: r {r['r']['normal_N']:.1f} N, l {r['l']['normal_N']:.1f} N "
        f"({100 * c.grf_rmse_N['normal'] / c.body_weight_N:.1f} % BW pooled); tangential: "
        f"r {r['r']['tangential_N']:.1f} N, l {r['l']['tangential_N']:.1f} N; moment about the "
        f"ankle: r {r['r']['moment_Nm']:.2f} N*m, l {r['l']['moment_Nm']:.2f} N*m",
    ]
    path = write_feet_toml(out / filename, c.feet, comments)
    data: dict = {"path": path}
    lo = c.bounds.lower.reshape(2, N_KNOTS)
    hi = c.bounds.upper.reshape(2, N_KNOTS)
    for f, side in enumerate(SIDES):
        s = c.feet.shape(side)
        cx = np.linspace(s.x[0], s.x[-1], int(n_curve))
        data[side] = {"x": np.array(s.x), "y": np.array(s.y), "curve_x": cx, "curve_y": s(cx),
                      "lower": lo[f].copy(), "upper": hi[f].copy()}
    return data
