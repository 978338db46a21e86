"""Equations of motion of the planar tree by the matrix-R formulation: M(z) z̈ = Q(z, ż) + Q_ext + B u.

R = ∂(segment CoM positions and absolute angles)/∂z, (3·nseg, ndof): rows 3i, 3i+1 are the
Jacobian of segment i's CoM, row 3i+2 has a 1 in column 2 + k for every k on i's path to the root.
With M̄ = diag(m_i, m_i, I_i) and Q̄ = gravity (−m_i g on each CoM's y):

    M = Rᵀ M̄ R   (kg, kg·m, kg·m²)         Q = Rᵀ (Q̄ − M̄ Ṙ ż)   (N, N·m)

Kernels (``_``-prefixed, numba, allocation-free) take the model arrays
``parent, joint, mass, com, inertia`` and a *dynamics workspace* ``dws`` made once by
:func:`dynamics_workspace`. After any kernel that takes ``z``, ``dws[0]`` (theta, rad) and
``dws[1]`` (origin, m) hold the segment frames at z; after one that also takes ``zd``,
``dws[2]`` (omega, rad/s) and ``dws[3]`` (vorigin, m/s) hold the frame velocities. Later kernels of
the same evaluation (contact, point forces) may use them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.kinematics import (
    _check_state, _frame_velocities, _frames, _point, _point_jacobian, _point_jdot_zd,
    _point_velocity,
)
from ..model.segments import Model


def dynamics_workspace(model: Model) -> tuple:
    """Scratch arrays for the kernels: (theta (nseg,), origin (nseg, 2), omega (nseg,),
    vorigin (nseg, 2), J (2, ndof), cols (ndof,) int64, p (2,), v (2,), a (2,))."""
    n, nd = model.nseg, model.ndof
    return (np.zeros(n), np.zeros((n, 2)), np.zeros(n), np.zeros((n, 2)), np.zeros((2, nd)),
            np.zeros(nd, np.int64), np.zeros(2), np.zeros(2), np.zeros(2))


def model_arrays(model: Model) -> tuple:
    """(parent, joint, mass, com, inertia): the model arrays every kernel takes first."""
    return model.parent, model.joint, model.mass, model.com, model.inertia


@njit(cache=True)
def _path_columns(parent, seg, cols):
    """cols[:n] = (0, 1, 2 + k for k on seg's path to the root); returns n."""
    cols[0] = 0
    cols[1] = 1
    n = 2
    k = seg
    while k >= 0:
        cols[n] = 2 + k
        n += 1
        k = parent[k]
    return n


@njit(cache=True)
def _assemble(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q, want_m, want_q):
    """Shared body of the M / Q kernels (want_m, want_q select what is written)."""
    theta, origin, omega, vorigin, J, cols, p, v, a = dws
    _frames(parent, joint, z, theta, origin)
    if want_q:
        _frame_velocities(parent, joint, theta, zd, omega, vorigin)
        Q[:] = 0.0
    if want_m:
        M[:, :] = 0.0
    for i in range(parent.shape[0]):
        _point(theta, origin, i, com[i, 0], com[i, 1], p)
        _point_jacobian(parent, origin, i, p[0], p[1], J)
        nc = _path_columns(parent, i, cols)
        m = mass[i]
        if want_m:
            inert = inertia[i]
            for ia in range(nc):
                ca = cols[ia]
                j0 = m * J[0, ca]
                j1 = m * J[1, ca]
                for ib in range(nc):
                    cb = cols[ib]
                    M[ca, cb] += j0 * J[0, cb] + j1 * J[1, cb]
                    if ia >= 2 and ib >= 2:
                        M[ca, cb] += inert
        if want_q:
            _point_velocity(theta, origin, omega, vorigin, i, com[i, 0], com[i, 1], v)
            _point_jdot_zd(parent, vorigin, zd, i, v[0], v[1], a)
            fx = -m * a[0]
            fy = -m * (g + a[1])
            for ia in range(nc):
                ca = cols[ia]
                Q[ca] += J[0, ca] * fx + J[1, ca] * fy


@njit(cache=True)
def _mass_matrix(parent, joint, mass, com, inertia, z, dws, M):
    """M (ndof, ndof) = Rᵀ M̄ R at z."""
    _assemble(parent, joint, mass, com, inertia, z, z, 0.0, dws, M, M[0], True, False)


@njit(cache=True)
def _bias_forces(parent, joint, mass, com, inertia, z, zd, g, dws, Q):
    """Q (ndof,) = Rᵀ (Q̄ − M̄ Ṙ ż): gravity (g m/s², along −y) and velocity terms, N / N·m."""
    _assemble(parent, joint, mass, com, inertia, z, zd, g, dws, dws[4], Q, False, True)


@njit(cache=True)
def _mass_bias(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q):
    """M and Q in one pass (the hot path of a residual)."""
    _assemble(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q, True, True)


@njit(cache=True)
def _add_point_force(parent, origin, seg, px, py, fx, fy, mz, Q):
    """Q += Jᵀ (fx, fy) + mz on every angle column of seg's path: force (N) at the world point
    (px, py) m fixed to segment seg, plus a pure moment mz N·m on seg. origin from ``_frames``."""
    Q[0] += fx
    Q[1] += fy
    k = seg
    while k >= 0:
        Q[2 + k] += -(py - origin[k, 1]) * fx + (px - origin[k, 0]) * fy + mz
        k = parent[k]


@njit(cache=True)
def _add_actuation(u, Q):
    """Q += B u for the standard B: u (ndof − 3,) acts on coordinates 3 … ndof − 1."""
    for j in range(u.shape[0]):
        Q[3 + j] += u[j]


# ----------------------------------------------------------------------------- Python façade

def mass_matrix(model: Model, z) -> np.ndarray:
    """Mass matrix M (ndof, ndof) at coordinates z (units: kg, kg·m, kg·m² by entry)."""
    z = _check_state(model, z)
    M = np.empty((model.ndof, model.ndof))
    _mass_matrix(*model_arrays(model), z, dynamics_workspace(model), M)
    return M


def bias_forces(model: Model, z, zd) -> np.ndarray:
    """Q (ndof,) at (z, ż): gravity plus velocity-dependent generalized forces (N, N·m)."""
    z = _check_state(model, z)
    zd = _check_state(model, zd, "zd")
    Q = np.empty(model.ndof)
    _bias_forces(*model_arrays(model), z, zd, model.gravity, dynamics_workspace(model), Q)
    return Q


def generalized_point_force(model: Model, z, seg: int, point, force, moment: float = 0.0) -> np.ndarray:
    """Generalized force (ndof,) of a force ``force`` (2,) N applied at the world point ``point``
    (2,) m fixed to segment ``seg``, plus a pure moment ``moment`` N·m on that segment."""
    z = _check_state(model, z)
    if not 0 <= int(seg) < model.nseg:
        raise ValueError(f"seg: {seg} is not a segment index (0 … {model.nseg - 1})")
    point = np.asarray(point, dtype=float).reshape(2)
    force = np.asarray(force, dtype=float).reshape(2)
    theta = np.empty(model.nseg)
    origin = np.empty((model.nseg, 2))
    _frames(model.parent, model.joint, z, theta, origin)
    Q = np.zeros(model.ndof)
    _add_point_force(model.parent, origin, int(seg), point[0], point[1], force[0], force[1],
                     float(moment), Q)
    return Q


def actuation_matrix(model: Model) -> np.ndarray:
    """B (ndof, ndof − 3): actuator j drives coordinate 3 + j (for the human, the 11 joints)."""
    nact = model.ndof - 3
    B = np.zeros((model.ndof, nact))
    B[3 + np.arange(nact), np.arange(nact)] = 1.0
    return B


def r_matrix(model: Model, z) -> np.ndarray:
    """R (3·nseg, ndof) = ∂(CoM x, CoM y, absolute angle of every segment)/∂z (reference use)."""
    z = _check_state(model, z)
    theta = np.empty(model.nseg)
    origin = np.empty((model.nseg, 2))
    _frames(model.parent, model.joint, z, theta, origin)
    R = np.zeros((3 * model.nseg, model.ndof))
    p = np.empty(2)
    J = np.empty((2, model.ndof))
    for i in range(model.nseg):
        _point(theta, origin, i, model.com[i, 0], model.com[i, 1], p)
        _point_jacobian(model.parent, origin, i, p[0], p[1], J)
        R[3 * i:3 * i + 2] = J
        k = i
        while k >= 0:
            R[3 * i + 2, 2 + k] = 1.0
            k = model.parent[k]
    return R
