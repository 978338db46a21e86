"""The field's measures of a simulated case: marker RMSE against captured markers, GRF RMSE per
component in % body weight, centre-of-pressure error, the start's peak force."""

from __future__ import annotations

import numpy as np
import pytest

from gaitfd.analysis.metrics import grf_errors, marker_rmse, start_peak_ratio
from gaitfd.model.human import generic_human
from gaitfd.model.kinematics import points_world


@pytest.fixture(scope="module")
def model():
    m = generic_human()
    return m.replace(marker_names=("thigh", "shank", "foot"), marker_seg=np.array([1, 2, 3]),
                     marker_local=np.array([[0.05, -0.2], [0.04, -0.25], [0.1, -0.03]]))


def _captured(model, t, Z, offset):
    xy = np.stack([points_world(model, z, model.marker_seg, model.marker_local) for z in Z])
    return t, {n: xy[:, k] + offset[k] for k, n in enumerate(model.marker_names)}


def test_marker_rmse_is_the_distance_to_the_captured_markers(model, walk):
    t, Z = walk["t"], walk["Z"]
    off = np.array([[0.03, 0.04], [0.0, 0.0], [0.0, -0.01]])         # 5 cm, 0 and 1 cm away
    tm, mk = _captured(model, t, Z, off)
    tm_sim = np.arange(t[10], t[50] + 1e-9, 1e-3)                      # a simulation inside the capture
    Zs = np.column_stack([np.interp(tm_sim, t, Z[:, j]) for j in range(Z.shape[1])])
    r = marker_rmse(model, tm_sim, Zs, (tm, mk))
    assert r["frames"] == 41
    assert r["per_marker_m"]["thigh"] == pytest.approx(0.05, abs=1e-9)
    assert r["per_marker_m"]["shank"] == pytest.approx(0.0, abs=1e-9)
    assert r["mean_m"] == pytest.approx(np.sqrt((0.05 ** 2 + 0.01 ** 2) / 3), abs=1e-9)
    mk["shank"][20:25] = np.nan                                        # a gap: left out, not NaN
    assert np.isfinite(marker_rmse(model, tm_sim, Zs, (tm, mk))["mean_m"])


def test_grf_errors_per_component_in_body_weight():
    bw = 700.0
    t = np.linspace(0, 1, 201)
    load = np.clip(np.sin(np.pi * t) * 1.2, 0, None) * bw             # a stance-like vertical force
    ref = {f: np.column_stack([0.1 * load, load, 0.1 + 0.3 * t, np.zeros_like(t)]) for f in "rl"}
    sim = np.zeros((t.size, 2, 4))
    for k, f in enumerate("rl"):
        sim[:, k] = ref[f]
    sim[:, 0, 1] += 0.10 * bw                                          # right: +10 % BW vertical
    sim[:, 1, 0] -= 0.05 * bw                                          # left: −5 % BW horizontal
    sim[:, 0, 2] += 0.02                                               # right CoP 2 cm ahead
    g = grf_errors(t, sim, t, ref, bw)
    assert g["vertical"]["r"] == pytest.approx(10.0) and g["vertical"]["l"] == pytest.approx(0.0, abs=1e-9)
    assert g["horizontal"]["l"] == pytest.approx(5.0) and g["horizontal"]["r"] == pytest.approx(0.0, abs=1e-9)
    assert g["vertical"]["both"] == pytest.approx(np.sqrt(50.0))
    assert g["cop_rmse_m"]["r"] == pytest.approx(0.02) and g["cop_rmse_m"]["l"] == pytest.approx(0.0, abs=1e-12)
    assert 0 < g["cop_samples"]["l"] < t.size                          # only where the foot is loaded
    sim[:, 1, 1] = 0.0                                                  # a foot that never touches
    assert grf_errors(t, sim, t, ref, bw)["cop_rmse_m"]["l"] is None


def test_start_peak_ratio_over_the_first_50_ms():
    t_ref = np.linspace(0.5, 1.5, 1001)                                # plates, 1 kHz
    landing = 8000.0 * np.clip(t_ref - 0.6, 0, None)                   # a heel strike at 0.6 s: 8 N/ms
    t = np.arange(0.6, 1.0, 1e-3)                                      # simulation from 0.6 s
    sim = 1.5 * np.interp(t, t_ref, landing)
    sim[100] = 5000.0                                                  # a spike after 50 ms: not counted
    assert start_peak_ratio(t, sim, t_ref, landing) == pytest.approx(1.5)   # 600 N / 400 N
    assert start_peak_ratio(t + 0.2, sim, t_ref, landing) == pytest.approx(1.5 * 400 / 2000)
    assert start_peak_ratio(t, sim, t_ref, 0 * landing) is None        # an unloaded foot has no ratio


def test_landing_peak_ratios_per_heel_strike_inside_the_simulation():
    from gaitfd.analysis.metrics import landing_peak_ratios

    t = np.arange(0.6, 1.5, 1e-3)
    bw = 700.0
    meas = 8000.0 * np.clip(t - 0.6, 0, 0.1) - 8000.0 * np.clip(t - 0.8, 0, 0.1)   # landing at the start, off at 0.9 s
    meas += 8000.0 * (np.clip(t - 1.0, 0, 0.1) - np.clip(t - 1.2, 0, 0.1) + np.clip(t - 1.47, 0, 0.1))  # strikes: 1.0, 1.47 s
    sim = meas.copy()
    sim[(t > 1.0) & (t < 1.2)] *= 2.0                                  # the landing at 1.0 s twice as fast
    (only,) = landing_peak_ratios(t, sim, meas, bw)   # not the start's landing, nor one 30 ms from the end
    assert only["time_s"] == pytest.approx(1.0 + 700.0 * 0.02 / 8000.0, abs=1e-3)   # through 2 % BW
    assert only["ratio"] == pytest.approx(2.0, rel=1e-3)
    assert landing_peak_ratios(t, meas, meas, bw)[0]["ratio"] == pytest.approx(1.0)


def test_captured_stance_slip_is_the_replayed_feet_sliding(subject_inverse):
    """The captured motion's own stance slip on the shipped soles, against finite differences of
    the foot's material point under the contact model's centre of pressure."""
    from gaitfd.analysis.contact_timing import replay_inputs
    from gaitfd.analysis.metrics import captured_stance_slip
    from gaitfd.contact.feet_toml import read_feet_toml
    from gaitfd.contact.volumetric import contact_series
    from gaitfd.io.trial import default_trial_path
    from gaitfd.model.kinematics import frames

    subject, inv = subject_inverse
    model = subject.model
    feet = read_feet_toml(default_trial_path().parent / "feet.toml")  # no toes
    slips = captured_stance_slip(subject, feet, inv.time, inv.measured)
    assert [len(slips["r"]), len(slips["l"])] == [1, 2]  # the window: a right stance, two left ones
    h = 1e-3
    t, z, _, meas, (w0, w1) = replay_inputs(subject, inv.time, inv.measured, h=h)
    px = contact_series(model, feet, z, subject.reference(t)[1])[:, :, 2]
    bw = model.total_mass * model.gravity
    for k, f in enumerate(("r", "l")):
        seg = model.feet[f]
        total = 0.0
        for i in np.flatnonzero((t >= w0) & (t <= w1) & (meas[:, k] > 0.1 * bw)):
            th, o = frames(model, z[i])
            c, s = np.cos(th[seg]), np.sin(th[seg])
            local = np.array([[c, s], [-s, c]]) @ (np.array([px[i, k], 0.0]) - o[seg])
            xs = []
            for j in (i - 1, i + 1):
                th_j, o_j = frames(model, z[j])
                xs.append(o_j[seg, 0] + np.cos(th_j[seg]) * local[0] - np.sin(th_j[seg]) * local[1])
            total += abs(xs[1] - xs[0]) / 2.0
        assert sum(slips[f]) == pytest.approx(total, rel=1e-3), f
        assert sum(slips[f]) > 0.005  # the captured stance feet slide under rigid soles


def test_grf_problems_name_each_foot_and_kind():
    from gaitfd.analysis.metrics import grf_problems

    case = {"vertical_force_rmse_percent_bw": {"r": 31.6, "l": 12.0},
            "peak_vertical_force_ratio": {"r": 1.87, "l": 1.2},
            "start_peak_vertical_force_ratio": {"r": None, "l": 3.66}}
    assert grf_problems(case) == ["right vertical force 32 % BW RMS off", "right peak 1.9 × the measured one",
                                  "left first-50-ms peak 3.7 × the measured one"]
    landing = dict(case, landing_peak_vertical_force_ratio={"r": [], "l": [{"time_s": 1.246, "ratio": 2.01},
                                                                         {"time_s": 2.4, "ratio": 1.6}]})
    assert grf_problems(landing)[-1] == "left landing at 1.25 s: its first-50-ms peak 2.0 × the measured one"
    assert grf_problems({"vertical_force_rmse_percent_bw": {"r": 9.1, "l": 11.1},
                         "peak_vertical_force_ratio": {"r": 1.07, "l": 0.98},
                         "start_peak_vertical_force_ratio": {"r": 1.45, "l": 0.77}}) == []
