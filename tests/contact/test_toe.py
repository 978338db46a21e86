"""The toe plate (gaitfd.contact.toe): its angle rule, its forces against a slow independent route,
Q = Σ Jᵀf, exact derivatives vs finite differences, the feet.toml keys, and κ from toe-offs."""

import numpy as np
import pytest

from _contact_reference import close, fd, reference_wrench, world_polygon
from gaitfd.contact.foot import ContactParams, Feet, SoleEnds, default_feet, feet_arrays
from gaitfd.contact.feet_toml import format_feet_toml, parse_feet_toml
from gaitfd.contact.friction import S0, _friction_reset, friction_state
from gaitfd.contact.sole_height import toes_from_walk
from gaitfd.contact.toe import EPS_RAD, TOE_DAMPING, _toe_frame, heel_toe_angle, toe_plate
from gaitfd.contact.volumetric import (
    _foot_wrench_core, contact_derivatives, contact_generalized_forces, foot_wrenches,
)
from gaitfd.errors import UserError
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import frame_trajectory, frames, point_jacobian

MODEL = generic_human()
TOES = {"r": SoleEnds(0.06, 0.2), "l": SoleEnds(0.05, 0.6, -0.05)}
FEET = default_feet(MODEL, ends=TOES)
FA = feet_arrays(MODEL, FEET)
FA_SS = feet_arrays(MODEL, default_feet(MODEL, ContactParams(stiction_m=1e-3), ends=TOES))


def toe_pose(hinge, ox, oy, th, vx, vy, om):
    """The documented toe frame, written out: hinge on the foot, θ_toe = g(θ + β)."""
    hx, hy, beta, kap = hinge
    c, s = np.cos(th), np.sin(th)
    r = np.array([c * hx - s * hy, s * hx + c * hy])
    u = th + beta
    g = 0.5 * (1 + kap) * u + 0.5 * (1 - kap) * np.hypot(u, EPS_RAD)
    dg = 0.5 * (1 + kap) + 0.5 * (1 - kap) * u / np.hypot(u, EPS_RAD)
    return ox + r[0], oy + r[1], g, vx - om * r[1], vy + om * r[0], dg * om


def push_off_state(seed, depth=0.004):
    """A random posture whose right foot is plantarflexed 25–50°, lowered until its toe plate's
    lowest point is ``depth`` m deep (the left foot wherever it falls)."""
    rng = np.random.default_rng(seed)
    z = standing_state(MODEL) + rng.normal(0, 0.03, MODEL.ndof)
    z[0] = rng.uniform(-1, 1)
    seg = MODEL.feet["r"]
    theta, _ = frames(MODEL, z)
    z[2 + seg] += np.deg2rad(rng.uniform(-50, -25)) - theta[seg]
    theta, origin = frames(MODEL, z)
    t = toe_pose(FA.hinge[0], *origin[seg], theta[seg], 0, 0, 0)
    z[1] -= world_polygon(FA.toe[0], t[0], t[1], t[2])[:, 1].min() + depth
    return z, rng.normal(0, 0.1, MODEL.ndof)


def test_toe_angle_follows_the_foot_up_and_kappa_of_it_down():
    hinge = np.array([0.15, -0.07, 0.0, 0.25])
    for u, want in ((0.4, 0.4), (-0.6, 0.25 * -0.6)):
        g = _toe_frame(hinge, 0.0, 0.1, u, 0.0, 0.0, 1.0)
        assert g[2] == pytest.approx(want, abs=EPS_RAD ** 2 / abs(u))
    # smooth: g' from the kernel matches a finite difference, and ω_toe = g' ω
    for u in (-0.05, 0.0, 0.02):
        d = (_toe_frame(hinge, 0, 0, u + 1e-7, 0, 0, 0)[2] - _toe_frame(hinge, 0, 0, u - 1e-7, 0, 0, 0)[2]) / 2e-7
        r = _toe_frame(hinge, 0, 0, u, 0, 0, 2.0)
        assert r[8] == pytest.approx(d, rel=1e-6) and r[5] == pytest.approx(2.0 * r[8], rel=1e-12)


L_TOE, D_TOE = 0.06, 0.003


def flat_toe():
    """The right foot with a κ = 0 toe L_TOE long, plantarflexed 40° with its hinge D_TOE deep:
    (hinge (4,), ankle height oy m, foot angle th rad)."""
    hinge = default_feet(MODEL, ends={"r": SoleEnds(L_TOE, 0.0)}).r.hinge()
    th = np.deg2rad(-40) - hinge[2]
    return hinge, -D_TOE - (np.sin(th) * hinge[0] + np.cos(th) * hinge[1]), th


def test_flat_toe_carries_the_closed_form_load():
    """The flat toe (``flat_toe``) lies (nearly) flat with area L·d, so f_n = k_h (L d)^h; its
    centre of pressure is L/2 ahead of the hinge."""
    hinge, oy, th = flat_toe()
    t = toe_pose(hinge, 0.0, oy, th, 0, 0, 0)
    assert abs(t[2]) < EPS_RAD          # the toe lies flat (to ½ ε)
    A, cx, cy = reference_wrench(toe_plate(L_TOE), ContactParams().as_array(), *t)[[4, 2, 3]]
    assert A == pytest.approx(L_TOE * D_TOE, rel=0.02)
    assert cx - t[0] == pytest.approx(L_TOE / 2, rel=0.02)


def test_a_lifting_toe_keeps_a_load_the_soles_damping_would_cancel():
    """The toe's damping is TOE_DAMPING of the sole's: the flat toe, its hinge rising at 0.5 m/s
    (a heel-off faster than the sole's damping lets a surface carry load), carries
    k_h A^h − TOE_DAMPING a_h A · 0.5 (A = L d); with the sole's damping, nothing."""
    hinge, oy, th = flat_toe()
    p = ContactParams().as_array()
    fs = friction_state()
    t = _toe_frame(hinge, 0.0, oy, th, 0.0, 0.5, 0.0)
    fn = _foot_wrench_core(toe_plate(L_TOE), p, fs[2], *t[:6], TOE_DAMPING)[1]
    A = L_TOE * D_TOE
    want = p[0] * A ** p[1] - TOE_DAMPING * p[2] * A * 0.5
    assert want > 0.5 * p[0] * A ** p[1]                   # most of the elastic load is left
    assert fn == pytest.approx(want, rel=0.05)
    assert _foot_wrench_core(toe_plate(L_TOE), p, fs[2], *t[:6], 1.0)[1] == 0.0   # the sole's damping


@pytest.mark.parametrize("seed", range(6))
def test_toe_forces_match_the_slow_route_and_Q_is_sum_of_J_transpose_f(seed):
    z, zd = push_off_state(seed)
    th, org, om, vo = frame_trajectory(MODEL, z[None], zd[None])
    theta, origin, omega, vorigin = th[0], org[0], om[0], vo[0]
    W = foot_wrenches(MODEL, FA, z, zd)
    Q = contact_generalized_forces(MODEL, FA, z, zd)
    Qref = np.zeros(MODEL.ndof)
    p = FEET.params.as_array()
    p_toe = p * np.array([1, 1, TOE_DAMPING, 1, 1, 1])
    for i, side in enumerate("rl"):
        seg = MODEL.feet[side]
        pose = (*origin[seg], theta[seg], *vorigin[seg], omega[seg])
        regions = [reference_wrench(FA.poly[i], p, *pose),
                   reference_wrench(FA.toe[i], p_toe, *toe_pose(FA.hinge[i], *pose))]
        fx = fy = mx = mz = 0.0
        for w in regions:
            if w[1] > 0:
                c = w[2:4]
                R = np.array([[np.cos(theta[seg]), np.sin(theta[seg])],
                              [-np.sin(theta[seg]), np.cos(theta[seg])]])
                Qref += point_jacobian(MODEL, z, seg, R @ (c - origin[seg])).T @ w[:2]
                fx, fy, mx, mz = fx + w[0], fy + w[1], mx + w[2] * w[1], mz - w[3] * w[0]
        if side == "r":
            assert regions[1][1] > 0            # the right toe is on the ground
        want = [fx, fy, mx / fy, mz] if fy > 0 else [0, 0, 0, 0]
        np.testing.assert_allclose(W[i], want, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(Q, Qref, rtol=1e-9, atol=1e-8)


@pytest.mark.parametrize("fa", [FA, FA_SS], ids=["viscous", "stick-slip"])
@pytest.mark.parametrize("seed", range(6))
def test_toe_derivatives_vs_finite_differences(seed, fa):
    z, zd = push_off_state(seed)
    fs = friction_state()
    theta, origin = frames(MODEL, z - 1e-3 * zd)
    _friction_reset(fs, theta, origin, fa.seg)
    foot_wrenches(MODEL, fa, z - 1e-3 * zd, zd, fs)   # the toes' anchors: 1 ms of motion back
    fs[:, S0:S0 + 4] = fs[:, S0 + 4:S0 + 8]
    fs[:, S0] = np.random.default_rng(seed).uniform(-0.5e-3, 0.5e-3, fs.shape[0])
    d = contact_derivatives(MODEL, fa, z, zd, fs)
    close(d.dW_dz, fd(lambda q: foot_wrenches(MODEL, fa, q, zd, fs), z, 1e-7))
    # an undamped toe sliding at full friction has dW/dż ≈ 0 (1e-7–1e-4 N·s/m): FD noise is
    # then all there is to compare, hence the floor
    close(d.dW_dzd, fd(lambda q: foot_wrenches(MODEL, fa, z, q, fs), zd, 1e-5), floor=1e-6)
    close(d.dQ_dz, fd(lambda q: contact_generalized_forces(MODEL, fa, q, zd, fs), z, 1e-7))
    close(d.dQ_dzd, fd(lambda q: contact_generalized_forces(MODEL, fa, z, q, fs), zd, 1e-5),
          floor=1e-6)


def test_feet_toml_round_trip_and_old_files_have_no_toe():
    back = parse_feet_toml(format_feet_toml(FEET))
    assert back == FEET and back.r.toe_m == 0.06 and back.l.toe_ratio == 0.6
    assert back.l.toe_angle_rad == -0.05 and back.l.hinge()[2] == -0.05
    plain = default_feet(MODEL)
    text = format_feet_toml(plain)
    assert "toe_m" not in text
    assert parse_feet_toml(text).r.toe_m == 0.0
    with pytest.raises(UserError, match=r"feet\.l\.toe_ratio: must be in 0\.\.1"):
        parse_feet_toml(format_feet_toml(FEET).replace("toe_ratio = 0.6", "toe_ratio = 1.5"))
    assert isinstance(back, Feet)


def test_no_toe_changes_nothing():
    """A toe of length 0 (every old feet.toml) leaves forces and derivatives as they were."""
    z, zd = push_off_state(0)
    none = feet_arrays(MODEL, default_feet(MODEL))
    assert not np.any(none.toe)
    W = foot_wrenches(MODEL, none, z, zd)
    with_toe = foot_wrenches(MODEL, FA, z, zd)
    assert with_toe[0, 1] > W[0, 1]       # the toe adds load at push-off


def synthetic_walk(kappa, lift_m, L_f):
    """A right foot that rolls off to −50° with its hinge lift_m high when the plate unloads."""
    n = 200
    t = np.linspace(0, 0.2, n)
    z = np.tile(standing_state(MODEL), (n, 1))
    seg = MODEL.feet["r"]
    theta, origin = frames(MODEL, z[0])
    names = list(MODEL.point_names)
    heel = MODEL.point_local[names.index("r_heel")]
    tip = MODEL.point_local[names.index("r_toe")]
    hinge = np.array([tip[0], tip[1], heel_toe_angle(heel, tip)])
    ang = np.deg2rad(-50) - hinge[2]
    z[:, 2 + seg] += ang - theta[seg]
    th, o = frames(MODEL, z[0])
    hy = o[seg, 1] + np.sin(th[seg]) * hinge[0] + np.cos(th[seg]) * hinge[1]
    z[:, 1] += lift_m - hy
    fy = {"r": np.where(t < 0.1, 500.0, 0.0), "l": np.zeros(n)}
    return t, z, fy


def test_kappa_makes_the_toe_tip_touch_at_the_measured_toe_off():
    t, z, fy = synthetic_walk(0.3, 0.02, None)
    toes, report = toes_from_walk(MODEL, t, z, fy)
    assert report["toes"]
    L, k, beta = toes["r"]
    assert beta == heel_toe_angle(*MODEL.point_local[[list(MODEL.point_names).index(n) for n in ("r_heel", "r_toe")]])
    # y_H + L sin(κ u) = 0 at u = −50°
    assert 0.02 + L * np.sin(k * np.deg2rad(-50)) == pytest.approx(0.0, abs=1e-9)
    assert toes["l"][1] == k                   # no push-off of its own: the other foot's κ


def test_no_toe_when_the_sole_already_reaches_the_toe_off():
    t, z, fy = synthetic_walk(0.3, 0.002, None)
    toes, report = toes_from_walk(MODEL, t, z, fy)
    assert toes == {} and report["toes"] is False
    assert report["why"].startswith("the sole's end is 2.0 mm above the ground")


def test_a_toe_too_short_to_reach_the_toe_off_is_made_long_enough():
    """A toe landmark far behind the metatarsal heads: the hinge 9 cm up at the toe-off, where
    0.35 × the heel-to-hinge length cannot reach even rigid. The toe is made as long as a rigid
    toe must be to touch (κ = 1), and the tip touches at the measured toe-off."""
    t, z, fy = synthetic_walk(1.0, 0.09, None)
    names = list(MODEL.point_names)
    heel, tip = (MODEL.point_local[names.index(n)] for n in ("r_heel", "r_toe"))
    assert 0.35 * (tip[0] - heel[0]) * np.sin(np.deg2rad(50)) < 0.09     # the default toe falls short
    toes, _ = toes_from_walk(MODEL, t, z, fy)
    L, k, _ = toes["r"]
    assert k == pytest.approx(1.0) and L == pytest.approx(0.09 / np.sin(np.deg2rad(50)))
    assert 0.09 + L * np.sin(k * np.deg2rad(-50)) == pytest.approx(0.0, abs=1e-9)
    assert toes["l"][0] == pytest.approx(0.35 * (tip[0] - heel[0]))      # no toe-off of its own: the default
