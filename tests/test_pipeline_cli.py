"""End to end on the shipped trial with its shipped calibration: gaitfd simulate, then gaitfd report
rebuilding the report from the saved files; and a marker map without head landmarks."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from gaitfd.io.sto import read_sto


def _gaitfd(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "gaitfd.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "D"
    p = _gaitfd("simulate", "--cases", "1,2", "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    return out


def test_simulate_meets_the_paper_ordering_with_the_shipped_calibration(simulated):
    s = json.loads((simulated / "summary.json").read_text())
    c1, c2 = s["cases"]["1"], s["cases"]["2"]
    assert c1["completed"] and c2["completed"]
    assert c2["rmse_m"] <= 0.012 and c1["rmse_m"] <= 0.030      # measured 0.0083 / 0.0137 m
    assert c2["rmse_m"] < c1["rmse_m"]                          # case 2 beats case 1 (paper, Table 3)
    assert 0 < c2["max_base_residual"] < 1e-2                   # no residual actuators, computed
    assert c2["realtime_factor"] > 0                            # recorded; speed is benchmarked elsewhere
    assert c2["simulated_s"] == pytest.approx(s["window"]["end_s"] - s["window"]["start_s"], abs=2e-3)
    assert set(c2["joint_angle_rmse_deg"]) == {"trunk", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee",
                                               "l_ankle", "neck", "r_shoulder", "r_elbow", "l_shoulder", "l_elbow"}
    assert max(c2["joint_angle_rmse_deg"].values()) < 3.0
    sim, meas = read_sto(simulated / "case2_grf.sto"), read_sto(simulated / "grf.sto")
    for f in "rl":   # the start's peak force, against the files written (measured 2.25 / 0.73 with the shipped files)
        t0 = sim.time[0]
        first = sim.column(f"{f}_fy")[sim.time <= t0 + 0.05].max()
        plates = meas.column(f"{f}_fy")[(meas.time >= t0 - 1e-9) & (meas.time <= t0 + 0.05)].max()
        assert c2["start_peak_vertical_force_ratio"][f] == pytest.approx(first / plates, rel=1e-3)
        assert 0.3 < c2["start_peak_vertical_force_ratio"][f] < 3.0
    # the captured motion's own stance slip on the soles (measured 37 / 16 mm), beside the simulated
    ct = s["contact_timing"]
    for f in "rl":
        assert ct["captured_stance_slip_m"][f] == max(ct["captured_stance_slip_per_stance_m"][f])
        assert 0.005 < ct["captured_stance_slip_m"][f] < 0.1
    # the simulated feet's contact timing, per case, as the written forces give it
    from gaitfd.analysis.contact_timing import contact_timing

    fn = np.column_stack([sim.column(f"{f}_fy") for f in "rl"])
    plates = np.column_stack([np.interp(sim.time, meas.time, meas.column(f"{f}_fy")) for f in "rl"])
    again = contact_timing(sim.time, fn, plates, s["body_mass_kg"] * 9.81, (sim.time[0] + 0.02, sim.time[-1] - 0.02))
    assert c2["contact_timing"]["max_abs_error_s"] == pytest.approx(again["max_abs_error_s"], abs=1e-9)
    assert c2["contact_timing"]["holds"] == again["holds"]
    # the landings inside the window: the left heel strike of the right cycle, from the written forces
    (landing,) = c2["landing_peak_vertical_force_ratio"]["l"]
    assert c2["landing_peak_vertical_force_ratio"]["r"] == []        # the right foot lands at the start only
    assert 1.2 < landing["time_s"] < 1.3
    span = (sim.time >= landing["time_s"] - 1e-9) & (sim.time <= landing["time_s"] + 0.05 + 1e-9)
    assert landing["ratio"] == pytest.approx(fn[span, 1].max() / plates[span, 1].max(), rel=1e-3)
    assert len(c2["contact_timing"]["l"]["heel_strike_error_s"]) == 1    # the left heel strike mid-window
    assert c2["contact_timing"]["r"]["heel_strike_error_s"] == []        # the window's own strikes: not scored
    assert c2["contact_timing"]["max_abs_error_s"] < 0.05                 # measured 37 ms (the GA's soles)
    k = read_sto(simulated / "case2_kinematics.sto")
    assert k.in_degrees and k.names[:3] == ("x", "y", "trunk")
    assert k.time[0] == pytest.approx(s["window"]["start_s"])


def test_report_is_rebuilt_from_the_saved_files(simulated):
    report = simulated / "report.html"
    report.unlink()
    (simulated / "stick_figures.png").unlink()
    p = _gaitfd("report", str(simulated), "--quiet")
    assert p.returncode == 0, p.stderr
    html = report.read_text()
    assert html.count("data:image/png;base64") >= 8 and "data:image/gif;base64" in html
    assert (simulated / "stick_figures.png").exists()
    from gaitfd.analysis.report_format import qty

    c2 = json.loads((simulated / "summary.json").read_text())["cases"]["2"]
    assert f">{qty(c2['rmse_m'], 'cm', scale=100)}<" in html            # the headline, in cm
    assert f">{qty(c2['marker_rmse']['mean_m'], 'cm', scale=100)}<" in html
    assert 0.3 < c2["marker_rmse"]["mean_m"] * 100 < 3.0                  # simulated vs captured markers
    assert 0 < c2["grf_percent_bw"]["measured"]["vertical"]["both"] < 30
    assert all(0 < c2["grf_percent_bw"]["measured"]["cop_rmse_m"][f] < 0.1 for f in "rl")
    assert sorted(p.name for p in (simulated / "opensim").iterdir() if p.suffix == ".mot") == [
        "case1.mot", "case2.mot", "ik.mot", "reference.mot"]              # simulate exports for OpenSim


def test_report_on_a_missing_folder_is_a_user_error(tmp_path):
    p = _gaitfd("report", str(tmp_path / "nope"))
    assert p.returncode == 2 and p.stderr.startswith("gaitfd: error:") and "Traceback" not in p.stderr


def test_a_map_without_head_landmarks_keeps_the_neck_neutral(trial_copy):
    from gaitfd.io.trial import load_trial, load_trial_spec
    from gaitfd.subject import prepare_subject

    spec = load_trial_spec(trial_copy)
    lines, skip = [], False
    for line in Path(spec.marker_map_path).read_text().splitlines():
        if line.startswith("["):
            skip = line.strip() == "[landmarks.head_top]"
        if not skip and not line.startswith("head = "):
            lines.append(line)
    text = "\n".join(lines) + "\n"
    mp = trial_copy.parent / "nohead.toml"
    mp.write_text(text)
    toml = trial_copy.read_text().replace('map = "opensim-gait"', f'map = "{mp.name}"')
    trial_copy.write_text(toml)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        subject = prepare_subject(load_trial(load_trial_spec(trial_copy)))
    assert any("head" in str(x.message) and "neutral" in str(x.message) for x in w)
    neck = subject.model.coord("neck")
    assert np.all(subject.z_ik[:, neck] == 0.0)
    assert "neck" in subject.fixed_coords
    assert np.ptp(subject.z_ik[:, subject.model.coord("r_knee")]) > 0.5   # the rest is fitted
