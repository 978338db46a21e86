"""Case-2 weights refined in the loop: CMA-ES on the in-loop objective with the feet fixed."""

import numpy as np
import pytest

from gaitfd.calibrate.feet_loop import LoopFeetObjective, bounds
from gaitfd.calibrate.weights_loop import LoopWeightsObjective, refine_weights_loop
from gaitfd.contact.foot import default_feet


@pytest.fixture(scope="module")
def loop(problem):
    model, ref, meas = problem
    feet = default_feet(model)
    return feet, lambda w: LoopFeetObjective(model, feet, [ref], [meas], w)


def test_the_objective_is_the_feet_loops_cost_of_the_same_run(loop):
    feet, make = loop
    w = np.exp(np.random.default_rng(0).normal(0, 0.7, 14))
    w /= np.exp(np.log(w).mean())                       # geometric mean 1, as weights_from_x makes
    feet_obj = make(w)
    per_window = [feet_obj.cost(m) for m in feet_obj.metrics_all(bounds(feet)[0])]
    assert LoopWeightsObjective(make(None), feet)(np.log(w)) == pytest.approx(np.mean(per_window), rel=1e-9)


def test_bad_weights_are_refined_and_the_same_seed_gives_the_same_weights(loop):
    feet, make = loop
    bad = np.ones(14)
    bad[:3] = 1e-2                                      # the base barely tracked
    obj = LoopWeightsObjective(make(None), feet)
    a = refine_weights_loop(obj, bad, generations=6, popsize=6, seed=2, workers=1)
    assert a.cost < 0.97 * a.start_cost, (a.start_cost, a.cost)
    assert obj(np.log(a.weights)) == pytest.approx(a.cost, rel=1e-9)   # the cost is the weights'
    assert a.start_cost == pytest.approx(obj(np.log(bad)), rel=1e-12)
    assert np.exp(np.log(a.weights).mean()) == pytest.approx(1.0)
    assert a.metrics[0]["completed"] and a.summary()["objective"] == a.cost
    b = refine_weights_loop(obj, bad, generations=6, popsize=6, seed=2, workers=1)
    np.testing.assert_array_equal(a.weights, b.weights)


def test_the_run_stage_writes_the_weights_the_cases_use(subject_inverse, tmp_path, monkeypatch):
    """gaitfd run's stage (small budget): weights.toml holds the refined weights, with both
    objectives in its comments; summary.json ``weights_loop``; the convergence figure."""
    from types import SimpleNamespace

    import gaitfd.calibrate.weights_loop as wl
    from gaitfd.calibration_stages import loop_weights_stage
    from gaitfd.contact.feet_toml import read_feet_toml
    from gaitfd.control.weights import read_weights_toml
    from gaitfd.io.trial import default_trial_path, load_trial_spec
    from gaitfd.progress import Reporter

    monkeypatch.setattr(wl, "GENERATIONS", 2)
    monkeypatch.setattr(wl, "POPSIZE", 4)
    subject, inv = subject_inverse
    spec = load_trial_spec(default_trial_path())
    feet, weights = read_feet_toml(spec.calibration_feet), read_weights_toml(spec.calibration_weights)
    args = SimpleNamespace(seed=0, workers=1, scheduler=None, resume=False)
    summary = {"weights": {"objective_m": 0.009}}
    w = loop_weights_stage(args, Reporter(quiet=True), tmp_path, subject, inv, feet, weights, summary)
    np.testing.assert_allclose(read_weights_toml(tmp_path / "weights.toml"), w, rtol=1e-12)
    s = summary["weights_loop"]
    assert s["evaluations"] == 8 and s["objective"] <= s["start_objective"]
    assert list(s["weights"]) == list(subject.model.coord_names) and len(s["windows_s"]) == 2
    text = (tmp_path / "weights.toml").read_text()
    assert "refined in the loop" in text and f"{s['start_objective']:.4f} -> {s['objective']:.4f}" in text
    assert (tmp_path / "convergence_weights_loop.png").stat().st_size > 1000
