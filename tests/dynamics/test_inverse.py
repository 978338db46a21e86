import numpy as np
import pytest
from dyn_reference import rnea

from gaitfd.dynamics.inverse import inverse_dynamics
from gaitfd.dynamics.matrix_r import generalized_point_force
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import model_points

MODEL = generic_human()


def test_trajectory_matches_newton_euler_and_subtracts_external_forces():
    rng = np.random.default_rng(0)
    n = 6
    Z = standing_state(MODEL) + rng.normal(0, 0.4, (n, MODEL.ndof))
    Zd = rng.normal(0, 2.0, (n, MODEL.ndof))
    Zdd = rng.normal(0, 5.0, (n, MODEL.ndof))
    Qext = rng.normal(0, 20.0, (n, MODEL.ndof))
    tau = inverse_dynamics(MODEL, Z, Zd, Zdd, q_ext=Qext)
    assert tau.shape == (n, MODEL.ndof)
    ref = np.array([rnea(MODEL, *s) for s in zip(Z, Zd, Zdd)]) - Qext
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-9)


def test_standing_on_measured_weight_leaves_no_base_residual():
    z = standing_state(MODEL)
    zero = np.zeros(MODEL.ndof)
    W = MODEL.total_mass * MODEL.gravity
    tau = inverse_dynamics(MODEL, z, zero, zero)[0]
    assert tau[1] == pytest.approx(W, rel=1e-12)     # the base must carry the whole weight
    assert tau[0] == 0.0
    foot = MODEL.seg("r_foot")
    assert tau[MODEL.coord("r_ankle")] == pytest.approx(
        MODEL.mass[foot] * MODEL.gravity * MODEL.com[foot, 0], rel=1e-12)
    # half the weight on each foot, under the whole-body CoM: no base residual force
    pts = dict(zip(MODEL.point_names, model_points(MODEL, z)))
    q = np.zeros(MODEL.ndof)
    for side in "rl":
        p = pts[f"{side}_ankle"].copy()
        p[1] = 0.0
        q += generalized_point_force(MODEL, z, MODEL.feet[side], p, [0.0, W / 2])
    tau = inverse_dynamics(MODEL, z, zero, zero, q_ext=q)[0]
    assert abs(tau[0]) < 1e-12 and abs(tau[1]) < 1e-9


def test_bad_shapes():
    z = np.zeros((3, MODEL.ndof))
    with pytest.raises(ValueError, match="zdd"):
        inverse_dynamics(MODEL, z, z, z[:2])
    with pytest.raises(ValueError, match="q_ext"):
        inverse_dynamics(MODEL, z, z, z, q_ext=np.zeros((3, 13)))
