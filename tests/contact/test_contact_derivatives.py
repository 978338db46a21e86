"""Exact contact derivatives vs central finite differences (foot pose, z and ż)."""

import numpy as np
import pytest

from _contact_reference import close, fd, lowered_random_state
from gaitfd.contact.foot import ContactParams, default_feet, feet_arrays
from gaitfd.contact.derivatives import _foot_wrench_grad
from gaitfd.contact.friction import S0, TH0, _friction_reset, friction_state
from gaitfd.contact.penetration import _penetration, _penetration_grad
from gaitfd.contact.volumetric import (
    _foot_wrench, contact_derivatives, contact_generalized_forces, foot_wrenches,
)
from gaitfd.model.human import generic_human, standing_state
from gaitfd.model.kinematics import frames

MODEL = generic_human()
FEET = default_feet(MODEL)
FA = feet_arrays(MODEL, FEET)


@pytest.mark.parametrize("seed", range(5))
def test_penetration_grad(seed):
    rng = np.random.default_rng(seed)
    poly = FA.poly[0]
    checked = 0
    for _ in range(5):
        oy, th = rng.uniform(0.058, 0.07), rng.normal(0, 0.2)
        r = _penetration_grad(poly, oy, th)
        assert np.allclose(r[:3], _penetration(poly, oy, th), rtol=1e-13, atol=0)
        J = fd(lambda q: np.array(_penetration(poly, q[0], q[1])), [oy, th], 1e-7)
        got = np.array([[r[3], r[6]], [r[4], r[7]], [r[5], r[8]]])
        if r[0] > 0:
            close(got, J)
            checked += 1
    assert checked >= 3


@pytest.mark.parametrize("stiction_m", [0.0, 1e-3])
@pytest.mark.parametrize("seed", range(8))
def test_foot_wrench_grad_vs_finite_differences(seed, stiction_m):
    """Both friction laws; stick-slip from a committed bristle deflection and a step-start pose a
    few mm / mrad away (so the step's slip Δ is not 0)."""
    rng = np.random.default_rng(seed)
    params = ContactParams(stiction_m=stiction_m).as_array()
    fs = friction_state()[0]

    def f(p):
        out = np.empty(7)
        _foot_wrench(FA.poly[1], params, fs, *p, out)
        return out[:4]

    checked = 0
    for _ in range(5):
        p = np.array([rng.uniform(-1, 1), rng.uniform(0.058, 0.066), rng.normal(0, 0.15),
                      *rng.normal(0, 0.1, 3)])
        fs[S0] = rng.uniform(-0.8, 0.8) * stiction_m
        fs[S0 + 1:TH0 + 1] = p[:3] + rng.normal(0, [0.002, 0.002, 0.003])
        out = np.empty(7)
        g = np.empty((4, 6))
        _foot_wrench_grad(FA.poly[1], params, fs, *p, out, g)
        np.testing.assert_allclose(out[:4], f(p), rtol=1e-12, atol=1e-12)
        if out[1] > 0:
            close(g, fd(f, p, 1e-8))
            checked += 1
    assert checked >= 3


FA_SS = feet_arrays(MODEL, default_feet(MODEL, ContactParams(stiction_m=1e-3)))


@pytest.mark.parametrize("fa", [FA, FA_SS], ids=["viscous", "stick-slip"])
@pytest.mark.parametrize("seed", range(8))
def test_wrench_and_generalized_force_derivatives_vs_finite_differences(seed, fa):
    """Stick-slip: at a state anchored 1 ms of motion earlier, with a committed deflection."""
    FA = fa
    z, zd = lowered_random_state(MODEL, FA, seed)
    fs = friction_state()
    theta, origin = frames(MODEL, z - 1e-3 * zd)
    _friction_reset(fs, theta, origin, FA.seg)
    fs[:, S0] = np.random.default_rng(seed).uniform(-0.5e-3, 0.5e-3, fs.shape[0])
    d = contact_derivatives(MODEL, FA, z, zd, fs)
    W = foot_wrenches(MODEL, FA, z, zd, fs)
    assert np.any(W[:, 1] > 0)
    close(d.dW_dz, fd(lambda q: foot_wrenches(MODEL, FA, q, zd, fs), z, 1e-7))
    close(d.dW_dzd, fd(lambda q: foot_wrenches(MODEL, FA, z, q, fs), zd, 1e-6))
    close(d.dQ_dz, fd(lambda q: contact_generalized_forces(MODEL, FA, q, zd, fs), z, 1e-7))
    close(d.dQ_dzd, fd(lambda q: contact_generalized_forces(MODEL, FA, z, q, fs), zd, 1e-6))
    # feet off the ground contribute nothing; the base x only moves the CoP
    for i in range(2):
        if W[i, 1] == 0:
            assert np.all(d.dW_dz[i] == 0) and np.all(d.dW_dzd[i] == 0)
        else:
            assert d.dW_dz[i, 2, 0] == 1.0 and d.dW_dz[i, 1, 0] == 0.0


def test_derivatives_of_the_standing_model_by_hand():
    """Lowered flat standing, at rest: dfy/dy = −k_h h A^(h−1) L_wet, dfy/dẏ = −a_h A."""
    z = standing_state(MODEL, -0.005)
    zd = np.zeros(MODEL.ndof)
    d = contact_derivatives(MODEL, FEET, z, zd)
    W = foot_wrenches(MODEL, FEET, z, zd)
    A = (W[0, 1] / 1e5) ** (1 / 0.79)
    h = 1e-7
    Ap = (foot_wrenches(MODEL, FEET, z - h * np.eye(MODEL.ndof)[1], zd)[0, 1] / 1e5) ** (1 / 0.79)
    L_wet = (Ap - A) / h                      # wetted length of the sole (m)
    assert 0.8 * FEET.r.length < L_wet < FEET.r.length
    assert d.dW_dz[0, 1, 1] == pytest.approx(-1e5 * 0.79 * A ** (0.79 - 1) * L_wet, rel=1e-5)
    assert d.dW_dzd[0, 1, 1] == pytest.approx(-2e6 * A, rel=1e-12)
    # friction stiffness against sliding: dfx/dẋ = −μ_f / v_s · fn at rest
    assert d.dW_dzd[0, 0, 0] == pytest.approx(-0.34 / 0.034 * W[0, 1], rel=1e-12)
    np.testing.assert_allclose(d.dQ_dzd[1], d.dW_dzd[0, 1] + d.dW_dzd[1, 1])
