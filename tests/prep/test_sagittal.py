import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.io.data import FootWrench, ForceData, MarkerData
from gaitfd.prep import ground_level, project_markers, sagittal_wrench
from gaitfd.prep.sagittal import check_level_ground


def test_moment_transfer_hand_calculation():
    # F = (100, 700, -30) N at P = (0.30, 0.05, 0.10) m with free moment T = (1, 2, 3) N·m;
    # ground at y = 0: mz = Tz - (py - ground)·Fx = 3 - 0.05·100 = -2 N·m
    fw = FootWrench(np.array([[100.0, 700.0, -30.0]]), np.array([[0.30, 0.05, 0.10]]), np.array([[1.0, 2.0, 3.0]]))
    w = sagittal_wrench(fw, ground_y=0.0)
    np.testing.assert_allclose(w, [[100.0, 700.0, 0.30, -2.0]])
    # a point already on the ground: the free moment passes through unchanged
    w = sagittal_wrench(fw, ground_y=0.05)
    assert w[0, 3] == pytest.approx(3.0)


def test_moment_transfer_matches_3d_cross_product():
    rng = np.random.default_rng(1)
    n = 50
    F, P, T = rng.normal(size=(n, 3)) * 300, rng.normal(size=(n, 3)) * 0.2, rng.normal(size=(n, 3))
    ground_y = -0.0075
    C = np.column_stack([P[:, 0], np.full(n, ground_y), P[:, 2]])
    expected = (T + np.cross(P - C, F))[:, 2]
    np.testing.assert_allclose(sagittal_wrench(FootWrench(F, P, T), ground_y)[:, 3], expected, rtol=1e-12)


def test_project_markers_and_ground_level():
    xyz = np.arange(2 * 3 * 3, dtype=float).reshape(2, 3, 3)
    md = MarkerData(np.array([0.0, 0.1]), ("a", "b", "c"), xyz, 10.0)
    xy = project_markers(md)
    assert xy.shape == (2, 3, 2)
    np.testing.assert_array_equal(xy, xyz[:, :, :2])
    # stance samples sit at -0.0075 m; swing samples (fy < 20 N) carry junk heights
    fy = np.array([0.0, 5.0, 300.0, 700.0, 400.0, 19.0])
    py = np.array([0.4, np.nan, -0.0075, -0.0075, -0.0075, 0.2])
    fw = FootWrench(np.column_stack([0 * fy, fy, 0 * fy]), np.column_stack([0 * fy, py, 0 * fy]), np.zeros((6, 3)))
    assert ground_level(ForceData(np.arange(6.0), {"r": fw, "l": fw})) == pytest.approx(-0.0075)
    swing_only = FootWrench(fw.force * 0, fw.point, fw.torque)
    with pytest.raises(UserError, match="20 N"):
        ground_level(ForceData(np.arange(6.0), {"r": swing_only}))


def test_loads_at_different_heights_are_refused():
    """Without plates each foot's stances count: a foot that steps 0.17 m up (stairs in a .mot)."""
    n = 40
    fy = np.r_[np.zeros(5), np.full(10, 700.0), np.zeros(10), np.full(10, 700.0), np.zeros(5)]
    py = np.r_[np.zeros(15), np.full(25, 0.17)]
    fw = FootWrench(np.column_stack([0 * fy, fy, 0 * fy]), np.column_stack([0 * fy, py, 0 * fy]), np.zeros((n, 3)))
    level = FootWrench(fw.force, np.zeros((n, 3)), np.zeros((n, 3)))
    check_level_ground(ForceData(np.arange(n) * 0.01, {"r": level, "l": level}))
    with pytest.raises(UserError) as e:
        check_level_ground(ForceData(np.arange(n) * 0.01, {"r": level, "l": fw}))
    assert "left foot at 0.24 s at 170 mm above the lowest" in e.value.what
