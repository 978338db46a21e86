"""Foot boundaries (Mouzo et al. 2015, Fig. 2) and the contact parameters (Table 1); feet.toml: ``gaitfd.contact.feet_toml``.

Foot frame (per foot): origin at the ankle joint centre, x̄ forward along the sole, ȳ up; it is the
foot segment's frame, horizontal in the neutral posture (see ``gaitfd.model.segments``).

Sole: a cubic spline through ``n`` (the paper: 10) points (x̄ᵢ, ȳᵢ), x̄ equally spaced from heel to
toe; the ordinates ȳᵢ are what the feet calibration optimises. Boundary condition: *natural*
(zero curvature at heel and toe). Of the usual choices it is the interpolant of least bending
energy, so it adds no curl of its own at the ends whatever ordinates an optimiser proposes
(not-a-knot extrapolates the end cubics and can hook the heel or toe).

Foot region (what penetrates the ground): the area above the sole, closed by vertical sides at the
heel and toe ends and a top edge at the ankle level (ȳ = 0, or 1 cm above the highest sole sample
if the sole reaches above the ankle). For the contact kernels the sole is sampled once at
``ContactParams.n_sole_points`` points equally spaced in x̄; the polygon (sole heel → toe, then the
two top corners toe → heel: counter-clockwise) is clipped exactly against the ground, see
``gaitfd.contact.volumetric``.

Toes (beyond the paper; ``toe_m`` > 0): where the sole ends at the metatarsal heads, a toe plate
``toe_m`` long hinged at the sole's end, whose angle follows the foot's by ``toe_ratio`` when the
foot plantarflexes (``gaitfd.contact.toe``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline

from gaitfd.model.segments import Model

from .toe import toe_plate

N_KNOTS = 10            # spline points per foot (the paper's choice)
N_PARAMS = 6            # the kernels' contact parameters: ContactParams.as_array()
OPTIONAL_PARAMS = ("stiction_m",)   # feet.toml [contact] keys that may be left out (→ default)
TOE_KEYS = ("toe_m", "toe_ratio", "toe_angle_rad")   # optional per foot in feet.toml (→ no toe)
FRICTION_LAWS = {"viscous": 0.0, "stick-slip": 1e-3}   # --friction choice → stiction_m (m)
SIDES = ("r", "l")      # row order of every per-foot array
BC_TYPE = "natural"     # spline boundary condition (see the module docstring)


# --------------------------------------------------------------------------------------------
# the sole spline
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class FootShape:
    """One foot's sole in its foot frame.

    x (n,) m strictly increasing (equally spaced heel → toe for the defaults), y (n,) m the
    ordinates ȳᵢ; coefs (4, n − 1) the spline's piecewise-polynomial coefficients (scipy ``PPoly``
    layout: on [xᵢ, xᵢ₊₁], s(x̄) = Σₖ coefs[k, i] (x̄ − xᵢ)^(3 − k)), computed here, read-only.
    toe_m m the toe plate's length beyond the sole's end (0: none, the foot ends there);
    toe_ratio (−, 0–1) how much of the foot's plantarflexion the toe follows (1: rigid, 0: stays
    flat on the ground); toe_angle_rad the toe's direction in the foot frame (the heel–toe line's
    angle: the toe lies flat when the foot does; ``gaitfd.contact.toe``).
    """

    x: np.ndarray
    y: np.ndarray
    toe_m: float = 0.0
    toe_ratio: float = 1.0
    toe_angle_rad: float = 0.0
    coefs: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        x = np.array(self.x, dtype=np.float64).ravel()
        y = np.array(self.y, dtype=np.float64).ravel()
        if x.size < 4:
            raise ValueError(f"FootShape.x: {x.size} points, need at least 4")
        if y.shape != x.shape:
            raise ValueError(f"FootShape.y: {y.size} ordinates for {x.size} abscissae")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("FootShape: x and y must be finite")
        if np.any(np.diff(x) <= 0):
            raise ValueError("FootShape.x must be strictly increasing (heel → toe)")
        for name in TOE_KEYS:
            problem = _toe_problem(name, getattr(self, name))
            if problem:
                raise ValueError(f"FootShape.{name}: {problem}")
            object.__setattr__(self, name, float(getattr(self, name)))
        coefs = np.ascontiguousarray(CubicSpline(x, y, bc_type=BC_TYPE).c)
        for name, a in (("x", x), ("y", y), ("coefs", coefs)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __eq__(self, other):
        if not isinstance(other, FootShape):
            return NotImplemented
        return (np.array_equal(self.x, other.x) and np.array_equal(self.y, other.y)
                and all(getattr(self, k) == getattr(other, k) for k in TOE_KEYS))

    __hash__ = None

    @property
    def length(self) -> float:
        """Heel-to-toe length along x̄ (m)."""
        return float(self.x[-1] - self.x[0])

    def with_ordinates(self, y) -> "FootShape":
        """The same abscissae and toe with new ordinates (the calibration's design variables)."""
        return FootShape(self.x, y, self.toe_m, self.toe_ratio, self.toe_angle_rad)

    def __call__(self, xq) -> np.ndarray:
        """ȳ (m) of the sole at x̄ = xq (array-like; linear extension of the end cubics beyond)."""
        xq = np.asarray(xq, dtype=np.float64)
        out = np.empty(xq.size)
        _spline_eval_many(self.x, self.coefs, xq.ravel(), out)
        return out.reshape(xq.shape)

    def sole(self, n: int) -> np.ndarray:
        """(n, 2) m: the sole sampled at n points equally spaced in x̄, heel to toe."""
        xs = np.linspace(self.x[0], self.x[-1], int(n))
        return np.column_stack([xs, self(xs)])

    def polygon(self, n: int) -> np.ndarray:
        """(n + 2, 2) m: the foot region as a counter-clockwise polygon (sole, toe top, heel top)."""
        sole = self.sole(n)
        top = max(0.0, float(sole[:, 1].max()) + 0.01)
        return np.vstack([sole, [[self.x[-1], top], [self.x[0], top]]])

    def toe_polygon(self) -> np.ndarray:
        """(4, 2) m the toe plate in its own frame (origin at the hinge; zeros when no toe)."""
        return toe_plate(self.toe_m)

    def hinge(self) -> np.ndarray:
        """(4,) the toe's hinge [x̄ m, ȳ m, β = toe_angle_rad, κ = toe_ratio] (``gaitfd.contact.toe``)."""
        return np.array([self.x[-1], self.y[-1], self.toe_angle_rad, self.toe_ratio])


def _toe_problem(name: str, v) -> str:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        return f"must be a number, got {v!r}"
    if not math.isfinite(v):
        return f"must be finite, got {v}"
    if name == "toe_m" and not 0.0 <= v <= 0.2:
        return f"must be in 0..0.2 m, got {v}"
    if name == "toe_ratio" and not 0.0 <= v <= 1.0:
        return f"must be in 0..1, got {v}"
    if name == "toe_angle_rad" and not abs(v) <= 0.5:
        return f"must be within ±0.5 rad, got {v}"
    return ""


@njit(cache=True)
def _spline_eval(breaks, coefs, xq):
    """Sole ordinate (m) at x̄ = xq for a PPoly-layout cubic (breaks (n,), coefs (4, n − 1))."""
    n = breaks.shape[0]
    i = np.searchsorted(breaks, xq, side="right") - 1
    if i < 0:
        i = 0
    elif i > n - 2:
        i = n - 2
    d = xq - breaks[i]
    return ((coefs[0, i] * d + coefs[1, i]) * d + coefs[2, i]) * d + coefs[3, i]


@njit(cache=True)
def _spline_eval_many(breaks, coefs, xq, out):
    for j in range(xq.shape[0]):
        out[j] = _spline_eval(breaks, coefs, xq[j])


# --------------------------------------------------------------------------------------------
# parameters and the pair of feet
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ContactParams:
    """Volumetric contact law f_n = k_h V^h + a_h V v_cn, f_t = −μ_f atan(v_ct / v_s) f_n.

    k_h N/m^(3h) hyper-volumetric pseudo-stiffness; h (−) exponent; a_h N·s/m⁴ (foundation
    stiffness × damping: a_h V v_cn is in N); mu_f (−) asymptotic friction coefficient (the friction
    coefficient tends to μ_f·π/2 at high sliding speed); v_s m/s friction shape velocity. Values:
    Mouzo et al. 2015, Table 1. V = area × 1 m (planar model). n_sole_points: sole samples per foot.
    stiction_m m: the stick-slip bristle's deflection at full friction (``gaitfd.contact.friction``;
    same sliding limit μ_f·π/2 and slope μ_f f_n / v_s); 0 (default) gives the paper's viscous law.
    """

    k_h: float = 1e5
    h: float = 0.79
    a_h: float = 2e6
    mu_f: float = 0.34
    v_s: float = 0.034
    stiction_m: float = 0.0
    n_sole_points: int = 50

    def __post_init__(self):
        for f in fields(self):
            problem = _param_problem(f.name, getattr(self, f.name))
            if problem:
                raise ValueError(f"ContactParams.{f.name}: {problem}")
        for f in fields(self):
            if f.name != "n_sole_points":
                object.__setattr__(self, f.name, float(getattr(self, f.name)))

    def as_array(self) -> np.ndarray:
        """(N_PARAMS,) [k_h, h, a_h, mu_f, v_s, stiction_m] as the kernels take them."""
        return np.array([self.k_h, self.h, self.a_h, self.mu_f, self.v_s, self.stiction_m],
                        dtype=np.float64)


def _param_problem(name: str, v) -> str:
    """'' if v is a valid value for ContactParams.name, else what is wrong."""
    if name == "n_sole_points":
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            return f"must be an integer, got {v!r}"
        return "" if 4 <= v <= 2000 else f"must be in 4..2000, got {v}"
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        return f"must be a number, got {v!r}"
    if not math.isfinite(v):
        return f"must be finite, got {v}"
    if name in ("k_h", "h", "v_s") and not v > 0:
        return f"must be > 0, got {v}"
    if name in ("a_h", "mu_f", "stiction_m") and v < 0:
        return f"must be >= 0, got {v}"
    return ""


@dataclass(frozen=True)
class Feet:
    """Both feet's soles (right ``r``, left ``l``, each in its own foot frame) + the contact law."""

    r: FootShape
    l: FootShape  # noqa: E741 (the side's name)
    params: ContactParams = ContactParams()

    def shape(self, side: str) -> FootShape:
        if side not in SIDES:
            raise ValueError(f"side must be 'r' or 'l', got {side!r}")
        return self.r if side == "r" else self.l


class FeetArrays(NamedTuple):
    """What the numba kernels take (row 0 = right foot, row 1 = left foot).

    seg (2,) int64 foot segment indices; poly (2, npoly, 2) m the foot regions as CCW polygons in
    the foot frames (npoly = n_sole_points + 2); params (N_PARAMS,) ``ContactParams.as_array``;
    toe (2, 4, 2) m the toe plates in their frames (zeros: no toe), hinge (2, 4) their hinges
    (``FootShape.hinge``).
    """

    seg: np.ndarray
    poly: np.ndarray
    params: np.ndarray
    toe: np.ndarray
    hinge: np.ndarray


def feet_arrays(model: Model, feet: Feet) -> FeetArrays:
    """Sample both soles once into the kernels' flat arrays (the kernels never see a spline)."""
    if not isinstance(feet, Feet):
        raise TypeError(f"feet: expected Feet, got {type(feet).__name__}")
    try:
        seg = np.array([model.feet[s] for s in SIDES], dtype=np.int64)
    except KeyError:
        raise ValueError(f"model {model.name!r} has no feet {{'r': seg, 'l': seg}}") from None
    n = feet.params.n_sole_points
    poly = np.ascontiguousarray(np.stack([feet.shape(s).polygon(n) for s in SIDES]))
    toe = np.ascontiguousarray(np.stack([feet.shape(s).toe_polygon() for s in SIDES]))
    hinge = np.ascontiguousarray(np.stack([feet.shape(s).hinge() for s in SIDES]))
    return FeetArrays(seg, poly, feet.params.as_array(), toe, hinge)


@dataclass(frozen=True)
class SoleEnds:
    """What the walk says about one sole's ends (beyond the paper; ``Subject.sole_ends``).

    toe_m m, toe_ratio, toe_angle_rad: the toe plate (``gaitfd.contact.toe``; toe_m 0: none); heel_raise_m m,
    heel_length_m m: the heel's rounding (``gaitfd.contact.sole_height.heels_from_strikes``): the
    sole rises above the heel–toe line by heel_raise_m·(1 − s/heel_length_m)² over the heel_length_m
    from its heel end (s: distance from the heel end along x̄)."""

    toe_m: float = 0.0
    toe_ratio: float = 1.0
    toe_angle_rad: float = 0.0
    heel_raise_m: float = 0.0
    heel_length_m: float = 0.0

    def describe(self) -> str:
        """One line: the toe and the heel's rounding (or 'as the static pose made it')."""
        parts = ([f"a toe {100 * self.toe_m:.1f} cm long following {self.toe_ratio:.2f} of its "
                  "plantarflexion"] if self.toe_m > 0 else []) + \
                ([f"a heel rounded {1000 * self.heel_raise_m:.0f} mm over {1000 * self.heel_length_m:.0f} mm"]
                 if self.heel_raise_m > 0 else [])
        return ", ".join(parts) or "as the static pose made it"

    def heel_profile(self, s) -> np.ndarray:
        """The heel's rise (m) above the heel–toe line at s (m) from the heel end."""
        s = np.asarray(s, float)
        if not (self.heel_raise_m > 0 and self.heel_length_m > 0):
            return np.zeros_like(s)
        return self.heel_raise_m * np.clip(1.0 - s / self.heel_length_m, 0.0, None) ** 2


def heel_toe_line(model: Model, side: str) -> tuple[np.ndarray, np.ndarray]:
    """(heel, toe) (2,) m each: the model's heel and toe points in the foot frame."""
    names = list(model.point_names)
    try:
        ih, it = names.index(f"{side}_heel"), names.index(f"{side}_toe")
    except ValueError:
        raise ValueError(f"model {model.name!r} has no points {side}_heel / {side}_toe") from None
    seg = model.feet[side]
    if model.point_seg[ih] != seg or model.point_seg[it] != seg:
        raise ValueError(f"{side}_heel / {side}_toe are not points of the {side} foot segment")
    return np.array(model.point_local[ih], float), np.array(model.point_local[it], float)


def nominal_sole(model: Model, side: str, ends: SoleEnds = SoleEnds()) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) (N_KNOTS,) m: the knots equally spaced from the heel to the toe point on the heel–toe
    line, raised by the heel's rounding of ``ends``."""
    heel, tip = heel_toe_line(model, side)
    x = np.linspace(heel[0], tip[0], N_KNOTS)
    y = np.interp(x, [heel[0], tip[0]], [heel[1], tip[1]]) + ends.heel_profile(x - x[0])
    return x, y


def default_foot_shape(model: Model, side: str, rounding_m: float = 0.005,
                       ends: SoleEnds = SoleEnds()) -> FootShape:
    """A sensible uncalibrated sole from the model's heel and toe points.

    10 points equally spaced from the heel to the toe point; flat at the heel/toe height (linear
    between them), curling up smoothly at both ends: ȳᵢ += rounding_m·uᵢ⁸ with u from −1 (heel) to
    +1 (toe), i.e. 5 mm at the extreme points, 0.7 mm at the next ones, < 0.05 mm in the middle.
    ends: the walk's toe and heel rounding (``SoleEnds``; default none): where the heel's rounding
    rises above the curl, it is taken instead; with a toe the front end does not curl up (the toe
    carries on from it, hinged on the line).
    """
    if side not in SIDES:
        raise ValueError(f"side must be 'r' or 'l', got {side!r}")
    x, line = nominal_sole(model, side)
    u = np.linspace(-1.0, 1.0, N_KNOTS)
    if ends.toe_m > 0:
        u = np.minimum(u, 0.0)
    y = line + np.maximum(rounding_m * u ** 8, ends.heel_profile(x - x[0]))
    return FootShape(x, y, ends.toe_m, ends.toe_ratio, ends.toe_angle_rad)


def default_feet(model: Model, params: ContactParams | None = None, ends: dict | None = None) -> Feet:
    """Both default soles (``default_foot_shape``) with Table 1's contact parameters; ends:
    {side: ``SoleEnds``} (``Subject.sole_ends``; default none)."""
    ends = ends or {}
    return Feet(*(default_foot_shape(model, s, ends=ends.get(s, SoleEnds())) for s in SIDES),
                params if params is not None else ContactParams())
