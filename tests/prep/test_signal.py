import numpy as np
import pytest

from gaitfd.errors import UserError
from gaitfd.prep import SplineTrajectory, lowpass


def _gain(f_hz, rate=600.0, cutoff=6.0):
    t = np.arange(0, 10, 1 / rate)
    x = np.sin(2 * np.pi * f_hz * t)
    y = lowpass(x, rate, cutoff)
    mid = slice(len(t) // 4, 3 * len(t) // 4)
    # least-squares amplitude and phase of the output against sin/cos at f
    basis = np.column_stack([np.sin(2 * np.pi * f_hz * t[mid]), np.cos(2 * np.pi * f_hz * t[mid])])
    a, b = np.linalg.lstsq(basis, y[mid], rcond=None)[0]
    return np.hypot(a, b), np.arctan2(b, a)


def test_lowpass_gains_and_zero_lag():
    g2, phase2 = _gain(2.0)
    g20, _ = _gain(20.0)
    g6, phase6 = _gain(6.0)
    assert g2 == pytest.approx(1.0, abs=0.005)
    assert g20 < 0.002
    assert g6 == pytest.approx(2**-0.5, abs=0.01)  # cutoff = -3 dB of the whole zero-lag filter
    assert abs(phase2) < 1e-6 and abs(phase6) < 1e-6


def test_lowpass_axis_edges_and_errors():
    rate = 60.0
    t = np.arange(0, 2.5, 1 / rate)
    slow = np.column_stack([np.sin(2 * np.pi * 1.0 * t), 1.0 + 0.5 * t])
    noisy = slow + 0.02 * np.sin(2 * np.pi * 25.0 * t)[:, None]
    y = lowpass(noisy, rate, 6.0)
    assert y.shape == slow.shape
    assert np.max(np.abs(y - slow)) < 0.01  # the ramp and the ends survive the padding
    np.testing.assert_allclose(lowpass(noisy.T, rate, 6.0, axis=1), y.T, atol=1e-12)
    with pytest.raises(UserError, match="Nyquist"):
        lowpass(noisy, rate, 30.0)
    with pytest.raises(UserError, match="NaN"):
        lowpass(np.where(t > 1, np.nan, t), rate, 6.0)


def test_spline_derivatives_match_sin():
    w = 2 * np.pi * 1.5
    t = np.arange(0, 2.5 + 1e-9, 1 / 60)
    q = np.column_stack([np.sin(w * t), 2 * np.cos(w * t)])
    sp = SplineTrajectory(t, q)  # quintic interpolation
    tt = np.linspace(0.2, 2.3, 500)
    np.testing.assert_allclose(sp.value(tt), np.column_stack([np.sin(w * tt), 2 * np.cos(w * tt)]), atol=1e-6)
    np.testing.assert_allclose(sp.d1(tt), np.column_stack([w * np.cos(w * tt), -2 * w * np.sin(w * tt)]), atol=1e-4 * w)
    np.testing.assert_allclose(sp.d2(tt), np.column_stack([-w**2 * np.sin(w * tt), -2 * w**2 * np.cos(w * tt)]), atol=2e-3 * w**2)
    assert sp.value(1.0).shape == (2,) and sp.d2(np.zeros((3, 4)) + 1).shape == (3, 4, 2)
    one = SplineTrajectory(t, q[:, 0])
    assert one.d1(tt).shape == tt.shape
    with pytest.raises(ValueError, match="outside"):
        sp.value([2.6])


def test_smoothing_splines_on_noisy_sin():
    w = 2 * np.pi * 1.0
    t = np.arange(0, 2.5 + 1e-9, 1 / 60)
    rng = np.random.default_rng(3)
    sd = 0.01
    q = np.sin(w * t) + rng.normal(0, sd, t.size)
    tt = np.linspace(0.3, 2.2, 300)
    true_d1, true_d2 = w * np.cos(w * tt), -(w**2) * np.sin(w * tt)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))
    interp = SplineTrajectory(t, q)
    smooth = SplineTrajectory(t, q, noise_std=sd)
    gcv = SplineTrajectory.gcv(t, q)
    # interpolating noisy data amplifies the noise in the derivatives; smoothing does not
    assert rms(interp.d1(tt) - true_d1) > 0.5
    assert rms(smooth.d1(tt) - true_d1) < 0.15
    assert rms(gcv.d1(tt) - true_d1) < 0.15
    assert rms(smooth.d2(tt) - true_d2) < 0.2 * w**2
    assert rms(smooth.value(t) - q) == pytest.approx(sd, rel=0.3)
