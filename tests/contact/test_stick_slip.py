"""Stick-slip friction (gaitfd.contact.friction): no creep under a held load, the friction cone,
sliding at μ f_n, and the state's commit-on-time-advance rule."""

import numpy as np
import pytest

from gaitfd.contact.foot import ContactParams, default_feet
from gaitfd.contact.friction import S0, S1, _friction_advance, friction_state
from gaitfd.contact.volumetric import _foot_wrench, foot_wrenches
from gaitfd.dynamics.integrate import integrate
from gaitfd.dynamics.residuals import (
    CONTACT_PD_STATUS, contact_pd_params, contact_pd_residual, contact_workspace,
)
from gaitfd.model.human import generic_human
from gaitfd.model.kinematics import frames, model_points

MODEL = generic_human()
W = MODEL.total_mass * MODEL.gravity
RECT = np.array([[-0.05, -0.07], [0.20, -0.07], [0.20, 0.0], [-0.05, 0.0]])


def pushed_stance(stiction_m, push_bw, t1=1.5):
    """A split stance (legs ±0.3 rad, feet flat, the CoM midway: a wide base that joint PD holds
    without balancing) pushed at the pelvis by push_bw body weights (+: forward)."""
    feet = default_feet(MODEL, ContactParams(stiction_m=stiction_m))
    z0 = np.zeros(MODEL.ndof)
    for side, a in (("r", 0.3), ("l", -0.3)):
        z0[MODEL.coord(f"{side}_hip")] = a
        z0[MODEL.coord(f"{side}_ankle")] = -a
    z0[1] = 0.003 - model_points(MODEL, z0)[:, 1].min()
    ff = np.zeros((2, MODEL.ndof))
    ff[:, 0] = push_bw * W
    p = contact_pd_params(MODEL, feet, kp=3000.0, kd=100.0, z_ref=z0, ff_t=[0.0, t1], ff=ff)
    ws = contact_workspace(MODEL)
    tr = integrate(MODEL, contact_pd_residual, p, z0, np.zeros(MODEL.ndof), 0.0, t1, ws=ws,
                   status_messages=CONTACT_PD_STATUS)
    assert tr.completed
    return tr, ws, feet


def _ankle_drift_m(tr, side, t_a=0.5, t_b=1.49):
    """How far the side's ankle moved along x between t_a and t_b (s), in m."""
    k = [int(np.searchsorted(tr.t, t)) for t in (t_a, t_b)]
    x = [frames(MODEL, tr.z[j])[1][MODEL.feet[side], 0] for j in k]
    return x[1] - x[0]


@pytest.mark.parametrize("push_bw", [0.0, 0.1])
def test_a_split_stance_holds_with_stiction_and_creeps_without(push_bw):
    """Under its own weight the split stance's feet are pushed apart, and a 0.1 BW push adds a
    horizontal load, both well inside the friction cone: the paper's viscous law can only hold
    them by sliding (measured: the feet splay 10–20 mm in a second), the bristle holds them
    (measured: ≤ 0.15 mm, the feet settling)."""
    tr, ws, feet = pushed_stance(1e-3, push_bw)
    tr0, _, _ = pushed_stance(0.0, push_bw)
    assert max(abs(_ankle_drift_m(tr, side)) for side in "rl") < 5e-4
    assert max(abs(_ankle_drift_m(tr0, side)) for side in "rl") > 5e-3
    w = foot_wrenches(MODEL, feet, tr.z[-1], tr.zd[-1], ws[6])
    assert w[:, 0].sum() == pytest.approx(-push_bw * W, abs=0.005 * W)   # friction holds the push
    assert np.all(np.abs(ws[6][:, S0]) < 0.8e-3)                          # stuck: inside δ


def test_friction_never_exceeds_the_cone_and_slides_at_mu_fn():
    rng = np.random.default_rng(3)
    params = ContactParams(stiction_m=1e-3).as_array()
    mu = np.pi / 2 * params[3]
    fs = friction_state()[0]
    out = np.empty(7)
    for _ in range(300):
        fs[S0] = rng.uniform(-1, 1) * params[5]
        fs[1:4] = rng.normal([0, 0.068, 0], [0.01, 0.001, 0.02])
        _foot_wrench(RECT, params, fs, 0.0, 0.068, rng.normal(0, 0.01), *rng.normal(0, 0.5, 3),
                     out)
        assert abs(out[0]) <= mu * out[1] * (1 + 1e-12)
        assert abs(fs[S1]) <= params[5] * (1 + 1e-12)
    # a foot dragged at 0.2 m/s for 40 steps of 1 ms: the bristle saturates, f_t → −μ f_n
    fs[:] = 0.0
    fs[2] = 0.068
    for k in range(40):
        x = 0.2 * 1e-3 * (k + 1)
        _foot_wrench(RECT, params, fs, x, 0.068, 0.0, 0.2, 0.0, 0.0, out)
        fs[:4] = fs[4:8]                                  # commit, as a time step would
    assert fs[S0] == pytest.approx(params[5], rel=0.02)
    assert out[0] == pytest.approx(-mu * out[1], rel=0.01)


def test_state_commits_when_time_moves_on_and_resets_when_it_goes_back():
    fs = friction_state()
    theta = np.zeros(MODEL.nseg)
    origin = np.zeros((MODEL.nseg, 2))
    seg = np.array([MODEL.feet["r"], MODEL.feet["l"]])
    _friction_advance(fs, 0.5, theta, origin, seg)       # fresh: anchored, no deflection
    fs[:, S1] = 0.7e-3                                    # a step's evaluation writes pending
    _friction_advance(fs, 0.5, theta, origin, seg)       # same step (Newton): nothing moves
    assert np.all(fs[:, S0] == 0.0)
    _friction_advance(fs, 0.501, theta, origin, seg)     # next step: the pending is committed
    assert np.all(fs[:, S0] == 0.7e-3)
    _friction_advance(fs, 0.1, theta, origin, seg)       # a new run: reset
    assert np.all(fs[:, S0] == 0.0)


def test_the_integrated_state_is_the_accepted_steps_state():
    """The integrator's last evaluation of each step is at its accepted solution, so the friction
    state it leaves equals a replay of the accepted trajectory, one evaluation per sample."""
    tr, ws, feet = pushed_stance(1e-3, 0.1, t1=0.3)
    p = contact_pd_params(MODEL, feet, kp=3000.0, kd=100.0, z_ref=tr.z[0], ff_t=[0.0, 0.3],
                          ff=np.tile(np.r_[0.1 * W, np.zeros(MODEL.ndof - 1)], (2, 1)))
    ws2 = contact_workspace(MODEL)
    r = np.zeros(MODEL.ndof)
    for i in range(tr.t.size):
        contact_pd_residual(tr.t[i], tr.z[i], tr.zd[i], tr.zdd[i], p, ws2, r)
        assert np.abs(r).max() < 1e-3 * W          # each accepted step solves the dynamics
    assert np.any(np.abs(ws[6][:, S0]) > 1e-5)     # the bristles are loaded
    np.testing.assert_allclose(ws2[6], ws[6], rtol=0, atol=1e-12)
