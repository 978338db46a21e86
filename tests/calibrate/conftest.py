"""Fixtures of the optimiser tests (helpers in faultkit.py)."""

from __future__ import annotations

import time

import pytest
from faultkit import TUNE_ARGS, DaskProcesses, gaitfd


@pytest.fixture
def dask_processes(tmp_path):
    """Factory: ``dask_processes(n)`` starts a scheduler and n workers, all stopped at the end."""
    started = []

    def start(n: int = 2) -> DaskProcesses:
        d = tmp_path / f"dask{len(started)}"
        d.mkdir()
        started.append(DaskProcesses(n, d))
        return started[-1]

    try:
        yield start
    finally:
        for c in started:
            c.stop()


@pytest.fixture(scope="session")
def serial_weights(tmp_path_factory) -> tuple[bytes, float]:
    """weights.toml of ``TUNE_ARGS`` run serially (--workers 1), and that run's wall time (s)."""
    out = tmp_path_factory.mktemp("serial") / "full"
    t0 = time.perf_counter()
    p = gaitfd([*TUNE_ARGS, "--workers", "1", "--out", str(out)])
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    return (out / "weights.toml").read_bytes(), time.perf_counter() - t0


@pytest.fixture(scope="module")
def problem(subject_inverse):
    """(model, reference, plates' (fx, fy) per foot on its grid (n, 2, 2)): the shipped trial's
    first 0.3 s of the window, for the in-loop objectives."""
    import numpy as np

    from gaitfd.simulate import build_reference

    subject, inv = subject_inverse
    w0 = subject.window[0]
    ref = build_reference(subject, inv, (w0, w0 + 0.3), 1e-3)
    meas = np.stack([np.column_stack([np.interp(ref.t, inv.time, inv.measured[f][:, c]) for c in (0, 1)])
                     for f in ("r", "l")], axis=1)
    return subject.model, ref, meas
