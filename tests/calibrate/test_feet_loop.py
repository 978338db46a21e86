"""Feet calibrated in the loop: CMA-ES on simulated case-2 runs against the plates."""

import numpy as np
import pytest

from gaitfd.calibrate.feet_loop import (FAIL_BASE, LOWER_MM, MU_RANGE, UPPER_MM, LoopFeetObjective, bounds,
                                        calibrate_feet_loop, feet_from_x)
from gaitfd.contact.foot import Feet, FootShape, default_feet


def _raised(feet: Feet, dy: float) -> Feet:
    return Feet(FootShape(feet.r.x, feet.r.y + dy), FootShape(feet.l.x, feet.l.y + dy), feet.params)


def test_the_design_vector_maps_onto_soles_and_contact_law(problem):
    model = problem[0]
    start = default_feet(model)
    x0, lo, hi = bounds(start)
    assert np.all(lo <= x0) and np.all(x0 <= hi)
    assert lo[0] == -LOWER_MM / 10 and hi[0] == UPPER_MM / 10 and (lo[-1], hi[-1]) == MU_RANGE
    same = feet_from_x(start, x0)
    np.testing.assert_array_equal(same.r.y, start.r.y)
    assert same.params == start.params
    x = x0.copy()
    x[3], x[12], x[-3], x[-2], x[-1] = 0.5, -0.2, np.log(2.0), -np.log(2.0), 0.5
    f = feet_from_x(start, x)
    assert f.r.y[3] - start.r.y[3] == pytest.approx(0.005) and f.l.y[2] - start.l.y[2] == pytest.approx(-0.002)
    assert f.params.k_h == pytest.approx(2 * start.params.k_h) and f.params.a_h == pytest.approx(start.params.a_h / 2)
    assert f.params.mu_f == 0.5 and f.params.h == start.params.h


def test_feet_with_toes_also_vary_the_toe_angles(problem):
    from gaitfd.contact.foot import SoleEnds
    start = default_feet(problem[0], ends={"r": SoleEnds(0.06, 0.3, 0.02), "l": SoleEnds(0.06, 0.4)})
    x0, lo, hi = bounds(start)
    assert x0.size == 25 and (lo[-1], hi[-1]) == (-2.5, 2.5) and (lo[-3], hi[-3]) == MU_RANGE
    x = x0.copy()
    x[-2], x[-1], x[22] = 1.0, -2.0, 0.5
    f = feet_from_x(start, x)
    assert f.r.toe_angle_rad == pytest.approx(0.12) and f.l.toe_angle_rad == pytest.approx(-0.2)
    assert f.params.mu_f == 0.5 and f.r.toe_m == 0.06 and f.l.toe_ratio == 0.4


def test_a_lost_run_scores_above_any_completed_one(problem):
    model, ref, meas = problem
    obj = LoopFeetObjective(model, _raised(default_feet(model), -0.1), [ref], [meas])
    x0 = bounds(obj.start)[0]
    m = obj.metrics(x0, 0)
    assert not m["completed"]                       # soles 10 cm in the ground: above 3 BW
    assert obj(x0) >= FAIL_BASE


def test_floating_soles_are_brought_down_to_the_plates_forces(problem):
    model, ref, meas = problem
    start = _raised(default_feet(model), 0.006)     # 6 mm too high: the feet barely carry the body
    obj = LoopFeetObjective(model, start, [ref], [meas])
    a = calibrate_feet_loop(obj, generations=10, popsize=8, seed=3, workers=1)
    before, after = a.start_metrics[0], a.metrics[0]
    assert before["completed"] and after["completed"]
    assert after["vertical_pct_bw"] < 0.85 * before["vertical_pct_bw"], (before, after)
    assert a.cost < a.start_cost
    s = a.summary()                                  # no replay given: its terms are reported as zeros
    assert s["replay_bad_events"] == {"start": 0, "calibrated": 0}
    assert s["replay_timing_excess_s"] == s["replay_unloaded_impulse_bws"] == {"start": 0.0, "calibrated": 0.0}
    b = calibrate_feet_loop(obj, generations=10, popsize=8, seed=3, workers=1)
    np.testing.assert_array_equal(a.feet.r.y, b.feet.r.y)            # same seed, same feet
    assert a.feet.params == b.feet.params


def test_replayed_contact_timing_beyond_tolerance_costs(problem, subject_inverse):
    from gaitfd.analysis.contact_timing import replay_inputs, replay_timing
    from gaitfd.calibrate.feet_loop import REPLAY_EVENT_COST, REPLAY_FREE_S, REPLAY_IMPULSE_BWS, REPLAY_SCALE_S
    from gaitfd.contact.feet_toml import read_feet_toml
    from gaitfd.io.trial import default_trial_path

    subject, inv = subject_inverse
    model, ref, meas = problem
    window = (float(ref.t[0]), float(ref.t[-1]))
    start = read_feet_toml(default_trial_path().parent / "feet.toml")
    obj = LoopFeetObjective(model, start, [ref], [meas], replay=replay_inputs(subject, inv.time, inv.measured, window))
    x0 = bounds(start)[0]
    low = x0.copy()
    low[:20] = -LOWER_MM / 10                       # both soles 5 mm lower: earlier strikes, later toe-offs

    def excess(x):  # from the summary's own replay report
        ct = replay_timing(subject, feet_from_x(start, x), inv.time, inv.measured, window)
        return sum(max(0.0, abs(e) - REPLAY_FREE_S) for f in "rl"
                   for e in ct[f]["heel_strike_error_s"] + ct[f]["toe_off_error_s"] if e is not None)

    excess_s, bad, impulse = obj.replay_check(low)
    assert excess_s == pytest.approx(excess(low), abs=1e-12)
    assert excess_s > obj.replay_check(x0)[0] + 0.005
    plain = np.mean([obj.cost(m) for m in obj.metrics_all(low)])
    assert obj(low) == pytest.approx(plain + excess_s / REPLAY_SCALE_S + REPLAY_EVENT_COST * bad
                                     + impulse / REPLAY_IMPULSE_BWS)
    assert LoopFeetObjective(model, start, [ref], [meas]).replay_check(low) == (0.0, 0, 0.0)


def test_a_replayed_contact_the_plates_do_not_have_costs(problem, subject_inverse):
    from gaitfd.analysis.contact_timing import replay_inputs, replay_normal_forces
    from gaitfd.calibrate.feet_loop import REPLAY_EVENT_COST, REPLAY_IMPULSE_BWS
    from gaitfd.contact.feet_toml import read_feet_toml
    from gaitfd.io.trial import default_trial_path

    subject, inv = subject_inverse
    model, ref, meas = problem
    window = (float(ref.t[0]), float(ref.t[-1]))
    start = read_feet_toml(default_trial_path().parent / "feet.toml")
    t, z, zd, fy, w = replay_inputs(subject, inv.time, inv.measured, window)
    x0 = bounds(start)[0]
    clean = LoopFeetObjective(model, start, [ref], [meas], replay=(t, z, zd, fy, w))
    assert clean.replay_check(x0)[1] == 0           # the shipped soles meet the plates' contacts
    gap = fy.copy()
    mid = (t > 0.75) & (t < 0.8)
    gap[mid, 0] = 0.0                               # the right plate "reads zero" for 50 ms mid-stance
    obj = LoopFeetObjective(model, start, [ref], [meas], replay=(t, z, zd, gap, w))
    (e0, b0, i0), (e1, b1, i1) = clean.replay_check(x0), obj.replay_check(x0)
    assert b1 == 2 and e1 == e0                     # a toe-off and a heel strike the soles do not have
    carried = replay_normal_forces(model, start, z[mid], zd[mid])[:, 0].sum() * 1e-3 / clean.bw
    assert carried > 0.02 and i1 - i0 == pytest.approx(carried, rel=1e-6)   # BW·s the soles carry in the gap
    m = obj.metrics_all(x0)
    assert obj.total(m, (e1, b1, i1)) - clean.total(m, (e0, b0, i0)) == pytest.approx(
        2 * REPLAY_EVENT_COST + carried / REPLAY_IMPULSE_BWS)


def test_the_polish_moves_only_the_contact_law_and_only_downhill(problem):
    from dataclasses import replace

    from gaitfd.calibrate.feet_loop import polish_contact_law
    from gaitfd.contact.feet_toml import read_feet_toml
    from gaitfd.io.trial import default_trial_path

    model, ref, meas = problem
    shipped = read_feet_toml(default_trial_path().parent / "feet.toml")
    start = Feet(shipped.r, shipped.l, replace(shipped.params, a_h=shipped.params.a_h / 2.5))   # under-damped
    obj = LoopFeetObjective(model, start, [ref], [meas])
    x0, lo, hi = bounds(start)
    f0 = obj(x0)
    x, f, report = polish_contact_law(obj, x0, f0, lo, hi, max_evals=30)
    assert f < f0 - 0.1 and f == pytest.approx(obj(x)) and report["to"] == f and report["from"] == f0
    assert report["evaluations"] == 30                          # stopped at its budget
    np.testing.assert_array_equal(x[:20], x0[:20])             # the soles as they were
    assert np.all(lo <= x) and np.all(x <= hi)
    again = polish_contact_law(obj, x0, f0, lo, hi, max_evals=30)[0]
    np.testing.assert_array_equal(x, again)                   # deterministic
    best, same, _ = polish_contact_law(obj, x, f - 100.0, lo, hi, max_evals=10)
    assert best is x and same == f - 100.0                    # nothing beats a better cost: x kept
