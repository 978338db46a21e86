"""`--friction stick-slip` reaches the calibrated feet.toml (and the paper's law stays the default)."""

import subprocess
import sys

from gaitfd.contact.feet_toml import read_feet_toml


def _calibrate(out, *extra):
    return subprocess.run([sys.executable, "-m", "gaitfd.cli", "calibrate-feet", "--method", "paper",
                           "--generations", "1", "--popsize", "4", "--workers", "1", "--out", str(out),
                           "--quiet", *extra], capture_output=True, text=True, timeout=600)


def test_friction_choice_is_written_to_feet_toml(tmp_path):
    p = _calibrate(tmp_path / "ss", "--friction", "stick-slip")
    assert p.returncode == 0, p.stderr
    feet = read_feet_toml(tmp_path / "ss" / "feet.toml")
    assert feet.params.stiction_m == 1e-3
    assert "stiction_m = 0.001" in (tmp_path / "ss" / "feet.toml").read_text()
    p = _calibrate(tmp_path / "v")
    assert p.returncode == 0, p.stderr
    assert read_feet_toml(tmp_path / "v" / "feet.toml").params.stiction_m == 0.0
    p = _calibrate(tmp_path / "bad", "--friction", "sticky")
    assert p.returncode == 2 and "Traceback" not in p.stderr and not (tmp_path / "bad").exists()
