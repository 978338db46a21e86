"""Output weights by CMA-ES (pycma): case 2's 14 (the paper's Table 2, fitted to this subject) and
case 3's 20 (the paper's future work).

Search space: log-weights, bounded to [1e-2, 1e2] around 1 (the weighted least squares is
invariant to a common scale of W, so the weights are normalised to a geometric mean of 1).
Objective: the case-2 point RMSE (m, the Table 3 measure) of a simulation over the tuning
window(s); a run that fails (falls, diverges) scores a penalty that grows with how early it
failed: 0.1 m + 0.5 m × the fraction of the window left. Deterministic (no randomness inside), so
the same seed gives the same weights on every backend.

Case 3: log-weights of the 14 coordinates and log-factors of the 6 reaction rows on their derived
weights (gaitfd.control.row_weights), normalised by the coordinates' geometric mean; started from
the case-2 weights. Objective (dimensionless, per window, then averaged): point RMSE / case 2's +
vertical-GRF RMSE vs the measured forces / case 2's, so 2 is case 2 itself and < 2 trades better;
a failed run scores 4 + 10 × the fraction of the window left.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.metrics import point_rmse
from ..contact.foot import Feet
from ..control.weights import write_case3_weights_toml, write_weights_toml
from ..simulate import N_GRF, Reference, simulate_case
from ..window_runs import simulate_windows
from .cmaes import CMAConfig, CMAES
from .optimize import OptimizeResult, minimize
from .parallel import Evaluator

LOG_BOUND = np.log(100.0)
GENERATIONS = 40
POPSIZE = 12
SIGMA0 = 1.0
FAIL_BASE_M, FAIL_SLOPE_M = 0.1, 0.5
GENERATIONS_CASE3 = 25
SIGMA0_CASE3 = 0.5
FAIL3_BASE, FAIL3_SLOPE = 4.0, 10.0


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

    def _score(self, res, ref: Reference) -> float:
        tr = res.traj
        if not tr.completed:
            left = (ref.t[-1] - tr.t[-1]) / (ref.t[-1] - ref.t[0])
            return FAIL_BASE_M + FAIL_SLOPE_M * float(left)
        return point_rmse(self.model, ref.z, tr.z)

    def scores(self, x) -> list[float]:
        """The case-2 point RMSE (m; a lost run: FAIL_BASE_M + FAIL_SLOPE_M × the window left) on
        every reference (a window that starts another simulated once)."""
        runs = simulate_windows(self.model, self.refs, self.feet, 2, weights_from_x(x), warmup=False)
        return [self._score(res, r) for res, r in zip(runs, self.refs)]

    def __call__(self, x) -> float:
        return float(np.mean(self.scores(x)))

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


def case3_weights_from_x(x, grf0) -> np.ndarray:
    """Case-3 weights (20,) from x (20,): 14 coordinate log-weights, 6 log-factors on grf0 (6,)."""
    x = np.asarray(x, float)
    g = x[:-N_GRF].mean()
    return np.r_[np.exp(x[:-N_GRF] - g), np.asarray(grf0, float) * np.exp(x[-N_GRF:] - g)]


def normal_grf_rmse(result, measured_fn: np.ndarray) -> float:
    """Vertical GRF RMSE (N) of a case vs the measured normal forces (n, 2) on its grid, both feet pooled."""
    n = result.traj.t.shape[0]
    return float(np.sqrt(np.mean(np.square(result.wrench[:, :, 1] - measured_fn[:n]))))


class Case3Objective:
    """Picklable, deterministic cost of x (see the module docstring) against case-2 baselines
    (rmse_m, grf_N) per reference; measured (n, 2) the measured normal forces on each grid."""

    def __init__(self, model, feet: Feet, refs: list[Reference], measured: list, grf0, baselines: list):
        self.model, self.feet, self.refs = model, feet, list(refs)
        self.measured = [np.asarray(m, float) for m in measured]
        self.grf0 = np.asarray(grf0, float)
        self.baselines = [tuple(map(float, b)) for b in baselines]

    def run(self, x, ref: Reference):
        return simulate_case(self.model, ref, self.feet, 3, case3_weights_from_x(x, self.grf0), warmup=False)

    def metrics(self, x, i: int) -> tuple[float, float, bool, float]:
        """(rmse_m, grf_N, completed, fraction of the window left) on reference i."""
        ref = self.refs[i]
        res = self.run(x, ref)
        left = float((ref.t[-1] - res.traj.t[-1]) / (ref.t[-1] - ref.t[0]))
        return (point_rmse(self.model, ref.z, res.traj.z), normal_grf_rmse(res, self.measured[i]),
                res.completed, left)

    def score(self, x, i: int) -> float:
        rmse, grf, ok, left = self.metrics(x, i)
        if not ok:
            return FAIL3_BASE + FAIL3_SLOPE * left
        b_rmse, b_grf = self.baselines[i]
        return rmse / b_rmse + grf / b_grf

    def __call__(self, x) -> float:
        return float(np.mean([self.score(x, i) for i in range(len(self.refs))]))

    def fingerprint(self) -> str:
        h = np.concatenate([np.r_[r.t[[0, -1]], r.z[0], r.z[-1]] for r in self.refs]
                           + [self.grf0, np.ravel(self.baselines)])
        return f"weights3:{self.model.total_mass:.6f}:{np.round(h, 9).tobytes().hex()[:64]}"


def tune_case3_weights(objective: Case3Objective, x0, generations: int = GENERATIONS_CASE3,
                       popsize: int = POPSIZE, seed: int = 0, workers: int | None = None,
                       scheduler: str | None = None, checkpoint: str | Path | None = None,
                       resume: bool = False, progress: bool | None = None) -> WeightsTuning:
    """CMA-ES over case 3's 20 log-weights from x0 (σ0 = SIGMA0_CASE3); ``uniform_cost_m`` of the
    result is the start's cost (x0), and the start is kept if nothing beat it. The bounds
    (±LOG_BOUND) widen to hold x0 (case-2 weights refined in the loop may lie beyond them)."""
    t0 = time.perf_counter()
    x0 = np.asarray(x0, float)
    config = CMAConfig(x0=x0, sigma0=SIGMA0_CASE3, lower=np.minimum(-LOG_BOUND, x0),
                       upper=np.maximum(LOG_BOUND, x0), popsize=popsize, generations=generations, seed=seed)
    with Evaluator(workers=workers, scheduler=scheduler) as ev:
        res = minimize(objective, CMAES, config, evaluator=ev, checkpoint=checkpoint, resume=resume,
                       progress=progress, label="tuning case-3 weights")
        backend = ev.backend
    start = objective(x0)
    x = res.x if res.f <= start else x0
    return WeightsTuning(case3_weights_from_x(x, objective.grf0), min(res.f, start), start, res.history,
                         seed, popsize, res.generations, res.evaluations, time.perf_counter() - t0,
                         backend, res.resumed_from, res)


def write_case3_weights_result(path, tuning: WeightsTuning, windows) -> Path:
    t = tuning
    wins = ", ".join(f"{a:.3f}–{b:.3f} s" for a, b in windows)
    return write_case3_weights_toml(path, t.weights, comments=[
        f"tuned by gaitfd tune-weights --case 3 (CMA-ES, pycma): seed {t.seed}, popsize {t.popsize}, "
        f"generations {t.generations}, evaluations {t.evaluations}",
        f"objective: mean over {wins} of point RMSE / case 2's + vertical GRF RMSE / case 2's: "
        f"{t.cost_m:.4f} (start: case-2 weights + derived reaction weights, {t.uniform_cost_m:.4f})"])
