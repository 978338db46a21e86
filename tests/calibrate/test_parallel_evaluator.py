"""Evaluator: same values in the same order serially, on local processes and on Dask; lost
workers are re-run."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gaitfd.calibrate.parallel import Evaluator, split_chunks
from gaitfd.errors import UserError


class Rosen:
    """A deterministic, picklable objective (Rosenbrock) with some floating-point work."""

    def __call__(self, x):
        x = np.asarray(x, float)
        return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


class KillOnce:
    """Kills the process evaluating it, once: the first time any worker meets row ``victim``.

    The flag file makes "once" hold across processes; the value is Rosen's, so the population's
    result does not depend on the kill.
    """

    def __init__(self, flag: str, victim: float):
        self.flag = flag
        self.victim = victim

    def __call__(self, x):
        if x[0] == self.victim and not os.path.exists(self.flag):
            Path(self.flag).write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
        return Rosen()(x)


def population(n=23, d=5, seed=4):
    return np.random.default_rng(seed).uniform(-2, 2, (n, d))


def test_split_chunks_keeps_order_and_rows():
    X = population(10, 3)
    for k in (1, 3, 4, 10, 50):
        parts = split_chunks(X, k)
        assert len(parts) == min(k, 10)
        assert np.array_equal(np.concatenate(parts), X)


def test_serial_values_in_order():
    X = population()
    with Evaluator(workers=1) as ev:
        assert ev.backend == "serial"
        f = ev.map(Rosen(), X)
    assert f.dtype == np.float64 and f.shape == (X.shape[0],)
    assert np.array_equal(f, [Rosen()(x) for x in X])
    assert Evaluator(workers=1).map(Rosen(), np.empty((0, 5))).shape == (0,)


def test_bad_arguments():
    for bad in (0, -1, 2.5, True):
        with pytest.raises(UserError):
            Evaluator(workers=bad)
    with pytest.raises(ValueError):
        Evaluator(workers=2, mp_context="fork")
    with pytest.raises(ValueError):
        Evaluator(workers=1).map(Rosen(), np.zeros(3))


def test_processes_identical_to_serial_and_survive_a_killed_worker(tmp_path):
    """Two spawned workers give bit-identical values; a worker SIGKILLed mid-generation breaks
    the pool, the evaluator starts a fresh one and re-runs the lost chunks (same result)."""
    X = population(24)
    serial = Evaluator(workers=1).map(Rosen(), X)
    with Evaluator(workers=2, chunks_per_worker=2) as ev:
        assert ev.backend == "processes"
        fn = Rosen()
        assert np.array_equal(ev.map(fn, X), serial)
        assert np.array_equal(ev.map(fn, X[::-1]), serial[::-1])   # the pool is reused
        flag = tmp_path / "killed"
        assert np.array_equal(ev.map(KillOnce(str(flag), X[7, 0]), X), serial)
        assert flag.exists() and ev.restarts == 1


def test_processes_give_up_after_retries(tmp_path):
    X = population(6)
    with Evaluator(workers=2, retries=0) as ev:
        with pytest.raises(RuntimeError, match="died"):
            ev.map(KillOnce(str(tmp_path / "k"), X[0, 0]), X)


def test_objective_errors_propagate():
    class Boom:
        def __call__(self, x):
            raise ZeroDivisionError("bug")

    with pytest.raises(ZeroDivisionError):
        Evaluator(workers=1).map(Boom(), population(3))


# --------------------------------------------------------------------------------------------
# Dask (LocalCluster on 127.0.0.1; < 30 s including the cluster start)
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("dask.distributed")
    import cloudpickle

    # the workers are fresh interpreters: ship this test module's classes by value
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    cluster = distributed.LocalCluster(processes=True, n_workers=2, threads_per_worker=1,
                                       host="127.0.0.1", dashboard_address=None)
    try:
        yield cluster
    finally:
        cluster.close()
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def test_dask_identical_to_processes_and_reschedules_a_killed_worker(dask_cluster, tmp_path):
    t0 = time.perf_counter()
    X = population(24)
    serial = Evaluator(workers=1).map(Rosen(), X)
    with Evaluator(scheduler=dask_cluster.scheduler_address) as ev:
        assert ev.backend == "dask" and ev.n_workers() == 2
        assert np.array_equal(ev.map(Rosen(), X), serial)
        flag = tmp_path / "killed"
        assert np.array_equal(ev.map(KillOnce(str(flag), X[3, 0]), X), serial)
        assert flag.exists()
    assert time.perf_counter() - t0 < 30.0


def test_dask_bad_address():
    pytest.importorskip("dask.distributed")
    with pytest.raises(UserError, match="scheduler"):
        Evaluator(scheduler="tcp://127.0.0.1:9", connect_timeout_s=1)
