"""The [case3] table of a weights file (20 row weights) and Table 3 in summary.json."""

import numpy as np
import pytest

from gaitfd.analysis.table3 import table3
from gaitfd.control.weights import (REACTION_ROWS, read_case3_weights, read_weights_toml,
                                    write_case3_weights_toml)
from gaitfd.errors import UserError
from gaitfd.model.segments import COORDINATES


def test_case3_weights_round_trip_and_checks(tmp_path):
    w = np.r_[np.linspace(0.5, 2.0, 14), [4e-9, 5e-8, 0.0, 3e-9, 6e-8, 4e-8]]
    p = write_case3_weights_toml(tmp_path / "w3.toml", w, comments=["a test"])
    np.testing.assert_array_equal(read_case3_weights(p), w)
    with pytest.raises(UserError, match="no \\[weights\\] table"):
        read_weights_toml(p)                                    # not a case-2 file
    text = p.read_text()
    (tmp_path / "bad.toml").write_text(text.replace("l_moment = 4e-08\n", ""))
    with pytest.raises(UserError, match="case3.l_moment: missing"):
        read_case3_weights(tmp_path / "bad.toml")
    (tmp_path / "bad.toml").write_text(text.replace("r_hip", "r_hop"))
    with pytest.raises(UserError, match="unknown row"):
        read_case3_weights(tmp_path / "bad.toml")
    (tmp_path / "bad.toml").write_text(text.replace("x = 0.5", "x = 0.0"))
    with pytest.raises(UserError, match="case3.x: must be a positive"):
        read_case3_weights(tmp_path / "bad.toml")


def test_a_case2_file_may_carry_case3_weights(tmp_path):
    p = tmp_path / "w.toml"
    body = "\n".join(f"{n} = 1.0" for n in COORDINATES)
    p.write_text(f"[weights]\n{body}\n")
    assert read_case3_weights(p, required=False) is None
    with pytest.raises(UserError, match="no \\[case3\\] table"):
        read_case3_weights(p)
    p.write_text(f"[weights]\n{body}\n[case3]\n{body}\n" + "\n".join(f"{n} = 1e-8" for n in REACTION_ROWS) + "\n")
    assert read_weights_toml(p).shape == (14,) and read_case3_weights(p)[-1] == 1e-8


def test_table3_rows_in_the_paper_order_with_its_numbers():
    s = {"cases": {"1": {"variant": "pivot outputs", "completed": True, "rmse_m": 0.0137},
                   "2": {"variant": "tuned weights", "completed": True, "rmse_m": 0.0083},
                   "3": {"variant": "tuned weights", "completed": False, "rmse_m": 0.2}},
         "case_variants": {"1": {"variant": "joint outputs", "completed": True, "rmse_m": 0.0138},
                           "3": {"variant": "derived weights", "completed": True, "rmse_m": 0.0124}}}
    t = table3(s)
    assert [(r["case"], r["variant"]) for r in t["rows"]] == [
        ("1", "joint outputs"), ("1", "pivot outputs"), ("2", "tuned weights"), ("3", "derived weights"),
        ("3", "tuned weights")]
    assert [r["paper_m"] for r in t["rows"]] == [0.1070, None, 0.0382, 0.4818, None]
    assert [r["rmse_m"] for r in t["rows"]] == [0.0138, 0.0137, 0.0083, 0.0124, None]   # failed: null
    assert t["measure"].startswith("RMS over time and all model points")
    assert "this trial's (this trial, overground walk)" in t["note"]
    s.update(trial="btk", belt_speed_mps=0.0, window={"start_s": 1.142, "end_s": 2.19})
    assert "(btk, overground walk)" in table3(s)["note"] and "window 1.142–2.190 s" in table3(s)["note"]
    s.update(trial="subject01_walk", belt_speed_mps=1.36)
    assert "(subject01_walk, treadmill walk (belt speed 1.36 m/s added to x))" in table3(s)["note"]
