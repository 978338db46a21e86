"""The HTML report: one self-contained file; the headline per case first, beside the paper's
Table 3 (and OpenSim CMC when known); warnings and the window at the top; each figure beside its
numbers; every number with its unit; no dict dumps or snake_case labels; text escaped."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest

from gaitfd.analysis import figures as F
from gaitfd.analysis.animation import stick_gif
from gaitfd.analysis.report import render_report, write_report
from gaitfd.analysis.report_format import label, number, qty

ANGLES = {"trunk": 0.25, "r_hip": 1.75, "r_knee": 0.5, "l_ankle": 2.9}


def _case(rmse, completed=True, **kw):
    c = {"completed": completed, "failure": None if completed else {"time_s": 1.03, "reason": "hip below 0.4 m"},
         "simulated_s": 1.235 if completed else 0.41, "rmse_m": rmse, "wall_s": 0.05, "realtime_factor": 24.7,
         "max_base_residual": 1.5e-9, "coordinate_rmse": {"x": 0.97, "y": 0.68, "trunk": 1.51, "r_hip": 3.25},
         "joint_angle_rmse_deg": dict(ANGLES), "joint_torque_rmse_Nm": {"r_hip": 29.7},
         "grf_percent_bw": {against: {"vertical": {"r": 11.7, "l": 13.3, "both": 12.5},
                                      "horizontal": {"r": 5.06, "l": 4.87, "both": 4.97},
                                      "cop_rmse_m": {"r": 0.0415, "l": None}, "cop_samples": {"r": 741, "l": 0}}
                            for against in ("measured", "consistent")},
         "marker_rmse": {"mean_m": 0.0155, "per_marker_m": {"R.ASIS": 0.013}, "frames": 74},
         "peak_vertical_force_N": {"r": 869.0, "l": 1058.0},
         "peak_vertical_force_ratio": {"r": 1.08, "l": 0.94}, "start_peak_vertical_force_ratio": {"r": 1.85, "l": None},
         "stance_slip_m": {"r": 0.0274, "l": 0.0168},
         "contact_timing": {"max_abs_error_s": 0.049, "holds": False, "tolerance_s": 0.02,
                            "r": {"heel_strike_error_s": [], "toe_off_error_s": [-0.049], "missed_events": 0,
                                  "extra_events": 3, "contact_while_unloaded_s": 0.11},
                            "l": {"heel_strike_error_s": [0.004], "toe_off_error_s": [], "missed_events": 0,
                                  "extra_events": 0, "contact_while_unloaded_s": 0.0}}}
    c.update(kw)
    return c


SUMMARY = {
    "trial": "subject01_walk",
    "window": {"start_s": 0.6182, "end_s": 1.8522},
    "events_s": {"r": {"heel_strikes": [0.6182, 1.8522]}},
    "belt_speed_mps": 1.117, "body_mass_kg": 72.6,
    "notes": ["marker map mine: segment head has no landmarks; its joint stays neutral"],
    "ik": {"mean_marker_rmse_m": 0.0089, "fixed_coordinates": ["neck"]},
    "inverse_dynamics": {"residual_force_rms_N": 23.5,
                         "residual_rms": {"x_force_N": 15.4, "y_force_N": 17.7, "trunk_moment_Nm": 11.3},
                         "joint_moment_peak_Nm": {"r_hip": -59.8}},
    "feet": {"per_foot": {"r": {"normal_N": 257.6, "tangential_N": 94.9, "moment_Nm": 45.5, "normal_pct_bw": 36.2}}},
    "cases": {"1": _case(0.0137, contact_timing={"max_abs_error_s": 0.009, "holds": True}), "2": _case(0.00827), "3": _case(0.4818, completed=False)},
    "contact_timing": {"tolerance_s": 0.02, "max_abs_error_s": 0.031, "holds": False,
                       "r": {"heel_strike_error_s": [-0.031], "toe_off_error_s": [0.004], "missed_events": 0,
                             "extra_events": 0},
                       "l": {"heel_strike_error_s": [0.002], "toe_off_error_s": [], "missed_events": 0,
                             "extra_events": 2, "contact_while_unloaded_s": 0.012},
                       "captured_stance_slip_m": {"r": 0.0375, "l": 0.0156}},
    "settings": {"cases": [1, 2, 3], "step_ms": 1.0, "feet": "default", "weights": "feet/weights.toml",
                 "gains": {"cp": 1e3, "cv": 63.2, "kp": 1e3}},
}


@pytest.fixture(scope="module")
def figure_files(tmp_path_factory, walk):
    d = tmp_path_factory.mktemp("figs")
    t, Z = walk["t"], walk["Z"]
    pngs = [
        F.plot_coordinate(d / "r_hip_angle.png", "r_hip", "deg", t, Z[:, 3],
                          {"case 2": (t, walk["Zs"][:, 3])}, scale=np.degrees(1.0)),
        F.plot_base_coordinates(d / "base_coordinates.png", t, Z[:, :3], {"case 2": (t, walk["Zs"][:, :3])}),
        F.plot_convergence(d / "weights_history.png", [(16 * g, 1 / g, 2 / g) for g in range(1, 11)], "cost (m)"),
    ]
    gif = stick_gif(d / "walk.gif", F.SEGMENTS, walk["P"][:26], walk["Ps"][:26], t[:26])
    return pngs, gif


def _html(path):
    files = list(path.parent.iterdir())
    assert files == [path], files                     # one file, no side files or leftovers
    return path.read_text(encoding="utf-8")


def _visible(text):
    return re.sub(r"<[^>]+>", " ", re.sub(r'src="data:[^"]+"', "", text))


def test_report_reads_like_a_results_section(tmp_path, figure_files):
    pngs, gif = figure_files
    out = write_report(tmp_path / "report.html", "gaitfd run", SUMMARY, [*pngs, gif])
    text = _html(out)
    for bad in ('src="http', "src='http", 'href="http', "<link", "<script", "url(", "@import"):
        assert bad not in text
    assert text.count("data:image/png;base64,") == len(pngs) and text.count("data:image/gif;base64,") == 1
    b64 = re.search(r'data:image/gif;base64,([A-Za-z0-9+/=]+)"', text).group(1)
    assert base64.b64decode(b64) == gif.read_bytes()
    # order: warnings and window, then the headline, then the sections
    pos = [text.index(s) for s in ("Warnings", "Analysis window", "analysis: headline", "Base body", "Joint angles and markers",
                                   "Ground reactions", "Settings")]
    assert pos == sorted(pos)
    assert "segment head has no landmarks" in text and "default soles" in text and "Neck" in text
    assert ("right heel strike 31 ms early; left foot: 2 contact event(s) the plates do not have (12 ms in "
            "contact while its plate reads zero)") in text
    assert "Case 3 failed at 1.03 s: hip below 0.4 m" in text and 'class="fail"' in text
    assert "0.618–1.852 s (1.234 s)" in text and "from a right heel strike to the next" in text
    assert "belt speed 1.12 m/s (treadmill motion made overground)" in text
    assert "stance feet held" not in text
    held = {**SUMMARY, "inputs": {"stance_hold": {"max_abs": {"x": 0.0068, "y": 0.0029, "r_knee": 0.0244, "l_hip": 0.02},
                                                  "loaded_slide_m": {"before": {"r": 0.076, "l": 0.052},
                                                                     "after": {"r": 0.003, "l": 0.002}}}}}
    assert ("stance feet held: the motion moved by at most 6.8 mm (x), 2.9 mm (y), 1.4°; the loaded feet slide "
            "76 / 52 → 3 / 2 mm (r / l)") in render_report("t", held)
    # the headline: cm, % BW, "none", speed; the paper's Table 3 beside it
    head = text[text.index("analysis: headline"): text.index("Base body")]
    for cell in (">1.37 cm<", ">0.827 cm<", ">48.2 cm<", ">10.7 cm<", ">3.82 cm<", ">1.55 cm<",
                 ">12.5 % BW<", ">24.7× real time<", "none (max 1.5 × 10⁻⁹)", "1.4° · 2.9° (left ankle)",
                 "Table 3</h3>"):
        assert cell in head, cell
    # each figure beside its numbers: the base-coordinates image and its RMSE table in one section
    base = text[text.index("Base body"): text.index("Joint angles and markers")]
    assert "Paper&#x27;s Figure 4" in base or "paper&#x27;s Figure 4" in base
    assert ">0.970 cm<" in base and ">1.51°<" in base and base.count("data:image/png") == 1
    grf = text[text.index("Ground reactions"):]
    assert ">4.15 cm<" in grf and ">13.3 % BW<" in grf and ">1058 N<" in grf
    assert ">1.08 ×<" in grf and ">1.85 ×<" in grf and ">27 mm<" in grf
    assert "First 50 ms: peak ÷ measured, left foot</td><td>—<" in grf  # an unloaded foot: no ratio
    assert "the captured motion itself on these soles: right foot 38 mm, left foot 16 mm" in grf
    assert ">9.0 ms<" in grf and ">49 ms<" in grf and "while the plate reads zero, right foot</td><td>—<" in grf
    assert ">110 ms<" in grf and "Feet on the ground when the plates say</td><td>yes</td><td>no</td>" in grf
    assert ("Case 2: the simulated feet do not meet the ground when the plates say: right toe-off 49 ms early; "
            "right foot: 3 contact event(s) the plates do not have (110 ms in contact while its plate reads "
            "zero)") in text and "Case 1: the simulated feet" not in text
    assert ("the simulated ground reactions do not match the plates: right first-50-ms peak 1.9 × the measured "
            "one (warned beyond 20 % BW RMS or 1.5 × the measured peak)") in text
    assert "Cp = 1000 s⁻², Cv = 63.2 s⁻¹, Kp = 1000 s⁻¹" in text
    assert "Other figures" in text                     # a figure of no section is still shown
    visible = _visible(text)
    for raw in ("rmse_m", "residual_force_rms_N", "joint_angle_rmse_deg", "{'", "{\"", "_N", "e-0"):
        assert raw not in visible, raw


def test_table3_from_the_summary_when_present(tmp_path):
    s = json.loads(json.dumps(SUMMARY))
    s["table3"] = {"measure": "RMS of the points' x, y (m)", "note": "case 1 with joint outputs",
                   "rows": [{"case": "1", "variant": "joint outputs", "rmse_m": 0.0137, "paper_m": 0.1070},
                            {"case": "1", "variant": "the paper's setup", "rmse_m": 0.0912, "paper_m": 0.1070}]}
    s["opensim_cmc"] = {"joint_centre_rmse_m": 0.0118, "joint_angle_rmse_mean_deg": 0.269,
                        "residual_rms": {"fx_N": 5.28, "fy_N": 6.97, "mz_Nm": 6.53}, "realtime_factor": 0.0199,
                        "note": "joint centres vs OpenSim IK"}
    s["belt_speed_mps"], s["events_s"] = 0.0, {"l": {"heel_strikes": [0.6185]}}   # overground, from the left
    text = _html(write_report(tmp_path / "r.html", "t", s, []))
    window = text[text.index("Analysis window"):]
    window = window[:window.index("</div>")]
    assert "from a left heel strike to the next" in window and "overground" in window and "treadmill" not in window
    assert "the paper&#x27;s setup" in text and ">9.12 cm<" in text and "RMS of the points" in text
    assert "OpenSim CMC" in text and ">1.18 cm<" in text and "5.3 N, 7.0 N, 6.5 N·m RMS" in text
    assert "0.020× real time" in text and 'class="peer"' in text


def test_report_inverse_only_and_escaping(tmp_path):
    summary = {"trial": "<script>alert(1)</script>", "window": {"start_s": 0.5, "end_s": 1.7},
               "inverse_dynamics": {"residual_rms": {"x_force_N": 3.0}}}
    out = write_report(tmp_path / "inverse.html", "Run <b>x</b>", summary, [],
                       {"note": "a & b <i>"}, [("<caption>", ["<th>"], [["<td>"]])])
    text = _html(out)
    assert "<script" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "<b>x</b>" not in text and "Run &lt;b&gt;x&lt;/b&gt;" in text
    assert "a &amp; b &lt;i&gt;" in text and "&lt;td&gt;" in text and "&lt;th&gt;" in text
    assert "No forward dynamic analysis" in text and "Warnings" not in text
    assert "data:image" not in text


def test_report_rejects_non_image(tmp_path):
    p = tmp_path / "notes.txt"
    p.write_text("x")
    with pytest.raises(ValueError, match="notes.txt"):
        write_report(tmp_path / "r.html", "t", {}, [p])
    assert not (tmp_path / "r.html").exists()


def test_numbers_units_and_labels():
    assert number(0.03817) == "0.0382" and number(24.7) == "24.7" and number(1235.4) == "1235"
    assert number(1.5e-9) == "1.50 × 10⁻⁹" and number(-2.5) == "−2.50" and number(None) == "—"
    assert number(0.0) == "0" and number(3) == "3" and number(True) == "yes"
    assert qty(0.0137, "cm", scale=100) == "1.37 cm" and qty(6.4e-5, "deg") == "< 0.01°"
    assert qty(12.54, "% BW") == "12.5 % BW" and qty(None, "N") == "—" and qty(1.5, "deg", 2) == "1.5°"
    assert label("r_knee") == "Right knee" and label("l_hip_moment") == "Left hip"
    assert label("x") == "Hip x (forward)" and label("trunk") == "Trunk angle" and label("l") == "Left foot"


def test_the_weights_the_cases_ran_with_are_the_refined_ones_when_refined(tmp_path):
    s = json.loads(json.dumps(SUMMARY))
    s["weights"] = {"weights": {"x": 0.55, "r_knee": 15.1}, "objective_m": 0.0195, "uniform_objective_m": 0.0243,
                    "evaluations": 480, "wall_s": 60.3}
    text = _visible(_html(write_report(tmp_path / "r.html", "t", s, [])))
    assert "Case-2 weights" in text and "refined in the loop" not in text
    s["weights_loop"] = {"weights": {"x": 0.61, "r_knee": 12.4}, "start_objective": 6.89, "objective": 5.50,
                         "evaluations": 240, "wall_s": 19.0}
    (tmp_path / "r.html").unlink()
    text = _visible(_html(write_report(tmp_path / "r.html", "t", s, [])))
    text = text[text.index("Case-2 weights (CMA-ES)"):]
    row = re.search(r"Right knee\s+(\S+)\s+(\S+)", text)
    assert row and row.groups() == ("15.1", "12.4")             # tuned, then refined (used)
    assert "refined in the loop (used)" in text and "6.89" in text and "5.50" in text and "19.0 s" in text


def test_a_reduced_calibration_budget_is_warned_about(tmp_path):
    s = json.loads(json.dumps(SUMMARY))
    s["settings"] = {"budget": 0.25, "seed": 0}
    text = _visible(_html(write_report(tmp_path / "r.html", "t", s, [])))
    assert "Calibrated on 0.25 × the default budget" in text
    assert re.search(r"Calibration budget \(× the default generations\)\s+0\.250", text)
    s["settings"]["budget"] = 1.0
    (tmp_path / "r.html").unlink()
    assert "default budget" not in _visible(_html(write_report(tmp_path / "r.html", "t", s, [])))


def test_the_feet_calibrated_in_the_loop_show_their_costs_and_law(tmp_path):
    s = json.loads(json.dumps(SUMMARY))
    s["feet_loop"] = {"start_objective": 33.35, "objective": 8.16, "evaluations": 600, "wall_s": 52.7,
                      "contact_params": {"k_h": 3.0e5, "a_h": 5.94e6, "mu_f": 0.2306},
                      "polish": {"from": 9.44, "to": 8.16, "evaluations": 60}}
    text = _visible(_html(write_report(tmp_path / "r.html", "t", s, [])))
    text = text[text.index("calibrated in the loop (the in-loop cost"):]
    for shown in ("33.4", "CMA-ES 9.44", "Contact law polished (60 simulations) 8.16", "0.231", "52.7 s"):
        assert shown in " ".join(text.split()), shown
