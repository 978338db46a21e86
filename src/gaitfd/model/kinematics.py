"""Forward kinematics of the planar tree: segment frames, points, velocities and Jacobians.

The ``_``-prefixed functions are allocation-free numba kernels on plain arrays (they write into
the output arrays they are given); the public functions check shapes once and allocate.
Column 2 + k of a Jacobian belongs to segment k's angle coordinate (k = 0: the base angle).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .segments import Model


@njit(cache=True)
def _frames(parent, joint, z, theta, origin):
    """Absolute angles theta (nseg,) rad and joint origins origin (nseg, 2) m for coordinates z."""
    theta[0] = z[2]
    origin[0, 0] = z[0]
    origin[0, 1] = z[1]
    for i in range(1, parent.shape[0]):
        p = parent[i]
        theta[i] = theta[p] + z[2 + i]
        c = np.cos(theta[p])
        s = np.sin(theta[p])
        origin[i, 0] = origin[p, 0] + c * joint[i, 0] - s * joint[i, 1]
        origin[i, 1] = origin[p, 1] + s * joint[i, 0] + c * joint[i, 1]


@njit(cache=True)
def _frame_velocities(parent, joint, theta, zd, omega, vorigin):
    """Absolute angular velocities omega (nseg,) rad/s and joint-origin velocities (nseg, 2) m/s."""
    omega[0] = zd[2]
    vorigin[0, 0] = zd[0]
    vorigin[0, 1] = zd[1]
    for i in range(1, parent.shape[0]):
        p = parent[i]
        omega[i] = omega[p] + zd[2 + i]
        c = np.cos(theta[p])
        s = np.sin(theta[p])
        rx = c * joint[i, 0] - s * joint[i, 1]
        ry = s * joint[i, 0] + c * joint[i, 1]
        vorigin[i, 0] = vorigin[p, 0] - omega[p] * ry
        vorigin[i, 1] = vorigin[p, 1] + omega[p] * rx


@njit(cache=True)
def _point(theta, origin, seg, lx, ly, out):
    """World position (2,) m of local point (lx, ly) of segment seg."""
    c = np.cos(theta[seg])
    s = np.sin(theta[seg])
    out[0] = origin[seg, 0] + c * lx - s * ly
    out[1] = origin[seg, 1] + s * lx + c * ly


@njit(cache=True)
def _point_velocity(theta, origin, omega, vorigin, seg, lx, ly, out):
    """World velocity (2,) m/s of local point (lx, ly) of segment seg."""
    c = np.cos(theta[seg])
    s = np.sin(theta[seg])
    rx = c * lx - s * ly
    ry = s * lx + c * ly
    out[0] = vorigin[seg, 0] - omega[seg] * ry
    out[1] = vorigin[seg, 1] + omega[seg] * rx


@njit(cache=True)
def _point_jacobian(parent, origin, seg, px, py, J):
    """J (2, ndof) = d(point)/dz for the world point (px, py) fixed to segment seg."""
    J[:, :] = 0.0
    J[0, 0] = 1.0
    J[1, 1] = 1.0
    k = seg
    while k >= 0:
        J[0, 2 + k] = -(py - origin[k, 1])
        J[1, 2 + k] = px - origin[k, 0]
        k = parent[k]


@njit(cache=True)
def _point_jdot_zd(parent, vorigin, zd, seg, vx, vy, out):
    """out (2,) = (dJ/dt) ż for a point fixed to segment seg moving with velocity (vx, vy)."""
    out[0] = 0.0
    out[1] = 0.0
    k = seg
    while k >= 0:
        w = zd[2 + k]
        out[0] -= w * (vy - vorigin[k, 1])
        out[1] += w * (vx - vorigin[k, 0])
        k = parent[k]


@njit(cache=True)
def _points(parent, joint, seg, local, z, theta, origin, out):
    """World positions out (npts, 2) of many local points (seg (npts,), local (npts, 2))."""
    _frames(parent, joint, z, theta, origin)
    for j in range(seg.shape[0]):
        s = seg[j]
        c = np.cos(theta[s])
        sn = np.sin(theta[s])
        out[j, 0] = origin[s, 0] + c * local[j, 0] - sn * local[j, 1]
        out[j, 1] = origin[s, 1] + sn * local[j, 0] + c * local[j, 1]


def _check_state(model: Model, z, name="z") -> np.ndarray:
    z = np.ascontiguousarray(z, dtype=np.float64)
    if z.shape != (model.ndof,):
        raise ValueError(f"{name}: shape {z.shape}, expected ({model.ndof},)")
    return z


def frames(model: Model, z) -> tuple[np.ndarray, np.ndarray]:
    """(theta (nseg,) rad, origin (nseg, 2) m) of every segment at coordinates z."""
    z = _check_state(model, z)
    theta = np.empty(model.nseg)
    origin = np.empty((model.nseg, 2))
    _frames(model.parent, model.joint, z, theta, origin)
    return theta, origin


def frame_trajectory(model: Model, Z, ZD) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every segment's frame and its rates for each row of (Z, ZD) (n, ndof): theta (n, nseg) rad,
    origin (n, nseg, 2) m, omega (n, nseg) rad/s, vorigin (n, nseg, 2) m/s."""
    Z = np.ascontiguousarray(Z, dtype=np.float64)
    ZD = np.ascontiguousarray(ZD, dtype=np.float64)
    if Z.ndim != 2 or Z.shape[1] != model.ndof or ZD.shape != Z.shape:
        raise ValueError(f"Z, ZD: shapes {Z.shape}, {ZD.shape}, expected (n, {model.ndof})")
    n, nseg = Z.shape[0], model.nseg
    theta, origin = np.empty((n, nseg)), np.empty((n, nseg, 2))
    omega, vorigin = np.empty((n, nseg)), np.empty((n, nseg, 2))
    for i in range(n):
        _frames(model.parent, model.joint, Z[i], theta[i], origin[i])
        _frame_velocities(model.parent, model.joint, theta[i], ZD[i], omega[i], vorigin[i])
    return theta, origin, omega, vorigin


def points_world(model: Model, z, seg, local) -> np.ndarray:
    """World positions (npts, 2) m of local points ``local`` (npts, 2) fixed to segments ``seg``."""
    z = _check_state(model, z)
    seg = np.ascontiguousarray(seg, dtype=np.int64)
    local = np.ascontiguousarray(local, dtype=np.float64).reshape(-1, 2)
    theta = np.empty(model.nseg)
    origin = np.empty((model.nseg, 2))
    out = np.empty((seg.shape[0], 2))
    _points(model.parent, model.joint, seg, local, z, theta, origin, out)
    return out


def points_trajectory(model: Model, Z, seg, local) -> np.ndarray:
    """(n, k, 2) m the local points ``local`` (k, 2) of segments ``seg`` (k,) in the world, for every
    row of Z (n, ndof)."""
    Z = np.atleast_2d(np.asarray(Z, dtype=np.float64))
    theta, origin, _, _ = frame_trajectory(model, Z, np.zeros_like(Z))
    seg, local = np.asarray(seg, dtype=np.int64), np.asarray(local, dtype=np.float64)
    c, s = np.cos(theta[:, seg]), np.sin(theta[:, seg])
    x = origin[:, seg, 0] + c * local[:, 0] - s * local[:, 1]
    y = origin[:, seg, 1] + s * local[:, 0] + c * local[:, 1]
    return np.stack([x, y], axis=-1)


def ground_velocity(origin, omega, vorigin) -> np.ndarray:
    """(n, nseg) m/s each segment's horizontal velocity at ground level (of its material point at
    y = 0: v_ox + ω o_y, the same for every such point) from ``frame_trajectory``'s arrays."""
    return vorigin[..., 0] + omega * origin[..., 1]


def com_trajectory(model: Model, Z) -> np.ndarray:
    """(n, 2) m the whole body's centre of mass for every row of Z (n, ndof)."""
    p = points_trajectory(model, Z, np.arange(model.nseg), model.com)
    x, y = (np.ascontiguousarray(p[..., d]) for d in (0, 1))
    return np.column_stack([x @ model.mass, y @ model.mass]) / model.total_mass


def com_height(model: Model, Z) -> np.ndarray:
    """(n,) m the whole body's centre-of-mass height for every row of Z (n, ndof)."""
    return com_trajectory(model, Z)[:, 1]


def model_points(model: Model, z) -> np.ndarray:
    """The model's RMSE points (npts, 2) m (joint centres and segment ends) at z."""
    return points_world(model, z, model.point_seg, model.point_local)


def model_points_trajectory(model: Model, Z) -> np.ndarray:
    """Model points for every row of Z (n, ndof): (n, npts, 2) m."""
    Z = np.asarray(Z, dtype=np.float64)
    return np.stack([model_points(model, z) for z in Z])


def point_jacobian(model: Model, z, seg: int, local) -> np.ndarray:
    """(2, ndof) Jacobian of the local point ``local`` (2,) of segment ``seg`` at z."""
    z = _check_state(model, z)
    theta, origin = frames(model, z)
    p = np.empty(2)
    _point(theta, origin, int(seg), float(local[0]), float(local[1]), p)
    J = np.empty((2, model.ndof))
    _point_jacobian(model.parent, origin, int(seg), p[0], p[1], J)
    return J


def _velocity_state(model: Model, z, zd, seg: int, local):
    """(zd, vorigin, v): checked ż, the frame-origin velocities and the point's velocity (2,) m/s."""
    z = _check_state(model, z)
    zd = _check_state(model, zd, "zd")
    theta, origin = frames(model, z)
    omega = np.empty(model.nseg)
    vorigin = np.empty((model.nseg, 2))
    _frame_velocities(model.parent, model.joint, theta, zd, omega, vorigin)
    v = np.empty(2)
    _point_velocity(theta, origin, omega, vorigin, int(seg), float(local[0]), float(local[1]), v)
    return zd, vorigin, v


def point_velocity(model: Model, z, zd, seg: int, local) -> np.ndarray:
    """World velocity (2,) m/s of a local point of segment ``seg``."""
    return _velocity_state(model, z, zd, seg, local)[2]


def point_jdot_zd(model: Model, z, zd, seg: int, local) -> np.ndarray:
    """(dJ/dt) ż (2,) m/s² for a local point of segment ``seg`` (its acceleration when z̈ = 0)."""
    zd, vorigin, v = _velocity_state(model, z, zd, seg, local)
    out = np.empty(2)
    _point_jdot_zd(model.parent, vorigin, zd, int(seg), v[0], v[1], out)
    return out
