"""Feet calibration: the paper's foot-boundary pre-process (Mouzo et al. 2015, section 2).

Design variables: the 10 sole ordinates ȳᵢ of each foot (20: right ȳ₁…ȳ₁₀, then left), at fixed
abscissae x̄ᵢ equally spaced from the model's heel point to its toe point (the default sole's,
``gaitfd.contact.foot.default_foot_shape``). Bounds: around the straight heel–toe line of the
default sole (the heel and toe points' height, ≈ 0.10 m below the ankle: the footprint of the static
standing pose, foot flat on the ground), ``below_m`` = 3 mm lower to ``above_m`` = 2 cm higher. The
sole may not reach more than a few millimetres below the standing footprint (soft tissue and shoe
compression), but may rise anywhere (a foot that barely touches). The sole stays below the ankle
(ȳ < 0) for any point in the bounds.

Why such a tight lower bound: along the reference motion the rigid-foot model cannot bend the shoe,
so the unconstrained fit (4 cm below, 3 cm above) lowers the toe by 2–2.5 cm and makes bumps to
produce push-off forces at the reference kinematics. It fits the reference better (normal-force RMSE
≈ 160 N against ≈ 230 N here) but *simulates* worse than the flat default sole: on subject01 case 2
RMSE 0.022 m against 0.0135 m, left heel-strike peaks of 1.5 kN. With the physical bound the
simulation improves on the default sole instead (case 1 / 2 / 3: 0.0133 / 0.0123 / 0.0107 m; vertical
GRF RMSE vs measured 66 / 96 N right / left, against 88 / 94 N), which is what the soles are for.

Cost: along the *reference* motion (kinematics only, no simulation) on the inverse stage's force
samples inside the analysis window, each foot's contact-model reaction (``_add_contact_forces``,
exactly the simulation's contact, Table 1's parameters) against the motion-consistent one:

    cost = Σ_feet ( w_n RMS(f_n − f_n*) + w_t RMS(f_t − f_t*) + w_m RMS(M_a − M_a*) )

with f_n = fy, f_t = fx (N) and M_a the reaction's moment about that foot's *ankle joint centre*
(N·m), RMS over the window, swing included (a sole that touches in swing is wrong too).

Why the ankle: both sides can express a moment there at every sample (the target's CoP is
undefined when its foot carries nothing, and a moment about the ground origin would be dominated
by the walking distance times the force); it is the moment the foot passes to the shank, so its
error is an error in the ankle torque the forward simulation must supply; and it sums both ways a
sole can be wrong: too much or too little force, and force in the wrong place along the foot
(1 cm of CoP error at 700 N is 7 N·m).

Weights w = (w_n, w_t, w_m) = (1, 1, 10) by default. The paper scales its moment by 100 "to balance
the weight of the three components": a factor that balances moments ~100× smaller than the forces,
i.e. moments about the CoP (≈ 1 N·m in 2D). About the ankle the moment is only ≈ 0.1 m × force
(on subject01: RMS of the targets ≈ 450 N normal, 50 N tangential, 60 N·m ankle moment), so the
balancing factor is ≈ 10 (1 N·m weighs like 10 N: the moment as a force at the ankle–sole lever
arm). The literal ×100 (``WEIGHTS_PAPER``) makes the fit almost all moment: on subject01 it buys
0.7 N·m of moment RMSE for ≈ 27 N more normal-force RMSE.

What it achieves on the shipped subject01 along the reference motion: with the wide bounds and the
default budget, normal-force RMSE ≈ 160 N per foot (22.5 % of body weight), tangential ≈ 107 N,
ankle moment ≈ 29 N·m (with the default tight bounds: ≈ 265 / 195 N normal); 10 % BW is out of
reach for *any* sole with Table 1's law along this reference motion (the GA is not the limit: a
Powell / Nelder–Mead polish finds the same optima to 0.2 %). Fitting the normal force alone gives
≈ 125 N. What limits it: (1) the damping term a_h V v_cn with the reference foot velocities (with
a_h = 0 the normal-only optimum is ≈ 95 N); (2) in mid-stance the reference foot rotates at
≈ −0.3 rad/s about an almost still ankle, so the sole slides back at 2.5–3 cm/s and the friction
law (v_s = 0.034 m/s) pushes forward by 130–200 N whatever the sole (tangential RMSE ≳ 100 N); (3)
at 800 N one millimetre of penetration is ≈ 60 N, finer than marker-based foot kinematics.

Speed: the frames of every sample (``_frames``/``_frame_velocities``) are computed once per trial;
a candidate only changes the sole polygon, obtained as B·ȳ (the natural cubic spline is linear in
its ordinates: B is the spline's basis sampled at the kernels' sole points, equal to
``FootShape.polygon`` to rounding). One cost evaluation (741 samples × 2 feet): ≈ 0.4–0.6 ms.
"""

from __future__ import annotations

import hashlib
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from gaitfd.contact.foot import (N_KNOTS, SIDES, ContactParams, Feet, FootShape,
                                 default_foot_shape, write_feet_toml)
from gaitfd.contact.volumetric import _add_contact_forces
from gaitfd.model.kinematics import _frame_velocities, _frames
from gaitfd.model.segments import Model

from .optimize import GAConfig, GeneticAlgorithm, OptimizeResult, minimize
from .parallel import Evaluator

log = logging.getLogger("gaitfd.calibrate")

BELOW_M = 0.003             # lower bound: this much below the default heel–toe line
ABOVE_M = 0.02              # upper bound: this much above it
WEIGHTS = (1.0, 1.0, 10.0)        # normal N, tangential N, moment about the ankle N·m
WEIGHTS_PAPER = (1.0, 1.0, 100.0)  # the paper's literal factor (see the module docstring)
COMPONENTS = ("normal", "tangential", "moment")

# default budget: 10 k evaluations (converged to ≈ 0.1 % of a 3× longer run on subject01)
GENERATIONS = 100
POPSIZE = 100


# --------------------------------------------------------------------------------------------
# design variables and bounds
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FeetBounds:
    """x (2, 10) m fixed abscissae per foot (rows r, l); nominal (2, 10) m the straight heel–toe
    line of the default sole; lower, upper (20,) m the bounds of [ȳ_r, ȳ_l]."""

    x: np.ndarray
    nominal: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def feet(self, v, params: ContactParams | None = None) -> Feet:
        """The Feet for a design vector v (20,)."""
        y = np.asarray(v, float).reshape(2, N_KNOTS)
        return Feet(FootShape(self.x[0], y[0]), FootShape(self.x[1], y[1]),
                    params if params is not None else ContactParams())


def feet_bounds(model: Model, below_m: float = BELOW_M, above_m: float = ABOVE_M) -> FeetBounds:
    """Bounds of the 20 ordinates around each foot's default heel–toe line (see the module)."""
    if not (below_m > 0 and above_m > 0):
        raise ValueError("below_m and above_m must be > 0")
    xs, nom = [], []
    for side in SIDES:
        d = default_foot_shape(model, side)
        xs.append(np.array(d.x))
        nom.append(np.interp(d.x, [d.x[0], d.x[-1]], _heel_toe(model, side)))
    x, nominal = np.array(xs), np.array(nom)
    if np.any(nominal + above_m >= 0.0):
        raise ValueError("above_m would put the sole above the ankle")
    lower = (nominal - below_m).ravel()
    upper = (nominal + above_m).ravel()
    for a in (x, nominal, lower, upper):
        a.setflags(write=False)
    return FeetBounds(x, nominal, lower, upper)


def _heel_toe(model: Model, side: str) -> tuple[float, float]:
    names = list(model.point_names)
    h = model.point_local[names.index(f"{side}_heel")][1]
    t = model.point_local[names.index(f"{side}_toe")][1]
    return float(h), float(t)


def _sole_basis(x: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(xs (n,), B (n, 10)): the kernels' sole abscissae and the spline basis there (ys = B ȳ)."""
    xs = np.linspace(x[0], x[-1], n)
    B = np.empty((n, x.size))
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = 1.0
        B[:, j] = FootShape(x, e)(xs)
    return xs, B


# --------------------------------------------------------------------------------------------
# kernels
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _ankle_moment(W, ox, oy):
    """Moment (N·m) about the ankle (ox, oy) of a report row [fx, fy, px, mz about (px, 0)]."""
    return (W[2] - ox) * W[1] + oy * W[0] + W[3]


@njit(cache=True)
def _grf_series(parent, theta, origin, omega, vorigin, seg, poly, params, W_out):
    """Per sample i the contact report W_out[i] (2, 4) of both feet along precomputed frames.

    theta (m, nseg), origin (m, nseg, 2), omega (m, nseg), vorigin (m, nseg, 2): the frames of
    each sample; seg, poly, params: ``FeetArrays``.
    """
    Q = np.zeros(parent.shape[0] + 2)
    for i in range(theta.shape[0]):
        _add_contact_forces(parent, theta[i], origin[i], omega[i], vorigin[i], seg, poly, params,
                            Q, W_out[i])


@njit(cache=True)
def _grf_sse(parent, theta, origin, omega, vorigin, seg, poly, params, target, sse):
    """sse (2, 3) := per foot Σᵢ e² of [normal, tangential, ankle moment] vs target (m, 2, 3)."""
    Q = np.zeros(parent.shape[0] + 2)
    W = np.zeros((2, 4))
    for f in range(2):
        for c in range(3):
            sse[f, c] = 0.0
    for i in range(theta.shape[0]):
        _add_contact_forces(parent, theta[i], origin[i], omega[i], vorigin[i], seg, poly, params,
                            Q, W)
        for f in range(2):
            k = seg[f]
            e = W[f, 1] - target[i, f, 0]
            sse[f, 0] += e * e
            e = W[f, 0] - target[i, f, 1]
            sse[f, 1] += e * e
            e = _ankle_moment(W[f], origin[i, k, 0], origin[i, k, 1]) - target[i, f, 2]
            sse[f, 2] += e * e


# --------------------------------------------------------------------------------------------
# the objective (picklable, deterministic)
# --------------------------------------------------------------------------------------------

class FeetObjective:
    """cost(v) for the 20 ordinates v = [ȳ_r, ȳ_l] (see the module docstring).

    Holds only plain arrays: the frames of the m window samples, the targets (m, 2, 3) [f_n* N,
    f_t* N, M_a* N·m about the ankle], the sole bases and the contact parameters; calling it has no
    side effects, so it can be shipped to worker processes and evaluated anywhere.
    """

    def __init__(self, model: Model, bounds: FeetBounds, time_s, z, zd, target_wrench,
                 params: ContactParams | None = None, weights=WEIGHTS):
        params = params if params is not None else ContactParams()
        z = np.ascontiguousarray(z, float)
        zd = np.ascontiguousarray(zd, float)
        m, nseg = z.shape[0], model.nseg
        if z.shape != (m, model.ndof) or zd.shape != z.shape:
            raise ValueError(f"z, zd: shapes {z.shape}, {zd.shape}, expected (m, {model.ndof})")
        target_wrench = np.asarray(target_wrench, float)
        if target_wrench.shape != (m, 2, 4):
            raise ValueError(f"target_wrench: shape {target_wrench.shape}, expected ({m}, 2, 4)")
        self.time = np.array(time_s, float)
        self.parent = np.array(model.parent)
        self.seg = np.array([model.feet[s] for s in SIDES], dtype=np.int64)
        self.params = params.as_array()
        self.n_sole = params.n_sole_points
        self.weights = np.array(weights, float)
        self.bounds = bounds
        self.n_var = 2 * N_KNOTS
        self.theta = np.empty((m, nseg))
        self.origin = np.empty((m, nseg, 2))
        self.omega = np.empty((m, nseg))
        self.vorigin = np.empty((m, nseg, 2))
        for i in range(m):
            _frames(model.parent, model.joint, z[i], self.theta[i], self.origin[i])
            _frame_velocities(model.parent, model.joint, self.theta[i], zd[i], self.omega[i],
                              self.vorigin[i])
        xs, B = zip(*(_sole_basis(bounds.x[f], self.n_sole) for f in range(2)))
        self.xs, self.B = np.array(xs), np.array(B)
        self.target_wrench = target_wrench.copy()
        self.target = np.empty((m, 2, 3))
        for f in range(2):
            k = self.seg[f]
            w = target_wrench[:, f]
            self.target[:, f, 0] = w[:, 1]
            self.target[:, f, 1] = w[:, 0]
            self.target[:, f, 2] = ((w[:, 2] - self.origin[:, k, 0]) * w[:, 1]
                                    + self.origin[:, k, 1] * w[:, 0] + w[:, 3])

    # ---- candidate → kernel arrays --------------------------------------------------------
    def polygons(self, v) -> np.ndarray:
        """(2, n_sole + 2, 2) m the foot polygons of v (as ``FootShape.polygon``)."""
        y = np.asarray(v, float).reshape(2, N_KNOTS)
        n = self.n_sole
        poly = np.empty((2, n + 2, 2))
        for f in range(2):
            ys = self.B[f] @ y[f]
            top = max(0.0, float(ys.max()) + 0.01)
            poly[f, :n, 0] = self.xs[f]
            poly[f, :n, 1] = ys
            poly[f, n] = (self.xs[f][-1], top)
            poly[f, n + 1] = (self.xs[f][0], top)
        return poly

    def sse(self, v) -> np.ndarray:
        """(2, 3) per foot Σ e² of [normal N², tangential N², ankle moment (N·m)²]."""
        out = np.empty((2, 3))
        _grf_sse(self.parent, self.theta, self.origin, self.omega, self.vorigin, self.seg,
                 self.polygons(v), self.params, self.target, out)
        return out

    def rmse(self, v) -> np.ndarray:
        """(2, 3) per foot RMS error [normal N, tangential N, moment about the ankle N·m]."""
        return np.sqrt(self.sse(v) / self.theta.shape[0])

    def __call__(self, v) -> float:
        v = np.asarray(v, float)
        if v.shape != (self.n_var,) or not np.all(np.isfinite(v)):
            return math.inf
        return float((self.rmse(v) * self.weights).sum())

    def wrenches(self, v) -> np.ndarray:
        """(m, 2, 4) the model's [fx, fy, px, mz about (px, 0)] per sample and foot."""
        W = np.empty((self.theta.shape[0], 2, 4))
        _grf_series(self.parent, self.theta, self.origin, self.omega, self.vorigin, self.seg,
                    self.polygons(v), self.params, W)
        return W

    def fingerprint(self) -> str:
        """A digest of everything the cost depends on (checkpoints refuse other problems)."""
        h = hashlib.sha256()
        for a in (self.theta, self.origin, self.omega, self.vorigin, self.target, self.B,
                  self.params, self.weights, self.bounds.lower, self.bounds.upper):
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()[:16]


def _window_samples(subject, inverse):
    m = inverse.in_window(subject.window)
    if m.sum() < 2:
        raise ValueError("the inverse stage has fewer than 2 force samples in the window")
    return m


def feet_objective(subject, inverse, *, params: ContactParams | None = None,
                   weights=WEIGHTS, bounds: FeetBounds | None = None,
                   target: dict[str, np.ndarray] | None = None) -> FeetObjective:
    """The calibration cost for a subject: reference motion and consistent wrenches in the
    window (``target``: foot → (m_all, 4) to fit other wrenches, e.g. synthetic ones)."""
    m = _window_samples(subject, inverse)
    bounds = bounds if bounds is not None else feet_bounds(subject.model)
    target = inverse.consistent if target is None else target
    tw = np.stack([np.asarray(target[s], float)[m] for s in SIDES], axis=1)
    return FeetObjective(subject.model, bounds, inverse.time[m], inverse.z[m], inverse.zd[m], tw,
                         params, weights)


def feet_vector(feet: Feet) -> np.ndarray:
    """(20,) the design vector [ȳ_r, ȳ_l] of ``feet``."""
    return np.concatenate([feet.r.y, feet.l.y])


def feet_cost(subject, inverse, x) -> float:
    """The calibration cost of the 20 ordinates x (or of a ``Feet``) on this subject."""
    if isinstance(x, Feet):
        x = feet_vector(x)
    return feet_objective(subject, inverse)(np.asarray(x, float))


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


def feet_report(objective: FeetObjective, v, body_weight_N: float) -> dict:
    """RMS errors of the ordinates v: per foot and pooled (see ``FeetCalibration``)."""
    r = objective.rmse(v)
    per = {s: {"normal_N": float(r[f, 0]), "tangential_N": float(r[f, 1]),
               "moment_Nm": float(r[f, 2]), "normal_pct_bw": float(100 * r[f, 0] / body_weight_N)}
           for f, s in enumerate(SIDES)}
    pooled = np.sqrt(np.mean(r ** 2, axis=0))
    return {"per_foot": per, "grf_rmse_N": {"normal": float(pooled[0]),
                                             "tangential": float(pooled[1])},
            "moment_rmse_Nm": float(pooled[2])}


def calibrate_feet(subject, inverse, generations: int = GENERATIONS, popsize: int = POPSIZE,
                   seed: int = 0, workers: int | None = None, scheduler: str | None = None,
                   checkpoint: str | Path | None = None, resume: bool = False,
                   progress: bool | None = None, *, params: ContactParams | None = None,
                   weights=WEIGHTS, bounds: FeetBounds | None = None,
                   target: dict[str, np.ndarray] | None = None,
                   evaluator: Evaluator | None = None) -> FeetCalibration:
    """Fit the 20 sole ordinates with a GA (pymoo, seeded) to the motion-consistent reactions.

    generations × popsize evaluations (default 100 × 100, ≈ 0.5 ms each); workers / scheduler:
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
