"""The forces are low-passed like the kinematics, but the plates' contacts stay where they are."""

import numpy as np
import pytest

from gaitfd.prep.prepare import PreparedForces, lowpass_forces


def _stance(t, a, b, peak=800.0):
    """A vertical force: a half-sine stance on [a, b] with a 300 N heel-strike spike (15 ms) on it."""
    fy = np.where((t >= a) & (t <= b), peak * np.sin(np.pi * np.clip((t - a) / (b - a), 0, 1)), 0.0)
    fy += np.where((t >= a) & (t <= a + 0.015), 300.0 * np.sin(np.pi * (t - a) / 0.015), 0.0)
    return fy


@pytest.fixture
def forces():
    t = np.arange(0.0, 2.0, 1e-3)
    feet = {}
    for f, (a, b) in (("r", (0.2, 0.9)), ("l", (0.75, 1.5))):
        fy = _stance(t, a, b)
        fx = 0.15 * fy * np.cos(np.pi * np.clip((t - a) / (b - a), 0, 1))
        px = np.where(fy > 0, 0.3 + 0.25 * (t - a) / (b - a), 0.0) + 1.2 * t
        feet[f] = np.column_stack([fx, fy, px, 0.01 * fy])
    return PreparedForces(t, feet, {}, 1.2, 0.0, 0.0, 1.999)


def test_the_spike_is_gone_the_stance_stays(forces):
    out = lowpass_forces(forces, 6.0)
    t = forces.time
    for f, (a, b) in (("r", (0.2, 0.9)), ("l", (0.75, 1.5))):
        raw, fil = forces.feet[f], out.feet[f]
        loaded = raw[:, 1] >= forces.off_N
        assert np.array_equal(fil[:, 1] > 0, loaded & (fil[:, 1] > 0))   # no force where the plate read none
        on = t[fil[:, 1] > 0]
        assert on[0] == pytest.approx(a, abs=0.01) and on[-1] == pytest.approx(b, abs=0.01)
        spike = (t > a) & (t < a + 0.015)
        assert (raw[spike, 1] - fil[spike, 1]).max() > 150                # the 300 N spike mostly removed
        mid = (t > a + 0.2) & (t < b - 0.2)
        np.testing.assert_allclose(fil[mid, 1], raw[mid, 1], rtol=0.03)  # the stance itself kept
        np.testing.assert_allclose(fil[mid, 2], raw[mid, 2], atol=2e-3)  # CoP from the filtered moment
        assert np.all(fil[~loaded][:, [0, 1, 3]] == 0.0)


def test_a_lower_cutoff_smooths_more(forces):
    raw = forces.feet["r"][:, 1]
    near = (forces.time > 0.19) & (forces.time < 0.3)                  # around the heel-strike spike
    left = [np.abs(lowpass_forces(forces, c).feet["r"][near, 1] - raw[near]).max() for c in (40.0, 6.0)]
    assert left[1] > 1.5 * left[0]                                     # 6 Hz removes more of it than 40 Hz
