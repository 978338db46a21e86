"""The heel's rounding from the walk's heel strikes (gaitfd.contact.sole_height.heels_from_strikes)."""

import numpy as np
import pytest

from gaitfd.calibrate.feet_objective import BELOW_M, feet_bounds
from gaitfd.contact.foot import SoleEnds, default_feet, heel_toe_line
from gaitfd.contact.sole_height import heels_from_strikes
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import frames, points_world

MODEL = generic_human()


def strike(depth_m, angle_deg, n=100):
    """A right foot dorsiflexed angle_deg whose heel point is depth_m below the ground when its
    plate loads (at frame n // 2); the left plate stays unloaded."""
    t = np.linspace(0, 0.1, n)
    z = np.tile(standing_state(MODEL), (n, 1))
    seg = MODEL.feet["r"]
    heel, tip = heel_toe_line(MODEL, "r")
    beta = np.arctan2(tip[1] - heel[1], tip[0] - heel[0])
    theta, _ = frames(MODEL, z[0])
    z[:, 2 + seg] += np.deg2rad(angle_deg) - beta - theta[seg]
    y = points_world(MODEL, z[0], np.array([seg]), heel[None])[0, 1]
    z[:, 1] -= y + depth_m
    fy = {"r": np.where(np.arange(n) >= n // 2, 600.0, 0.0), "l": np.zeros(n)}
    return t, z, fy, heel, tip


@pytest.mark.parametrize("depth,angle", [(0.01, 20.0), (0.006, 12.0)])
def test_the_rounded_heel_just_touches_at_the_measured_strike(depth, angle):
    t, z, fy, heel, tip = strike(depth, angle)
    heels, report = heels_from_strikes(MODEL, t, z, fy)
    assert set(heels) == {"r"} and report["r"]["strikes"][0]["heel_height_m"] == pytest.approx(-depth)
    a, c = heels["r"]
    assert a == pytest.approx(2 * depth) and c == pytest.approx((4 - np.sqrt(8)) * depth / np.sin(np.deg2rad(angle)))
    # the sole's height at that strike, heel end at −depth, line rising at sin(angle): its lowest
    # point with the rounding is on the ground, tangentially
    s = np.linspace(0, 0.2, 200001)
    h = -depth + s * np.sin(np.deg2rad(angle)) + SoleEnds(heel_raise_m=a, heel_length_m=c).heel_profile(s)
    assert h.min() == pytest.approx(0.0, abs=1e-8)
    assert 0 < s[np.argmin(h)] < c


def test_shallow_or_flat_strikes_need_no_rounding():
    for depth, angle in ((0.002, 20.0), (0.01, 1.0), (-0.005, 20.0)):
        t, z, fy, *_ = strike(depth, angle)
        assert heels_from_strikes(MODEL, t, z, fy)[0] == {}


def test_the_rounding_raises_the_default_sole_and_the_calibration_bounds():
    ends = {"r": SoleEnds(heel_raise_m=0.02, heel_length_m=0.05)}
    plain, rounded = default_feet(MODEL), default_feet(MODEL, ends=ends)
    rise = rounded.r.y - plain.r.y
    x = rounded.r.x - rounded.r.x[0]
    assert rise[0] == pytest.approx(0.02 - 0.005)          # the rounding replaces the 5 mm curl
    assert np.all(rise[x >= 0.05] == 0) and np.array_equal(rounded.l.y, plain.l.y)
    b0, b1 = feet_bounds(MODEL), feet_bounds(MODEL, ends=ends)
    lift = (b1.lower - b0.lower)[:10]
    np.testing.assert_allclose(lift, ends["r"].heel_profile(x), atol=1e-15)
    assert b1.lower[0] == pytest.approx(b1.nominal[0, 0] - BELOW_M)
