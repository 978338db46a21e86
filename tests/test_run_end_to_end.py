"""gaitfd run end to end on the shipped trial, every stage on a small budget (--budget): what it
writes, the budgets it reports, and that its calibration files reproduce its cases through gaitfd
simulate."""

from __future__ import annotations

import json

import pytest

from gaitfd.cli import main
from gaitfd.io.sto import read_sto

BUDGET = 0.05   # every optimiser's generations × this: 2 each (the GA's 100 → 5); seconds, not minutes


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "R"
    code = main(["run", "--out", str(out), "--quiet", "--workers", "1", "--seed", "3",
                 "--budget", str(BUDGET)])
    assert code == 0
    return out


def test_run_writes_every_stage_with_the_budget_it_was_given(run):
    for name in ("feet.toml", "weights.toml", "weights_case3.toml", "summary.json", "report.html",
                 "grf.png", "convergence_feet.png", "convergence_feet_loop.png",
                 "convergence_weights.png", "convergence_weights_loop.png",
                 "convergence_weights_case3.png", "opensim"):
        assert (run / name).exists(), name
    for c in "123":
        for kind in ("kinematics", "torques", "grf"):
            assert (run / f"case{c}_{kind}.sto").is_file()
    s = json.loads((run / "summary.json").read_text())
    assert (s["feet"]["generations"], s["feet"]["popsize"], s["feet"]["seed"]) == (5, 100, 3)
    for stage in ("weights", "feet_loop", "weights_loop", "weights_case3"):
        assert s[stage]["generations"] == 2, stage
    polish = s["feet_loop"]["polish"]                # the contact law's polish: 60 × the budget
    assert 1 <= polish["evaluations"] <= 3 and polish["to"] <= polish["from"]
    assert s["feet_loop"]["evaluations"] == 2 * s["feet_loop"]["popsize"] + polish["evaluations"]
    assert s["settings"]["budget"] == BUDGET
    assert s["settings"]["case3_weights"].startswith("tuned")
    assert all(s["cases"][c]["completed"] for c in "123")


def test_the_files_run_wrote_reproduce_its_cases(run, tmp_path):
    again = tmp_path / "S"
    code = main(["simulate", "--out", str(again), "--quiet", "--feet", str(run / "feet.toml"),
                 "--weights", str(run / "weights.toml"),
                 "--case3-weights", str(run / "weights_case3.toml")])
    assert code == 0
    a = json.loads((run / "summary.json").read_text())["cases"]
    b = json.loads((again / "summary.json").read_text())["cases"]
    for c in "123":
        assert b[c]["rmse_m"] == pytest.approx(a[c]["rmse_m"], rel=1e-9, abs=1e-12)
        assert b[c]["vertical_force_rmse_percent_bw"] == pytest.approx(
            a[c]["vertical_force_rmse_percent_bw"], rel=1e-9)
        x, y = read_sto(run / f"case{c}_grf.sto"), read_sto(again / f"case{c}_grf.sto")
        assert abs(x.column("l_fy") - y.column("l_fy")).max() < 1e-6


def test_the_budget_scales_each_default_and_generations_is_the_first_stages_own():
    from argparse import Namespace

    from gaitfd.calibration_stages import budgeted, generations

    run = Namespace(generations=None, budget=0.25)
    assert (generations(run, 100), budgeted(run, 45), budgeted(run, 20)) == (25, 11, 5)
    assert budgeted(Namespace(budget=0.01), 45) == 2
    feet = Namespace(generations=7)                  # calibrate-feet --generations 7: no --budget
    assert generations(feet, 100) == 7 and budgeted(feet, 45) == 45   # the in-loop stage keeps its own
