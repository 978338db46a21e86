"""The planar multibody model as data: a tree of rigid segments with revolute joints.

Conventions (documented here once, used everywhere):
- Ground frame: x forward (walking direction), y up (OpenSim's sagittal plane, seen from the
  subject's right). Every angle is positive counter-clockwise in that view (about +z, as OpenSim):
  hip flexion +, knee extension + (flexion is negative), ankle dorsiflexion +, trunk leaning
  backwards +, shoulder flexion +, elbow extension + (flexion negative).
- Coordinates z = (x, y, θ0, α1 … α_{n-1}): (x, y) is the origin of segment 0 (the base; for the
  human, the hip joint centre) in m, θ0 its absolute angle, α_i the relative angle of segment i to
  its parent (rad). Segment i ≥ 1 is driven by coordinate 2 + i.
- Every segment frame is aligned with the ground frame when all angles are zero (upright,
  neutral posture): limbs hang along −y, the trunk and head point along +y, the feet along +x.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

HUMAN_SEGMENTS = (
    "trunk", "r_thigh", "r_shank", "r_foot", "l_thigh", "l_shank", "l_foot",
    "head", "r_upper_arm", "r_forearm", "l_upper_arm", "l_forearm",
)
HUMAN_PARENTS = (-1, 0, 1, 2, 0, 4, 5, 0, 0, 8, 0, 10)
COORDINATES = (
    "x", "y", "trunk", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle",
    "neck", "r_shoulder", "r_elbow", "l_shoulder", "l_elbow",
)
GRAVITY = 9.81


@dataclass(frozen=True)
class Model:
    """Parameters of a planar tree model (immutable; arrays are read-only).

    segment_names (nseg,); coord_names (nseg + 2,); parent (nseg,) int, parent[0] = -1 and
    parent[i] < i; joint (nseg, 2) m: segment i's proximal joint in its parent's frame (row 0 unused);
    mass (nseg,) kg; com (nseg, 2) m in the segment's frame; inertia (nseg,) kg·m² about the CoM
    (sagittal axis); tip (nseg, 2) m: the segment's distal end in its own frame (for drawing);
    point_names/point_seg/point_local: the model points of the paper's RMSE (joint centres and
    segment ends); marker_names/marker_seg/marker_local: markers fixed to segments (m);
    feet: {"r": segment index, "l": segment index}; gravity m/s².
    """

    name: str
    segment_names: tuple[str, ...]
    coord_names: tuple[str, ...]
    parent: np.ndarray
    joint: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    tip: np.ndarray
    point_names: tuple[str, ...] = ()
    point_seg: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    point_local: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    marker_names: tuple[str, ...] = ()
    marker_seg: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    marker_local: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    feet: dict = field(default_factory=dict)
    gravity: float = GRAVITY

    def __post_init__(self):
        n = len(self.segment_names)
        conv = {
            "parent": (np.int64, (n,)), "joint": (np.float64, (n, 2)), "mass": (np.float64, (n,)),
            "com": (np.float64, (n, 2)), "inertia": (np.float64, (n,)), "tip": (np.float64, (n, 2)),
            "point_seg": (np.int64, None), "point_local": (np.float64, None),
            "marker_seg": (np.int64, None), "marker_local": (np.float64, None),
        }
        for key, (dtype, shape) in conv.items():
            a = np.ascontiguousarray(getattr(self, key), dtype=dtype).copy()
            if shape is not None and a.shape != shape:
                raise ValueError(f"Model.{key}: shape {a.shape}, expected {shape}")
            a.setflags(write=False)
            object.__setattr__(self, key, a)
        if len(self.coord_names) != n + 2:
            raise ValueError("Model.coord_names must have nseg + 2 entries")
        if self.parent[0] != -1 or any(not (0 <= self.parent[i] < i) for i in range(1, n)):
            raise ValueError("Model.parent must be topologically ordered with parent[0] = -1")
        if np.any(self.mass <= 0) or np.any(self.inertia <= 0):
            raise ValueError("Model: masses and inertias must be positive")

    @property
    def nseg(self) -> int:
        return len(self.segment_names)

    @property
    def ndof(self) -> int:
        return len(self.coord_names)

    @property
    def total_mass(self) -> float:
        return float(self.mass.sum())

    def seg(self, name: str) -> int:
        return self.segment_names.index(name)

    def coord(self, name: str) -> int:
        return self.coord_names.index(name)

    def replace(self, **changes) -> "Model":
        from dataclasses import replace

        return replace(self, **changes)
