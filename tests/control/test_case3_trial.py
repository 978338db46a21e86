"""Case 3 and pivot-output case 1 on the shipped trial with its shipped calibration (the analysis
window): the derived reaction weights balance the rows, case 3 completes and its vertical forces are
closer to the measured ones than case 2's; the paper's literal weights lose the motion at once;
case 1 with pivot outputs keeps the joints here and reproduces the joint-output run."""

import numpy as np
import pytest

from gaitfd.analysis.metrics import point_rmse
from gaitfd.calibrate.weights import normal_grf_rmse
from gaitfd.contact.feet_toml import read_feet_toml
from gaitfd.control.weights import read_weights_toml
from gaitfd.io.trial import default_trial_path, load_trial_spec
from gaitfd.simulate import PAPER_GRF_WEIGHTS, build_reference, derive_grf_weights, simulate_case


@pytest.fixture(scope="module")
def trial(subject_inverse):
    subject, inv = subject_inverse
    spec = load_trial_spec(default_trial_path())
    ref = build_reference(subject, inv, subject.window, 1e-3)
    meas = np.column_stack([np.interp(ref.t, inv.time, inv.measured[f][:, 1]) for f in ("r", "l")])
    return subject.model, ref, read_feet_toml(spec.calibration_feet), read_weights_toml(spec.calibration_weights), meas


@pytest.fixture(scope="module")
def derived(trial):
    model, ref, feet, _, _ = trial
    return derive_grf_weights(model, ref, feet)


def test_derived_weights_make_the_rows_contribute_alike(derived):
    d = derived
    assert d.converged and len(d.history) >= 3
    w = np.array(d.weights)
    # the reaction rows are N/s beside rad/s²: weights far below 1, and the measured magnitudes set them
    assert np.all((1e-11 < w) & (w < 1e-5)), w
    np.testing.assert_allclose(w, (d.kinematic_rms[-1] / np.array(d.reaction_rms[-1])) ** 2, rtol=1e-12)
    # the normal-force rows carry the largest residuals (N/s), so they weigh least
    assert w[0] < w[1] and w[0] < w[2]


def test_case3_completes_and_its_forces_beat_case2(trial, derived):
    model, ref, feet, w2, meas = trial
    c3 = simulate_case(model, ref, feet, 3, grf_weights=derived.weights)
    c2 = simulate_case(model, ref, feet, 2, w2)
    assert c3.completed and c2.completed
    rmse3 = point_rmse(model, ref.z, c3.traj.z)
    assert rmse3 < 0.015, rmse3                                   # measured 1.24 cm
    g3, g2 = normal_grf_rmse(c3, meas), normal_grf_rmse(c2, meas)
    assert g3 < g2, (g3, g2)                                      # measured 85.6 vs 87.1 N
    # the reactions were tracked: the simulated y2 differ from an untracked run's
    assert np.abs(c3.y2).max() > 100 and c3.variant == "given weights"


def test_the_literal_paper_weights_lose_the_motion(trial):
    """The paper's literal reaction weights let the reactions dominate: the motion is lost before
    the window's end (when exactly is chaotic: it moves with a mm/s of belt speed)."""
    model, ref, feet, _, _ = trial
    res = simulate_case(model, ref, feet, 3, grf_weights=PAPER_GRF_WEIGHTS)
    assert not res.completed
    assert res.traj.failure_time_s < ref.t[-1] - 0.1, res.traj.failure_time_s
    assert res.variant == "literal paper weights"


def test_pivot_outputs_keep_the_joints_and_match_the_joint_run(trial):
    model, ref, feet, _, _ = trial
    joints = simulate_case(model, ref, feet, 1)
    piv = simulate_case(model, ref, feet, 1, case1_outputs="pivots", hysteresis=0.0)
    assert joints.completed and piv.completed and piv.variant == "pivot outputs"
    assert len(piv.outputs) == 1 and piv.outputs[0][1].tolist() == list(range(3, 14))
    assert piv.traj.t.shape == joints.traj.t.shape
    # re-checked every 10 ms (a restart of the integrator each time): the same motion to Newton tolerance
    np.testing.assert_allclose(piv.traj.z, joints.traj.z, atol=1e-6)
    np.testing.assert_allclose(piv.u, joints.u, atol=1e-2 * np.abs(joints.u).max())


def test_a_changed_choice_is_tracked_exactly_from_the_switch_on(trial, monkeypatch):
    """Force a switch (as a new pivot choice would) at the 4th re-check, 40 ms in: trunk tracked,
    l_elbow free. From then on the trunk's acceleration is the commanded one (eq. 8), the elbow's not."""
    import gaitfd.simulate as sim
    from gaitfd.control.row_weights import row_residuals

    model, ref, feet, _, _ = trial
    short = sim.Reference(*(a[:101] for a in (ref.t, ref.z, ref.zd, ref.zdd, ref.y2, ref.y2d)))
    joints = np.arange(3, 14)
    other = np.array([2] + list(range(3, 13)))          # trunk in, l_elbow (13) out
    checks = []

    def choose(P, current=None, hysteresis=0.25):
        if current is None:
            return joints, True
        checks.append(1)
        if len(checks) >= 4 and not np.array_equal(current, other):
            return other, True
        return current, False

    monkeypatch.setattr(sim, "choose_outputs", choose)
    res = sim.simulate_case(model, short, feet, 1, case1_outputs="pivots", warmup=False)
    assert res.completed and len(res.outputs) == 2
    ts = res.outputs[1][0]
    assert ts == pytest.approx(short.t[40], abs=1e-9)
    kin, _ = row_residuals(short, res.traj, np.zeros((len(res.traj.t), 6)), 1e3, 2 * np.sqrt(1e3), 1e3)
    after, before = res.traj.t > ts + 1e-9, res.traj.t < ts - 1e-9
    assert np.abs(kin[after, 2]).max() < 1e-3 < np.abs(kin[before, 2]).max()     # trunk: exact after
    assert np.abs(kin[before, 13]).max() < 1e-3 < np.abs(kin[after, 13]).max()   # l_elbow: exact before
