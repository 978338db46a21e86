"""Case-2 output weights by CMA-ES (pycma): the paper's Table 2, fitted to this subject.

Search space: log-weights, bounded to [1e-2, 1e2] around 1 (the weighted least squares is
invariant to a common scale of W, so the weights are normalised to a geometric mean of 1).
Objective: the case-2 point RMSE (m, the Table 3 measure) of a simulation over the tuning
window(s); a run that fails (falls, diverges) scores a penalty that grows with how early it
failed: 0.1 m + 0.5 m × the fraction of the window left. Deterministic (no randomness inside), so
the same seed gives the same weights on every backend.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.metrics import point_rmse
from ..contact.foot import Feet
from ..control.weights import write_weights_toml
from ..simulate import Reference, simulate_case
from .cmaes import CMAConfig, CMAES
from .optimize import OptimizeResult, minimize
from .parallel import Evaluator

LOG_BOUND = np.log(100.0)
GENERATIONS = 40
POPSIZE = 12
SIGMA0 = 1.0
FAIL_BASE_M, FAIL_SLOPE_M = 0.1, 0.5


def weights_from_x(x) -> np.ndarray:
    """Weights (14,) from log-weights x, normalised to a geometric mean of 1."""
    x = np.asarray(x, float)
    return np.exp(x - x.mean())


class WeightsObjective:
    """Picklable, deterministic cost of log-weights x: mean case-2 point RMSE (m) over the references."""

    def __init__(self, model, feet: Feet, refs: list[Reference]):
        self.model = model
        self.feet = feet
        self.refs = list(refs)

    def run(self, x, ref: Reference):
        return simulate_case(self.model, ref, self.feet, 2, weights_from_x(x), warmup=False)

    def score(self, x, ref: Reference) -> float:
        res = self.run(x, ref)
        tr = res.traj
        if not tr.completed:
            left = (ref.t[-1] - tr.t[-1]) / (ref.t[-1] - ref.t[0])
            return FAIL_BASE_M + FAIL_SLOPE_M * float(left)
        return point_rmse(self.model, ref.z, tr.z)

    def __call__(self, x) -> float:
        return float(np.mean([self.score(x, r) for r in self.refs]))

    def fingerprint(self) -> str:
        h = np.concatenate([np.r_[r.t[[0, -1]], r.z[0], r.z[-1]] for r in self.refs])
        return f"weights:{self.model.total_mass:.6f}:{np.round(h, 9).tobytes().hex()[:64]}"


@dataclass(frozen=True)
class WeightsTuning:
    weights: np.ndarray
    cost_m: float
    uniform_cost_m: float
    history: dict
    seed: int
    popsize: int
    generations: int
    evaluations: int
    wall_s: float
    backend: str
    resumed_from: int
    optimize: OptimizeResult


def tune_weights(model, feet: Feet, refs: list[Reference], generations: int = GENERATIONS,
                 popsize: int = POPSIZE, seed: int = 0, workers: int | None = None,
                 scheduler: str | None = None, checkpoint: str | Path | None = None,
                 resume: bool = False, progress: bool | None = None) -> WeightsTuning:
    """CMA-ES over the 14 log-weights from uniform weights (x0 = 0, σ0 = 1)."""
    t0 = time.perf_counter()
    obj = WeightsObjective(model, feet, refs)
    n = model.ndof
    config = CMAConfig(x0=np.zeros(n), sigma0=SIGMA0, lower=np.full(n, -LOG_BOUND),
                       upper=np.full(n, LOG_BOUND), popsize=popsize, generations=generations, seed=seed)
    with Evaluator(workers=workers, scheduler=scheduler) as ev:
        res = minimize(obj, CMAES, config, evaluator=ev, checkpoint=checkpoint, resume=resume,
                       progress=progress, label="tuning case-2 weights")
        backend = ev.backend
    uniform = obj(np.zeros(n))
    w = weights_from_x(res.x) if res.f <= uniform else np.ones(n)
    return WeightsTuning(w, min(res.f, uniform), uniform, res.history, seed, popsize, res.generations,
                         res.evaluations, time.perf_counter() - t0, backend, res.resumed_from, res)


def write_weights_result(path, tuning: WeightsTuning, windows) -> Path:
    t = tuning
    wins = ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in windows)
    return write_weights_toml(path, t.weights, comments=[
        f"tuned by gaitfd tune-weights (CMA-ES, pycma): seed {t.seed}, popsize {t.popsize}, "
        f"generations {t.generations}, evaluations {t.evaluations}",
        f"objective: mean case-2 point RMSE over {wins}: {t.cost_m:.5f} m (uniform weights: {t.uniform_cost_m:.5f} m)"])
