"""The subject's 12-segment model from a static trial: segment lengths and joint-centre offsets from
the marker map's landmarks, inertial parameters from de Leva (1996) scaled by body mass."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..io.data import MarkerData
from .human import HumanGeometry, build_human
from .landmarks import legs_stature, static_landmarks
from .markers import MarkerMap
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
        d = median_length(src, a, b)
        return default if np.isnan(d) else d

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


# plausible ranges: segment / stature (Winter 2009 gives thigh 0.245, shank 0.246, hip → shoulder
# 0.288), thigh / shank, foot length (heel → toe, m) and ankle height above the sole (m)
OF_HEIGHT = {"thigh": (0.17, 0.33), "shank": (0.17, 0.33), "trunk": (0.18, 0.42)}
THIGH_OVER_SHANK = (0.65, 1.5)
TRUNK_OVER_LEG = (0.35, 0.9)
FOOT_M = (0.10, 0.35)
ANKLE_M = (0.02, 0.20)


def median_length(src: dict[str, np.ndarray], a: str, b: str) -> float:
    """Median distance (m) between landmarks ``a`` and ``b`` over the frames of ``src`` (name →
    (n, 3) or (3,)) where both are seen; NaN when either is absent or never seen."""
    if a not in src or b not in src:
        return float("nan")
    d = np.linalg.norm(np.atleast_2d(src[a]) - np.atleast_2d(src[b]), axis=-1)
    d = d[np.isfinite(d)]
    return float(np.median(d)) if d.size else float("nan")


ASYMMETRY = 0.10  # a segment whose right and left lengths differ by more than this fraction is warned of


def asymmetry_notes(lm: dict[str, np.ndarray], source: str) -> list[str]:
    """A warning (list of at most one) when a leg segment's (thigh, shank, foot) right and left
    lengths (median landmark distance over ``lm``'s frames, m) differ by more than ``ASYMMETRY`` of
    their mean: the planar model has one length per segment."""
    off = []
    for name, (a, b) in (("thigh", ("hip", "knee")), ("shank", ("knee", "ankle")), ("foot", ("heel", "toe"))):
        if not all(f"{s}_{k}" in lm for s in "rl" for k in (a, b)):
            continue
        r, l = (median_length(lm, f"{s}_{a}", f"{s}_{b}") for s in "rl")
        if abs(r - l) > ASYMMETRY * 0.5 * (r + l):
            off.append(f"{name} {r:.3f} / {l:.3f} m ({200 * abs(r - l) / (r + l):.0f} %)")
    if not off:
        return []
    return [f"{source}: the right and left legs differ ({', '.join(off)}, r / l): the model has one length "
            "per segment, their mean, so each side's landmarks sit off it (check the markers' placement and labels)"]


def check_geometry(lm: dict[str, np.ndarray], geom: HumanGeometry, ground_y: float,
                   height_m: float | None, source: str, motion_lm: dict[str, np.ndarray] | None = None) -> None:
    """Raise a ``UserError`` naming the landmark and the file when the subject's geometry is not a
    human's: segment lengths against the stature (or each other), feet (heel behind the ankle,
    ankle behind the toe, foot length, ankle above the sole) in the static pose (x forward)."""
    def bad(landmark, what, hint="check the marker map's landmarks and the marker file"):
        raise UserError(source, f"landmark {landmark}: {what}", hint)

    src = motion_lm if motion_lm is not None else {k: v[None, :] for k, v in lm.items()}

    legs = []
    for s in "rl":
        seg = {}
        for name, (a, b) in (("thigh", ("hip", "knee")), ("shank", ("knee", "ankle"))):
            if f"{s}_{a}" in src and f"{s}_{b}" in src:
                seg[name] = median_length(src, f"{s}_{a}", f"{s}_{b}")
                if height_m and not (OF_HEIGHT[name][0] <= seg[name] / height_m <= OF_HEIGHT[name][1]):
                    lo, hi = OF_HEIGHT[name]
                    bad(f"{s}_{b}", f"{name} length {seg[name]:.3f} m ({s}_{a} → {s}_{b}) is not "
                        f"{lo:.2f}–{hi:.2f} of the stature {height_m:.2f} m")
                if not (0.15 < seg[name] < 0.65):
                    bad(f"{s}_{b}", f"{name} length {seg[name]:.3f} m ({s}_{a} → {s}_{b}) is not 0.15–0.65 m")
        if len(seg) == 2:
            r = seg["thigh"] / seg["shank"]
            if not (THIGH_OVER_SHANK[0] <= r <= THIGH_OVER_SHANK[1]):
                bad(f"{s}_knee", f"thigh/shank length ratio {r:.2f} ({seg['thigh']:.3f} / {seg['shank']:.3f} m) "
                    f"is not {THIGH_OVER_SHANK[0]}–{THIGH_OVER_SHANK[1]}")
            legs.append(seg["thigh"] + seg["shank"])
    trunk = float(np.hypot(*geom.neck))
    if height_m and not (OF_HEIGHT["trunk"][0] <= trunk / height_m <= OF_HEIGHT["trunk"][1]):
        bad("neck", f"trunk length {trunk:.3f} m (hips → neck) is not {OF_HEIGHT['trunk'][0]:.2f}–"
            f"{OF_HEIGHT['trunk'][1]:.2f} of the stature {height_m:.2f} m")
    if legs and "neck" in lm and not (TRUNK_OVER_LEG[0] <= trunk / np.mean(legs) <= TRUNK_OVER_LEG[1]):
        bad("neck", f"trunk length {trunk:.3f} m (hips → neck) is not {TRUNK_OVER_LEG[0]}–{TRUNK_OVER_LEG[1]} "
            f"of the leg length {np.mean(legs):.3f} m")
    facing = "the static pose must face the walking direction (x forward)"
    for s in "rl":
        if not all(f"{s}_{k}" in lm for k in ("ankle", "heel", "toe")):
            continue
        ax, ay = lm[f"{s}_ankle"][:2]
        hx, tx = lm[f"{s}_heel"][0], lm[f"{s}_toe"][0]
        if not hx < tx:
            bad(f"{s}_heel", f"the heel is not behind the toe in the static pose (heel x {hx:.3f} m, "
                f"toe x {tx:.3f} m)", facing)
        if not (FOOT_M[0] <= tx - hx <= FOOT_M[1]):
            bad(f"{s}_toe", f"foot length {tx - hx:.3f} m ({s}_heel → {s}_toe along x) is not "
                f"{FOOT_M[0]}–{FOOT_M[1]} m", facing)
        if not hx < ax < tx:
            bad(f"{s}_ankle", f"the ankle (x {ax:.3f} m) is not between the heel ({hx:.3f}) and the toe "
                f"({tx:.3f}) in the static pose", facing)
        if not (ANKLE_M[0] <= ay - ground_y <= ANKLE_M[1]):
            bad(f"{s}_ankle", f"the ankle is {ay - ground_y:.3f} m above the ground (y = {ground_y:.3f} m) "
                f"in the static pose, not {ANKLE_M[0]}–{ANKLE_M[1]} m",
                "check the ground height and the static trial")


def build_subject_model(mmap: MarkerMap, static: MarkerData, mass_kg: float, sex: str = "male",
                        ground_y: float = 0.0, height_m: float | None = None, name: str = "subject",
                        motion_lm: dict[str, np.ndarray] | None = None,
                        static_lm: dict[str, np.ndarray] | None = None) -> tuple[Model, HumanGeometry]:
    """The scaled 12-segment model of a subject (markers are attached later, by IK calibration).
    The geometry is checked first (:func:`check_geometry`): bad landmarks are a ``UserError``."""
    lm = static_lm if static_lm is not None else static_landmarks(mmap, static, height_m)
    geom = subject_geometry(lm, ground_y, height_m, motion_lm)
    source = str(static.source or "static trial")
    check_geometry(lm, geom, ground_y, height_m, source, motion_lm)
    for key in ("thigh", "shank", "upper_arm", "forearm", "head_length"):
        v = getattr(geom, key)
        if not (0.05 < v < 1.0):
            raise UserError(source, f"{key} length {v:.3f} m is implausible", "check the marker map's landmarks")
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


def stated_height_off(height_m: float | None, info, lm: dict, notes: list, tolerance: float = 1.33) -> bool:
    """Whether the height a C3D states (``PROCESSING:Height``, as ``info`` says; not the trial
    file's) is more than ``tolerance`` × off the stature the static pose's legs give
    (:func:`~gaitfd.model.landmarks.legs_stature`; a placeholder, say 1 for 1.80 m): then a note
    says so, and the caller uses the legs' stature instead."""
    line = next((x for x in info if x.startswith("height ") and "PROCESSING:Height" in x), None)
    stature = legs_stature(lm)
    if line is None or stature is None or not height_m or 1 / tolerance <= height_m / stature <= tolerance:
        return False
    notes.append(f"{line.split(' from ')[1].split(' (')[0]} states a height of {height_m:.2f} m "
                 f"(PROCESSING:Height), but its legs give a stature of {stature:.2f} m: the stated height is "
                 "not used (set height_m in the trial file if it is right)")
    return True
