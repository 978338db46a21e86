"""Scaling: the subject's segment lengths and joint offsets from synthetic landmarks placed by the
forward kinematics of a model of known, deliberately non-standard geometry."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitfd.model.human import HumanGeometry, build_human, standing_state
from gaitfd.model.kinematics import points_world
from gaitfd.model.scaling import HAND_FRACTION, foot_landmark_locals, subject_geometry

# not the proportions of any stature: every length differs from HumanGeometry.from_height's
GEOM = HumanGeometry(neck=(0.0, 0.55), shoulder=(0.03, 0.49), head_length=0.21, upper_arm=0.31,
                     forearm=0.27, hand=HAND_FRACTION * 0.27, thigh=0.47, shank=0.39,
                     heel=(-0.06, -0.085), toe=(0.19, -0.085))
TRUE = build_human(GEOM, 70.0, name="true")
LATERAL = {"r": 0.09, "l": -0.09}      # z of the right / left landmarks (m), any value works
POINT = {"r_hip": "hip", "l_hip": "hip", "r_shoulder": "shoulder", "l_shoulder": "shoulder"}
NAMES = ("r_hip", "l_hip", "neck", "head_top", "r_shoulder", "l_shoulder", "r_knee", "l_knee",
         "r_ankle", "l_ankle", "r_heel", "l_heel", "r_toe", "l_toe", "r_elbow", "l_elbow",
         "r_wrist", "l_wrist")


def landmarks_3d(Z: np.ndarray, noise_m: float = 0.0, seed: int = 0) -> dict[str, np.ndarray]:
    """name → (n, 3) m: the true model's points at each row of Z, with a lateral z per side."""
    rng = np.random.default_rng(seed)
    names = list(TRUE.point_names)
    out = {}
    for name in NAMES:
        j = names.index(POINT.get(name, name))
        xy = np.array([points_world(TRUE, z, [TRUE.point_seg[j]], TRUE.point_local[j])[0] for z in Z])
        side = LATERAL.get(name[0], 0.0) if name[1] == "_" else 0.0
        p = np.c_[xy, np.full(len(Z), side)]
        out[name] = p + rng.normal(0.0, noise_m, p.shape)
    return out


def static_landmarks() -> dict[str, np.ndarray]:
    """name → (3,): the standing pose, sole on the ground line y = 0."""
    return {k: v[0] for k, v in landmarks_3d(standing_state(TRUE)[None, :]).items()}


def walking_poses(n: int = 25) -> np.ndarray:
    w = np.linspace(0, 2 * np.pi, n)
    Z = np.tile(standing_state(TRUE), (n, 1))
    Z[:, 0] = np.linspace(0, 1.2, n)
    Z[:, 2] = 0.08 * np.sin(w)
    Z[:, 3:] = np.deg2rad([25, -35, 10, -25, -35, 10, 8, -20, -30, 20, -30]) * np.sin(w)[:, None]
    return Z


def check_geometry(g: HumanGeometry, atol: float):
    for key in ("head_length", "upper_arm", "forearm", "hand", "thigh", "shank"):
        assert getattr(g, key) == pytest.approx(getattr(GEOM, key), abs=atol), key
    for key in ("neck", "shoulder", "heel", "toe"):
        np.testing.assert_allclose(getattr(g, key), getattr(GEOM, key), atol=atol, err_msg=key)


def test_static_landmarks_give_the_segment_lengths():
    check_geometry(subject_geometry(static_landmarks(), ground_y=0.0), atol=1e-12)


def test_the_scaled_model_has_the_true_joint_offsets_and_points():
    g = subject_geometry(static_landmarks(), ground_y=0.0)
    model = build_human(g, 70.0)
    np.testing.assert_allclose(model.joint, TRUE.joint, atol=1e-12)
    np.testing.assert_allclose(model.tip, TRUE.tip, atol=1e-12)
    np.testing.assert_allclose(model.point_local, TRUE.point_local, atol=1e-12)
    # e.g. the knee sits one thigh length below the hip, the ankle one shank below the knee
    assert model.joint[model.seg("r_shank")][1] == pytest.approx(-0.47)
    assert model.joint[model.seg("l_foot")][1] == pytest.approx(-0.39)


def test_motion_landmarks_give_the_lengths_as_medians_over_the_motion():
    """With noisy trajectories the lengths are median 3D distances: within the noise."""
    noise = 0.002
    g = subject_geometry(static_landmarks(), 0.0, motion_lm=landmarks_3d(walking_poses(), noise, 1))
    check_geometry(g, atol=2 * noise)
    # the feet still come from the (noise-free) static pose
    np.testing.assert_allclose(g.heel, GEOM.heel, atol=1e-12)


def test_lengths_are_3d_distances():
    """Knees lateral of the hips and ankles: the thigh and shank are longer than in the plane."""
    lm = static_landmarks()
    for s in "rl":
        lm[f"{s}_knee"] = lm[f"{s}_knee"] + np.array([0.0, 0.0, 0.04 * np.sign(LATERAL[s])])
    g = subject_geometry(lm, 0.0)
    assert g.thigh == pytest.approx(np.hypot(GEOM.thigh, 0.04), abs=1e-12)
    assert g.shank == pytest.approx(np.hypot(GEOM.shank, 0.04), abs=1e-12)


def test_motion_lengths_ignore_glitches():
    """A few frames with a jumping knee marker (a swap, a reflection) do not change the medians."""
    Z = walking_poses()
    mlm = landmarks_3d(Z, 0.001, 2)
    for s in "rl":
        mlm[f"{s}_knee"][[3, 11, 19]] += np.array([0.0, 0.12, 0.0])
    g = subject_geometry(static_landmarks(), 0.0, motion_lm=mlm)
    assert g.thigh == pytest.approx(GEOM.thigh, abs=0.002)
    assert g.shank == pytest.approx(GEOM.shank, abs=0.002)


def test_static_pose_with_raised_arms_does_not_move_the_shoulders():
    """The trunk layout comes from the motion when given: abducted static arms do not matter."""
    lm = static_landmarks()
    for s in "rl":
        lm[f"{s}_shoulder"] = lm[f"{s}_shoulder"] + np.array([0.0, 0.04, 0.0])
    assert subject_geometry(lm, 0.0).shoulder[1] == pytest.approx(GEOM.shoulder[1] + 0.04)
    g = subject_geometry(lm, 0.0, motion_lm=landmarks_3d(walking_poses()))
    np.testing.assert_allclose(g.shoulder, GEOM.shoulder, atol=1e-12)


def test_missing_landmarks_fall_back_to_stature_proportions():
    lm = static_landmarks()
    for k in ("r_elbow", "l_elbow"):
        del lm[k]
    g = subject_geometry(lm, 0.0, height_m=1.62)
    fallback = HumanGeometry.from_height(1.62)
    assert g.upper_arm == pytest.approx(fallback.upper_arm)
    assert g.forearm == pytest.approx(fallback.forearm)     # elbow → wrist needs the elbow too
    assert g.thigh == pytest.approx(GEOM.thigh)


def test_a_lower_ground_line_lowers_the_sole():
    g0 = subject_geometry(static_landmarks(), ground_y=0.0)
    g = subject_geometry(static_landmarks(), ground_y=-0.01)
    assert g.heel[1] == pytest.approx(GEOM.heel[1] - 0.01)
    assert g.toe[1] == pytest.approx(GEOM.toe[1] - 0.01)
    assert dataclasses.replace(g, heel=g0.heel, toe=g0.toe) == g0


def test_foot_landmarks_in_the_foot_frame():
    loc = foot_landmark_locals(static_landmarks())
    for s in "rl":
        np.testing.assert_allclose(loc[f"{s}_heel"], GEOM.heel, atol=1e-12)
        np.testing.assert_allclose(loc[f"{s}_toe"], GEOM.toe, atol=1e-12)


def test_legs_of_different_lengths_are_warned_of():
    from gaitfd.model.scaling import asymmetry_notes

    lm = {"r_hip": [0, 1.0, 0.1], "r_knee": [0, 0.55, 0.1], "r_ankle": [0, 0.10, 0.1],
          "l_hip": [0, 1.0, -0.1], "l_knee": [0, 0.54, -0.1], "l_ankle": [0, 0.05, -0.1]}
    lm = {k: np.asarray(v, float) for k, v in lm.items()}
    # thigh 0.45 / 0.46 m (2 %): fine; shank 0.45 / 0.49 m (9 %): fine
    assert asymmetry_notes(lm, "walk.c3d") == []
    lm["l_ankle"] = np.array([0, 0.03, -0.1])  # shank 0.51 m: 12.5 % longer than the right
    (note,) = asymmetry_notes(lm, "walk.c3d")
    assert note.startswith("walk.c3d: the right and left legs differ (shank 0.450 / 0.510 m (12 %), r / l)")
