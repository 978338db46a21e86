"""Inverse dynamics of trajectories: τ = M z̈ − Q − Q_ext (generalized forces that produce z̈).

Entries of τ: 0, 1 the base residual forces along x and y (N, at the base origin = hip), 2 the
base residual moment (N·m, about the base origin), 3 … ndof − 1 the joint torques (N·m, applied by
the parent on the child, positive counter-clockwise).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.segments import Model
from .matrix_r import _mass_bias, dynamics_workspace, model_arrays


@njit(cache=True)
def _inverse_dynamics(parent, joint, mass, com, inertia, g, Z, Zd, Zdd, Qext, dws, M, Q, out):
    """out[k] = M(Z[k]) Zdd[k] − Q(Z[k], Zd[k]) − Qext[k] for every sample k (Qext may have 0 rows)."""
    n, nd = Z.shape
    has_ext = Qext.shape[0] > 0
    for k in range(n):
        _mass_bias(parent, joint, mass, com, inertia, Z[k], Zd[k], g, dws, M, Q)
        for i in range(nd):
            s = -Q[i]
            if has_ext:
                s -= Qext[k, i]
            for j in range(nd):
                s += M[i, j] * Zdd[k, j]
            out[k, i] = s


def _as_traj(model: Model, a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != model.ndof:
        raise ValueError(f"{name}: shape {a.shape}, expected (n, {model.ndof})")
    return np.ascontiguousarray(a)


def inverse_dynamics(model: Model, z, zd, zdd, q_ext=None) -> np.ndarray:
    """Generalized forces τ (n, ndof) (N, N·m) for trajectories z, ż, z̈ (n, ndof) (m, rad; /s; /s²).

    ``q_ext`` (n, ndof), optional: known external generalized forces (e.g. measured ground
    reactions mapped by :func:`~gaitfd.dynamics.matrix_r.generalized_point_force`); they are
    subtracted, so τ is what the joints and the base residuals must supply. 1-D inputs (one state)
    are accepted and give a (1, ndof) result.
    """
    Z = _as_traj(model, z, "z")
    Zd = _as_traj(model, zd, "zd")
    Zdd = _as_traj(model, zdd, "zdd")
    n = Z.shape[0]
    for name, a in (("zd", Zd), ("zdd", Zdd)):
        if a.shape[0] != n:
            raise ValueError(f"{name}: {a.shape[0]} samples, z has {n}")
    if q_ext is None:
        Qext = np.zeros((0, model.ndof))
    else:
        Qext = _as_traj(model, q_ext, "q_ext")
        if Qext.shape[0] != n:
            raise ValueError(f"q_ext: {Qext.shape[0]} samples, z has {n}")
    out = np.empty((n, model.ndof))
    M = np.empty((model.ndof, model.ndof))
    Q = np.empty(model.ndof)
    _inverse_dynamics(*model_arrays(model), model.gravity, Z, Zd, Zdd, Qext,
                      dynamics_workspace(model), M, Q, out)
    return out
