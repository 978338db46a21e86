"""Feet calibration on the shipped trial: the cost against an independent NumPy reference, the
GA recovering a known sole, resume, and the feet.toml / figure data."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitfd.calibrate.feet import calibrate_feet, write_feet_result
from gaitfd.calibrate.feet_objective import (ABOVE_M, BELOW_M, WEIGHTS, feet_bounds, feet_cost,
                                             feet_objective, feet_vector)
from gaitfd.contact.foot import N_KNOTS, Feet, default_feet, feet_arrays
from gaitfd.contact.feet_toml import read_feet_toml
from gaitfd.contact.volumetric import foot_wrenches
from gaitfd.inverse import run_inverse
from gaitfd.io.trial import default_trial_path, load_trial, load_trial_spec
from gaitfd.model.kinematics import frames
from gaitfd.subject import prepare_subject


def viscous(feet: Feet) -> Feet:
    """The feet with the paper's viscous friction: what the GA's cost uses along the motion."""
    return replace(feet, params=replace(feet.params, stiction_m=0.0))


@pytest.fixture(scope="module")
def trial():
    subject = prepare_subject(load_trial(load_trial_spec(default_trial_path())))
    return subject, run_inverse(subject)


def reference_cost(subject, inverse, feet: Feet, target=None, weights=WEIGHTS):
    """The documented cost, computed the slow way (public façades, NumPy)."""
    model = subject.model
    m = inverse.in_window(subject.window)
    target = inverse.consistent if target is None else target
    total = 0.0
    rms = np.zeros((2, 3))
    for f, side in enumerate("rl"):
        seg = model.feet[side]
        err = []
        for i in np.flatnonzero(m):
            _, origin = frames(model, inverse.z[i])
            ox, oy = origin[seg]
            w = foot_wrenches(model, viscous(feet), inverse.z[i], inverse.zd[i])[f]
            t = target[side][i]
            # moment about the ankle of (fx, fy) at (px, 0) plus mz
            mw = (w[2] - ox) * w[1] + oy * w[0] + w[3]
            mt = (t[2] - ox) * t[1] + oy * t[0] + t[3]
            err.append((w[1] - t[1], w[0] - t[0], mw - mt))
        rms[f] = np.sqrt(np.mean(np.square(err), axis=0))
        total += float(rms[f] @ np.asarray(weights))
    return total, rms


def test_bounds_bracket_the_default_sole(trial):
    subject, _ = trial
    b = feet_bounds(subject.model)
    assert b.x.shape == b.nominal.shape == (2, N_KNOTS)
    assert b.lower.shape == b.upper.shape == (2 * N_KNOTS,)
    assert np.allclose(b.upper - b.lower, BELOW_M + ABOVE_M) and np.all(b.upper < 0)
    d = feet_vector(default_feet(subject.model))
    assert np.all(b.lower < d) and np.all(d < b.upper)
    for f, side in enumerate("rl"):
        assert np.array_equal(b.x[f], default_feet(subject.model).shape(side).x)


def test_objective_matches_the_contact_facade_and_the_numpy_reference(trial):
    subject, inverse = trial
    obj = feet_objective(subject, inverse)
    feet = default_feet(subject.model)
    v = feet_vector(feet)
    assert np.abs(obj.polygons(v) - feet_arrays(subject.model, feet).poly).max() < 1e-15
    m = np.flatnonzero(inverse.in_window(subject.window))
    W = obj.wrenches(v)
    for j in range(0, m.size, 37):
        i = m[j]
        ref = foot_wrenches(subject.model, viscous(feet), inverse.z[i], inverse.zd[i])
        assert np.allclose(W[j], ref, rtol=1e-10, atol=1e-9)
    cost, rms = reference_cost(subject, inverse, feet)
    assert np.allclose(obj.rmse(v), rms, rtol=1e-9)
    assert obj(v) == pytest.approx(cost, rel=1e-10)
    assert feet_cost(subject, inverse, feet) == obj(v) == feet_cost(subject, inverse, v)
    assert obj(np.full(20, np.nan)) == np.inf and obj(v[:10]) == np.inf


WIDE = dict(below_m=0.04, above_m=0.03)  # the search space of the unconstrained GA


def synthetic(subject, inverse):
    """A known sole inside the wide bounds (8 mm below the heel–toe line, a rocker at both ends)
    and the wrenches it produces along the reference motion."""
    b = feet_bounds(subject.model, **WIDE)
    u = np.linspace(-1.0, 1.0, N_KNOTS)
    y = (b.nominal - 0.008 + 0.012 * u ** 4).ravel()
    y[N_KNOTS:] += 0.002
    truth = b.feet(y)
    W = np.array([foot_wrenches(subject.model, viscous(truth), z, zd)
                  for z, zd in zip(inverse.z, inverse.zd)])
    return y, {"r": W[:, 0], "l": W[:, 1]}


def test_ga_recovers_a_known_sole(trial):
    subject, inverse = trial
    y_true, target = synthetic(subject, inverse)
    wide = feet_bounds(subject.model, **WIDE)
    obj = feet_objective(subject, inverse, target=target, bounds=wide)
    assert obj(y_true) < 1e-6
    start = obj.rmse(feet_vector(default_feet(subject.model)))
    cal = calibrate_feet(subject, inverse, generations=80, popsize=50, seed=0, workers=1,
                         target=target, progress=False, bounds=wide)
    assert np.all(np.diff(cal.history) <= 0) and cal.cost == cal.history[-1]
    bw = cal.body_weight_N
    for f, side in enumerate("rl"):
        r = cal.rmse[side]
        # from ≈ 250–400 N with the default sole to a few per cent of body weight
        assert start[f, 0] > 200.0
        assert r["normal_N"] < 0.04 * bw and r["normal_pct_bw"] < 4.0
        assert r["tangential_N"] < 10.0 and r["moment_Nm"] < 4.0
    # the sole where it carries load (> 5 mm deep at some sample) is near the truth
    P_true, P_cal = obj.polygons(y_true), obj.polygons(cal.x)
    n = obj.n_sole
    for f, side in enumerate("rl"):
        k = obj.seg[f]
        c = np.cos(obj.theta[:, k])[:, None]
        s = np.sin(obj.theta[:, k])[:, None]
        depth = -(obj.origin[:, k, 1][:, None] + s * P_true[f, :n, 0] + c * P_true[f, :n, 1])
        loaded = depth.max(axis=0) > 0.005
        assert loaded.sum() > n // 2
        err = (P_cal[f, :n, 1] - P_true[f, :n, 1])[loaded]
        assert np.sqrt(np.mean(err ** 2)) < 0.0075 and np.abs(err).max() < 0.025  # a GA budget, not an exact fit
    # the wrench series it reports are the ones the contact model gives for the Feet it returns
    i = np.flatnonzero(inverse.in_window(subject.window))[300]
    assert np.allclose(cal.model_wrench[300],
                       foot_wrenches(subject.model, viscous(cal.feet), inverse.z[i], inverse.zd[i]),
                       rtol=1e-9, atol=1e-8)


def test_calibration_beats_the_default_sole_on_subject01(trial):
    subject, inverse = trial
    wide = feet_bounds(subject.model, **WIDE)
    obj = feet_objective(subject, inverse, bounds=wide)
    d = feet_vector(default_feet(subject.model))
    default_normal = np.sqrt(np.mean(obj.rmse(d)[:, 0] ** 2))      # ≈ 320 N
    cal = calibrate_feet(subject, inverse, generations=15, popsize=30, seed=2, workers=1,
                         progress=False, bounds=wide)
    assert cal.cost < 0.85 * obj(d)      # the default sole already sits where the walk's foot-flat frames put it
    assert cal.grf_rmse_N["normal"] < 0.7 * default_normal
    s = cal.summary()
    assert set(s["grf_rmse_N"]) == {"normal", "tangential"} and s["moment_rmse_Nm"] > 0
    assert s["normal_rmse_pct_bw"] == pytest.approx(
        100 * s["grf_rmse_N"]["normal"] / (subject.model.mass.sum() * subject.model.gravity))
    assert cal.model_wrench.shape == cal.target_wrench.shape == (cal.time.size, 2, 4)


def test_checkpoint_resume_is_bit_identical(trial, tmp_path):
    subject, inverse = trial
    ck = tmp_path / "feet_ga.npz"
    kw = dict(popsize=12, seed=5, workers=1, progress=False)
    ref = calibrate_feet(subject, inverse, generations=6, **kw)
    calibrate_feet(subject, inverse, generations=3, checkpoint=ck, **kw)
    res = calibrate_feet(subject, inverse, generations=6, checkpoint=ck, resume=True, **kw)
    assert res.resumed_from == 3 and res.generations == 6
    assert np.array_equal(res.x, ref.x) and res.cost == ref.cost
    assert np.array_equal(res.history, ref.history) and res.evaluations == ref.evaluations
    assert res.rmse == ref.rmse


def test_write_feet_result(trial, tmp_path):
    subject, inverse = trial
    cal = calibrate_feet(subject, inverse, generations=2, popsize=8, seed=0, workers=1,
                         progress=False)
    data = write_feet_result(tmp_path / "out", cal, n_curve=50)
    path = data["path"]
    assert path == tmp_path / "out" / "feet.toml"
    back = read_feet_toml(path)
    assert back == cal.feet and back.params == cal.feet.params
    text = path.read_text()
    assert "seed 0" in text and "RMSE normal" in text
    for f, side in enumerate("rl"):
        d = data[side]
        assert d["x"].shape == d["y"].shape == d["lower"].shape == (N_KNOTS,)
        assert d["curve_x"].shape == d["curve_y"].shape == (50,)
        assert np.array_equal(d["y"], cal.x[N_KNOTS * f:N_KNOTS * (f + 1)])
        assert d["curve_x"][0] == d["x"][0] and d["curve_x"][-1] == d["x"][-1]
        assert d["curve_y"][0] == pytest.approx(d["y"][0], abs=1e-12)
