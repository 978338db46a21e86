"""gaitfd tune-weights --case 3 (a tiny budget) writes a [case3] weights file that gaitfd simulate
uses for case 3, with the derived-weights run and case 1's two output choices beside it in Table 3."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from gaitfd.control.weights import read_case3_weights
from gaitfd.io.sto import read_sto


def _gaitfd(*args):
    return subprocess.run([sys.executable, "-m", "gaitfd.cli", *args], capture_output=True, text=True, timeout=600)


ARGS = ["tune-weights", "--case", "3", "--popsize", "2", "--seed", "1", "--workers", "1", "--quiet"]


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    tw = tmp_path_factory.mktemp("tw3") / "D"
    p = _gaitfd(*ARGS, "--generations", "1", "--out", str(tw))
    assert p.returncode == 0, p.stderr
    return tw


def test_tune_case3_then_simulate_with_its_weights(tuned, tmp_path):
    tw = tuned
    w = read_case3_weights(tw / "weights_case3.toml")
    assert w.shape == (20,) and np.all(w[:14] > 0) and np.all(w[14:] < 1e-4)
    s = json.loads((tw / "summary.json").read_text())["weights_case3"]
    assert s["evaluations"] == 2 and s["objective"] <= s["start_objective"]
    for win in s["per_window"].values():
        assert set(win) == {"case2", "case3_derived", "case3_tuned"}
        assert win["case2"]["completed"] and 0 < win["case2"]["rmse_m"] < 0.02
        assert 20 < win["case2"]["vertical_grf_rmse_N"] < 300

    sim = tmp_path / "sim"
    p = _gaitfd("simulate", "--cases", "1,3", "--case1-outputs", "pivots", "--case3-weights",
                str(tw / "weights_case3.toml"), "--out", str(sim), "--quiet")
    assert p.returncode in (0, 3), p.stderr
    summary = json.loads((sim / "summary.json").read_text())
    assert summary["cases"]["3"]["variant"] == "tuned weights"
    np.testing.assert_allclose(summary["cases"]["3"]["row_weights"], w, rtol=1e-12)
    assert summary["case_variants"]["3"]["variant"] == "derived weights"
    rows = [(r["case"], r["variant"]) for r in summary["table3"]["rows"]]
    assert rows == [("1", "joint outputs"), ("1", "pivot outputs"), ("3", "derived weights"), ("3", "tuned weights")]
    out = read_sto(sim / "case1_outputs.sto")
    assert out.names[:3] == ("x", "y", "trunk") and out.data.shape[1] == 14
    assert np.all(out.data.sum(axis=1) == 11)                  # always 11 outputs tracked
    assert (sim / "case1_outputs.png").exists()


def test_a_missing_case3_weights_file_is_a_user_error(tmp_path):
    p = _gaitfd("simulate", "--cases", "3", "--case3-weights", str(tmp_path / "nope.toml"),
                "--out", str(tmp_path / "o"), "--quiet")
    assert p.returncode == 2 and p.stderr.startswith("gaitfd: error:") and "nope.toml" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_case3_tuning_resumes_to_the_same_weights(tuned, tmp_path):
    full, part = tmp_path / "full", tmp_path / "part"
    assert _gaitfd(*ARGS, "--generations", "2", "--out", str(full)).returncode == 0
    shutil.copytree(tuned, part)
    assert (part / "tune_weights_case3.checkpoint.npz").exists()
    p = _gaitfd(*ARGS, "--generations", "2", "--out", str(part), "--resume")
    assert p.returncode == 0, p.stderr
    assert (part / "weights_case3.toml").read_bytes() == (full / "weights_case3.toml").read_bytes()
    assert json.loads((part / "summary.json").read_text())["weights_case3"]["resumed_from"] == 1


class _Bowl:
    """A picklable stand-in for Case3Objective: a quadratic bowl around log-weights 0."""
    grf0 = np.full(6, 1e-3)

    def __call__(self, x):
        return float(np.sum(np.square(x)))


def test_case3_tuning_starts_from_weights_beyond_its_bounds():
    """Case-2 weights refined in the loop may lie past the ±ln 100 search box (0.0095 was one):
    the search starts from them anyway (before: pycma's 'argument of inverse must be within the
    given bounds', an internal error of gaitfd tune-weights --case 3)."""
    from gaitfd.calibrate.weights import LOG_BOUND, tune_case3_weights

    x0 = np.zeros(20)
    x0[4] = -LOG_BOUND - 0.1
    tw = tune_case3_weights(_Bowl(), x0, generations=3, popsize=4, seed=0, workers=1, progress=False)
    assert tw.uniform_cost_m == pytest.approx(np.sum(np.square(x0)))
    assert tw.cost_m < tw.uniform_cost_m
