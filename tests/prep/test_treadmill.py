import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.prep import contact_intervals, contact_mask, estimate_belt_speed, to_overground


def test_belt_speed_on_synthetic_markers(synthetic):
    s = synthetic
    t = s.markers.time
    xs, masks = {}, {}
    for foot, side in (("r", "R"), ("l", "L")):
        xs[foot] = np.column_stack([s.markers.marker(f"{side}.Heel")[:, 0], s.markers.marker(f"{side}.Midfoot.Sup")[:, 0]])
        ivs = contact_intervals(s.forces.time, s.forces.feet[foot].force[:, 1])
        masks[foot] = contact_mask(ivs, t)
    assert estimate_belt_speed(t, xs, masks) == pytest.approx(1.3, abs=1e-9)
    # the swing samples, if wrongly counted as stance, bias it
    everywhere = {f: np.ones_like(m) for f, m in masks.items()}
    assert abs(estimate_belt_speed(t, xs, everywhere) - 1.3) > 0.1


def test_belt_speed_prefers_complete_stances():
    t = np.linspace(0.0, 2.0, 121)
    x = np.where(t < 1.35, 0.5 - 3.0 * t, 3.0 - 1.3 * t)  # the cut stance is long and wrong
    cut_and_complete = (t <= 1.2) | ((t >= 1.5) & (t <= 1.9))
    assert estimate_belt_speed(t, {"r": x}, {"r": cut_and_complete}) == pytest.approx(1.3, abs=1e-9)
    assert estimate_belt_speed(t, {"r": x}, {"r": t <= 1.2}) == pytest.approx(3.0, abs=1e-9)

def test_belt_speed_zero_for_overground_and_error_without_stance():
    t = np.linspace(0, 2, 121)
    x = np.where(t < 1, 0.5, 1.9)  # foot planted, swings, planted again
    mask = (t < 0.8) | (t > 1.2)
    assert estimate_belt_speed(t, {"r": x}, {"r": mask}) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(UserError, match="speed_mps"):
        estimate_belt_speed(t, {"r": x}, {"r": np.zeros_like(t, dtype=bool)})


def test_galilean_transform():
    t = np.linspace(0.0, 2.0, 201)
    v = 1.12
    stance_x = 0.8 - v * t  # a marker carried backwards by the belt
    xs = np.column_stack([stance_x, 0.3 + 0 * t])
    out = to_overground(t, xs, v)
    np.testing.assert_allclose(out[:, 0], 0.8, atol=1e-12)  # stands still overground
    np.testing.assert_allclose(out[:, 1], 0.3 + v * t)
    np.testing.assert_allclose(np.gradient(out[:, 1], t), v)  # velocities differ by exactly v
    out0 = to_overground(t, stance_x, v, t0=1.0)
    np.testing.assert_allclose(out0, 0.8 - v * 1.0)
    np.testing.assert_allclose(to_overground(t, stance_x, 0.0), stance_x)
