"""Windows that start together are simulated once (gaitfd.window_runs): the cut of the longer run
is the shorter window's own run, failures inside the shorter window are kept, case 3 never shares."""

import numpy as np
import pytest

import gaitfd.window_runs as wr
from gaitfd.contact.foot import default_feet
from gaitfd.simulate import LossLimits, build_reference, simulate_case


@pytest.fixture(scope="module")
def windows(subject_inverse):
    subject, inv = subject_inverse
    w0 = subject.window[0]
    short = build_reference(subject, inv, (w0, w0 + 0.15), 1e-3)
    long = build_reference(subject, inv, (w0, w0 + 0.3), 1e-3)
    later = build_reference(subject, inv, (w0 + 0.05, w0 + 0.2), 1e-3)
    return subject, default_feet(subject.model), short, long, later


def test_a_reference_ends_on_its_grid(subject_inverse):
    """The references stop at the last grid time at or before the window's end (the integrator's
    step is then h itself, and windows with one start share their samples)."""
    subject, inv = subject_inverse
    w0 = subject.window[0]
    ref = build_reference(subject, inv, (w0, w0 + 0.1237), 1e-3)
    assert ref.t.shape == (124,) and ref.t[-1] <= w0 + 0.1237
    np.testing.assert_allclose(np.diff(ref.t), 1e-3, rtol=1e-9)


def test_the_cut_of_the_longer_run_is_the_shorter_runs_own(windows):
    subject, feet, short, long, later = windows
    assert wr.starts(short, long, 2) and not wr.starts(long, short, 2) and not wr.starts(later, long, 2)
    own = simulate_case(subject.model, short, feet, 2)
    got = wr.cut(simulate_case(subject.model, long, feet, 2), short)
    assert got.completed and got.traj.t.shape == own.traj.t.shape
    # the same run, to the bit: both windows are integrated on one grid with step h
    np.testing.assert_array_equal(got.traj.z, own.traj.z)
    np.testing.assert_array_equal(got.wrench, own.wrench)


def test_simulate_windows_runs_each_start_once(windows, monkeypatch):
    subject, feet, short, long, later = windows
    calls = []
    real = wr.simulate_case
    monkeypatch.setattr(wr, "simulate_case", lambda m, ref, *a, **k: calls.append(ref) or real(m, ref, *a, **k))
    out = wr.simulate_windows(subject.model, [short, long, later], feet, 2)
    assert [c.t.shape[0] for c in calls] == [long.t.shape[0], later.t.shape[0]]     # not short
    assert [r.traj.t.shape[0] for r in out] == [short.t.shape[0], long.t.shape[0], later.t.shape[0]]
    calls.clear()
    wr.simulate_windows(subject.model, [short, long], feet, 3, grf_weights=(1e-8, 1e-7, 1e-7))
    assert len(calls) == 2                  # case 3 tracks reaction rates, which end one-sided


def test_a_run_lost_inside_the_shorter_window_is_lost_there(windows):
    subject, feet, short, long, _ = windows
    stop = LossLimits(trunk_deg=1e-3)       # lost within a few ms
    own = simulate_case(subject.model, short, feet, 2, lost=stop)
    got = wr.simulate_windows(subject.model, [short, long], feet, 2, lost=stop)[0]
    assert not own.completed and not got.completed
    assert got.traj.failure_time_s == pytest.approx(own.traj.failure_time_s)
    assert got.traj.failure_reason == own.traj.failure_reason
