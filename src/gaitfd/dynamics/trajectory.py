"""The result of a forward integration (``gaitfd.dynamics.integrate``): the accepted samples and
why the run ended."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`integrate`. t (n,) s; z, zd, zdd (n, ndof) (m, rad; per s; per s²);
    newton_iterations (n,) per step (0 for the first sample); completed: reached t1;
    failure_reason / failure_time_s: why and when it stopped (None if completed); flag: the
    residual's status code when a flag stopped it (0 otherwise);
    tangent_updates, residual_evaluations: work counters; h: the step used (s)."""

    t: np.ndarray
    z: np.ndarray
    zd: np.ndarray
    zdd: np.ndarray
    newton_iterations: np.ndarray
    completed: bool
    failure_reason: str | None = None
    failure_time_s: float | None = None
    tangent_updates: int = 0
    residual_evaluations: int = 0
    line_search_backtracks: int = 0
    h: float = 0.0
    flag: int = 0

    @property
    def mean_newton_iterations(self) -> float:
        it = self.newton_iterations[1:]
        return float(it.mean()) if it.size else 0.0
