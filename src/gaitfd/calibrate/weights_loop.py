"""Case-2 weights refined in the loop (beyond the paper): after the feet are calibrated in the loop
(``feet_loop``), the 14 case-2 weights are moved by CMA-ES (pycma) on that same objective with the
feet fixed, so the weights that were tuned for tracking alone, on the GA's feet, also see the
simulated reactions and contact timing of the feet they will run with.

Design variables: the 14 log-weights from the tuned ones (σ0 = SIGMA0 in log units, within the
tuning's bounds ±ln 100, normalised to a geometric mean of 1 as there, as the tuned ones are).
Objective: the mean over the tuning windows of ``LoopFeetObjective.cost`` (tracking, vertical and
horizontal GRF, simulated contact timing; the replayed terms are left out: they depend on the soles
only). The start is kept if nothing beats it. Deterministic: same seed, same weights.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..contact.foot import Feet
from ..window_runs import simulate_windows
from .cmaes import CMAConfig, CMAES
from .feet_loop import LoopFeetObjective
from .optimize import OptimizeResult, minimize
from .parallel import Evaluator
from .weights import LOG_BOUND, weights_from_x

GENERATIONS, POPSIZE = 20, 12
SIGMA0 = 0.5


class LoopWeightsObjective:
    """Picklable, deterministic cost of case-2 log-weights x: the in-loop cost of ``loop`` (its
    references and plates' forces) with ``feet`` fixed."""

    def __init__(self, loop: LoopFeetObjective, feet: Feet):
        self.loop, self.feet = loop, feet

    def metrics_all(self, x) -> list[dict]:
        """``LoopFeetObjective.run_metrics`` of every window with weights x."""
        lo = self.loop
        runs = simulate_windows(lo.model, lo.refs, self.feet, 2, weights_from_x(x), warmup=False)
        return [lo.run_metrics(res, i, self.feet) for i, res in enumerate(runs)]

    def __call__(self, x) -> float:
        return float(np.mean([self.loop.cost(m) for m in self.metrics_all(x)]))

    def fingerprint(self) -> str:
        return "weightsloop:" + self.loop.fingerprint() + ":" + np.round(
            np.r_[self.feet.r.y, self.feet.l.y, self.feet.params.as_array()], 9).tobytes().hex()[:32]


@dataclass(frozen=True)
class LoopWeightsTuning:
    weights: np.ndarray
    cost: float
    start_cost: float
    start_metrics: list
    metrics: list
    seed: int
    popsize: int
    generations: int
    evaluations: int
    wall_s: float
    backend: str
    resumed_from: int
    optimize: OptimizeResult

    def summary(self) -> dict:
        return {"objective": self.cost, "start_objective": self.start_cost,
                "objective_terms": "the in-loop cost of feet_loop (per window, without the replayed terms), "
                                   "the feet fixed",
                "start": self.start_metrics, "refined": self.metrics, "seed": self.seed,
                "popsize": self.popsize, "generations": self.generations, "evaluations": self.evaluations,
                "wall_s": self.wall_s, "backend": self.backend, "resumed_from": self.resumed_from}


def refine_weights_loop(objective: LoopWeightsObjective, weights, generations: int = GENERATIONS,
                        popsize: int = POPSIZE, seed: int = 0, workers: int | None = None,
                        scheduler: str | None = None, checkpoint: str | Path | None = None,
                        resume: bool = False, progress: bool | None = None) -> LoopWeightsTuning:
    """CMA-ES from ``weights`` (14,); the start is kept if nothing beat it."""
    t0 = time.perf_counter()
    n = np.size(weights)
    xw = np.log(np.asarray(weights, float))
    x0 = np.clip(xw, -0.999 * LOG_BOUND, 0.999 * LOG_BOUND)   # pycma's start: inside its bounds
    config = CMAConfig(x0=x0, sigma0=SIGMA0, lower=np.full(n, -LOG_BOUND), upper=np.full(n, LOG_BOUND),
                       popsize=popsize, generations=generations, seed=seed)
    with Evaluator(workers=workers, scheduler=scheduler) as ev:
        res = minimize(objective, CMAES, config, evaluator=ev, checkpoint=checkpoint, resume=resume,
                       progress=progress, label="refining case-2 weights in the loop")
        backend = ev.backend
    m0 = objective.metrics_all(xw)
    start = float(np.mean([objective.loop.cost(m) for m in m0]))   # = objective(xw), simulated once
    better = res.f < start
    return LoopWeightsTuning(weights_from_x(res.x) if better else np.asarray(weights, float),
                             min(res.f, start), start, m0,
                             objective.metrics_all(res.x) if better else m0, seed, popsize,
                             res.generations, res.evaluations, time.perf_counter() - t0, backend,
                             res.resumed_from, res)
