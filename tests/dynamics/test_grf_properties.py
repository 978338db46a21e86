"""Property tests (hypothesis) of the motion-consistent ground-reaction correction."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitfd.dynamics.grf import base_contribution, consistent_wrenches

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@st.composite
def problem(draw):
    n = draw(st.integers(1, 6))
    arr = lambda lo, hi, shape: np.array(draw(st.lists(st.floats(lo, hi), min_size=int(np.prod(shape)),
                                                        max_size=int(np.prod(shape))))).reshape(shape)
    base = np.c_[arr(-2, 3, (n,)), arr(0.7, 1.1, (n,))]
    wrench, contact = {}, {}
    for f in ("r", "l"):
        w = np.c_[arr(-200, 200, (n,)), arr(0, 900, (n,)), arr(-1, 4, (n,)), arr(-10, 10, (n,))]
        on = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
        w[~on] = 0.0
        wrench[f], contact[f] = w, on
    residual = arr(-200, 200, (n, 3))
    return base, wrench, residual, contact


@settings(max_examples=150, deadline=None)
@given(problem())
def test_correction_removes_the_base_residual_and_spares_feet_in_the_air(p):
    base, wrench, residual, contact = p
    out, unresolved = consistent_wrenches(base, wrench, residual, contact)
    added = sum(base_contribution(base, out[f]) - base_contribution(base, wrench[f]) for f in wrench)
    ok = ~unresolved
    np.testing.assert_allclose(added[ok], residual[ok], atol=1e-6 * (1 + np.abs(residual[ok]).max(initial=0)))
    assert np.array_equal(unresolved, ~(contact["r"] | contact["l"]))
    for f in wrench:
        air = ~contact[f]
        assert np.array_equal(out[f][air], wrench[f][air])          # no force on a foot in the air
        assert np.array_equal(out[f][:, 2], wrench[f][:, 2])        # the CoP is kept


@settings(max_examples=60, deadline=None)
@given(problem(), st.floats(0.2, 5.0))
def test_the_correction_is_the_smallest_one(p, scale):
    """Scaling the residual scales the correction (it is linear and minimal: zero residual, zero change)."""
    base, wrench, residual, contact = p
    a, _ = consistent_wrenches(base, wrench, residual, contact)
    b, _ = consistent_wrenches(base, wrench, scale * residual, contact)
    z, _ = consistent_wrenches(base, wrench, 0 * residual, contact)
    for f in wrench:
        np.testing.assert_allclose(b[f] - wrench[f], scale * (a[f] - wrench[f]), atol=1e-6 * (1 + scale * 1e3))
        np.testing.assert_allclose(z[f], wrench[f], atol=1e-9)
