"""Feet calibrated in the loop (beyond the paper): the soles and, within physical ranges, the contact
law's k_h, a_h and μ fitted so that the *simulated* case-2 reactions match the plates while the
motion is still tracked.

The paper fits the soles along the captured motion (kinematics only: ``feet_objective``); what a
sole does there is not what it does in a simulation, where the controller, the unactuated base and
the feet interact. Here every candidate is simulated (case 2, the given weights, the tuning
windows) and scored, dimensionless, per window:

    cost = RMSE / 1 cm + 5 × max(0, RMSE − 1 cm) / 1 cm
           + vertical GRF RMSE / (5 % BW) + horizontal GRF RMSE / (5 % BW)
           + mean |contact timing error| / 20 ms + 0.5 × (missed + extra contact events)
           + mean stance slip / 5 mm   (stick-slip friction only)

(the tracking must stay within its target: beyond RMSE_CAP_M it costs CAP_SLOPE times more; GRF
RMSE against the plates' forces, both feet pooled; contact timing of the simulated feet
against the plates, ``gaitfd.analysis.contact_timing``: a foot that lands early or scuffs the
ground in swing costs; stance slip: ``gaitfd.analysis.metrics.stance_slip`` per stance, charged
only when the law can hold a foot — with stick-slip friction a low μ that lets the feet slide to
shed horizontal force then costs; the paper's viscous law must slide to carry any horizontal force,
and charging it lost a corpus trial); a run that loses the motion scores
FAIL_BASE + FAIL_SLOPE × the fraction of the window left. Once per candidate it also pays
Σ max(0, |e| − REPLAY_FREE_S) / REPLAY_SCALE_S over the contact events e of its soles along the
captured motion (the ``contact_timing`` of summary.json, whose target is ±20 ms: scored on the
simulation alone, a heel moved so that the simulated foot lands on time landed 57 ms late in the
replay), REPLAY_EVENT_COST per replayed contact event missed or added (a swing foot that
scuffs the ground in the replay, or a stance foot that lifts off mid-stance) and the replayed
normal impulse carried while the plates read zero per REPLAY_IMPULSE_BWS body-weight seconds (the
count is a plateau CMA-ES cannot descend; the impulse is a slope). Design variables
(CMA-ES, pycma): the 20
ordinate offsets from the start soles (mm, within [−LOWER_MM, +UPPER_MM]), log k_h/k_h0 and
log a_h/a_h0 (within ±ln 3), μ (within MU_RANGE), and with toes their angles (within
±TOE_ANGLE_RANGE × TOE_ANGLE_SCALE rad of the start's). CMA-ES over these 23–25 dimensions
stops short of the contact law's optimum (README: kineticstoolkit's damping), so its best is then
polished in log k_h, log a_h and μ alone (Powell's method, scipy, within the same bounds, at most
POLISH_EVALS evaluations). Deterministic: same seed, same feet.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize as scipy_minimize

from ..analysis.contact_timing import TOLERANCE_S, contact_timing, replayed_contact
from ..analysis.metrics import point_rmse, stance_slip
from ..contact.foot import N_KNOTS, TOE_KEYS, Feet
from ..simulate import Reference, simulate_case
from ..window_runs import simulate_windows
from .cmaes import CMAConfig, CMAES
from .optimize import OptimizeResult, minimize
from .parallel import Evaluator

LOWER_MM, UPPER_MM = 5.0, 15.0
LOG_RANGE = np.log(3.0)
MU_RANGE = (0.2, 0.9)
SIGMA0 = 0.3                 # in the scaled space (1 = 10 mm, or a factor e, or Δμ = 1)
GENERATIONS, POPSIZE = 45, 12
SCALES = (0.01, 0.05, 0.05)  # m, body weights, body weights
SLIP_SCALE = 0.005           # m of stance slip per stance (issue 11's target) that costs 1
FAIL_BASE, FAIL_SLOPE = 20.0, 40.0
RMSE_CAP_M, CAP_SLOPE = 0.01, 5.0   # m; extra cost per cm of RMSE beyond the cap
EVENT_COST = 0.5             # per contact event missed or added (a foot that scuffs in swing: 2)
REPLAY_FREE_S = 0.015        # replayed events this close to the plates' cost nothing ...
REPLAY_SCALE_S = 0.005       # ... and each 5 ms further costs 1 (the target is ±20 ms)
REPLAY_EVENT_COST = 1.0      # per replayed contact event missed or added (a swing foot scuffing: 2) ...
REPLAY_IMPULSE_BWS = 0.005   # ... and each 5 ms of body weight carried while the plate reads zero: 1
N_X = 2 * N_KNOTS + 3        # + 2 toe angles when the start feet have toes
TOE_ANGLE_SCALE = 0.1        # rad of toe angle per unit of x
TOE_ANGLE_RANGE = 2.5        # ± this many units (± 0.25 rad) from the start's
POLISH_EVALS = 60            # evaluations of the contact law's polish after CMA-ES


def has_toes(start: Feet) -> bool:
    return start.r.toe_m > 0 or start.l.toe_m > 0


def feet_from_x(start: Feet, x) -> Feet:
    """Feet for design vector x (23,): [Δȳ_r (10), Δȳ_l (10)] / 10 mm, log k_h factor, log a_h
    factor, μ; with toes (25,) also [Δβ_r, Δβ_l] / 0.1 rad, the toes' angles."""
    x = np.asarray(x, float)
    n = 2 * N_KNOTS
    dy = 0.01 * x[:n].reshape(2, N_KNOTS)
    p = start.params
    params = replace(p, k_h=p.k_h * float(np.exp(x[n])), a_h=p.a_h * float(np.exp(x[n + 1])), mu_f=float(x[n + 2]))
    shapes = [start.r.with_ordinates(start.r.y + dy[0]), start.l.with_ordinates(start.l.y + dy[1])]
    if x.size > N_X:
        shapes = [replace(s, toe_angle_rad=s.toe_angle_rad + TOE_ANGLE_SCALE * float(d))
                  for s, d in zip(shapes, x[N_X:N_X + 2])]
    return Feet(*shapes, params)


def bounds(start: Feet) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x0, lower, upper) of the design vector around the start feet."""
    n = 2 * N_KNOTS
    x0 = np.r_[np.zeros(n + 2), np.clip(start.params.mu_f, *MU_RANGE)]
    lower = np.r_[np.full(n, -LOWER_MM / 10), -LOG_RANGE, -LOG_RANGE, MU_RANGE[0]]
    upper = np.r_[np.full(n, UPPER_MM / 10), LOG_RANGE, LOG_RANGE, MU_RANGE[1]]
    if has_toes(start):
        x0, lower, upper = np.r_[x0, 0.0, 0.0], np.r_[lower, -TOE_ANGLE_RANGE, -TOE_ANGLE_RANGE], \
            np.r_[upper, TOE_ANGLE_RANGE, TOE_ANGLE_RANGE]
    return x0, lower, upper


class LoopFeetObjective:
    """Picklable, deterministic cost of x (see the module docstring) over the references; measured:
    per reference the plates' (fx, fy) per foot on its grid, (n, 2, 2) [foot, (fx, fy)]."""

    def __init__(self, model, start: Feet, refs: list[Reference], measured: list, weights=None, replay=None):
        self.model, self.start, self.refs = model, start, list(refs)
        self.replay = replay
        self.measured = [np.asarray(m, float) for m in measured]
        self.weights = None if weights is None else np.asarray(weights, float)
        self.bw = model.total_mass * model.gravity
        self.charges_slip = start.params.stiction_m > 0

    def metrics(self, x, i: int) -> dict:
        """rmse_m, vertical/horizontal GRF RMSE (% BW), completed, the fraction of the window left."""
        feet = feet_from_x(self.start, x)
        return self.run_metrics(simulate_case(self.model, self.refs[i], feet, 2, self.weights, warmup=False), i, feet)

    def metrics_all(self, x) -> list[dict]:
        """:meth:`metrics` of every window (a window that starts another simulated once)."""
        feet = feet_from_x(self.start, x)
        runs = simulate_windows(self.model, self.refs, feet, 2, self.weights, warmup=False)
        return [self.run_metrics(res, i, feet) for i, res in enumerate(runs)]

    def run_metrics(self, res, i: int, feet) -> dict:
        """The metrics of one simulated case-2 run ``res`` on reference i (soles ``feet``): see
        :meth:`metrics`."""
        ref, meas = self.refs[i], self.measured[i]
        n = res.traj.t.shape[0]
        err = res.wrench[:, :, :2] - meas[:n]
        rms = lambda a: float(np.sqrt(np.mean(np.square(a))))
        ct = contact_timing(res.traj.t, res.wrench[:, :, 1], meas[:n, :, 1], self.bw)
        errs = [abs(e) for f in ("r", "l") for e in ct[f]["heel_strike_error_s"] + ct[f]["toe_off_error_s"]
                if e is not None]
        slips = [v for per in stance_slip(self.model, res.traj.t, res.traj.z, res.traj.zd, res.wrench,
                                                   feet).values()
                 for v in per]
        return {"rmse_m": point_rmse(self.model, ref.z, res.traj.z), "vertical_pct_bw": 100 * rms(err[:, :, 1]) / self.bw,
                "horizontal_pct_bw": 100 * rms(err[:, :, 0]) / self.bw, "completed": bool(res.completed),
                "left": float((ref.t[-1] - res.traj.t[-1]) / (ref.t[-1] - ref.t[0])),
                "timing_mean_abs_s": float(np.mean(errs)) if errs else 0.0,
                "timing_bad_events": int(sum(ct[f]["missed_events"] + ct[f]["extra_events"] for f in ("r", "l"))),
                "stance_slip_m": float(np.mean(slips)) if slips else 0.0}

    def cost(self, m: dict) -> float:
        """The cost of one window's :meth:`metrics`."""
        if not m["completed"]:
            return FAIL_BASE + FAIL_SLOPE * m["left"]
        s_rmse, s_v, s_h = SCALES
        return (m["rmse_m"] / s_rmse + CAP_SLOPE * max(0.0, m["rmse_m"] - RMSE_CAP_M) / s_rmse
                + m["vertical_pct_bw"] / (100 * s_v) + m["horizontal_pct_bw"] / (100 * s_h)
                + m["timing_mean_abs_s"] / TOLERANCE_S + EVENT_COST * m["timing_bad_events"]
                + (m["stance_slip_m"] / SLIP_SCALE if self.charges_slip else 0.0))

    def replay_check(self, x) -> tuple[float, int, float]:
        """(Σ over the replayed contact events of max(0, |timing error| − REPLAY_FREE_S) in s, the
        number of replayed contact events missed or added, the replayed normal impulse while the
        plates read zero in body-weight seconds): the candidate soles along the captured motion
        (``replay``: the output of ``gaitfd.analysis.contact_timing.replay_inputs``; None: zeros)."""
        if self.replay is None:
            return 0.0, 0, 0.0
        t, z, zd, meas, window = self.replay
        fn, ct = replayed_contact(self.model, feet_from_x(self.start, x), self.replay)
        excess = sum(max(0.0, abs(e) - REPLAY_FREE_S) for f in ("r", "l")
                     for e in ct[f]["heel_strike_error_s"] + ct[f]["toe_off_error_s"] if e is not None)
        bad = int(sum(ct[f]["missed_events"] + ct[f]["extra_events"] for f in ("r", "l")))
        unloaded = ((t >= window[0]) & (t <= window[1]))[:, None] & (meas <= ct["threshold_N"])
        impulse = float(np.sum(np.where(unloaded, fn, 0.0) * np.gradient(t)[:, None])) / self.bw
        return float(excess), bad, impulse

    def total(self, metrics: list[dict], replay: tuple[float, int, float]) -> float:
        """The objective from every window's :meth:`metrics` and the :meth:`replay_check`."""
        excess_s, bad, impulse_bws = replay
        return (float(np.mean([self.cost(m) for m in metrics])) + excess_s / REPLAY_SCALE_S
                + REPLAY_EVENT_COST * bad + impulse_bws / REPLAY_IMPULSE_BWS)

    def __call__(self, x) -> float:
        return self.total(self.metrics_all(x), self.replay_check(x))

    def fingerprint(self) -> str:
        h = np.concatenate([np.r_[r.t[[0, -1]], r.z[0], r.z[-1]] for r in self.refs]
                           + [self.start.r.y, self.start.l.y, self.start.params.as_array(),
                              [getattr(s, k) for s in (self.start.r, self.start.l) for k in TOE_KEYS]]
                           + ([self.weights] if self.weights is not None else []))
        tag = "" if self.replay is None else (f":replay{self.replay[0][0]:.4f}-{self.replay[0][-1]:.4f}"
                                              f":events{REPLAY_EVENT_COST:g}:{REPLAY_IMPULSE_BWS:g}")
        return f"feetloop:{self.model.total_mass:.6f}{tag}:{np.round(h, 9).tobytes().hex()[:64]}"


@dataclass(frozen=True)
class LoopFeetCalibration:
    feet: Feet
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
    start_replay: tuple = (0.0, 0, 0.0)   # LoopFeetObjective.replay_check of the start feet ...
    replay: tuple = (0.0, 0, 0.0)         # ... and of the calibrated ones
    polish: dict | None = None            # polish_contact_law's report (None: not polished)

    def summary(self) -> dict:
        p = self.feet.params
        return {"method": "loop", "objective": self.cost, "start_objective": self.start_cost,
                "objective_terms": "RMSE / 1 cm + 5 × (RMSE − 1 cm) / 1 cm beyond 1 cm + vertical GRF RMSE / 5 % BW + horizontal GRF RMSE / 5 % BW + mean |contact timing error| / 20 ms + 0.5 per missed or extra contact event"
                + (" + mean stance slip / 5 mm" if p.stiction_m > 0 else "") + ", per window"
                + f"; + Σ max(0, |replayed contact timing error| − {1000 * REPLAY_FREE_S:.0f} ms) / "
                  f"{1000 * REPLAY_SCALE_S:.0f} ms + {REPLAY_EVENT_COST:g} per missed or extra replayed "
                  f"contact event + the replayed normal impulse while the plates read zero / "
                  f"{REPLAY_IMPULSE_BWS:g} BW·s, along the captured motion",
                "start": self.start_metrics, "calibrated": self.metrics,
                **{key: {"start": self.start_replay[i], "calibrated": self.replay[i]} for i, key in
                   enumerate(("replay_timing_excess_s", "replay_bad_events", "replay_unloaded_impulse_bws"))},
                "contact_params": {"k_h": p.k_h, "h": p.h, "a_h": p.a_h, "mu_f": p.mu_f, "v_s": p.v_s,
                                   "stiction_m": p.stiction_m},
                "toe_angle_rad": {"r": self.feet.r.toe_angle_rad, "l": self.feet.l.toe_angle_rad},
                "seed": self.seed, "popsize": self.popsize, "generations": self.generations,
                "evaluations": self.evaluations, "wall_s": self.wall_s, "backend": self.backend,
                "resumed_from": self.resumed_from, "polish": self.polish}


class _Spent(Exception):
    """The polish's evaluations are spent."""


def polish_contact_law(objective: LoopFeetObjective, x, f: float, lower, upper,
                       max_evals: int = POLISH_EVALS) -> tuple[np.ndarray, float, dict]:
    """(x, cost, report): ``x`` (cost ``f``) with its contact law's log k_h, log a_h and μ refined by
    Powell's method (bounded, deterministic; stopped after ``max_evals`` evaluations), the soles and
    toes fixed; ``x`` itself where nothing beat it. report: the costs before and after and the
    evaluations."""
    idx = np.arange(2 * N_KNOTS, 2 * N_KNOTS + 3)
    x = np.asarray(x, float)
    best = {"f": f, "x": x, "n": 0}

    def cost(p):
        if best["n"] >= max_evals:
            raise _Spent
        best["n"] += 1
        y = x.copy()
        y[idx] = p
        c = objective(y)
        if c < best["f"]:
            best.update(f=c, x=y)
        return c

    try:
        scipy_minimize(cost, x[idx], method="Powell", bounds=list(zip(lower[idx], upper[idx])),
                       options={"xtol": 0.02, "ftol": 1e-3})
    except _Spent:
        pass
    return best["x"], best["f"], {"method": "Powell (scipy): log k_h, log a_h and μ; soles fixed",
                                  "from": f, "to": best["f"], "evaluations": best["n"]}


def calibrate_feet_loop(objective: LoopFeetObjective, generations: int = GENERATIONS, popsize: int = POPSIZE,
                        seed: int = 0, workers: int | None = None, scheduler: str | None = None,
                        checkpoint: str | Path | None = None, resume: bool = False,
                        progress: bool | None = None, polish_evals: int = POLISH_EVALS) -> LoopFeetCalibration:
    """CMA-ES from the start feet (the start kept if nothing beat it), then the contact law
    polished (:func:`polish_contact_law`, ``polish_evals`` evaluations; 0: not polished)."""
    t0 = time.perf_counter()
    x0, lower, upper = bounds(objective.start)
    config = CMAConfig(x0=x0, sigma0=SIGMA0, lower=lower, upper=upper, popsize=popsize,
                       generations=generations, seed=seed)
    with Evaluator(workers=workers, scheduler=scheduler) as ev:
        res = minimize(objective, CMAES, config, evaluator=ev, checkpoint=checkpoint, resume=resume,
                       progress=progress, label="calibrating feet in the loop")
        backend = ev.backend
    per = objective.metrics_all
    m0 = per(x0)
    r0 = objective.replay_check(x0)
    start = objective.total(m0, r0)   # = objective(x0), simulated once
    x = res.x if res.f <= start else x0
    f, polish = min(res.f, start), None
    if polish_evals > 0:
        x, f, polish = polish_contact_law(objective, x, f, lower, upper, polish_evals)
    kept = x is x0
    r = r0 if kept else objective.replay_check(x)
    return LoopFeetCalibration(feet_from_x(objective.start, x), f, start, m0, m0 if kept else per(x),
                               seed, popsize, res.generations,
                               res.evaluations + (polish["evaluations"] if polish else 0),
                               time.perf_counter() - t0, backend, res.resumed_from, res, r0, r, polish)
