"""Shared fixtures: a writable copy of the trial shipped inside the package."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from gaitfd.io.trial import default_trial_path


@pytest.fixture
def trial_copy(tmp_path: Path) -> Path:
    """Copy the shipped subject01_walk folder to ``tmp_path`` and return its trial.toml path.

    Tests may edit the copy (trial.toml or the data files) to provoke failures.
    """
    src = default_trial_path().parent
    dst = tmp_path / src.name
    shutil.copytree(src, dst)
    for f in dst.rglob("*"):
        f.chmod(0o644 if f.is_file() else 0o755)
    return dst / "trial.toml"


@pytest.fixture(scope="session")
def subject_inverse():
    """The shipped trial's Subject and InverseResult (computed once per test session)."""
    from gaitfd.inverse import run_inverse
    from gaitfd.io.trial import default_trial_path, load_trial, load_trial_spec
    from gaitfd.subject import prepare_subject

    subject = prepare_subject(load_trial(load_trial_spec(default_trial_path())))
    return subject, run_inverse(subject)
