"""The paper's 12-segment, 14-DOF planar human, built from segment geometry and de Leva (1996).

Segment order (= coordinate order, segments.COORDINATES): trunk (incl. pelvis; origin at the hip
joint centre), r_thigh, r_shank, r_foot, l_thigh, l_shank, l_foot, head, r_upper_arm, r_forearm
(+hand), l_upper_arm, l_forearm (+hand).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .anthropometry import de_leva
from .segments import COORDINATES, HUMAN_PARENTS, HUMAN_SEGMENTS, Model

POINT_NAMES = (
    "hip", "neck", "head_top", "shoulder",
    "r_knee", "r_ankle", "r_heel", "r_toe", "l_knee", "l_ankle", "l_heel", "l_toe",
    "r_elbow", "r_wrist", "l_elbow", "l_wrist",
)


@dataclass(frozen=True)
class HumanGeometry:
    """Lengths and landmarks of the 12-segment human in the neutral posture (m, segment frames).

    neck, shoulder: joint positions in the trunk frame (origin = hip joint centre);
    head_length (neck → vertex); upper_arm, forearm (elbow → wrist), hand (wrist → MET3);
    thigh, shank: joint-to-joint lengths along −y;
    heel, toe: foot points in the foot frame (origin = ankle joint centre, x̄ forward along the sole).
    """

    neck: tuple[float, float]
    shoulder: tuple[float, float]
    head_length: float
    upper_arm: float
    forearm: float
    hand: float
    thigh: float
    shank: float
    heel: tuple[float, float]
    toe: tuple[float, float]

    @classmethod
    def from_height(cls, height_m: float) -> "HumanGeometry":
        """Typical proportions of stature (Winter 2009, Fig. 4.1)."""
        H = float(height_m)
        ankle_h = 0.039 * H
        foot = 0.152 * H
        return cls(
            neck=(0.0, 0.288 * H), shoulder=(0.0, 0.288 * H), head_length=0.13 * H,
            upper_arm=0.186 * H, forearm=0.146 * H, hand=0.06 * H, thigh=0.245 * H,
            shank=0.246 * H, heel=(-0.22 * foot, -ankle_h), toe=(0.78 * foot, -ankle_h),
        )


def _axial(m_frac, com_frac, rg_frac, L, mass_kg, sign):
    """Mass, local CoM (along ±y) and inertia of a segment lying along the y axis."""
    m = m_frac * mass_kg
    return m, np.array([0.0, sign * com_frac * L]), m * (rg_frac * L) ** 2


def build_human(geometry: HumanGeometry, mass_kg: float, sex: str = "male", name: str = "human",
                trunk_com: tuple[float, float] | None = None) -> Model:
    """A 12-segment Model: de Leva masses/CoM/inertias scaled by mass_kg on the given geometry."""
    g = geometry
    t = de_leva(sex)
    n = len(HUMAN_SEGMENTS)
    mass = np.zeros(n)
    com = np.zeros((n, 2))
    inertia = np.zeros(n)
    joint = np.zeros((n, 2))
    tip = np.zeros((n, 2))

    neck = np.array(g.neck)
    shoulder = np.array(g.shoulder)
    # trunk: SUPR-MIDH; its CoM is at 'com' from SUPR (≈ the shoulder level) towards the hip
    L = float(np.hypot(*shoulder))
    f = t["Trunk"]
    mass[0] = f.mass * mass_kg
    com[0] = shoulder * (1.0 - f.com) if trunk_com is None else np.array(trunk_com)
    inertia[0] = mass[0] * (f.rg * L) ** 2
    tip[0] = neck
    # head: VERT-MIDG (de Leva 'Head'), CoM measured from the vertex
    f = t["Head"]
    mass[7], c, inertia[7] = _axial(f.mass, 1.0 - f.com, f.rg, g.head_length, mass_kg, +1)
    com[7] = c
    joint[7] = neck
    tip[7] = (0.0, g.head_length)
    for side, (th, sh, ft, ua, fa) in {"r": (1, 2, 3, 8, 9), "l": (4, 5, 6, 10, 11)}.items():
        f = t["Thigh"]
        mass[th], com[th], inertia[th] = _axial(f.mass, f.com, f.rg, g.thigh, mass_kg, -1)
        tip[th] = (0.0, -g.thigh)
        f = t["Shank"]
        mass[sh], com[sh], inertia[sh] = _axial(f.mass, f.com, f.rg, g.shank, mass_kg, -1)
        joint[sh] = (0.0, -g.thigh)
        tip[sh] = (0.0, -g.shank)
        f = t["Foot"]
        heel, toe = np.array(g.heel), np.array(g.toe)
        Lf = float(np.linalg.norm(toe - heel))
        mass[ft] = f.mass * mass_kg
        com[ft] = heel + f.com * (toe - heel) + np.array([0.0, 0.5 * abs(heel[1])])
        inertia[ft] = mass[ft] * (f.rg * Lf) ** 2
        joint[ft] = (0.0, -g.shank)
        tip[ft] = toe
        f = t["Upper arm"]
        mass[ua], com[ua], inertia[ua] = _axial(f.mass, f.com, f.rg, g.upper_arm, mass_kg, -1)
        joint[ua] = shoulder
        tip[ua] = (0.0, -g.upper_arm)
        # forearm + hand lumped: parallel-axis combination of the two de Leva segments
        fa_f, h_f = t["Forearm"], t["Hand"]
        m1, c1, i1 = _axial(fa_f.mass, fa_f.com, fa_f.rg, g.forearm, mass_kg, -1)
        m2, c2, i2 = _axial(h_f.mass, h_f.com, h_f.rg, g.hand, mass_kg, -1)
        c2 = c2 + np.array([0.0, -g.forearm])
        mass[fa] = m1 + m2
        com[fa] = (m1 * c1 + m2 * c2) / (m1 + m2)
        inertia[fa] = i1 + i2 + m1 * np.sum((c1 - com[fa]) ** 2) + m2 * np.sum((c2 - com[fa]) ** 2)
        joint[fa] = (0.0, -g.upper_arm)
        tip[fa] = (0.0, -g.forearm)

    s = {k: i for i, k in enumerate(HUMAN_SEGMENTS)}
    pts = [
        ("hip", 0, (0.0, 0.0)), ("neck", 0, neck), ("head_top", 7, (0.0, g.head_length)),
        ("shoulder", 0, shoulder),
    ]
    for side in "rl":
        pts += [
            (f"{side}_knee", s[f"{side}_shank"], (0.0, 0.0)),
            (f"{side}_ankle", s[f"{side}_foot"], (0.0, 0.0)),
            (f"{side}_heel", s[f"{side}_foot"], g.heel),
            (f"{side}_toe", s[f"{side}_foot"], g.toe),
        ]
    for side in "rl":
        pts += [
            (f"{side}_elbow", s[f"{side}_forearm"], (0.0, 0.0)),
            (f"{side}_wrist", s[f"{side}_forearm"], (0.0, -g.forearm)),
        ]
    assert tuple(p[0] for p in pts) == POINT_NAMES
    return Model(
        name=name, segment_names=HUMAN_SEGMENTS, coord_names=COORDINATES,
        parent=np.array(HUMAN_PARENTS), joint=joint, mass=mass, com=com, inertia=inertia, tip=tip,
        point_names=POINT_NAMES, point_seg=np.array([p[1] for p in pts]),
        point_local=np.array([p[2] for p in pts], dtype=float),
        feet={"r": s["r_foot"], "l": s["l_foot"]},
    )


def generic_human(mass_kg: float = 72.6, height_m: float = 1.75, sex: str = "male") -> Model:
    """A human of typical proportions (no markers needed): for tests, examples and defaults."""
    return build_human(HumanGeometry.from_height(height_m), mass_kg, sex, name="generic")


def standing_state(model: Model, ground_clearance: float = 0.0) -> np.ndarray:
    """Coordinates z (ndof,) of the upright neutral posture with the lowest foot point at
    ``ground_clearance`` m above y = 0 (x = 0)."""
    z = np.zeros(model.ndof)
    from .kinematics import model_points

    pts = model_points(model, z)
    z[1] = ground_clearance - pts[:, 1].min()
    return z
