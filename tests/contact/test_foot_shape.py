"""The sole spline, the default feet and the kernels' arrays."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from gaitfd.contact.foot import (
    N_KNOTS, ContactParams, Feet, FootShape, _spline_eval, default_feet, default_foot_shape,
    feet_arrays,
)
from gaitfd.model.human import generic_human

MODEL = generic_human()


def test_spline_is_scipys_natural_cubic_and_numba_evaluates_it():
    rng = np.random.default_rng(0)
    x = np.linspace(-0.06, 0.21, 10)
    y = -0.07 + rng.normal(0, 0.005, 10)
    s = FootShape(x, y)
    ref = CubicSpline(x, y, bc_type="natural")
    xs = np.linspace(x[0], x[-1], 777)
    np.testing.assert_allclose(s(xs), ref(xs), rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.coefs, ref.c, rtol=0, atol=0)
    assert s.coefs.shape == (4, 9) and s.coefs.flags.c_contiguous and not s.coefs.flags.writeable
    assert _spline_eval(s.x, s.coefs, 0.1234) == pytest.approx(float(ref(0.1234)), abs=1e-15)
    np.testing.assert_allclose(s(x), y, atol=1e-15)            # interpolates the ordinates
    assert ref(x[[0, -1]], 2) == pytest.approx([0.0, 0.0], abs=1e-10)   # natural ends


def test_footshape_validation():
    x = np.linspace(0, 0.2, 10)
    with pytest.raises(ValueError, match="increasing"):
        FootShape(x[::-1], np.zeros(10))
    with pytest.raises(ValueError, match="ordinates"):
        FootShape(x, np.zeros(9))
    with pytest.raises(ValueError, match="at least 4"):
        FootShape(x[:3], np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        FootShape(x, np.r_[np.nan, np.zeros(9)])
    s = FootShape(x, np.zeros(10))
    assert s.with_ordinates(np.ones(10)) == FootShape(x, np.ones(10))
    assert s != s.with_ordinates(np.ones(10))


@pytest.mark.parametrize("side", ["r", "l"])
def test_default_foot_shape_is_flat_with_rounded_ends(side):
    s = default_foot_shape(MODEL, side)
    heel = MODEL.point_local[MODEL.point_names.index(f"{side}_heel")]
    toe = MODEL.point_local[MODEL.point_names.index(f"{side}_toe")]
    assert s.x.size == N_KNOTS
    assert s.x[0] == heel[0] and s.x[-1] == pytest.approx(toe[0])
    np.testing.assert_allclose(np.diff(s.x), s.length / 9, rtol=1e-12)
    assert s.y[0] - heel[1] == pytest.approx(0.005) and s.y[-1] - toe[1] == pytest.approx(0.005)
    np.testing.assert_allclose(s.y[2:-2], heel[1], atol=5e-5)      # flat in the middle
    xs = np.linspace(s.x[0], s.x[-1], 2001)
    assert s(xs).min() > heel[1] - 2e-5                             # no dip below the flat
    assert s(xs).max() == pytest.approx(heel[1] + 0.005)


def test_feet_arrays_layout():
    feet = default_feet(MODEL, ContactParams(n_sole_points=41))
    fa = feet_arrays(MODEL, feet)
    assert fa.seg.tolist() == [MODEL.feet["r"], MODEL.feet["l"]] and fa.seg.dtype == np.int64
    assert fa.poly.shape == (2, 43, 2) and fa.poly.flags.c_contiguous
    np.testing.assert_array_equal(fa.params, [1e5, 0.79, 2e6, 0.34, 0.034, 0.0])
    for P in fa.poly:                                  # counter-clockwise, closed at ankle level
        x, y = P[:, 0], P[:, 1]
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
        assert P[-1, 1] == 0.0 and P[-2, 1] == 0.0
    np.testing.assert_allclose(fa.poly[0, :41], feet.r.sole(41))


def test_contact_params_defaults_and_validation():
    p = ContactParams()
    assert (p.k_h, p.h, p.a_h, p.mu_f, p.v_s) == (1e5, 0.79, 2e6, 0.34, 0.034)
    assert 40 <= p.n_sole_points <= 60
    for bad in ({"k_h": 0}, {"h": -1}, {"a_h": -1.0}, {"v_s": 0.0}, {"mu_f": float("nan")},
                {"n_sole_points": 3}, {"n_sole_points": 10.0}, {"k_h": True}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            ContactParams(**bad)
    with pytest.raises(ValueError, match="side"):
        default_feet(MODEL).shape("x")
    assert isinstance(default_feet(MODEL), Feet)
