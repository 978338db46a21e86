import numpy as np
import pytest
from dyn_reference import energy
from numba import njit

from gaitfd.dynamics.integrate import integrate
from gaitfd.dynamics.trajectory import Trajectory
from gaitfd.dynamics.residuals import PD_STATUS, pd_params, pd_residual, residual_workspace
from gaitfd.dynamics.inverse import inverse_dynamics
from gaitfd.dynamics.matrix_r import _mass_bias
from gaitfd.errors import SimulationFailed
from gaitfd.model.human import generic_human, standing_state

MODEL = generic_human()
G = MODEL.gravity


def swinging_state():
    z0 = standing_state(MODEL)
    z0[3:] += np.deg2rad([20, -30, 10, -15, -10, 5, 5, 30, -20, -40, -30])
    zd0 = np.zeros(MODEL.ndof)
    zd0[:3] = 1.0, 2.0, 0.5
    zd0[3:] = [2, -3, 2, -2, 3, -2, 1, 3, -2, 2, 3]
    return z0, zd0


def test_free_fall_is_detected_at_the_predicted_time():
    z0 = standing_state(MODEL)
    with pytest.raises(SimulationFailed) as info:
        integrate(MODEL, pd_residual, pd_params(MODEL), z0, np.zeros(MODEL.ndof), 0.0, 2.0,
                  h=1e-3, fall_height=0.4)
    e = info.value
    t_pred = np.sqrt(2 * (z0[1] - 0.4) / G)           # ≈ 0.328 s for the generic human
    assert t_pred < e.time_s <= t_pred + 1e-3 + 1e-12
    assert "fell" in e.reason
    tr = e.partial
    assert isinstance(tr, Trajectory) and not tr.completed
    assert tr.t[-1] == pytest.approx(e.time_s) and tr.failure_time_s == e.time_s
    assert tr.z[-1, 1] < 0.4 <= tr.z[-2, 1]
    # a rigid free fall: the trapezoid is exact for constant accelerations
    np.testing.assert_allclose(tr.z[:, 1], z0[1] - 0.5 * G * tr.t ** 2, atol=1e-12)
    np.testing.assert_allclose(tr.zdd[:, 1], -G, atol=1e-12)
    # no relative motion, up to the Newton tolerance on the initial z̈ (measured < 1e-8 rad)
    np.testing.assert_allclose(tr.z[:, 3:], 0.0, atol=1e-7)


def test_energy_drift_is_second_order():
    z0, zd0 = swinging_state()
    E0 = energy(MODEL, z0, zd0)
    drift = []
    for h in (2e-3, 1e-3, 5e-4):
        tr = integrate(MODEL, pd_residual, pd_params(MODEL), z0, zd0, 0.0, 2.0, h=h,
                       fall_height=None)
        assert tr.completed and tr.t[-1] == pytest.approx(2.0)
        k = int(round(0.01 / h))
        E = np.array([energy(MODEL, z, zd) for z, zd in zip(tr.z[::k], tr.zd[::k])])
        drift.append(np.abs(E - E0).max())
    # measured: 6.2e-4, 1.60e-4, 4.1e-5 J of E0 = 904 J; ratios 3.88, 3.95
    assert drift[1] < 3e-4
    assert 3.5 < drift[0] / drift[1] < 4.5 and 3.5 < drift[1] / drift[2] < 4.5


def _prescribed(t):
    rng = np.random.default_rng(3)
    A = np.r_[0.05, 0.03, 0.1, np.full(11, 0.4)]
    w = 2 * np.pi * np.r_[1.0, 2.0, 0.8, rng.uniform(0.8, 2.0, 11)]
    ph = rng.uniform(0, 2 * np.pi, 14)
    t = np.asarray(t)[:, None]
    s, c = np.sin(w * t + ph), np.cos(w * t + ph)
    return standing_state(MODEL) + A * s, A * w * c, -A * w ** 2 * s


@pytest.mark.parametrize("h, bound", [(1e-3, 5e-5), (5e-4, 1.3e-5)])
def test_inverse_then_forward_dynamics_round_trip(h, bound):
    # all 14 generalized forces from ID applied as feed-forward: FD follows z(t) open loop
    t = np.arange(0.0, 0.5 + h / 2, h)
    Z, Zd, Zdd = _prescribed(t)
    tau = inverse_dynamics(MODEL, Z, Zd, Zdd)
    tr = integrate(MODEL, pd_residual, pd_params(MODEL, ff_t=t, ff=tau), Z[0], Zd[0], 0.0, 0.5,
                   h=h, fall_height=None, a_tol=1e-8)
    err = np.abs(tr.z - Z).max()
    # measured: 2.7e-5 (h = 1 ms), 6.8e-6 (h = 0.5 ms), m or rad, after 0.5 s
    assert err < bound
    np.testing.assert_allclose(tr.zdd[0], Zdd[0], atol=1e-9)   # consistent initial accelerations


def test_trajectory_satisfies_trapezoid_and_equations_of_motion():
    z0, zd0 = swinging_state()
    kp, kd = 150.0, 8.0
    zref = standing_state(MODEL)
    h = 1e-3
    tr = integrate(MODEL, pd_residual, pd_params(MODEL, kp, kd, zref), z0, zd0, 0.0, 0.3, h=h,
                   fall_height=None)
    z, zd, zdd = tr.z, tr.zd, tr.zdd
    np.testing.assert_allclose(z[1:], z[:-1] + h * zd[:-1] + h * h / 4 * (zdd[:-1] + zdd[1:]),
                               atol=1e-13)
    np.testing.assert_allclose(zd[1:], zd[:-1] + h / 2 * (zdd[:-1] + zdd[1:]), atol=1e-12)
    tau = inverse_dynamics(MODEL, z, zd, zdd)      # what must have acted: the PD torques only
    u = kp * (zref[3:] - z[:, 3:]) - kd * zd[:, 3:]
    np.testing.assert_allclose(tau[:, :3], 0.0, atol=1e-3)
    np.testing.assert_allclose(tau[:, 3:], u, atol=1e-3)
    # tangent reused: two finite-difference tangents (t0 with h = 0, then h) for 300 steps
    # (a violent swing: measured 2.13 iterations per step to |Δz̈| ≤ 1e-5)
    assert tr.tangent_updates == 2
    assert 1.5 <= tr.mean_newton_iterations <= 2.6


def test_step_is_adjusted_to_divide_the_interval():
    tr = integrate(MODEL, pd_residual, pd_params(MODEL), standing_state(MODEL),
                   np.zeros(MODEL.ndof), 0.1, 0.1105, h=1e-3, fall_height=None)
    assert len(tr.t) == 12 and tr.h == pytest.approx(0.0105 / 11)
    assert tr.t[-1] == pytest.approx(0.1105) and tr.t[0] == 0.1


def test_torque_bound_flag_from_the_residual():
    z0, zd0 = swinging_state()
    p = pd_params(MODEL, kp=300.0, kd=10.0, z_ref=standing_state(MODEL), u_max=150.0)
    with pytest.raises(SimulationFailed) as info:
        integrate(MODEL, pd_residual, p, z0, zd0, 0.0, 1.0, fall_height=None,
                  status_messages=PD_STATUS)
    e = info.value
    assert "joint torque above the bound" in e.reason
    tr = e.partial
    zref = standing_state(MODEL)
    u = np.abs(300.0 * (zref[3:] - tr.z[:, 3:]) - 10.0 * tr.zd[:, 3:]).max(axis=1)
    assert u[-1] > 150.0 and np.all(u[:-1] <= 150.0)    # stops at the first offending step
    assert float(e.reason.split("value ")[1].rstrip(")")) == pytest.approx(u[-1], rel=1e-5)


def test_no_convergence_is_reported_with_time_and_partial():
    z0, zd0 = swinging_state()
    with pytest.raises(SimulationFailed) as info:
        integrate(MODEL, pd_residual, pd_params(MODEL), z0, zd0, 0.0, 0.1, h=1e-3,
                  max_iterations=1, fall_height=None, extrapolate=False)
    e = info.value
    assert "converge" in e.reason
    tr = e.partial
    # it stops at the first step that needs a second iteration, one step after the partial ends
    assert e.time_s == pytest.approx(tr.t[-1] + 1e-3) and len(tr.t) >= 2
    assert np.all(tr.newton_iterations <= 1)


@njit(cache=True)
def _blowup_residual(t, z, zd, zdd, params, ws, r):
    """Gravity-only dynamics that turns NaN after t_nan (params = (model arrays…, g, t_nan))."""
    parent, joint, mass, com, inertia, g, t_nan = params
    status, M, Q, u, dws = ws
    _mass_bias(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q)
    for i in range(r.shape[0]):
        s = -Q[i]
        for j in range(r.shape[0]):
            s += M[i, j] * zdd[j]
        r[i] = s if t < t_nan else np.nan


def test_custom_residual_plugs_in_and_non_finite_is_caught():
    params = (MODEL.parent, MODEL.joint, MODEL.mass, MODEL.com, MODEL.inertia, G, 0.0505)
    z0 = standing_state(MODEL)
    tr = integrate(MODEL, _blowup_residual, params, z0, np.zeros(14), 0.0, 0.05,
                   ws=residual_workspace(MODEL), fall_height=None)
    assert tr.completed and tr.zdd[-1, 1] == pytest.approx(-G)
    tr = integrate(MODEL, _blowup_residual, params, z0, np.zeros(14), 0.0, 0.1,
                   fall_height=None, raise_on_failure=False)
    assert not tr.completed and "non-finite" in tr.failure_reason
    assert tr.failure_time_s == pytest.approx(0.051) and tr.t[-1] == pytest.approx(0.050)


def test_tangent_reuse_policy_does_not_change_the_solution():
    z0, zd0 = swinging_state()
    p = pd_params(MODEL, 150.0, 8.0, standing_state(MODEL))
    args = (MODEL, pd_residual, p, z0, zd0, 0.0, 0.2)
    lazy = integrate(*args, slow_ratio=10.0, fall_height=None)     # never refresh after the first
    eager = integrate(*args, slow_ratio=0.0, fall_height=None)     # refresh after every iteration
    assert lazy.tangent_updates == 2 and eager.tangent_updates >= 10     # measured 16
    np.testing.assert_allclose(lazy.z, eager.z, atol=1e-9)
    with pytest.raises(TypeError, match="residual_fn"):
        integrate(MODEL, pd_residual.py_func, p, z0, zd0, 0.0, 0.2)
