"""Contact timing of the model's feet against the plates, and the slip of a stance foot."""

import numpy as np
import pytest

from gaitfd.analysis.contact_timing import contact_timing, timing_problems
from gaitfd.analysis.metrics import stance_slip
from gaitfd.model.human import generic_human
from gaitfd.model.kinematics import frames, points_world

BW = 700.0


def _box(t, a, b, level=600.0):
    return np.where((t >= a) & (t < b), level, 0.0)


def test_matching_contacts_hold_and_shifted_ones_are_measured():
    t = np.arange(0.0, 1.5, 1e-3)
    meas = np.column_stack([_box(t, 0.2, 0.8), _box(t, 0.7, 1.3)])
    same = contact_timing(t, meas, meas, BW)
    assert same["holds"] and same["max_abs_error_s"] == 0.0
    model = np.column_stack([_box(t, 0.23, 0.78) + _box(t, 0.95, 0.97, 50.0), _box(t, 0.7, 1.3)])
    rep = contact_timing(t, model, meas, BW)
    r = rep["r"]
    assert r["heel_strike_error_s"] == [pytest.approx(0.03)] and r["toe_off_error_s"] == [pytest.approx(-0.02)]
    assert r["extra_events"] == 2                                      # the touch in swing: down and up
    assert r["contact_while_unloaded_s"] == pytest.approx(0.02, abs=2e-3)
    assert r["no_contact_while_loaded_s"] == pytest.approx(0.05, abs=2e-3)
    assert rep["l"]["max_abs_error_s"] == 0.0 and not rep["holds"] and rep["max_abs_error_s"] == pytest.approx(0.03)
    assert timing_problems(rep) == ["right heel strike 30 ms late",
                                    "right foot: 2 contact event(s) the plates do not have "
                                    "(20 ms in contact while its plate reads zero)"]  # the 20 ms toe-off is within
    within = contact_timing(t, np.column_stack([_box(t, 0.21, 0.79), meas[:, 1]]), meas, BW)
    assert within["holds"] and timing_problems(within) == []           # 10 ms: inside ±20 ms


def test_a_stance_missed_by_the_model_is_counted_and_the_window_bounds_events():
    t = np.arange(0.0, 1.5, 1e-3)
    meas = np.column_stack([_box(t, 0.2, 0.8), _box(t, 0.7, 1.3)])
    model = np.column_stack([np.zeros_like(t), meas[:, 1]])
    rep = contact_timing(t, model, meas, BW)
    assert rep["r"]["missed_events"] == 2 and rep["r"]["heel_strike_error_s"] == [None]
    assert timing_problems(rep) == ["right foot: 2 measured contact event(s) with no model contact"]
    assert contact_timing(t, model, meas, BW, window=(0.85, 1.5))["r"]["missed_events"] == 0


def test_a_sole_already_down_when_the_replay_starts_is_at_least_that_early():
    """Schreiber & Moissenet's 2014014_C4_05: the replayed right heel grazes the ground 106 ms before
    the plate loads at the window's start, 6 ms before the replay's 100 ms margin: no model edge, so
    it was a "missed" event with no error; with ``on_at_start`` it is a heel strike ≥ 100 ms early.
    The trailing foot, in stance at t[0] with its strike long before, is not an event."""
    t = np.arange(0.526, 1.5, 1e-3)
    window = (0.626, 1.4)
    meas = np.column_stack([_box(t, 0.626, 1.3), _box(t, 0.0, 0.75)])
    model = np.column_stack([_box(t, 0.52, 1.3, 30.0) + _box(t, 0.626, 1.3), meas[:, 1]])
    plain = contact_timing(t, model, meas, BW, window)
    assert plain["r"]["heel_strike_error_s"] == [None] and plain["r"]["max_abs_error_s"] == 0.0
    rep = contact_timing(t, model, meas, BW, window, on_at_start=True)
    assert rep["r"]["heel_strike_error_s"] == [pytest.approx(-0.1, abs=1e-3)] and rep["r"]["missed_events"] == 0
    assert rep["l"]["extra_events"] == 0 and rep["l"]["missed_events"] == 0 and not rep["holds"]
    assert contact_timing(t, meas, meas, BW, window, on_at_start=True)["holds"]


def test_a_plate_ringing_about_the_threshold_at_toe_off_makes_one_event():
    t = np.arange(0.0, 1.5, 1e-3)
    meas = np.column_stack([_box(t, 0.2, 0.8), _box(t, 0.7, 1.3)])
    model = meas.copy()
    ring = (t >= 0.8) & (t < 0.812)
    meas[ring, 0] = np.where((t[ring] * 1000).round() % 4 < 2, 20.0, 5.0)  # 14 N threshold, crossed 6 times
    rep = contact_timing(t, model, meas, BW)
    assert rep["r"]["toe_off_error_s"] == [pytest.approx(-0.010, abs=1.5e-3)] and rep["r"]["missed_events"] == 0
    assert rep["holds"]
    # a real second contact, 30 ms after the first ends, stays one of its own (the model misses its 2 events)
    meas[ring, 0] = 0.0
    meas[(t >= 0.83) & (t < 0.86), 0] = 100.0
    assert contact_timing(t, model, meas, BW)["r"]["missed_events"] == 2


def _rotated(model, z, p, eps, sign):
    c, s = np.cos(eps), np.sin(eps)
    z2 = z.copy()
    d = z[:2] - p
    z2[:2] = p + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    z2[2] += sign * eps
    return z2


def test_a_foot_rolling_about_its_centre_of_pressure_does_not_slip_and_a_sliding_one_does():
    model = generic_human(75.0, 1.75)
    z = np.zeros(model.ndof)
    z[1] = 0.9
    seg = model.feet["r"]
    _, origin = frames(model, z)
    p = np.array([origin[seg, 0] + 0.05, 0.0])              # a point on the ground under the foot
    eps = 1e-6
    pts = lambda q: points_world(model, q, model.point_seg, model.point_local)
    rot = lambda a: np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    want = (pts(z) - p) @ rot(eps).T + p
    sign = min((1, -1), key=lambda sg: np.abs(pts(_rotated(model, z, p, eps, sg)) - want).max())
    zd = (_rotated(model, z, p, eps, sign) - z) / eps * 0.8          # 0.8 rad/s about p
    n = 200
    t = np.arange(n) * 1e-3
    Z, ZD = np.tile(z, (n, 1)), np.tile(zd, (n, 1))
    W = np.zeros((n, 2, 4))
    W[:, 0, 1], W[:, 0, 2] = 600.0, p[0]
    assert stance_slip(model, t, Z, ZD, W)["r"][0] < 1e-6
    slide = np.zeros(model.ndof)
    slide[0] = 0.05                                                 # the whole body slides at 5 cm/s
    s = stance_slip(model, t, Z, np.tile(slide, (n, 1)), W)
    assert s["r"][0] == pytest.approx(0.05 * (t[-1] - t[0] + 1e-3), rel=0.02) and s["l"] == []


def test_the_replay_stops_where_the_plates_forces_stop_being_known():
    # both feet on one plate from 1.5 s (kineticstoolkit's trial): the right force is unknown there,
    # zero-filled in the inverse stage; its drop is no toe-off
    from types import SimpleNamespace

    from gaitfd.analysis.contact_timing import replay_inputs

    t_f = np.arange(0.0, 2.0, 2.5e-3)
    zero = np.zeros_like(t_f)
    measured = {"r": np.column_stack([zero, _box(t_f, 0.3, 1.5, 800.0), zero, zero]),
                "l": np.column_stack([zero, _box(t_f, 0.1, 0.6, 800.0), zero, zero])}
    subject = SimpleNamespace(window=(0.3, 1.5), time=t_f, reference=lambda t: (np.zeros((t.size, 14)),) * 3,
                              forces=SimpleNamespace(valid_start_s=0.0, valid_end_s=1.5))
    t, _, _, meas, window = replay_inputs(subject, t_f, measured)
    assert t[0] == pytest.approx(0.2) and t[-1] <= 1.5 + 1e-12
    model = np.column_stack([_box(t, 0.3, 1.7, 800.0), meas[:, 1]])   # the right foot stays on the ground
    rep = contact_timing(t, model, meas, BW, window)
    assert rep["holds"] and rep["r"]["toe_off_error_s"] == []
    subject.forces.valid_end_s = 2.0                                  # were the zeros measured:
    t, _, _, meas, window = replay_inputs(subject, t_f, measured)
    rep = contact_timing(t, np.column_stack([_box(t, 0.3, 1.7, 800.0), meas[:, 1]]), meas, BW, window)
    assert not rep["holds"] and rep["r"]["toe_off_error_s"] == [None]  # ... a toe-off the model misses
