"""A case-2 simulation on a short window of the shipped trial tracks the captured motion."""

import numpy as np
import pytest

from gaitfd.analysis.metrics import base_residuals, point_rmse
from gaitfd.contact.foot import default_feet
from gaitfd.simulate import build_reference, simulate_case


@pytest.fixture(scope="module")
def short(subject_inverse):
    subject, inv = subject_inverse
    w0 = subject.window[0]
    ref = build_reference(subject, inv, (w0, w0 + 0.3), 1e-3)
    return subject, ref


def test_case2_tracks_a_short_window(short):
    subject, ref = short
    feet = default_feet(subject.model)
    res = simulate_case(subject.model, ref, feet, 2)
    assert res.completed
    assert res.traj.t[-1] == pytest.approx(ref.t[-1])
    rmse = point_rmse(subject.model, ref.z, res.traj.z)
    assert rmse < 0.012, rmse                       # measured 0.6 cm over the first 0.3 s
    # joint angles track to well under a degree; the base is free and drifts more
    joint_err = np.rad2deg(np.abs(res.traj.z[:, 3:] - ref.z[:, 3:])).max()
    assert joint_err < 2.0, joint_err
    # no residual actuators: the base rows of the equations of motion balance to Newton tolerance
    res_b = base_residuals(subject.model, res.traj.z[::25], res.traj.zd[::25], res.traj.zdd[::25],
                           res.wrench[::25])
    assert np.abs(res_b).max() < 1e-3
    # the feet carry the body: mean total vertical force ≈ body weight within 25 %
    bw = subject.model.total_mass * subject.model.gravity
    assert 0.75 * bw < res.wrench[:, :, 1].sum(axis=1).mean() < 1.25 * bw
