"""The feet-calibration cost: the paper's foot-boundary pre-process (Mouzo et al. 2015, section 2).

Design variables: the 10 sole ordinates ȳᵢ of each foot (20: right ȳ₁…ȳ₁₀, then left), at fixed
abscissae x̄ᵢ equally spaced from the model's heel point to its toe point (the default sole's,
``gaitfd.contact.foot.default_foot_shape``). Bounds: around the straight heel–toe line of the
default sole (the heel and toe points' height below the ankle: the footprint of the standing
pose, foot flat on the ground, moved to the walk's foot-flat frames), raised by the heel's rounding
that the walk's heel strikes ask for (``gaitfd.contact.foot.nominal_sole``), ``below_m`` (default
``BELOW_M``) lower to ``above_m`` (``ABOVE_M``) higher. The sole may not reach more than a few
millimetres below that line (soft tissue and shoe compression), but may rise anywhere (a foot that
barely touches) up to TOP_M below the ankle.

Why such a tight lower bound: along the reference motion the rigid-foot model cannot bend the shoe,
so an unconstrained fit lowers the toe by centimetres and makes bumps to produce push-off forces at
the reference kinematics. It fits the reference better but *simulates* worse than the flat default
sole (larger tracking error, sharp heel-strike force peaks). With the physical bound the simulation
improves on the default sole instead, which is what the soles are for.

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

Weights w = (w_n, w_t, w_m) = ``WEIGHTS``. The paper scales its moment by 100 "to balance the
weight of the three components": a factor that balances moments ~100× smaller than the forces,
i.e. moments about the CoP (of order 1 N·m in 2D). About the ankle the moment is of order the
ankle–sole lever arm (≈ 0.1 m) times the force, so the balancing factor is ≈ 10 (1 N·m weighs
like 10 N: the moment as a force at that lever arm). The literal ×100 (``WEIGHTS_PAPER``) makes
the fit almost all moment, buying little moment error for much more normal-force error.

What limits the fit (the achieved RMSEs are reported in summary.json's ``feet`` entry and in
feet.toml): with Table 1's law along a captured reference motion no sole reproduces the normal
force closely (the GA is not the limit: a Powell / Nelder–Mead polish finds the same optima).
(1) The damping term a_h V v_cn acts on the reference foot velocities; (2) in mid-stance the
reference foot rotates about an almost still ankle, so the sole slides back and the friction law
pushes forward whatever the sole; (3) under stance loads a millimetre of penetration changes the
normal force by tens of newtons, finer than marker-based foot kinematics resolve.

Speed: the frames of every sample (``frame_trajectory``) are computed once per trial;
a candidate only changes the sole polygon, obtained as B·ȳ (the natural cubic spline is linear in
its ordinates: B is the spline's basis sampled at the kernels' sole points, equal to
``FootShape.polygon`` to rounding).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from gaitfd.contact.foot import N_KNOTS, SIDES, ContactParams, Feet, FootShape, SoleEnds, nominal_sole
from gaitfd.contact.toe import toe_plate
from gaitfd.contact.friction import friction_state
from gaitfd.contact.volumetric import _add_contact_forces, _contact_series
from gaitfd.model.kinematics import frame_trajectory
from gaitfd.model.segments import Model

BELOW_M = 0.003             # lower bound: this much below the default heel–toe line
ABOVE_M = 0.02              # upper bound: this much above it
TOP_M = 0.005               # … and at least this far below the ankle
WEIGHTS = (1.0, 1.0, 10.0)        # normal N, tangential N, moment about the ankle N·m
WEIGHTS_PAPER = (1.0, 1.0, 100.0)  # the paper's literal factor (see the module docstring)
COMPONENTS = ("normal", "tangential", "moment")


# --------------------------------------------------------------------------------------------
# design variables and bounds
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FeetBounds:
    """x (2, 10) m fixed abscissae per foot (rows r, l); nominal (2, 10) m the straight heel–toe
    line of the default sole, raised by the heel's rounding (``nominal_sole``); lower, upper (20,) m
    the bounds of [ȳ_r, ȳ_l]; toes (2, 3) the fixed [toe_m m, toe_ratio, toe_angle_rad] per foot
    (``gaitfd.contact.toe``; toe_m 0: none)."""

    x: np.ndarray
    nominal: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    toes: np.ndarray

    def feet(self, v, params: ContactParams | None = None) -> Feet:
        """The Feet for a design vector v (20,)."""
        y = np.asarray(v, float).reshape(2, N_KNOTS)
        return Feet(*(FootShape(self.x[f], y[f], *self.toes[f]) for f in range(2)),
                    params if params is not None else ContactParams())


def feet_bounds(model: Model, below_m: float = BELOW_M, above_m: float = ABOVE_M,
                ends: dict | None = None) -> FeetBounds:
    """Bounds of the 20 ordinates around each foot's default heel–toe line (see the module), raised
    by the heel's rounding of ends {side: ``SoleEnds``} (``Subject.sole_ends``), whose toes every
    candidate carries."""
    if not (below_m > 0 and above_m > 0):
        raise ValueError("below_m and above_m must be > 0")
    e = [(ends or {}).get(side, SoleEnds()) for side in SIDES]
    x, nominal = (np.array(a) for a in zip(*(nominal_sole(model, side, s) for side, s in zip(SIDES, e))))
    if np.any(nominal - below_m >= -TOP_M):
        raise ValueError("the sole's nominal line reaches the ankle")
    lower = (nominal - below_m).ravel()
    upper = np.minimum(nominal + above_m, -TOP_M).ravel()     # never above the ankle
    toe = np.array([(s.toe_m, s.toe_ratio, s.toe_angle_rad) for s in e], float)
    for a in (x, nominal, lower, upper, toe):
        a.setflags(write=False)
    return FeetBounds(x, nominal, lower, upper, toe)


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
def _grf_sse(parent, theta, origin, omega, vorigin, seg, poly, toe, hinge, params, target, sse):
    """sse (2, 3) := per foot Σᵢ e² of [normal, tangential, ankle moment] vs target (m, 2, 3)."""
    Q = np.zeros(parent.shape[0] + 2)
    W = np.zeros((2, 4))
    for f in range(2):
        for c in range(3):
            sse[f, c] = 0.0
    fs = friction_state()   # unused: params has no stick-slip (see FeetObjective)
    for i in range(theta.shape[0]):
        _add_contact_forces(parent, theta[i], origin[i], omega[i], vorigin[i], seg, poly, toe, hinge,
                            params, fs, Q, W)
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
        m = z.shape[0]
        if z.shape != (m, model.ndof) or zd.shape != z.shape:
            raise ValueError(f"z, zd: shapes {z.shape}, {zd.shape}, expected (m, {model.ndof})")
        target_wrench = np.asarray(target_wrench, float)
        if target_wrench.shape != (m, 2, 4):
            raise ValueError(f"target_wrench: shape {target_wrench.shape}, expected ({m}, 2, 4)")
        self.time = np.array(time_s, float)
        self.parent = np.array(model.parent)
        self.seg = np.array([model.feet[s] for s in SIDES], dtype=np.int64)
        # the paper's viscous friction: a stuck bristle has no meaning along a replayed motion
        # (whose feet slide under the model's soles); stick-slip acts in simulations only
        self.params = replace(params, stiction_m=0.0).as_array()
        self.n_sole = params.n_sole_points
        self.weights = np.array(weights, float)
        self.bounds = bounds
        self.n_var = 2 * N_KNOTS
        self.theta, self.origin, self.omega, self.vorigin = frame_trajectory(model, z, zd)
        xs, B = zip(*(_sole_basis(bounds.x[f], self.n_sole) for f in range(2)))
        self.xs, self.B = np.array(xs), np.array(B)
        self.toe = np.stack([toe_plate(bounds.toes[f, 0]) for f in range(2)])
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

    def hinges(self, v) -> np.ndarray:
        """(2, 4) the toe hinges of v (as ``FootShape.hinge``)."""
        y = np.asarray(v, float).reshape(2, N_KNOTS)
        b = self.bounds
        return np.array([[b.x[f, -1], y[f, -1], b.toes[f, 2], b.toes[f, 1]] for f in range(2)])

    def sse(self, v) -> np.ndarray:
        """(2, 3) per foot Σ e² of [normal N², tangential N², ankle moment (N·m)²]."""
        out = np.empty((2, 3))
        _grf_sse(self.parent, self.theta, self.origin, self.omega, self.vorigin, self.seg,
                 self.polygons(v), self.toe, self.hinges(v), self.params, self.target, out)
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
        _contact_series(self.parent, self.theta, self.origin, self.omega, self.vorigin, self.seg,
                    self.polygons(v), self.toe, self.hinges(v), self.params, W)
        return W

    def fingerprint(self) -> str:
        """A digest of everything the cost depends on (checkpoints refuse other problems)."""
        h = hashlib.sha256()
        for a in (self.theta, self.origin, self.omega, self.vorigin, self.target, self.B,
                  self.params, self.weights, self.bounds.lower, self.bounds.upper,
                  self.bounds.toes):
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
    bounds = bounds if bounds is not None else feet_bounds(subject.model, ends=subject.sole_ends)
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


def feet_report(objective: FeetObjective, v, body_weight_N: float) -> dict:
    """RMS errors of the ordinates v: per foot and pooled (see ``feet.FeetCalibration``)."""
    r = objective.rmse(v)
    per = {s: {"normal_N": float(r[f, 0]), "tangential_N": float(r[f, 1]),
               "moment_Nm": float(r[f, 2]), "normal_pct_bw": float(100 * r[f, 0] / body_weight_N)}
           for f, s in enumerate(SIDES)}
    pooled = np.sqrt(np.mean(r ** 2, axis=0))
    return {"per_foot": per, "grf_rmse_N": {"normal": float(pooled[0]),
                                             "tangential": float(pooled[1])},
            "moment_rmse_Nm": float(pooled[2])}
