"""The captured motion adjusted so that loaded stance feet do not slide (prep.stance_hold)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from gaitfd.analysis.metrics import captured_stance_slip
from gaitfd.contact.foot import default_feet
from gaitfd.inverse import run_inverse
from gaitfd.io.trial import load_trial, load_trial_spec
from gaitfd.prep.prepare import PreparedForces
from gaitfd.prep.signal import lowpass
from gaitfd.prep.stance_hold import hold_stance_feet, slide_velocity
from gaitfd.subject import prepare_subject


@pytest.fixture(scope="module")
def held(tmp_path_factory):
    """The shipped trial's subject with ``hold_stance_feet = true``."""
    import shutil
    from gaitfd.io.trial import default_trial_path

    dst = tmp_path_factory.mktemp("trial") / "t"
    shutil.copytree(default_trial_path().parent, dst)
    p = dst / "trial.toml"
    p.write_text(re.sub(r"^lowpass_hz = 6.0", "lowpass_hz = 6.0\nhold_stance_feet = true", p.read_text(), flags=re.M))
    return prepare_subject(load_trial(load_trial_spec(p)))


def _loaded_slide(subject, h=1e-3):
    """{foot: m} ∫|v| dt of the foot's ground-level point where its plate carries > 10 % BW, on a
    1 kHz grid of the reference spline (not the samples the correction was fitted on)."""
    m = subject.model
    t = np.arange(subject.time[0], subject.time[-1], h)
    z, zd, _ = subject.reference(t)
    bw = m.total_mass * m.gravity
    out = {}
    for f in ("r", "l"):
        fy = np.interp(t, subject.forces.time, np.nan_to_num(subject.forces.feet[f][:, 1]))
        out[f] = float(np.sum(np.abs(slide_velocity(m, z, zd, m.feet[f])) * (fy > 0.1 * bw)) * h)
    return out


def test_the_shipped_walk_s_loaded_feet_stop_sliding_for_a_small_correction(subject_inverse, held):
    unheld = subject_inverse[0]
    before, after = _loaded_slide(unheld), _loaded_slide(held)
    assert min(before.values()) > 0.04                    # 76 / 52 mm over the trial
    assert max(after.values()) < 0.005
    dz = held.z - unheld.z
    assert np.abs(dz[:, :2]).max(axis=0).tolist() == pytest.approx([0.0068, 0.0029], abs=0.001)
    assert np.degrees(np.abs(dz[:, 2:]).max()) < 1.6     # the right knee's 1.4° is the most
    assert np.degrees(np.abs(dz[:, 9:]).max()) < 0.3     # the arms move only to keep the base's balance
    rep = held.inputs["stance_hold"]
    assert rep["loaded_slide_m"]["after"]["r"] < 0.05 * rep["loaded_slide_m"]["before"]["r"]
    assert rep["max_abs"]["r_hip"] == pytest.approx(np.abs(dz[:, 3]).max())
    assert unheld.inputs["stance_hold"] is None
    # the project's own measure, with the default soles: the captured stance slip falls
    feet = default_feet(held.model)
    slip = {}
    for name, s in (("before", unheld), ("after", held)):
        inv = run_inverse(s)
        slip[name] = captured_stance_slip(s, feet, inv.time, inv.measured)
        if name == "before":
            inv0 = inv
    assert max(slip["before"]["r"]) > 0.025 and max(max(v) for v in slip["after"].values()) < 0.006
    # the plates' forces still carry the held motion: inverse dynamics' base residual barely grows
    k = (inv.time >= held.window[0]) & (inv.time <= held.window[1])
    force = [float(np.sqrt(np.mean(np.sum(i.tau_measured[k, :2] ** 2, axis=1)))) for i in (inv0, inv)]
    moment = [float(np.sqrt(np.mean(i.tau_measured[k, 2] ** 2))) for i in (inv0, inv)]
    assert force[1] < force[0] + 4.0 and moment[1] < moment[0] + 1.0    # 23.5 → 25.5 N, 11.3 → 10.8 N·m


def test_by_default_the_motion_is_the_low_passed_ik(subject_inverse):
    unheld = subject_inverse[0]
    assert np.allclose(unheld.z, lowpass(unheld.z_ik, 60.0, 6.0, axis=0), atol=1e-12)


def test_unloaded_feet_leave_the_motion_as_it_is(subject_inverse):
    s = subject_inverse[0]
    t = s.time
    z, zd, _ = s.reference(t)
    zero = PreparedForces(t, {f: np.zeros((t.size, 4)) for f in ("r", "l")}, {}, 0.0, 0.0, t[0], t[-1])
    out, rep = hold_stance_feet(s.model, t, z, zd, zero)
    assert np.abs(out - z).max() < 1e-12 and rep["loaded_slide_m"]["before"] == {"r": 0.0, "l": 0.0}
