"""Eq. 3 values, signs and limits; generalized forces vs Jᵀf; the standing model on its feet."""

import numpy as np
import pytest

from _contact_reference import lowered_random_state, reference_wrench
from gaitfd.contact.foot import ContactParams, default_feet, feet_arrays
from gaitfd.contact.friction import friction_state
from gaitfd.contact.volumetric import (
    _foot_wrench, contact_details, contact_generalized_forces, foot_wrenches,
)
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import frames, point_jacobian, point_velocity

MODEL = generic_human()
FEET = default_feet(MODEL)
FA = feet_arrays(MODEL, FEET)
PARAMS = ContactParams(stiction_m=0.0).as_array()   # the paper's law
# a rectangular foot 0.25 m long, its bottom at ȳ = −0.07 (foot frame)
RECT = np.array([[-0.05, -0.07], [0.20, -0.07], [0.20, 0.0], [-0.05, 0.0]])


def wrench(poly, oy, th=0.0, vx=0.0, vy=0.0, om=0.0, ox=0.0):
    out = np.empty(7)
    _foot_wrench(poly, PARAMS, friction_state()[0], ox, oy, th, vx, vy, om, out)
    return out


def test_unit_check_of_notes():
    """V = 0.25 m × 2 mm × 1 m = 5e-4 m³: k_h V^h ≈ 250 N; +0.1 m/s penetration adds 100 N."""
    w = wrench(RECT, 0.068)
    assert w[4] == pytest.approx(5e-4, rel=1e-12)
    assert w[1] == pytest.approx(1e5 * 5e-4 ** 0.79, rel=1e-12)
    assert w[1] == pytest.approx(246.71, abs=0.01)
    w2 = wrench(RECT, 0.068, vy=-0.1)
    assert w2[5] == pytest.approx(0.1)
    assert w2[1] - w[1] == pytest.approx(2e6 * 5e-4 * 0.1, rel=1e-12)   # 100 N
    assert w[2] == pytest.approx(0.075) and w[3] == pytest.approx(-0.001)


def test_damping_adds_force_when_penetrating_faster_and_clamps_at_zero():
    f = [wrench(RECT, 0.068, vy=v)[1] for v in (0.2, 0.0, -0.1, -0.3)]
    assert np.all(np.diff(f) > 0)
    # separating fast: k_h V^h + a_h V v_cn < 0 is clamped to 0 (no sticking)
    w = wrench(RECT, 0.068, vy=0.5, vx=0.3)
    assert w[1] == 0.0 and w[0] == 0.0


@pytest.mark.parametrize("v", [0.01, 0.1, 1.0])
def test_friction_opposes_sliding(v):
    fwd = wrench(RECT, 0.068, vx=v)
    back = wrench(RECT, 0.068, vx=-v)
    assert fwd[0] < 0 < back[0]
    assert fwd[0] == pytest.approx(-back[0])
    assert fwd[0] == pytest.approx(-0.34 * np.arctan(v / 0.034) * fwd[1], rel=1e-12)


def test_friction_tends_to_mu_f_pi_over_2():
    fn = wrench(RECT, 0.068)[1]
    w = wrench(RECT, 0.068, vx=20.0)
    assert -w[0] / w[1] == pytest.approx(0.34 * np.pi / 2, rel=2e-3)
    assert -wrench(RECT, 0.068, vx=0.034)[0] == pytest.approx(0.34 * np.pi / 4 * fn, rel=1e-12)


def test_centroid_velocity_includes_rotation():
    """A foot spinning about its ankle: v at the centroid = ω × (c − o)."""
    w = wrench(RECT, 0.068, om=2.0)
    cx, cy = w[2], w[3]
    assert w[5] == pytest.approx(-(2.0 * cx))            # v_cn = −v_y = −ω (cx − ox)
    assert w[6] == pytest.approx(-2.0 * (cy - 0.068))    # v_ct = −ω (cy − oy)


@pytest.mark.parametrize("stiction_m", [0.0, 1e-3])
@pytest.mark.parametrize("seed", range(5))
def test_kernel_matches_slow_reference(seed, stiction_m):
    """Stick-slip, stateless (the foot anchored where it is): f_t from the sliding speed alone."""
    rng = np.random.default_rng(seed)
    params = ContactParams(stiction_m=stiction_m).as_array()
    for _ in range(10):
        args = (rng.uniform(-1, 1), rng.uniform(0.055, 0.07), rng.normal(0, 0.15),
                *rng.normal(0, 0.3, 3))
        got = np.empty(7)
        fs = friction_state()[0]
        fs[1:4] = args[:3]                   # anchored at the current pose: Δ = 0
        _foot_wrench(FA.poly[0], params, fs, *args, got)
        ref = reference_wrench(FA.poly[0], params, *args)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)


def test_zero_force_above_ground():
    z = standing_state(MODEL, 0.001)
    zd = np.zeros(MODEL.ndof)
    zd[1] = -1.0                       # falling, but not touching yet
    assert np.all(contact_details(MODEL, FEET, z, zd) == 0.0)
    assert np.all(foot_wrenches(MODEL, FEET, z, zd) == 0.0)
    assert np.all(contact_generalized_forces(MODEL, FEET, z, zd) == 0.0)


def test_standing_lowered_5mm_touches_flat_with_equal_feet():
    z = standing_state(MODEL, -0.005)
    zd = np.zeros(MODEL.ndof)
    det = contact_details(MODEL, FEET, z, zd)
    W = foot_wrenches(MODEL, FEET, z, zd)
    np.testing.assert_array_equal(det[0], det[1])
    np.testing.assert_array_equal(W[0], W[1])
    shape = FEET.r
    L, dx = shape.length, shape.length / 9
    A = det[0, 4]
    # flat sole 5 mm deep, minus the curled ends: between (L − 2 knot spacings)·d and L·d
    assert (L - 2 * dx) * 0.005 < A < L * 0.005
    assert A == pytest.approx(0.875 * L * 0.005, rel=0.03)
    assert W[0, 1] == pytest.approx(1e5 * A ** 0.79, rel=1e-12)
    assert W[0, 1] == pytest.approx(481.3, abs=0.5)
    # centre of pressure mid-foot (symmetric sole), no tangential force, no moment
    heel, toe = MODEL.point_local[MODEL.point_names.index("r_heel")], \
        MODEL.point_local[MODEL.point_names.index("r_toe")]
    assert W[0, 2] == pytest.approx(0.5 * (heel[0] + toe[0]), abs=1e-9)
    assert W[0, 0] == 0.0 and W[0, 3] == 0.0
    assert det[0, 3] == pytest.approx(-0.0025, abs=3e-4)   # about half the depth
    Q = contact_generalized_forces(MODEL, FEET, z, zd)
    assert Q[1] == pytest.approx(2 * W[0, 1])
    assert Q[0] == 0.0


def random_contact_state(seed):
    return lowered_random_state(MODEL, FA, seed)


@pytest.mark.parametrize("seed", range(6))
def test_generalized_force_is_J_transpose_f_and_power_matches(seed):
    z, zd = random_contact_state(seed)
    det = contact_details(MODEL, FEET, z, zd)
    W = foot_wrenches(MODEL, FEET, z, zd)
    Q = contact_generalized_forces(MODEL, FEET, z, zd)
    assert np.any(det[:, 1] > 0)
    theta, origin = frames(MODEL, z)
    Qref = np.zeros(MODEL.ndof)
    power = 0.0
    for i, side in enumerate("rl"):
        seg = MODEL.feet[side]
        if det[i, 1] == 0:
            continue
        c = det[i, 2:4]
        c_local = np.array([[np.cos(theta[seg]), np.sin(theta[seg])],
                            [-np.sin(theta[seg]), np.cos(theta[seg])]]) @ (c - origin[seg])
        f = det[i, :2]
        Qref += point_jacobian(MODEL, z, seg, c_local).T @ f
        v = point_velocity(MODEL, z, zd, seg, c_local)
        np.testing.assert_allclose(v, [det[i, 6], -det[i, 5]], atol=1e-12)
        power += f @ v
        assert W[i, 2] == det[i, 2]
        assert W[i, 3] == pytest.approx(-det[i, 3] * det[i, 0])
    np.testing.assert_allclose(Q, Qref, rtol=1e-12, atol=1e-10)
    assert zd @ Q == pytest.approx(power, rel=1e-12, abs=1e-10)


def test_moment_about_cop_is_that_of_the_force_at_the_centroid():
    z, zd = random_contact_state(1)
    W = foot_wrenches(MODEL, FEET, z, zd)
    det = contact_details(MODEL, FEET, z, zd)
    for i in range(2):
        fx, fy, cx, cy = det[i, :4]
        # r × f with r = centroid − (px, 0)
        assert W[i, 3] == pytest.approx((cx - W[i, 2]) * fy - (cy - 0.0) * fx)


def test_facade_checks_shapes_and_types():
    with pytest.raises(ValueError, match="z"):
        foot_wrenches(MODEL, FEET, np.zeros(3), np.zeros(MODEL.ndof))
    with pytest.raises(ValueError, match="zd"):
        foot_wrenches(MODEL, FEET, np.zeros(MODEL.ndof), np.zeros(3))
    with pytest.raises(TypeError, match="feet"):
        foot_wrenches(MODEL, {"r": 1}, np.zeros(MODEL.ndof), np.zeros(MODEL.ndof))
    # precomputed arrays are accepted and give the same numbers
    z, zd = random_contact_state(2)
    np.testing.assert_array_equal(foot_wrenches(MODEL, FA, z, zd),
                                  foot_wrenches(MODEL, FEET, z, zd))


@pytest.mark.parametrize("stiction_m", [0.0, 1e-3])
def test_contact_series_is_the_facade_row_by_row(stiction_m):
    from gaitfd.contact.volumetric import contact_series
    from _contact_reference import lowered_random_state

    feet = default_feet(MODEL, ContactParams(stiction_m=stiction_m))
    states = [lowered_random_state(MODEL, feet_arrays(MODEL, feet), s) for s in range(6)]
    Z, ZD = np.array([s[0] for s in states]), np.array([s[1] for s in states])
    W = contact_series(MODEL, feet, Z, ZD)
    assert np.any(W[:, :, 1] > 0)
    for i in range(len(Z)):
        np.testing.assert_array_equal(W[i], foot_wrenches(MODEL, feet, Z[i], ZD[i]))
