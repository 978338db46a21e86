"""The shipped plug-in-gait map's hip centres: the lab's own hip centre (virtual RHJC, or the
proximal end of Plug-in Gait's femur bone RFEP) when the trial has it, else Harrington's."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitfd.io.data import MarkerData
from gaitfd.model.hip_centre import harrington_hip
from gaitfd.model.landmarks import motion_landmarks, static_landmarks
from gaitfd.model.markers import load_marker_map, resolve_marker_map

PELVIS = {"RASI": [0.10, 1.00, 0.12], "LASI": [0.10, 1.00, -0.12],
          "RPSI": [-0.06, 1.02, 0.05], "LPSI": [-0.06, 1.02, -0.05]}
LEGS = {f"{s}{k}": np.array(v) * [1, 1, sgn] for s, sgn in (("R", 1), ("L", -1)) for k, v in
        (("KNE", [0.05, 0.52, 0.14]), ("ANK", [0.03, 0.08, 0.11]), ("HEE", [-0.03, 0.04, 0.09]),
         ("TOE", [0.17, 0.03, 0.09]), ("THI", [0.07, 0.75, 0.15]))}
# Plug-in Gait's femur bone: origin at the knee centre, proximal end at the hip centre
BONES = {"RFEP": [0.045, 0.905, 0.08], "LFEP": [0.045, 0.905, -0.08]}


def md(points: dict, n: int = 3, dx: float = 0.0) -> MarkerData:
    xyz = np.stack([np.broadcast_to(np.asarray(v, float) + [dx, 0, 0], (n, 3)) for v in points.values()], axis=1)
    return MarkerData(np.arange(n) / 100.0, tuple(points), xyz.copy(), 100.0, Path("trial.c3d"))


def test_plug_in_gait_uses_the_femur_bone_hip_centre_and_carries_it_with_the_pelvis():
    mmap = load_marker_map("plug-in-gait")
    static, motion = md({**PELVIS, **LEGS, **BONES}), md({**PELVIS, **LEGS}, dx=0.5)
    res, _ = resolve_marker_map(mmap, static, motion)
    assert res.landmarks["r_hip"].static == {"mid": ["RFEP"]}
    assert res.landmarks["l_hip"].clusters == (("RASI", "LASI", "RPSI", "LPSI"),)
    lm = static_landmarks(res, static)
    np.testing.assert_allclose(lm["r_hip"], BONES["RFEP"])
    # the motion has no bones: the centre rides on the pelvis markers (walked 0.5 m forward)
    np.testing.assert_allclose(motion_landmarks(res, static, motion, lm)["l_hip"][1], [0.545, 0.905, -0.08], atol=1e-9)


def test_plug_in_gait_without_virtual_centres_falls_back_to_harrington():
    mmap = load_marker_map("plug-in-gait")
    data = md({**PELVIS, **LEGS})
    res, _ = resolve_marker_map(mmap, data, data)
    assert res.landmarks["r_hip"].static["method"] == "harrington"
    lm = static_landmarks(res, data)
    back = 0.5 * (np.array(PELVIS["RPSI"]) + PELVIS["LPSI"])
    np.testing.assert_allclose(lm["r_hip"], harrington_hip(np.array(PELVIS["RASI"]), np.array(PELVIS["LASI"]), back, "r"))
