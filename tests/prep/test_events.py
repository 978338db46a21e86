import numpy as np
import pytest

from conftest import half_sine_crossings, half_sine_force
from gaitfd.errors import UserError
from gaitfd.prep import GaitEvents, contact_intervals, default_window, longest_window


def test_hysteresis_ignores_chatter_around_threshold():
    t = np.arange(0, 1, 0.001)
    fy = np.zeros_like(t)
    fy[(t >= 0.2) & (t < 0.7)] = 300.0
    # chatter 14–26 N around the 20 N threshold before the rise and after the fall
    chatter = 20.0 + 6.0 * np.sign(np.sin(2 * np.pi * 200 * t))
    fy[(t >= 0.15) & (t < 0.2)] = chatter[(t >= 0.15) & (t < 0.2)]
    fy[(t >= 0.7) & (t < 0.75)] = chatter[(t >= 0.7) & (t < 0.75)]
    ivs = contact_intervals(t, fy, on_N=20.0, off_N=10.0)
    assert len(ivs) == 1
    assert ivs[0].start == pytest.approx(0.15, abs=0.002)  # first upward crossing of 20 N
    assert ivs[0].end == pytest.approx(0.75, abs=0.003)  # last downward crossing of 20 N
    assert not ivs[0].open_start and not ivs[0].open_end
    # without hysteresis (off = on) the chatter splits the contact into many short ones
    assert len(contact_intervals(t, fy, on_N=20.0, off_N=20.0, min_duration_s=0.0)) > 10
    # a real dip below the off level does split it
    fy2 = fy.copy()
    fy2[(t >= 0.4) & (t < 0.45)] = 5.0
    assert len(contact_intervals(t, fy2)) == 2


def test_events_on_synthetic_force_curves():
    t = np.arange(0, 2.5, 1 / 1000)
    stances = [(-0.3, 0.4), (1.0, 1.7), (2.2, 2.9)]
    ivs = contact_intervals(t, half_sine_force(t, stances))
    assert [(iv.open_start, iv.open_end) for iv in ivs] == [(True, False), (False, False), (False, True)]
    assert ivs[0].start == 0.0 and ivs[2].end == pytest.approx(t[-1])
    hs, to = half_sine_crossings(1.0, 1.7, 20.0)
    assert ivs[1].start == pytest.approx(hs, abs=1e-5)
    assert ivs[1].end == pytest.approx(to, abs=1e-5)
    assert ivs[0].end == pytest.approx(half_sine_crossings(-0.3, 0.4, 20.0)[1], abs=1e-5)
    assert ivs[2].start == pytest.approx(half_sine_crossings(2.2, 2.9, 20.0)[0], abs=1e-5)
    # a 10 ms spike in swing is dropped
    fy = half_sine_force(t, stances)
    fy[(t > 0.7) & (t < 0.71)] = 60.0
    assert len(contact_intervals(t, fy)) == 3
    # no data (NaN) makes the neighbouring contact ends open
    fy[(t > 1.3) & (t < 1.4)] = np.nan
    mid = [iv for iv in contact_intervals(t, fy) if 0.9 < iv.start < 1.5 or 0.9 < iv.end < 1.5]
    assert [(iv.open_start, iv.open_end) for iv in mid] == [(False, True), (True, False)]


def _walk(t):
    r = [(-0.3, 0.4), (0.9, 1.6), (2.1, 2.8)]
    l = [(0.25, 0.95), (1.45, 2.15)]
    return GaitEvents.from_forces(t, {"r": half_sine_force(t, r), "l": half_sine_force(t, l)}), r, l


def test_gait_events_and_windows():
    t = np.arange(0, 2.5, 1 / 600)
    ev, r, l = _walk(t)
    c = lambda a, b: half_sine_crossings(a, b, 20.0)
    np.testing.assert_allclose(ev["r"].heel_strikes, [c(*r[1])[0], c(*r[2])[0]], atol=1e-4)
    np.testing.assert_allclose(ev["r"].toe_offs, [c(*r[0])[1], c(*r[1])[1]], atol=1e-4)
    np.testing.assert_allclose(ev["l"].heel_strikes, [c(*l[0])[0], c(*l[1])[0]], atol=1e-4)
    np.testing.assert_allclose(ev["l"].toe_offs, [c(*l[0])[1], c(*l[1])[1]], atol=1e-4)
    start, end = default_window(ev, 0.0, 2.5)
    assert (start, end) == pytest.approx((c(*r[1])[0], c(*r[2])[0]), abs=1e-4)
    assert default_window(ev, 0.0, 2.5, foot="l") == pytest.approx((c(*l[0])[0], c(*l[1])[0]), abs=1e-4)
    assert longest_window(ev, 0.0, 2.5) == pytest.approx((c(*l[0])[0], c(*r[2])[0]), abs=1e-4)


def test_default_window_error_without_complete_cycle():
    t = np.arange(0, 2.5, 1 / 600)
    ev, _, _ = _walk(t)
    # forces valid only up to 2.0 s: the second right heel strike (≈2.11 s) is outside
    with pytest.raises(UserError, match="no complete right gait cycle") as err:
        default_window(ev, 0.0, 2.0)
    assert err.value.where == "window"
    with pytest.raises(UserError, match="fewer than two heel strikes"):
        longest_window(ev, 1.0, 1.4)


def test_flight_phases_are_the_stretches_with_no_foot_loaded():
    """A run (Hamner & Delp's treadmill runs): stances 0.0–0.25 and 0.32–0.57 s, flights between."""
    from gaitfd.prep.events import ContactInterval, flight_phases
    run = {"r": (ContactInterval(0.0, 0.25), ContactInterval(0.64, 0.89)), "l": (ContactInterval(0.32, 0.57),)}
    got = flight_phases(run, 0.0, 0.89)
    assert [(round(a, 3), round(b, 3)) for a, b in got] == [(0.25, 0.32), (0.57, 0.64)]
    walk = {"r": (ContactInterval(0.0, 0.62),), "l": (ContactInterval(0.5, 1.1),)}   # double support
    assert flight_phases(walk, 0.0, 1.1) == []
    assert flight_phases(walk, 0.0, 1.115) == []                 # 15 ms at the end: under min_s
    assert [(round(a, 3), round(b, 3)) for a, b in flight_phases(walk, 0.0, 1.2)] == [(1.1, 1.2)]
