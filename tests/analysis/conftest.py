"""Synthetic gait data for the analysis tests (no pipeline objects needed)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitfd.model.human import generic_human
from gaitfd.model.kinematics import model_points_trajectory
from gaitfd.model.segments import COORDINATES

PERIOD_S = 1.1


def synthetic_walk(duration_s: float = 1.2, rate_hz: float = 100.0, drift: float = 0.0):
    """(t (n,), Z (n, 14)) of a plausible planar walk: x at 1.3 m/s, sinusoidal joint angles,
    y set each frame so the lowest foot point touches y = 0. ``drift`` adds a growing error
    (what a simulation that loses track looks like)."""
    t = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    w = 2 * np.pi * t / PERIOD_S
    d = np.radians
    Z = np.zeros((t.size, len(COORDINATES)))
    c = {n: i for i, n in enumerate(COORDINATES)}
    for side, ph in (("r", 0.0), ("l", np.pi)):
        Z[:, c[f"{side}_hip"]] = d(5 + 20 * np.cos(w + ph))
        Z[:, c[f"{side}_knee"]] = d(-5 - 25 * (1 - np.cos(w + ph - 2.2)))
        Z[:, c[f"{side}_ankle"]] = d(8 * np.sin(w + ph))
        Z[:, c[f"{side}_shoulder"]] = d(-15 * np.cos(w + ph))
        Z[:, c[f"{side}_elbow"]] = d(-25 + 5 * np.cos(w + ph))
    Z[:, c["trunk"]] = d(-4 + 2 * np.sin(2 * w))
    Z[:, c["neck"]] = d(3 * np.sin(2 * w))
    Z[:, c["x"]] = 1.3 * t + 0.02 * np.sin(2 * w)
    if drift:
        Z[:, 3:] += drift * (t / duration_s)[:, None] * d(10)
        Z[:, c["x"]] += drift * 0.2 * t ** 2
        Z[:, c["trunk"]] += drift * d(6) * t
    model = generic_human()
    P = model_points_trajectory(model, Z)
    Z[:, c["y"]] = -P[:, :, 1].min(axis=1)
    return t, Z


@pytest.fixture(scope="session")
def walk():
    """Reference and 'simulated' walks with their model points (n, npts, 2)."""
    model = generic_human()
    t, Z = synthetic_walk()
    _, Zs = synthetic_walk(drift=1.0)
    return {
        "t": t, "Z": Z, "Zs": Zs,
        "P": model_points_trajectory(model, Z), "Ps": model_points_trajectory(model, Zs),
    }


def grf_series(t: np.ndarray, phase: float = 0.0, scale: float = 1.0) -> np.ndarray:
    """(n, 4) [fx, fy, px, mz] of a double-hump stance (≈ 60 % of a cycle), zero in swing."""
    s = ((t / PERIOD_S + phase) % 1.0) / 0.6
    stance = s < 1.0
    fy = np.where(stance, 700 * (np.sin(np.pi * s) + 0.25 * np.sin(3 * np.pi * s)), 0.0) * scale
    fx = np.where(stance, -120 * np.sin(2 * np.pi * s), 0.0) * scale
    px = np.where(stance, 0.5 + 1.3 * t - 0.1 + 0.25 * s, 0.0)
    return np.column_stack([fx, fy, px, np.zeros_like(t)])


@pytest.fixture(scope="session")
def grf():
    """The :func:`grf_series` maker."""
    return grf_series
