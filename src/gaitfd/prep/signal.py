"""Zero-lag low-pass filtering and smooth spline trajectories with analytic derivatives."""

from __future__ import annotations

import numpy as np
from scipy import interpolate, signal

from gaitfd.errors import UserError


def lowpass(x: np.ndarray, rate_hz: float, cutoff_hz: float, order: int = 4, axis: int = 0) -> np.ndarray:
    """Zero-lag Butterworth low-pass of uniformly sampled ``x`` along ``axis``.

    Forward–backward (``scipy.signal.sosfiltfilt``), so the whole filter has order 2·``order``
    and no phase lag. ``cutoff_hz`` is the −3 dB point of the *whole* filter: the single-pass
    design cutoff is raised by Winter's correction (Research Methods in Biomechanics, 2009), the
    usual biomechanics convention. Padding: odd reflection about each end sample over about three
    periods of the cutoff (at most n − 1 samples), which keeps the end values and slopes.
    """
    x = np.asarray(x, dtype=float)
    nyquist = 0.5 * float(rate_hz)
    if not 0.0 < cutoff_hz < nyquist:
        raise UserError(
            "cutoff_hz",
            f"low-pass cutoff {cutoff_hz:g} Hz must be above 0 and below the Nyquist frequency "
            f"{nyquist:g} Hz of data sampled at {rate_hz:g} Hz",
            "choose a lower cutoff",
        )
    if not np.all(np.isfinite(x)):
        raise UserError("lowpass", "the signal contains NaN or infinite samples (gaps)", "fill the gaps first")
    n = x.shape[axis]
    if n < 4:
        raise ValueError(f"need at least 4 samples to filter, got {n}")
    # two passes: |H|^2 of one pass = 1/sqrt(2) at the target cutoff (in the bilinear-warped domain)
    correction = (2.0 ** (1.0 / 2.0) - 1.0) ** (1.0 / (2.0 * order))
    warped = np.tan(np.pi * cutoff_hz / rate_hz) / correction
    design_hz = np.arctan(warped) * rate_hz / np.pi
    sos = signal.butter(order, design_hz, btype="low", fs=rate_hz, output="sos")
    padlen = int(min(n - 1, np.ceil(3.0 * rate_hz / cutoff_hz)))
    return signal.sosfiltfilt(sos, x, axis=axis, padtype="odd", padlen=padlen)


class SplineTrajectory:
    """A smooth trajectory q(t) through samples, with analytic derivatives.

    ``t`` (n,) s strictly increasing; ``q`` (n,) or (n, k). Default: the interpolating spline of
    degree ``k`` (quintic, ``scipy.interpolate.make_interp_spline``, not-a-knot ends). With
    ``noise_std`` (scalar or (k,), units of q) a smoothing spline of degree ``k`` per column
    (``scipy.interpolate.make_splrep`` with s = n·noise_std²: the fit stays within about one
    noise standard deviation RMS of the samples). ``SplineTrajectory.gcv`` makes cubic
    smoothing splines with the smoothing chosen by generalised cross-validation.
    ``value``, ``d1``, ``d2`` take any time array inside [t[0], t[-1]] and return
    shape t.shape + q.shape[1:].
    """

    def __init__(self, t: np.ndarray, q: np.ndarray, k: int = 5, noise_std=None):
        t, q = self._check(t, q)
        if noise_std is None:
            splines = [interpolate.make_interp_spline(t, q, k=k, axis=0)]
        else:
            sd = np.broadcast_to(np.asarray(noise_std, dtype=float), q.shape[1:] or (1,))
            cols = q.reshape(len(t), -1)
            splines = [
                interpolate.make_splrep(t, cols[:, j], k=k, s=len(t) * float(sd.ravel()[j]) ** 2)
                for j in range(cols.shape[1])
            ]
        self._set(t, q, splines)

    @classmethod
    def gcv(cls, t: np.ndarray, q: np.ndarray) -> SplineTrajectory:
        """Cubic smoothing splines, one per column, smoothing chosen by GCV
        (``scipy.interpolate.make_smoothing_spline``)."""
        t, q = cls._check(t, q)
        cols = q.reshape(len(t), -1)
        obj = cls.__new__(cls)
        obj._set(t, q, [interpolate.make_smoothing_spline(t, cols[:, j]) for j in range(cols.shape[1])])
        return obj

    @staticmethod
    def _check(t, q):
        t = np.asarray(t, dtype=float)
        q = np.asarray(q, dtype=float)
        if t.ndim != 1 or q.shape[:1] != t.shape:
            raise ValueError(f"t must be (n,) and q (n, ...); got {t.shape} and {q.shape}")
        if np.any(np.diff(t) <= 0):
            raise ValueError("t must be strictly increasing")
        if not np.all(np.isfinite(q)):
            raise ValueError("q contains NaN or infinite samples")
        return t, q

    def _set(self, t, q, splines):
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self._shape = q.shape[1:]
        self._splines = [(s, s.derivative(1), s.derivative(2)) for s in splines]

    def _eval(self, t, which: int) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        tol = 1e-9 * max(1.0, abs(self.t1 - self.t0))
        if t.size and (t.min() < self.t0 - tol or t.max() > self.t1 + tol):
            raise ValueError(f"times outside the spline's range [{self.t0}, {self.t1}] s")
        t = np.clip(t, self.t0, self.t1)
        parts = [s[which](t) for s in self._splines]
        if len(parts) == 1:
            return parts[0]
        return np.stack(parts, axis=-1).reshape(t.shape + self._shape)

    def value(self, t) -> np.ndarray:
        """q(t), units of q."""
        return self._eval(t, 0)

    def d1(self, t) -> np.ndarray:
        """dq/dt, units of q per s."""
        return self._eval(t, 1)

    def d2(self, t) -> np.ndarray:
        """d²q/dt², units of q per s²."""
        return self._eval(t, 2)
