"""The forward dynamic analysis: the paper's cases 1–3 run from the reference state at the window's
start to its end, with the CTC controller inside the implicit trapezoidal integrator."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .contact.foot import Feet, feet_arrays
from .control.ctc import LOST_CODES, N_GRF, STATUS_MESSAGES, ctc_residual, ctc_workspace, replay
from .control.pivots import HYSTERESIS, choose_outputs, output_matrix
from .control.row_weights import equal_contribution_weights, row_magnitudes, row_residuals
from .dynamics.integrate import integrate
from .dynamics.trajectory import Trajectory
from .errors import SimulationFailed, UserError
from .inverse import InverseResult
from .model.kinematics import frames
from .subject import Subject

CASES = {1: "joint angles (eq. 8)", 2: "all 14 coordinates, weighted (eq. 9)",
         3: "14 coordinates + 6 ground reactions, weighted (eq. 9)"}
CASE1_OUTPUTS = ("joints", "pivots")
# case 3: the paper's weights of the normal force, tangential force and moment rows ("so that the
# 20 outputs have a similar order of magnitude"). Here the reaction rows are force *rates* (N/s)
# beside accelerations (rad/s²) and eq. 9 weights the squared rows: the default weights are
# derived from the rows' measured magnitudes on the trial (derive_grf_weights,
# gaitfd.control.row_weights); 'paper' keeps these literal values, under which the reactions
# dominate and the motion is lost (README: when, on the shipped trial).
PAPER_GRF_WEIGHTS = (1e-3, 1e-2, 1e-2)
GRF_COMPONENTS = ("normal", "tangential", "moment")
GRF_RAMP_BW = 0.1  # case 3: a foot's reaction rows fade in below this normal force (body weights)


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
class LossLimits:
    """When a case has lost the motion (it stops there, ``completed: false``): the trunk angle more
    than ``trunk_deg`` (deg) or the hip position more than ``base_m`` (m) off the reference, or a
    foot's normal force above ``force_bw`` body weights. None disables a limit."""

    trunk_deg: float | None = 15.0
    base_m: float | None = 0.15
    force_bw: float | None = 3.0

    def __post_init__(self):
        for name in ("trunk_deg", "base_m", "force_bw"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise UserError(f"--lost-{name.replace('_', '-')}", f"must be a number > 0, got {v}",
                                "or 'none' to disable")

    def arrays(self, model) -> tuple[float, float, float]:
        """(trunk rad, base m, force N) as the controller takes them (inf: disabled)."""
        inf = np.inf
        return (inf if self.trunk_deg is None else float(np.deg2rad(self.trunk_deg)),
                inf if self.base_m is None else float(self.base_m),
                inf if self.force_bw is None else float(self.force_bw * model.total_mass * model.gravity))

    def as_dict(self) -> dict:
        return {"trunk_deg": self.trunk_deg, "base_m": self.base_m, "force_bw": self.force_bw}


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
    wrenches (n, 2, 4) [fx, fy, px, mz], reactions y2 (n, 6) (case 3), wall time of the loop (s),
    the row weights used; ``outputs``: case 1's tracked coordinates as [(t_s, indices (11,)), …]
    from each (re-)choice on; ``variant``: a short label (e.g. "pivot outputs", "derived weights")."""

    case: int
    traj: Trajectory
    u: np.ndarray
    wrench: np.ndarray
    y2: np.ndarray
    wall_s: float
    weights: np.ndarray
    outputs: tuple = ()
    variant: str = ""

    @property
    def completed(self) -> bool:
        return self.traj.completed

    @property
    def lost(self) -> bool:
        """Stopped because the motion was lost (a :class:`LossLimits` limit), not a numerical failure."""
        return not self.traj.completed and self.traj.flag in LOST_CODES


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
    """The references on t0 + i·h up to the window's end (the last grid time at or before it, so
    the integrator's step is h itself and windows with one start share their grid)."""
    t0, t1 = window
    n = int(np.floor((t1 - t0) / h + 1e-6)) + 1
    t = t0 + h * np.arange(n)
    z, zd, zdd = subject.reference(t)
    y2 = np.zeros((n, N_GRF))
    for k, f in enumerate(("r", "l")):
        w = np.column_stack([np.interp(t, inverse.time, inverse.consistent[f][:, c]) for c in range(4)])
        y2[:, 3 * k] = w[:, 1]
        y2[:, 3 * k + 1] = w[:, 0]
        y2[:, 3 * k + 2] = ankle_moment(subject.model, z, w, f)
    y2d = np.gradient(y2, h, axis=0)
    return Reference(t, z, zd, zdd, y2, y2d)


def case_selection(model, case: int, weights: np.ndarray | None, grf_weights=None, outputs=None):
    """(sel coordinate indices, row weights (ny,), n2) for a case.
    case 1: ``outputs`` the 11 tracked coordinates (default the joints), unit weights (eq. 8).
    case 2: ``weights`` (14,) (default uniform).
    case 3: ``weights`` (20,) = 14 coordinates then 6 reaction rows (r, l × normal, tangential,
    moment), or else kinematic weights 1 and ``grf_weights`` (normal, tangential, moment) per foot."""
    nd = model.ndof
    if case == 1:
        sel = np.arange(3, nd) if outputs is None else np.sort(np.asarray(outputs, np.int64))
        if sel.shape != (nd - 3,) or len(set(sel.tolist())) != nd - 3 or sel[0] < 0 or sel[-1] >= nd:
            raise ValueError(f"outputs: need {nd - 3} distinct coordinate indices, got {outputs}")
        return sel, np.ones(nd - 3), 0
    w = np.ones(nd) if weights is None else np.asarray(weights, float)
    if case == 3 and w.shape == (nd + N_GRF,):
        if np.any(~np.isfinite(w)) or np.any(w[:nd] <= 0) or np.any(w[nd:] < 0):
            raise UserError("case-3 weights", f"need {nd} positive and {N_GRF} non-negative weights, got {w}",
                            "check the [case3] table of the weights file")
        return np.arange(nd), w, N_GRF
    if w.shape != (nd,) or np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise UserError("weights", f"need {nd} positive weights, got {w}", "check weights.toml")
    if case == 2:
        return np.arange(nd), w, 0
    if case == 3:
        if grf_weights is None:
            raise ValueError("case 3 needs grf_weights (see derive_grf_weights) or 20 weights")
        gw = tuple(float(v) for v in grf_weights)
        if len(gw) != 3 or not all(np.isfinite(v) and v >= 0 for v in gw):
            raise UserError("--case3-grf-weights", f"need 3 weights >= 0, got {grf_weights}", "e.g. 1e-8,1e-7,1e-7")
        return np.arange(nd), np.r_[np.ones(nd), np.tile(gw, 2)], N_GRF
    raise UserError("--cases", f"unknown case {case}", "cases are 1, 2 and 3")


def ctc_params(model, feet: Feet, ref: Reference, case: int, weights, gains: Gains,
               u_max: float = 5e3, grf_ramp_bw: float = GRF_RAMP_BW,
               grf_weights=None, outputs=None, lost: LossLimits = LossLimits()) -> tuple:
    """The controller's parameter tuple. grf_ramp_bw: case 3's reaction rows of a foot are weighted
    by min(1, f_n / (grf_ramp_bw · body weight))², so they fade in and out with the contact;
    ``lost``: when the motion counts as lost (the run stops there)."""
    sel, w, n2 = case_selection(model, case, weights, grf_weights, outputs)
    fa = feet_arrays(model, feet)
    trunk_max, base_max, f_max = lost.arrays(model)
    c = np.ascontiguousarray
    return (model.parent, model.joint, model.mass, model.com, model.inertia, float(model.gravity),
            c(fa.seg, dtype=np.int64), c(fa.poly, dtype=float), c(fa.toe, dtype=float),
            c(fa.hinge, dtype=float), c(fa.params, dtype=float),
            c(sel, dtype=np.int64), c(w, dtype=float), float(gains.cp), float(gains.cv_value),
            float(gains.kp), float(ref.t[0]), ref.h, c(ref.z), c(ref.zd), c(ref.zdd), c(ref.y2),
            c(ref.y2d), int(n2), float(u_max), float(f_max),
            float(grf_ramp_bw * model.total_mass * model.gravity), trunk_max, base_max)


def _with_sel(params: tuple, sel) -> tuple:
    return params[:11] + (np.ascontiguousarray(sel, dtype=np.int64),) + params[12:]


def _run(model, params, ref, ws, fall_height, progress, pivots):
    """Integrate (and replay) the whole window, timing the loop (s); with ``pivots`` = (recheck_s, hysteresis) case 1's
    outputs are re-chosen every recheck_s from the state reached (see gaitfd.control.pivots)."""
    t_all0 = float(ref.t[0])
    kw = dict(ws=ws, fall_height=fall_height, status_messages=STATUS_MESSAGES, raise_on_failure=False,
              progress=progress)
    n = ref.t.shape[0]
    t_start = time.perf_counter()
    if pivots is None:
        parts = [(integrate(model, ctc_residual, params, ref.z[0], ref.zd[0], t_all0, float(ref.t[-1]),
                            ref.h, **kw), params)]
        changes = ()
    else:
        recheck_s, hysteresis = pivots
        kw["progress"] = None  # parts are shorter than the integrator's progress chunks: report per part
        every = max(1, int(round(recheck_s / ref.h)))
        sel, _ = choose_outputs(output_matrix(model, ref.z[0]))
        changes, parts = [(t_all0, sel)], []
        z0, zd0, zdd0, i = ref.z[0], ref.zd[0], None, 0
        while i < n - 1:
            j = min(i + every, n - 1)
            p = _with_sel(params, sel)
            tr = integrate(model, ctc_residual, p, z0, zd0, float(ref.t[i]), float(ref.t[j]), ref.h, zdd0=zdd0, **kw)
            parts.append((tr, p))
            if progress is not None:
                progress(float(tr.t[-1]))
            if not tr.completed:
                break
            z0, zd0, zdd0 = tr.z[-1], tr.zd[-1], tr.zdd[-1]
            sel, changed = choose_outputs(output_matrix(model, z0), sel, hysteresis)
            if changed:
                changes.append((float(tr.t[-1]), sel))
                zdd0 = None  # consistent with the new outputs
            i = j
    wall = time.perf_counter() - t_start  # the loop (integration and re-choices), not the replay
    # join the parts (a part's first sample is the previous part's last) and record u, wrench, y2
    keep = [slice(0 if q == 0 else 1, None) for q in range(len(parts))]
    cat = lambda name: np.concatenate([getattr(tr, name)[k] for (tr, _), k in zip(parts, keep)])
    t, z, zd, zdd = (np.ascontiguousarray(cat(a)) for a in ("t", "z", "zd", "zdd"))
    last = parts[-1][0]
    traj = Trajectory(t, z, zd, zdd, cat("newton_iterations"), last.completed, last.failure_reason,
                      last.failure_time_s, sum(tr.tangent_updates for tr, _ in parts),
                      sum(tr.residual_evaluations for tr, _ in parts),
                      sum(tr.line_search_backtracks for tr, _ in parts), parts[0][0].h, last.flag)
    m = t.shape[0]
    U, W, Y2 = np.zeros((m, model.ndof - 3)), np.zeros((m, 2, 4)), np.zeros((m, N_GRF))
    a = 0
    for (tr, p), k in zip(parts, keep):
        b = a + tr.t[k].shape[0]
        replay(p, ws, t[a:b], z[a:b], zd[a:b], zdd[a:b], U[a:b], W[a:b], Y2[a:b])
        a = b
    return traj, U, W, Y2, tuple(changes), wall


def simulate_case(model, ref: Reference, feet: Feet, case: int, weights=None,
                  gains: Gains = Gains(), fall_height: float = 0.4, progress=None,
                  raise_on_failure: bool = False, warmup: bool = True, grf_weights=None,
                  case1_outputs: str = "joints", recheck_s: float = 0.01,
                  hysteresis: float = HYSTERESIS, lost: LossLimits = LossLimits()) -> CaseResult:
    """Run one case on ``model`` from the reference state at ref.t[0] to ref.t[-1] (step ref.h).

    case 1: ``case1_outputs`` "joints" (the paper) or "pivots" (re-chosen every ``recheck_s`` s,
    with ``hysteresis``). case 3: ``weights`` (20,), or ``grf_weights`` (3,), or neither: then the
    reaction weights are derived on ``ref`` (:func:`derive_grf_weights`, a few extra runs).
    ``lost``: when the motion counts as lost (:class:`LossLimits`; the run stops, not completed)."""
    if case1_outputs not in CASE1_OUTPUTS:
        raise UserError("--case1-outputs", f"unknown choice {case1_outputs!r}", "use joints or pivots")
    nd = model.ndof
    variant = "tuned weights" if case == 2 and weights is not None else "uniform weights"
    if case == 1:
        variant = "joint outputs" if case1_outputs == "joints" else "pivot outputs"
    if case == 3:
        full = weights is not None and np.shape(weights) == (nd + N_GRF,)
        if full:
            variant = "tuned weights"
        elif grf_weights is None:
            grf_weights = derive_grf_weights(model, ref, feet, gains, lost=lost).weights
            variant = "derived weights"
        else:
            variant = "literal paper weights" if tuple(grf_weights) == PAPER_GRF_WEIGHTS else "given weights"
    params = ctc_params(model, feet, ref, case, weights, gains, grf_weights=grf_weights, lost=lost)
    n2 = params[23]
    ws = ctc_workspace(model, len(params[11]), n2)
    if warmup:  # JIT warm-up (compiled code is cached on disk: this loads it) so wall_s is the loop's
        integrate(model, ctc_residual, params, ref.z[0], ref.zd[0], float(ref.t[0]), float(ref.t[2]),
                  ref.h, ws=ws, fall_height=None, raise_on_failure=False)
    pivots = (recheck_s, hysteresis) if case == 1 and case1_outputs == "pivots" else None
    traj, U, W, Y2, changes, wall = _run(model, params, ref, ws, fall_height, progress, pivots)
    if case == 1 and not changes:
        changes = ((float(ref.t[0]), np.asarray(params[11])),)
    res = CaseResult(case, traj, U, W, Y2, wall, np.asarray(params[12]), changes, variant)
    if raise_on_failure and not traj.completed:
        raise SimulationFailed(traj.failure_time_s, traj.failure_reason, partial=res)
    return res


@dataclass(frozen=True)
class GrfWeightsDerivation:
    """Case 3's derived reaction weights (normal, tangential, moment; per foot alike) and the rows'
    magnitudes they came from: kinematic_rms (rad/s², pooled), reaction_rms (N/s, N/s, N·m/s) at
    each iteration (iteration 0: the case-2 run, reactions untracked)."""

    weights: tuple
    kinematic_rms: list
    reaction_rms: list
    history: list
    converged: bool


def derive_grf_weights(model, ref: Reference, feet: Feet, gains: Gains = Gains(), iterations: int = 4,
                       rtol: float = 0.05, lost: LossLimits = LossLimits()) -> GrfWeightsDerivation:
    """Equal-contribution reaction weights on ``ref`` (gaitfd.control.row_weights): measure the rows'
    residuals on a case-2 run (uniform weights), set w_c = (s_kin / s_c)², re-measure on the
    case-3 run with those weights and repeat until they change by less than ``rtol``. A case-3
    run that fails keeps the previous weights."""
    ramp = GRF_RAMP_BW * model.total_mass * model.gravity
    skh, srh, hist = [], [], []

    def measure(res):
        n = res.traj.t.shape[0]
        y2 = reactions(model, res.traj.z, res.wrench)
        kin, rea = row_residuals(ref, res.traj, y2, gains.cp, gains.cv_value, gains.kp)
        s_kin, s = row_magnitudes(kin, rea, np.column_stack([y2[:n, 0] > ramp, y2[:n, 3] > ramp]))
        w = equal_contribution_weights(s_kin, s)
        skh.append(s_kin)
        srh.append(s.tolist())
        hist.append(w.tolist())
        return w

    w = measure(simulate_case(model, ref, feet, 2, None, gains, warmup=False, lost=lost))
    w_ok, converged = None, False
    for _ in range(iterations):
        res = simulate_case(model, ref, feet, 3, None, gains, warmup=False, grf_weights=tuple(w), lost=lost)
        if not res.completed:
            w = w if w_ok is None else w_ok
            break
        w_ok = w
        w_new = measure(res)
        converged = bool(np.all(np.abs(w_new / w - 1.0) < rtol))
        w = w_new
        if converged:
            break
    return GrfWeightsDerivation(tuple(float(v) for v in w), skh, srh, hist, converged)


def reactions(model, z: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """y2 (n, 6): (fn, ft, moment about the ankle) per foot of a wrench series (n, 2, 4)."""
    y2 = np.zeros((z.shape[0], N_GRF))
    for k, f in enumerate(("r", "l")):
        y2[:, 3 * k] = wrench[:, k, 1]
        y2[:, 3 * k + 1] = wrench[:, k, 0]
        y2[:, 3 * k + 2] = ankle_moment(model, z, wrench[:, k], f)
    return y2
