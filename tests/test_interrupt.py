"""Ctrl-C (SIGINT) at any moment of ``gaitfd inverse``: one line, exit code 130, no truncated file.

The command runs in a subprocess on the shipped trial. SIGINT is sent either a fixed time after the
start (``--quiet``: stderr must then be exactly the one "interrupted" line) or once a given stage
has begun (read from the progress lines on stderr), including in the middle of the figure writing.
Every file left in the results folder must be complete: each .sto parses (``read_sto`` checks
``nRows`` and ragged rows), summary.json and model.toml parse, each PNG ends with its IEND chunk, and
no temporary file is left behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from gaitfd.io.sto import read_sto

EXIT_INTERRUPTED = 130  # cli.py: "130 interrupted"
TIMEOUT_S = 120
PNG_END = b"IEND\xaeB`\x82"


def start(out: Path, *extra: str, preexec_fn=None) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "gaitfd.cli", "inverse", "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                            text=True, env=env, preexec_fn=preexec_fn)


def assert_complete(out: Path) -> list[str]:
    """Every file in ``out`` is whole; returns their names."""
    if not out.exists():
        return []
    names = sorted(p.name for p in out.iterdir())
    for p in out.iterdir():
        assert not p.name.startswith("."), f"temporary file left behind: {p.name}"
        if p.suffix == ".sto":
            table = read_sto(p)  # raises on a truncated file (ragged row, fewer rows than nRows)
            assert table.time.size == int(table.header["nRows"]) and table.time.size > 10, p
        elif p.suffix == ".json":
            json.loads(p.read_text())
        elif p.suffix == ".toml":
            tomllib.loads(p.read_text())
        elif p.suffix == ".png":
            assert p.read_bytes().endswith(PNG_END), f"{p.name} is truncated"
    return names


def assert_one_interrupt_line(text: str) -> None:
    assert "Traceback" not in text and "Exception ignored" not in text, text
    lines = text.strip().splitlines()
    mine = [ln for ln in lines if ln.startswith("gaitfd:")]
    assert len(mine) == 1 and lines[-1] == mine[0], f"expected one final 'gaitfd: interrupted' line:\n{text}"
    assert mine[0].startswith("gaitfd: interrupted"), text


@pytest.mark.parametrize("delay_s", [0.3, 1.0, 2.0, 3.0])
def test_sigint_after_a_delay(delay_s, tmp_path):
    """Loading / imports, IK and inverse dynamics, figure writing, the very end."""
    out = tmp_path / "results"
    proc = start(out, "--quiet")
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=TIMEOUT_S)
    names = assert_complete(out)
    if proc.returncode == 0:  # it finished before the signal arrived: then everything is there
        assert err == "" and {"ik.sto", "id.sto", "grf.sto", "summary.json"} <= set(names), (err, names)
        return
    assert proc.returncode == EXIT_INTERRUPTED, f"exit {proc.returncode}:\n{err}"
    assert err.count("\n") == 1, f"--quiet: the one line only, got:\n{err}"
    assert_one_interrupt_line(err)
    assert "summary.json" not in names  # written last: its presence means the run completed


def _run_until(out: Path, stage: str, delay_s: float, preexec_fn=None) -> tuple[subprocess.Popen, str, str]:
    """Start, wait until the progress line of ``stage`` appears, wait ``delay_s`` more, send SIGINT;
    returns the process (finished) and stderr before / after the signal."""
    proc = start(out, preexec_fn=preexec_fn)
    before = []
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        before.append(line)
        if line.startswith(stage):
            break
    else:  # pragma: no cover
        proc.kill()
    assert before and before[-1].startswith(stage), f"stage {stage!r} never started:\n{''.join(before)}"
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    _, after = proc.communicate(timeout=TIMEOUT_S)
    return proc, "".join(before), after


@pytest.mark.parametrize("stage, delay_s", [
    ("model and inverse kinematics", 0.05),
    ("inverse dynamics", 0.0),
    ("writing results", 0.1),   # .sto files being written
    ("writing results", 0.8),   # figures being drawn (matplotlib)
], ids=["ik", "inverse-dynamics", "writing-sto", "writing-figures"])
def test_sigint_during_a_stage(stage, delay_s, tmp_path):
    out = tmp_path / "results"
    proc, before, after = _run_until(out, stage, delay_s)
    assert proc.returncode == EXIT_INTERRUPTED, f"exit {proc.returncode}:\n{before}{after}"
    assert_one_interrupt_line(after)
    assert "Traceback" not in before
    names = assert_complete(out)
    assert "summary.json" not in names


def test_sigint_reaches_a_background_run(tmp_path):
    """A shell without job control starts `gaitfd ... &` with SIGINT ignored; `kill -INT` must
    still stop it cleanly (the CLI restores the default handler)."""
    out = tmp_path / "results"
    proc, before, after = _run_until(out, "model and inverse kinematics", 0.05,
                                     preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert proc.returncode == EXIT_INTERRUPTED, f"exit {proc.returncode}:\n{before}{after}"
    assert_one_interrupt_line(after)
    assert_complete(out)


def test_resource_warnings_are_not_the_users_but_other_warnings_are(tmp_path):
    """A file left open (an import cut short by SIGINT leaves one) is not reported; a warning the
    run raises is, on one 'gaitfd: warning:' line."""
    code = """
import gc, sys, warnings
from gaitfd import cli

def leaky(args, rep):
    open(sys.argv[1])
    gc.collect()
    warnings.warn("a note for the user")
    return 0

cli.COMMANDS["inverse"] = leaky
sys.exit(cli.main(["inverse", "--out", sys.argv[2]]))
"""
    (tmp_path / "f.txt").write_text("x")
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path / "f.txt"), str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    text = p.stdout + p.stderr
    assert "unclosed file" not in text and "ResourceWarning" not in text, text
    assert "gaitfd: warning: a note for the user" in text, text
