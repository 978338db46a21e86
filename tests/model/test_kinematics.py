import numpy as np
import pytest

from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import (
    com_height, com_trajectory, frame_trajectory, frames, ground_velocity, model_points, point_jacobian,
    point_jdot_zd, point_velocity, points_trajectory, points_world,
)

MODEL = generic_human()


def random_state(seed):
    rng = np.random.default_rng(seed)
    z = standing_state(MODEL) + rng.normal(0, 0.4, MODEL.ndof)
    zd = rng.normal(0, 2.0, MODEL.ndof)
    return z, zd


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("seg", [0, 3, 6, 7, 9, 11])
def test_point_jacobian_matches_finite_differences(seed, seg):
    z, _ = random_state(seed)
    local = np.array([0.031, -0.117])
    J = point_jacobian(MODEL, z, seg, local)
    eps = 1e-6
    Jfd = np.empty_like(J)
    for k in range(MODEL.ndof):
        dz = np.zeros(MODEL.ndof)
        dz[k] = eps
        Jfd[:, k] = (points_world(MODEL, z + dz, [seg], local)[0]
                     - points_world(MODEL, z - dz, [seg], local)[0]) / (2 * eps)
    np.testing.assert_allclose(J, Jfd, atol=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_velocity_and_jdot_match_finite_differences(seed):
    z, zd = random_state(seed)
    seg, local = 3, np.array([0.15, -0.05])
    v = point_velocity(MODEL, z, zd, seg, local)
    np.testing.assert_allclose(v, point_jacobian(MODEL, z, seg, local) @ zd, atol=1e-12)
    h = 1e-6
    Jp = point_jacobian(MODEL, z + h * zd, seg, local)
    Jm = point_jacobian(MODEL, z - h * zd, seg, local)
    np.testing.assert_allclose(point_jdot_zd(MODEL, z, zd, seg, local),
                               (Jp - Jm) @ zd / (2 * h), atol=1e-6)


def test_standing_posture_geometry():
    z = standing_state(MODEL)
    pts = dict(zip(MODEL.point_names, model_points(MODEL, z)))
    assert pts["r_heel"][1] == pytest.approx(0.0, abs=1e-12)
    # knee 0.246·H above the ankle, ankle 0.039·H above the sole
    assert pts["r_knee"][1] - pts["r_ankle"][1] == pytest.approx(0.246 * 1.75)
    assert pts["l_ankle"][1] == pytest.approx(0.039 * 1.75)
    theta, origin = frames(MODEL, z)
    assert np.all(theta == 0.0)


def test_hip_flexion_moves_knee_forward():
    z = standing_state(MODEL)
    z[MODEL.coord("r_hip")] = np.deg2rad(30)
    pts = dict(zip(MODEL.point_names, model_points(MODEL, z)))
    L = 0.245 * 1.75
    np.testing.assert_allclose(pts["r_knee"] - pts["hip"], [L * np.sin(np.pi / 6), -L * np.cos(np.pi / 6)])
    np.testing.assert_allclose(pts["l_knee"] - pts["hip"], [0.0, -L])


def test_centre_of_mass_is_the_mass_weighted_mean_of_the_segments_centres():
    m = MODEL
    rng = np.random.default_rng(3)
    Z = standing_state(m)[None, :] + 0.3 * rng.standard_normal((4, m.ndof))
    seg = np.arange(m.nseg)
    want = np.array([m.mass @ points_world(m, z, seg, m.com) for z in Z]) / m.total_mass
    assert np.allclose(com_trajectory(m, Z), want, atol=1e-12)
    assert np.allclose(com_height(m, Z), want[:, 1], atol=1e-12)
    # standing upright the centre of mass is over the feet, about 55 % of the height up
    h = model_points(m, standing_state(m))[:, 1].max()
    assert 0.5 * h < com_height(m, standing_state(m)[None, :])[0] < 0.62 * h


def test_ground_velocity_is_the_velocity_of_the_segment_s_point_at_ground_level():
    z, zd = random_state(7)
    _, origin, omega, vorigin = frame_trajectory(MODEL, z[None], zd[None])
    theta, o = frames(MODEL, z)
    for seg in (6, 11):
        for x in (-0.3, 0.0, 0.4):                     # any point at y = 0 moves alike along x
            c, s = np.cos(theta[seg]), np.sin(theta[seg])
            d = np.array([x, 0.0]) - o[seg]
            local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
            assert ground_velocity(origin, omega, vorigin)[0, seg] == pytest.approx(
                point_velocity(MODEL, z, zd, seg, local)[0], abs=1e-12)
    assert points_trajectory(MODEL, z, [11], [local])[0, 0].tolist() == pytest.approx([0.4, 0.0], abs=1e-12)
