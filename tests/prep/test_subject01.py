"""The shipped OpenSim subject01 walk (numbers from its PROVENANCE.md)."""

import numpy as np
import pytest

from gaitfd.prep import default_window, longest_window, prepare_forces, prepare_markers

FORCE_DT = 1 / 600
PROVENANCE_ROUNDING = 0.0005  # its event times are given to the ms


@pytest.fixture(scope="module")
def prepared(subject01):
    markers, forces = subject01
    return markers, prepare_forces(forces, markers, speed="auto")


def test_subject01_belt_speed_and_ground(prepared):
    _, pf = prepared
    assert pf.belt_speed_mps == pytest.approx(1.12, abs=0.05)
    assert pf.ground_y_m == pytest.approx(-0.0075, abs=1e-6)


def test_subject01_events_and_windows(prepared):
    _, pf = prepared
    ev = pf.events
    tol = FORCE_DT + PROVENANCE_ROUNDING
    np.testing.assert_allclose(ev["r"].heel_strikes, [0.618, 1.853], atol=tol)
    np.testing.assert_allclose(ev["r"].toe_offs, [0.165, 1.410], atol=tol)
    np.testing.assert_allclose(ev["l"].heel_strikes, [1.247, 2.460], atol=tol)
    np.testing.assert_allclose(ev["l"].toe_offs, [0.788, 2.018], atol=tol)
    window = default_window(ev, pf.valid_start_s, pf.valid_end_s)
    assert window == pytest.approx((0.618, 1.853), abs=0.005)
    assert longest_window(ev, pf.valid_start_s, pf.valid_end_s) == pytest.approx((0.618, 2.460), abs=0.005)
    # body weight check of the provenance: mean total vertical force over the stride ≈ 714.8 N
    s = (pf.time >= window[0]) & (pf.time <= window[1])
    assert np.mean(pf.column("r", "fy")[s] + pf.column("l", "fy")[s]) == pytest.approx(714.8, abs=2.0)


def test_subject01_stance_heel_still_overground(prepared):
    markers, pf = prepared
    t, xy = prepare_markers(markers, pf.belt_speed_mps, pf.ground_y_m)
    heel = xy[:, markers.index("R.Heel")]
    mid = (t > 0.85) & (t < 1.10)  # right mid-stance (stance 0.618–1.410 s)
    assert np.ptp(heel[mid, 0]) < 0.005  # m: the planted heel barely moves overground
    assert 0.0 < np.min(heel[mid, 1]) < 0.12  # heel marker a few cm above the ground
    # the CoP progresses forwards (overground) through the stance
    px = pf.column("r", "px")
    assert px[np.searchsorted(pf.time, 1.35)] - px[np.searchsorted(pf.time, 0.65)] > 0.15
