"""The forward dynamic analysis: the paper's cases 1–3 run from the reference state at the window's
start to its end, with the CTC controller inside the implicit trapezoidal integrator."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .contact.foot import Feet, feet_arrays
from .control.ctc import N_GRF, STATUS_MESSAGES, ctc_residual, ctc_workspace, replay
from .dynamics.integrate import Trajectory, integrate
from .errors import SimulationFailed, UserError
from .inverse import InverseResult
from .model.kinematics import frames
from .subject import Subject

CASES = {1: "joint angles (eq. 8)", 2: "all 14 coordinates, weighted (eq. 9)",
         3: "14 coordinates + 6 ground reactions, weighted (eq. 9)"}
# case 3: weights of the normal force, tangential force and moment rows (per foot). The paper's
# values are PAPER_GRF_WEIGHTS "so that the 20 outputs have a similar order of magnitude"; here the
# reaction rows are force *rates* (ŷ2 = ẏ2* + Kp (y2* − y2), N/s with Kp = 1e3 s⁻¹): a 10 N error
# is a 1e4 N/s row, against 10 rad/s² for a 1 cm / 1° kinematic error under Cp = 1e3, so equal
# contributions need the paper's weights × 1e-5 (the default). With the literal values the
# reactions dominate: on subject01 the trunk pitches 58° forward and the run fails at 1.37 s,
# the paper's own finding that case 3 "is far from following the motion" (its RMSE 0.48 m).
PAPER_GRF_WEIGHTS = (1e-3, 1e-2, 1e-2)
GRF_WEIGHTS = tuple(1e-5 * w for w in PAPER_GRF_WEIGHTS)


@dataclass(frozen=True)
class Gains:
    """CTC gains: Cp (1/s²), Cv (1/s; default critical damping 2√Cp), Kp (1/s) for the reactions."""

    cp: float = 1e3
    cv: float | None = None
    kp: float = 1e3

    @property
    def cv_value(self) -> float:
        return 2.0 * np.sqrt(self.cp) if self.cv is None else float(self.cv)


@dataclass(frozen=True)
class Reference:
    """The tracked references on the integration grid t = t0 + i·h (i = 0 … n−1): z, ż, z̈ (n, 14)
    and the motion-consistent reactions y2 (n, 6) [fn N, ft N, moment about the ankle N·m per foot,
    right then left] with their time derivative."""

    t: np.ndarray
    z: np.ndarray
    zd: np.ndarray
    zdd: np.ndarray
    y2: np.ndarray
    y2d: np.ndarray

    @property
    def h(self) -> float:
        return float(self.t[1] - self.t[0])


@dataclass(frozen=True)
class CaseResult:
    """One simulated case: the trajectory (t, z, zd, zdd), torques u (n, 11) N·m, contact
    wrenches (n, 2, 4) [fx, fy, px, mz], completed, failure reason/time, wall time of the loop (s)."""

    case: int
    traj: Trajectory
    u: np.ndarray
    wrench: np.ndarray
    y2: np.ndarray
    wall_s: float
    weights: np.ndarray

    @property
    def completed(self) -> bool:
        return self.traj.completed


def ankle_moment(model, z: np.ndarray, wrench: np.ndarray, foot: str) -> np.ndarray:
    """Moment (n,) N·m about the ankle joint centre of a foot wrench series (n, 4) on y = 0."""
    seg = model.feet[foot]
    out = np.empty(z.shape[0])
    for i in range(z.shape[0]):
        _, origin = frames(model, z[i])
        ax, ay = origin[seg]
        fx, fy, px, mz = wrench[i]
        out[i] = (px - ax) * fy + ay * fx + mz if fy > 0 else 0.0
    return out


def build_reference(subject: Subject, inverse: InverseResult, window, h: float) -> Reference:
    t0, t1 = window
    n = int(round((t1 - t0) / h)) + 1
    t = t0 + h * np.arange(n)
    t[-1] = min(t[-1], t1)
    z, zd, zdd = subject.reference(t)
    y2 = np.zeros((n, N_GRF))
    for k, f in enumerate(("r", "l")):
        w = np.column_stack([np.interp(t, inverse.time, inverse.consistent[f][:, c]) for c in range(4)])
        y2[:, 3 * k] = w[:, 1]
        y2[:, 3 * k + 1] = w[:, 0]
        y2[:, 3 * k + 2] = ankle_moment(subject.model, z, w, f)
    y2d = np.gradient(y2, h, axis=0)
    return Reference(t, z, zd, zdd, y2, y2d)


def case_selection(model, case: int, weights: np.ndarray | None, grf_weights=None):
    """(sel coordinate indices, weights (ny,), n2) for a case; grf_weights: case 3's (normal,
    tangential, moment) row weights (default GRF_WEIGHTS)."""
    nd = model.ndof
    if case == 1:
        return np.arange(3, nd), np.ones(nd - 3), 0
    w = np.ones(nd) if weights is None else np.asarray(weights, float)
    if w.shape != (nd,) or np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise UserError("weights", f"need {nd} positive weights, got {w}", "check weights.toml")
    if case == 2:
        return np.arange(nd), w, 0
    if case == 3:
        gw = GRF_WEIGHTS if grf_weights is None else tuple(float(v) for v in grf_weights)
        if len(gw) != 3 or not all(np.isfinite(v) and v >= 0 for v in gw):
            raise UserError("--case3-grf-weights", f"need 3 weights >= 0, got {grf_weights}", "e.g. 1e-8,1e-7,1e-7")
        return np.arange(nd), np.r_[np.ones(nd), np.tile(gw, 2)], N_GRF
    raise UserError("--cases", f"unknown case {case}", "cases are 1, 2 and 3")


def ctc_params(model, feet: Feet, ref: Reference, case: int, weights, gains: Gains,
               u_max: float = 5e3, f_max_bw: float = 10.0, grf_ramp_bw: float = 0.1,
               grf_weights=None) -> tuple:
    """The controller's parameter tuple. grf_ramp_bw: case 3's reaction rows of a foot are weighted
    by min(1, f_n / (grf_ramp_bw · body weight))², so they fade in and out with the contact."""
    sel, w, n2 = case_selection(model, case, weights, grf_weights)
    fa = feet_arrays(model, feet)
    f_max = f_max_bw * model.total_mass * model.gravity
    c = np.ascontiguousarray
    return (model.parent, model.joint, model.mass, model.com, model.inertia, float(model.gravity),
            c(fa.seg, dtype=np.int64), c(fa.poly, dtype=float), c(fa.params, dtype=float),
            c(sel, dtype=np.int64), c(w, dtype=float), float(gains.cp), float(gains.cv_value),
            float(gains.kp), float(ref.t[0]), ref.h, c(ref.z), c(ref.zd), c(ref.zdd), c(ref.y2),
            c(ref.y2d), int(n2), float(u_max), float(f_max),
            float(grf_ramp_bw * model.total_mass * model.gravity))


def simulate_case(model, ref: Reference, feet: Feet, case: int, weights=None,
                  gains: Gains = Gains(), fall_height: float = 0.4, progress=None,
                  raise_on_failure: bool = False, warmup: bool = True, grf_weights=None) -> CaseResult:
    """Run one case on ``model`` from the reference state at ref.t[0] to ref.t[-1] (step ref.h)."""
    params = ctc_params(model, feet, ref, case, weights, gains, grf_weights=grf_weights)
    sel, _, n2 = case_selection(model, case, weights, grf_weights)
    ws = ctc_workspace(model, len(sel), n2)
    if warmup:  # JIT warm-up (compiled code is cached on disk: this loads it) so wall_s is the loop's
        integrate(model, ctc_residual, params, ref.z[0], ref.zd[0], float(ref.t[0]), float(ref.t[2]),
                  ref.h, ws=ws, fall_height=None, raise_on_failure=False)
    t0 = time.perf_counter()
    traj = integrate(model, ctc_residual, params, ref.z[0], ref.zd[0], float(ref.t[0]), float(ref.t[-1]),
                     ref.h, ws=ws, fall_height=fall_height, status_messages=STATUS_MESSAGES,
                     raise_on_failure=False, progress=progress)
    wall = time.perf_counter() - t0
    n = traj.t.shape[0]
    U = np.zeros((n, model.ndof - 3))
    W = np.zeros((n, 2, 4))
    Y2 = np.zeros((n, N_GRF))
    replay(params, ws, traj.t, np.ascontiguousarray(traj.z), np.ascontiguousarray(traj.zd),
           np.ascontiguousarray(traj.zdd), U, W, Y2)
    res = CaseResult(case, traj, U, W, Y2, wall, np.asarray(params[10]))
    if raise_on_failure and not traj.completed:
        raise SimulationFailed(traj.failure_time_s, traj.failure_reason, partial=res)
    return res
