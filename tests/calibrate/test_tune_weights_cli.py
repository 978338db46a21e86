"""gaitfd tune-weights: killed with SIGKILL mid-run and resumed, it writes a weights.toml
byte-identical to an uninterrupted run with the same seed."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gaitfd.control.weights import read_weights_toml

ARGS = ["tune-weights", "--seed", "3", "--generations", "6", "--popsize", "6", "--workers", "1", "--quiet"]


def _gaitfd(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "gaitfd.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def test_sigkill_then_resume_is_byte_identical(tmp_path: Path):
    full = tmp_path / "full"
    p = _gaitfd([*ARGS, "--out", str(full)])
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    reference = (full / "weights.toml").read_bytes()
    w = read_weights_toml(full / "weights.toml")
    assert w.shape == (14,) and np.all(w > 0)
    assert abs(np.log(w).mean()) < 1e-9            # normalised to a geometric mean of 1

    part = tmp_path / "part"
    p = _gaitfd([*ARGS, "--out", str(part)])
    ckpt = part / "tune_weights.checkpoint.npz"
    deadline = time.time() + 300
    while time.time() < deadline and not ckpt.exists():   # kill after the first generation or two
        time.sleep(0.05)
    assert ckpt.exists(), "no checkpoint was written"
    time.sleep(0.1)                                       # mid-run: 4-5 generations (> 1.5 s) remain
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=60)
    assert p.returncode == -signal.SIGKILL
    assert not (part / "weights.toml").exists()          # killed before the end: no result yet

    p = _gaitfd([*ARGS, "--out", str(part), "--resume"])
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    assert (part / "weights.toml").read_bytes() == reference
