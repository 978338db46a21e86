"""The soles placed by the walk's foot-flat frames (gaitfd.contact.sole_height.soles_from_stance)."""

import numpy as np
import pytest

from gaitfd.contact.sole_height import FLAT_MAX_RADPS, MIN_FLAT_S, flat_depth, soles_from_stance
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import points_world

MODEL = generic_human()


def rolling_stance(omega, lift_m=0.01, n=101, duration=0.2):
    """Both feet loaded with 600 N over `duration` s, the right foot turning about its ankle at
    omega (rad/s) in mid-stance and faster away from it (+20 rad/s per s² from there), the whole
    body lift_m above the standing pose."""
    t = np.linspace(0, duration, n)
    z = np.tile(standing_state(MODEL), (n, 1))
    z[:, 1] += lift_m
    s = t - t[n // 2]
    z[:, 2 + MODEL.feet["r"]] += omega * s + 20.0 / 3.0 * s ** 3
    fy = {"r": np.full(n, 600.0), "l": np.full(n, 600.0)}
    return t, z, fy


def sole_heights(model, z, side):
    names = list(model.point_names)
    idx = [names.index(f"{side}_heel"), names.index(f"{side}_toe")]
    local = np.array(model.point_local)[idx]
    return np.array([points_world(model, zi, model.point_seg[idx], local)[:, 1] for zi in z])


@pytest.mark.parametrize("omega", [0.3, 0.49, 0.51, 0.9])
def test_a_foot_rolling_through_its_stance_is_placed_at_the_contact_depth(omega):
    t, z, fy = rolling_stance(omega)
    model, report = soles_from_stance(MODEL, t, z, fy)
    r = report["r"]
    assert r["moved"]
    assert r["frames"] >= round(MIN_FLAT_S / (t[1] - t[0]))
    names = list(MODEL.point_names)
    heel, toe = (np.array(MODEL.point_local)[names.index(n)] for n in ("r_heel", "r_toe"))
    depth = flat_depth(600.0, float(toe[0] - heel[0]))
    assert r["depth_m"] == pytest.approx(depth)
    # in mid-stance (where the slowest and the slow frames agree) heel and toe sit at −depth
    y = sole_heights(model, z[len(t) // 2:len(t) // 2 + 1], "r")[0]
    assert y == pytest.approx([-depth, -depth], abs=3e-4)


def test_just_under_and_just_over_the_flat_rate_move_the_sole_alike():
    shifts = [soles_from_stance(MODEL, *rolling_stance(w))[1]["r"] for w in (0.49, 0.51)]
    for k in ("heel_shift_m", "toe_shift_m"):
        assert abs(shifts[0][k] - shifts[1][k]) < 2e-4
        assert abs(shifts[0][k]) > 0.009          # the body stood 10 mm up: the sole comes down


def test_a_foot_that_never_slows_is_left_as_the_static_pose_made_it():
    t, z, fy = rolling_stance(1.5 * FLAT_MAX_RADPS)
    model, report = soles_from_stance(MODEL, t, z, fy)
    assert not report["r"]["moved"] and "static pose" in report["r"]["note"]
    assert report["l"]["moved"]                   # the left foot stands still
    assert np.array_equal(sole_heights(model, z[:1], "r"), sole_heights(MODEL, z[:1], "r"))


def test_frames_facing_away_are_not_read():
    """Only the ``usable`` frames place the soles (the pipeline's: the pelvis facing the walk)."""
    t, z, fy = rolling_stance(0.3)
    usable = np.zeros(len(t), bool)
    model, report = soles_from_stance(MODEL, t, z, fy, usable=usable)
    assert not report["r"]["moved"] and not report["l"]["moved"]
    usable[len(t) // 2:] = True                   # the second half only: still 50 ms of foot-flat
    assert soles_from_stance(MODEL, t, z, fy, usable=usable)[1]["r"]["moved"]


def test_a_sole_the_walk_would_put_at_the_ankle_stays_where_the_static_put_it():
    """Frames whose IK says nothing of the soles (a turning walk seen by a planar model) once put a
    sole 136 mm up, at the ankle, and the calibration stopped with an internal error."""
    t, z, fy = rolling_stance(0.3, lift_m=-0.12)          # the body 12 cm *below* the ground
    model, report = soles_from_stance(MODEL, t, z, fy)
    assert not report["r"]["moved"] and "of the ankle" in report["r"]["note"]
    assert np.array_equal(model.point_local, MODEL.point_local)
