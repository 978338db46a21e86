"""A case that loses the motion stops there and says so (issue 10: never 'completed' while falling)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gaitfd.contact.foot import default_feet
from gaitfd.errors import UserError
from gaitfd.simulate import LossLimits, build_reference, simulate_case

OFF = LossLimits(None, None, None)


@pytest.fixture(scope="module")
def short(subject_inverse):
    subject, inv = subject_inverse
    w0 = subject.window[0]
    return subject, build_reference(subject, inv, (w0, w0 + 0.25), 1e-3), default_feet(subject.model)


def test_without_limits_the_short_window_completes(short):
    subject, ref, feet = short
    res = simulate_case(subject.model, ref, feet, 2, lost=OFF)
    assert res.completed
    trunk = np.rad2deg(np.abs(res.traj.z[:, 2] - ref.z[:, 2])).max()
    base = np.hypot(*(res.traj.z[:, :2] - ref.z[:, :2]).T).max()
    fmax = res.wrench[:, :, 1].max() / (subject.model.total_mass * subject.model.gravity)
    assert 0 < trunk < 15 and 0 < base < 0.15 and 0.3 < fmax < 3    # the defaults would not stop it


@pytest.mark.parametrize("limits, word", [(LossLimits(trunk_deg=1e-3), "trunk"),
                                          (LossLimits(base_m=1e-5), "hip position"),
                                          (LossLimits(force_bw=0.3), "normal force")])
def test_a_limit_below_what_the_run_reaches_stops_it_as_lost(short, limits, word):
    subject, ref, feet = short
    res = simulate_case(subject.model, ref, feet, 2, lost=limits)
    tr = res.traj
    assert not res.completed
    assert tr.failure_reason.startswith("lost") and word in tr.failure_reason, tr.failure_reason
    assert ref.t[0] <= tr.failure_time_s < ref.t[-1]
    assert tr.t[-1] == pytest.approx(tr.failure_time_s)              # stopped there: partial, not padded


def test_the_trunk_limit_stops_where_the_error_first_exceeds_it(short):
    subject, ref, feet = short
    free = simulate_case(subject.model, ref, feet, 2, lost=OFF)
    err = np.rad2deg(np.abs(free.traj.z[:, 2] - ref.z[:, 2]))
    limit = 0.5 * err.max()
    res = simulate_case(subject.model, ref, feet, 2, lost=LossLimits(trunk_deg=limit))
    first = free.traj.t[np.argmax(err > limit)]
    assert res.traj.failure_time_s == pytest.approx(first, abs=1.5e-3)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_limits_must_be_positive_numbers(bad):
    with pytest.raises(UserError):
        LossLimits(trunk_deg=bad)


def test_cli_reports_a_lost_case_with_exit_3_and_partial_results(tmp_path):
    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-m", "gaitfd.cli", "simulate", "--cases", "2", "--out", str(out),
                        "--lost-trunk-deg", "0.01"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 3, p.stderr
    assert "LOST at t =" in p.stdout + p.stderr
    c = json.loads((out / "summary.json").read_text())["cases"]["2"]
    assert c["completed"] is False and c["lost"] is True
    assert c["failure"]["reason"].startswith("lost: trunk") and c["failure"]["time_s"] < c["simulated_s"] + 1
    assert (out / "case2_kinematics.sto").exists()
    s = json.loads((out / "summary.json").read_text())
    assert s["settings"]["lost_when"] == {"trunk_deg": 0.01, "base_m": 0.15, "force_bw": 3.0}
