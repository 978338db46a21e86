"""A single planar leg (thigh, shank, foot) built from six-marker data, Winter-style.

The segment definitions follow GaitAnalysisToolKit's ``leg2d.m`` (Winter 2005, Biomechanics and
Motor Control of Human Movement): markers greater trochanter (GTRO), lateral epicondyle (LEK),
lateral malleolus (LM), heel (HEE) and fifth metatarsal head (MT5), optionally the shoulder (SHO).

- thigh: GTRO → LEK, the base segment with its origin at the hip = GTRO marker;
- shank: LEK → LM, its proximal joint (the knee) at LEK;
- foot: its axis is the heel → MT5 line (not ankle → toe), its joint (the ankle) at LM, which lies
  off that axis; the centre of mass is on the axis, at the table's fraction from the heel.

Centre-of-mass fractions are along the line from the proximal to the distal marker, radii of
gyration are fractions of the mean marker-to-marker length, masses fractions of body mass (default
Dempster via Winter's Table 4.1: "Thigh", "Leg", "Foot"). Coordinates as everywhere in gaitfd
(segments.py): z = (hip x, hip y, thigh angle, knee, ankle), angles CCW, 0 = thigh and shank
hanging along −y and the heel → MT5 line along +x; knee flexion and ankle plantarflexion are
negative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .anthropometry import SegmentFractions, dempster_winter
from .segments import GRAVITY, Model

LEG_SEGMENTS = ("thigh", "shank", "foot")
LEG_COORDINATES = ("x", "y", "thigh", "knee", "ankle")
LEG_MARKERS = ("GTRO", "LEK", "LM", "HEE", "MT5")
TABLE_NAMES = {"thigh": "Thigh", "shank": "Leg", "foot": "Foot"}


@dataclass(frozen=True)
class LegGeometry:
    """Segment geometry of the leg (m): thigh GTRO–LEK and shank LEK–LM lengths, foot heel–MT5
    length, and the heel in the foot frame (origin at the ankle = LM, x̄ along heel → MT5)."""

    thigh: float
    shank: float
    foot: float
    heel: tuple[float, float]


def leg_model(mass_kg: float, thigh_m: float, shank_m: float, foot_m: float,
              heel: tuple[float, float], fractions: Mapping[str, SegmentFractions] | None = None,
              gravity: float = GRAVITY, name: str = "leg2d") -> Model:
    """The 3-segment leg Model (thigh = base, origin at the hip; shank; foot).

    ``thigh_m``, ``shank_m``: joint-to-joint lengths (hip → knee, knee → ankle); ``foot_m`` the
    heel → MT5 length and ``heel`` (2,) the heel in the foot frame (from the ankle, x̄ along the
    heel → MT5 line, m). ``fractions``: {"thigh", "shank", "foot"} → SegmentFractions, default
    Dempster/Winter. Points: hip, knee, ankle, heel, toe (= MT5); markers: GTRO, LEK, LM, HEE, MT5.
    """
    table = dempster_winter()
    frac = {k: table[v] for k, v in TABLE_NAMES.items()}
    if fractions is not None:
        unknown = set(fractions) - set(LEG_SEGMENTS)
        if unknown:
            raise ValueError(f"fractions: unknown segments {sorted(unknown)}; use {LEG_SEGMENTS}")
        frac.update(fractions)
    heel = np.asarray(heel, dtype=float).reshape(2)
    toe = heel + (foot_m, 0.0)
    mass = np.array([frac[s].mass for s in LEG_SEGMENTS]) * mass_kg
    lengths = np.array([thigh_m, shank_m, foot_m], dtype=float)
    com = np.array([
        (0.0, -frac["thigh"].com * thigh_m),
        (0.0, -frac["shank"].com * shank_m),
        heel + (frac["foot"].com * foot_m, 0.0),
    ])
    inertia = mass * (np.array([frac[s].rg for s in LEG_SEGMENTS]) * lengths) ** 2
    joint = np.array([(0.0, 0.0), (0.0, -thigh_m), (0.0, -shank_m)])
    tip = np.array([(0.0, -thigh_m), (0.0, -shank_m), toe])
    pts = (("hip", 0, (0.0, 0.0)), ("knee", 1, (0.0, 0.0)), ("ankle", 2, (0.0, 0.0)),
           ("heel", 2, heel), ("toe", 2, toe))
    mk = (("GTRO", 0, (0.0, 0.0)), ("LEK", 1, (0.0, 0.0)), ("LM", 2, (0.0, 0.0)),
          ("HEE", 2, heel), ("MT5", 2, toe))
    return Model(
        name=name, segment_names=LEG_SEGMENTS, coord_names=LEG_COORDINATES,
        parent=np.array([-1, 0, 1]), joint=joint, mass=mass, com=com, inertia=inertia, tip=tip,
        point_names=tuple(p[0] for p in pts), point_seg=np.array([p[1] for p in pts]),
        point_local=np.array([p[2] for p in pts], dtype=float),
        marker_names=tuple(m[0] for m in mk), marker_seg=np.array([m[1] for m in mk]),
        marker_local=np.array([m[2] for m in mk], dtype=float),
        feet={"r": 2}, gravity=gravity,
    )


def _xy(markers: Mapping[str, np.ndarray], key: str) -> np.ndarray:
    a = np.asarray(markers[key], dtype=float)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"marker {key}: shape {a.shape}, expected (n, 2)")
    return a


def _mean_distance(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(np.linalg.norm(b - a, axis=1)))


def leg_geometry_from_markers(markers: Mapping[str, np.ndarray]) -> LegGeometry:
    """Mean segment geometry over the frames of ``markers`` {name: (n, 2) m} (leg2d uses the mean
    marker-to-marker lengths); the heel is the mean of HEE − LM in the heel → MT5 frame."""
    gtro, lek, lm, hee, mt5 = (_xy(markers, k) for k in LEG_MARKERS)
    u = mt5 - hee
    th = np.arctan2(u[:, 1], u[:, 0])
    r = hee - lm
    c, s = np.cos(th), np.sin(th)
    heel = (float(np.mean(c * r[:, 0] + s * r[:, 1])), float(np.mean(-s * r[:, 0] + c * r[:, 1])))
    return LegGeometry(thigh=_mean_distance(gtro, lek), shank=_mean_distance(lek, lm),
                       foot=_mean_distance(hee, mt5), heel=heel)


def line_angle(p, q, pd=None, qd=None, pdd=None, qdd=None):
    """Angle (rad, unwrapped, atan2 of q − p) of the line p → q ((n, 2) each) and, given the
    marker velocities and accelerations, its analytic first and second time derivatives (leg2d's
    formulas). Returns (angle, rate, acceleration); the derivatives are None when not given."""
    r = np.asarray(q, dtype=float) - np.asarray(p, dtype=float)
    ang = np.unwrap(np.arctan2(r[:, 1], r[:, 0]))
    if pd is None or qd is None:
        return ang, None, None
    rd = np.asarray(qd, dtype=float) - np.asarray(pd, dtype=float)
    r2 = r[:, 0] ** 2 + r[:, 1] ** 2
    cross = r[:, 0] * rd[:, 1] - r[:, 1] * rd[:, 0]
    rate = cross / r2
    if pdd is None or qdd is None:
        return ang, rate, None
    rdd = np.asarray(qdd, dtype=float) - np.asarray(pdd, dtype=float)
    dot = r[:, 0] * rd[:, 0] + r[:, 1] * rd[:, 1]
    acc = (r[:, 0] * rdd[:, 1] - r[:, 1] * rdd[:, 0]) / r2 - 2.0 * cross * dot / r2**2
    return ang, rate, acc


def leg_kinematics_from_markers(pos: Mapping[str, np.ndarray],
                                vel: Mapping[str, np.ndarray] | None = None,
                                acc: Mapping[str, np.ndarray] | None = None):
    """Coordinates z, ż, z̈ (n, 5) of :func:`leg_model` from (filtered) marker trajectories.

    ``pos``, ``vel``, ``acc``: {GTRO, LEK, LM, HEE, MT5: (n, 2)} in m, m/s, m/s² (however the
    caller differentiated them). The hip is the GTRO marker; the segment angles are those of the
    lines GTRO → LEK and LEK → LM (+ π/2, so that hanging along −y is 0) and heel → MT5, with
    leg2d's analytic derivatives. ż is None without ``vel``, z̈ None without ``vel`` and ``acc``.
    """
    if vel is None:
        acc = None
    sources = [src for src in (pos, vel, acc) if src is not None]
    lines = (("GTRO", "LEK", np.pi / 2), ("LEK", "LM", np.pi / 2), ("HEE", "MT5", 0.0))
    absolute = []                       # per segment: (angle, rate, acceleration)
    for a, b, offset in lines:
        args = [arr for src in sources for arr in (_xy(src, a), _xy(src, b))]
        ang, rate, ac = line_angle(*args)
        absolute.append((ang + offset, rate, ac))
    out = []
    for k, src in enumerate(sources):
        th = [seg[k] for seg in absolute]
        out.append(np.column_stack([_xy(src, "GTRO"), th[0], th[1] - th[0], th[2] - th[1]]))
    out += [None] * (3 - len(out))
    return tuple(out)
