"""The subject's 12-segment model from a static trial: segment lengths and joint-centre offsets from
the marker map's landmarks, inertial parameters from de Leva (1996) scaled by body mass."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..io.data import MarkerData
from .human import HumanGeometry, build_human
from .markers import MarkerMap, static_landmarks
from .segments import Model

HAND_FRACTION = 0.35  # hand length (wrist → MET3) as a fraction of the forearm; no hand markers


def _sag(p):
    return np.array([p[0], p[1]])


def subject_geometry(lm: dict[str, np.ndarray], ground_y: float, height_m: float | None = None,
                     motion_lm: dict[str, np.ndarray] | None = None) -> HumanGeometry:
    """Geometry from landmarks, m. With ``motion_lm`` (name → (n, 3) trajectories), joint-to-joint
    lengths are their median 3D distances over the motion and the trunk/head geometry its median
    sagittal layout (a static pose with abducted arms raises the acromions); otherwise everything comes
    from the static landmarks ``lm`` (name → (3,)). The feet always come from the static pose: there
    the foot frame is horizontal and the sole lies on the ground line y = ground_y."""
    fallback = HumanGeometry.from_height(height_m or 1.75)
    src = motion_lm if motion_lm is not None else {k: v[None, :] for k, v in lm.items()}

    def dist(a, b, default):
        if a in src and b in src:
            d = np.linalg.norm(src[a] - src[b], axis=-1)
            d = d[np.isfinite(d)]
            if d.size:
                return float(np.median(d))
        return default

    if "r_hip" not in lm or "l_hip" not in lm:
        raise UserError("marker map", "the hip landmarks r_hip and l_hip are required", "add them to the map")
    hip = 0.5 * (src["r_hip"][:, :2] + src["l_hip"][:, :2])
    neck = src["neck"][:, :2] if "neck" in src else hip + np.array(fallback.neck)
    axis = neck - hip
    L_trunk = float(np.nanmedian(np.linalg.norm(axis, axis=1)))
    ang = np.arctan2(-axis[:, 0], axis[:, 1])  # trunk frame: y along hip → neck
    c, s = np.cos(ang), np.sin(ang)

    def to_trunk(p):
        d = p - hip
        return np.nanmedian(np.c_[c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=0)

    shoulders = [src[k][:, :2] for k in ("r_shoulder", "l_shoulder") if k in src]
    shoulder = tuple(float(v) for v in to_trunk(np.mean(shoulders, axis=0))) if shoulders else (0.0, L_trunk)
    head = dist("head_top", "neck", fallback.head_length)

    def mean_sides(a, b, default):
        vals = [dist(f"{s}_{a}", f"{s}_{b}", np.nan) for s in "rl"]
        vals = [v for v in vals if np.isfinite(v)]
        return float(np.mean(vals)) if vals else default

    thigh = mean_sides("hip", "knee", fallback.thigh)
    shank = mean_sides("knee", "ankle", fallback.shank)
    upper_arm = mean_sides("shoulder", "elbow", fallback.upper_arm)
    forearm = mean_sides("elbow", "wrist", fallback.forearm)

    heels, toes = [], []
    for s in "rl":
        if all(f"{s}_{k}" in lm for k in ("ankle", "heel", "toe")):
            a = _sag(lm[f"{s}_ankle"])
            heels.append((lm[f"{s}_heel"][0] - a[0], ground_y - a[1]))
            toes.append((lm[f"{s}_toe"][0] - a[0], ground_y - a[1]))
    heel = tuple(np.mean(heels, axis=0)) if heels else fallback.heel
    toe = tuple(np.mean(toes, axis=0)) if toes else fallback.toe
    return HumanGeometry(
        neck=(0.0, L_trunk), shoulder=shoulder, head_length=head, upper_arm=upper_arm,
        forearm=forearm, hand=HAND_FRACTION * forearm, thigh=thigh, shank=shank,
        heel=(float(heel[0]), float(heel[1])), toe=(float(toe[0]), float(toe[1])),
    )


def build_subject_model(mmap: MarkerMap, static: MarkerData, mass_kg: float, sex: str = "male",
                        ground_y: float = 0.0, height_m: float | None = None, name: str = "subject",
                        motion_lm: dict[str, np.ndarray] | None = None) -> tuple[Model, HumanGeometry]:
    """The scaled 12-segment model of a subject (markers are attached later, by IK calibration)."""
    lm = static_landmarks(mmap, static)
    geom = subject_geometry(lm, ground_y, height_m, motion_lm)
    for key in ("thigh", "shank", "upper_arm", "forearm", "head_length"):
        v = getattr(geom, key)
        if not (0.05 < v < 1.0):
            raise UserError(str(static.source or "static trial"), f"{key} length {v:.3f} m is implausible",
                            "check the marker map's landmarks")
    return build_human(geom, mass_kg, sex, name=name), geom


def foot_landmark_locals(lm: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Heel and toe landmarks in the foot frame (2,) m: the foot frame is horizontal in the static
    pose, with its origin at the ankle joint centre."""
    out = {}
    for s in "rl":
        for k in ("heel", "toe"):
            if f"{s}_{k}" in lm and f"{s}_ankle" in lm:
                out[f"{s}_{k}"] = _sag(lm[f"{s}_{k}"]) - _sag(lm[f"{s}_ankle"])
    return out
