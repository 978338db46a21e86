import numpy as np
import pytest
from dyn_reference import energy, rnea

from gaitfd.dynamics.matrix_r import (
    actuation_matrix, bias_forces, generalized_point_force, mass_matrix, r_matrix,
)
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import point_jacobian, points_world

MODEL = generic_human()


def random_state(seed):
    rng = np.random.default_rng(seed)
    z = standing_state(MODEL) + rng.normal(0, 0.5, MODEL.ndof)
    zd = rng.normal(0, 2.0, MODEL.ndof)
    zdd = rng.normal(0, 5.0, MODEL.ndof)
    return z, zd, zdd


@pytest.mark.parametrize("seed", range(5))
def test_mass_matrix_symmetric_positive_definite_and_equals_RtMR(seed):
    z, _, _ = random_state(seed)
    M = mass_matrix(MODEL, z)
    np.testing.assert_allclose(M, M.T, atol=1e-14)
    assert np.linalg.eigvalsh(M).min() > 1e-4          # the smallest is a hand/foot ≈ 6e-3
    R = r_matrix(MODEL, z)
    Mbar = np.diag(np.column_stack([MODEL.mass, MODEL.mass, MODEL.inertia]).ravel())
    np.testing.assert_allclose(M, R.T @ Mbar @ R, atol=1e-12)
    # translation block: the whole body's mass
    np.testing.assert_allclose(M[:2, :2], MODEL.total_mass * np.eye(2), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_equations_of_motion_match_newton_euler(seed):
    z, zd, zdd = random_state(seed)
    lhs = mass_matrix(MODEL, z) @ zdd - bias_forces(MODEL, z, zd)
    tau = rnea(MODEL, z, zd, zdd)
    assert np.abs(tau).max() > 50.0                    # a non-trivial comparison
    np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_velocity_terms_consistent_with_mass_matrix_derivative(seed):
    # żᵀ(½Ṁ − C)ż = 0 with Q_vel = −C ż  ⇒  −ż·Q_vel = ½ żᵀ Ṁ ż
    z, zd, _ = random_state(seed)
    q_vel = bias_forces(MODEL, z, zd) - bias_forces(MODEL, z, np.zeros_like(zd))
    eps = 1e-6
    Mdot = (mass_matrix(MODEL, z + eps * zd) - mass_matrix(MODEL, z - eps * zd)) / (2 * eps)
    lhs, rhs = -zd @ q_vel, 0.5 * zd @ Mdot @ zd
    assert abs(rhs) > 0.1
    assert lhs == pytest.approx(rhs, rel=1e-7)


@pytest.mark.parametrize("seed", range(3))
def test_energy_balance_power_of_applied_forces(seed):
    # dE/dt = ż·τ along the motion z̈ = M⁻¹(Q + τ), E from an independent kinematics
    z, zd, _ = random_state(seed)
    tau = np.random.default_rng(seed + 10).normal(0, 30.0, MODEL.ndof)
    zdd = np.linalg.solve(mass_matrix(MODEL, z), bias_forces(MODEL, z, zd) + tau)
    eps = 1e-5
    dE = (energy(MODEL, z + eps * zd, zd + eps * zdd)
          - energy(MODEL, z - eps * zd, zd - eps * zdd)) / (2 * eps)
    assert dE == pytest.approx(zd @ tau, rel=1e-6, abs=1e-6)


def test_generalized_point_force_is_jacobian_transpose_plus_moment():
    z, _, _ = random_state(7)
    seg, local = MODEL.seg("r_foot"), np.array([0.2, -0.07])
    p = points_world(MODEL, z, [seg], local)[0]
    f, mz = np.array([120.0, 650.0]), 13.5
    Q = generalized_point_force(MODEL, z, seg, p, f, mz)
    J = point_jacobian(MODEL, z, seg, local)
    path = [MODEL.coord(c) for c in ("trunk", "r_hip", "r_knee", "r_ankle")]
    expected = J.T @ f
    expected[path] += mz
    np.testing.assert_allclose(Q, expected, atol=1e-12)
    # the left-leg and arm columns see nothing
    others = [k for k in range(3, MODEL.ndof) if k not in path]
    assert np.all(Q[others] == 0.0)
    assert Q[:2] == pytest.approx(f)


def test_actuation_matrix_selects_the_joints():
    B = actuation_matrix(MODEL)
    assert B.shape == (14, 11)
    np.testing.assert_array_equal(B[:3], 0.0)
    np.testing.assert_array_equal(B[3:], np.eye(11))


def test_standing_gravity_forces():
    z = standing_state(MODEL)
    Q = bias_forces(MODEL, z, np.zeros(MODEL.ndof))
    W = MODEL.total_mass * MODEL.gravity
    assert Q[1] == pytest.approx(-W, rel=1e-12)
    assert Q[0] == 0.0
    # the foot's CoM is ahead of the ankle: gravity plantarflexes it (clockwise, negative)
    foot = MODEL.seg("r_foot")
    assert Q[MODEL.coord("r_ankle")] == pytest.approx(
        -MODEL.mass[foot] * MODEL.gravity * MODEL.com[foot, 0], rel=1e-12)
    assert MODEL.com[foot, 0] > 0.02


def test_shape_errors_name_the_argument():
    with pytest.raises(ValueError, match="zd"):
        bias_forces(MODEL, np.zeros(14), np.zeros(13))
    with pytest.raises(ValueError, match="seg"):
        generalized_point_force(MODEL, np.zeros(14), 12, [0, 0], [0, 0])
