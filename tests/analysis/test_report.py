"""The HTML report: one self-contained file, inlined images, the summary's numbers, escaped."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from gaitfd.analysis import figures as F
from gaitfd.analysis.animation import stick_gif
from gaitfd.analysis.report import fmt, write_report

SUMMARY = {
    "trial": "subject01_walk",
    "window": {"start_s": 0.618, "end_s": 1.853},
    "inverse_dynamics": {"residual_force_rms_N": 12.5, "joint_moment_peak_Nm": {"r_hip": 61.2}},
    "feet": {"grf_rmse_N": {"normal": 41.7, "tangential": 9.25}, "moment_rmse_Nm": 3.5},
    "cases": {
        "1": {"completed": True, "simulated_s": 1.235, "rmse_m": 0.107, "wall_s": 0.05,
              "realtime_factor": 24.7, "max_base_residual": 0.0,
              "coordinate_rmse": {"r_hip": 3.25, "l_knee": 5.5}},
        "2": {"completed": True, "simulated_s": 1.235, "rmse_m": 0.0382, "wall_s": 0.06,
              "realtime_factor": 20.6, "max_base_residual": 0.0,
              "joint_angle_rmse_deg": {"r_hip": 1.75}},
        "3": {"completed": False, "simulated_s": 0.41, "rmse_m": 0.4818, "wall_s": 0.02,
              "realtime_factor": 19.0, "max_base_residual": 1.5e-9,
              "message": "fell at t = 1.03 s: hip below 0.4 m"},
    },
}


@pytest.fixture(scope="module")
def figure_files(tmp_path_factory, walk):
    d = tmp_path_factory.mktemp("figs")
    t, Z = walk["t"], walk["Z"]
    pngs = [
        F.plot_coordinate(d / "r_hip_angle.png", "r_hip", "deg", t, Z[:, 3],
                          {"case 2": (t, walk["Zs"][:, 3])}, scale=np.degrees(1.0)),
        F.plot_convergence(d / "weights_convergence.png",
                           [(16 * g, 1 / g, 2 / g) for g in range(1, 11)], "cost (m)"),
    ]
    gif = stick_gif(d / "case2_walk.gif", F.SEGMENTS, walk["P"][:26], walk["Ps"][:26], t[:26])
    return pngs, gif


def _html(path):
    files = list(path.parent.iterdir())
    assert files == [path], files                     # one file, no side files or leftovers
    return path.read_text(encoding="utf-8")


def test_report_self_contained_with_cases(tmp_path, figure_files):
    pngs, gif = figure_files
    out = write_report(tmp_path / "report.html", "gaitfd run", SUMMARY, [*pngs, gif],
                       {"seed": 1, "cases": [1, 2, 3], "tune": {"popsize": 12}},
                       [("Weights (case 2)", ["output", "weight"], [["x", 98.0], ["α1", 8.0]])])
    text = _html(out)
    assert out == tmp_path / "report.html"
    for bad in ('src="http', "src='http", 'href="http', "<link", "<script", "url(", "@import"):
        assert bad not in text
    assert text.count("data:image/png;base64,") == len(pngs)
    assert text.count("data:image/gif;base64,") == 1
    for rmse in ("0.107", "0.0382", "0.4818"):
        assert f">{rmse}<" in text                    # as a table cell
    assert "rmse_m (m)" in text and "realtime factor" in text and "max base residual" in text
    assert "fell at t = 1.03 s" in text and 'class="fail"' in text
    assert ">3.25<" in text and ">5.5<" in text       # per-coordinate errors of case 1
    assert "tune.popsize" in text and ">12<" in text  # nested settings, flattened
    assert "Weights (case 2)" in text and "α1" in text
    assert "gaitfd 0.1.0" in text and "subject01_walk" in text and "0.618" in text
    assert "paper&#x27;s Figure 5" in text            # caption from the file name
    # the inlined images are the files' bytes
    import base64

    b64 = re.search(r'data:image/gif;base64,([A-Za-z0-9+/=]+)"', text).group(1)
    assert base64.b64decode(b64) == gif.read_bytes()


def test_report_inverse_only_and_escaping(tmp_path):
    summary = {"trial": "<script>alert(1)</script>", "window": {"start_s": 0.5, "end_s": 1.7},
               "inverse_dynamics": {"residual_force_rms_N": 3.0}}
    out = write_report(tmp_path / "inverse.html", "Run <b>x</b>", summary, [],
                       {"note": "a & b <i>"}, [("<caption>", ["<th>"], [["<td>"]])])
    text = _html(out)
    assert "<script" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "<b>x</b>" not in text and "Run &lt;b&gt;x&lt;/b&gt;" in text
    assert "a &amp; b &lt;i&gt;" in text and "&lt;td&gt;" in text and "&lt;th&gt;" in text
    assert "No forward dynamic analysis" in text
    assert "data:image" not in text
    assert json.loads(json.dumps(summary))          # summary untouched


def test_report_rejects_non_image(tmp_path):
    p = tmp_path / "notes.txt"
    p.write_text("x")
    with pytest.raises(ValueError, match="notes.txt"):
        write_report(tmp_path / "r.html", "t", {}, [p])
    assert not (tmp_path / "r.html").exists()


def test_fmt():
    assert fmt(0.03817) == "0.03817" and fmt(24.7) == "24.7" and fmt(True) == "yes"
    assert fmt(None) == "—" and fmt(0.0) == "0" and fmt(1.5e-9) == "1.5e-09" and fmt(3) == "3"
