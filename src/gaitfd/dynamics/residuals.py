"""Simple residuals for :func:`gaitfd.dynamics.integrate.integrate`, used by tests and benchmarks:
joint PD control under gravity (``pd_residual``), and the same with both feet's volumetric ground
contact (``contact_pd_residual``). Each comes with its params builder, workspace and status
messages."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..contact.friction import _friction_advance, friction_state
from ..contact.volumetric import _add_contact_forces, _arrays
from ..model.kinematics import _check_state
from ..model.segments import Model
from .matrix_r import _mass_bias, dynamics_workspace, model_arrays


# ----------------------------------------------------------------------------- joint PD, no contact

def residual_workspace(model: Model, status_size: int = 4) -> tuple:
    """ws for the residuals below: (status (4,), M (ndof, ndof), Q (ndof,), u (ndof − 3,), dws)."""
    nd = model.ndof
    return (np.zeros(status_size), np.zeros((nd, nd)), np.zeros(nd), np.zeros(nd - 3),
            dynamics_workspace(model))


@njit(cache=True)
def _table_force(tt, F, t, Q):
    """Q += F(t), linearly interpolated in the table (tt (m,) s, F (m, ndof)); held at the ends."""
    m = tt.shape[0]
    if m == 0:
        return
    if t <= tt[0]:
        for i in range(Q.shape[0]):
            Q[i] += F[0, i]
        return
    if t >= tt[m - 1]:
        for i in range(Q.shape[0]):
            Q[i] += F[m - 1, i]
        return
    lo, hi = 0, m - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tt[mid] <= t:
            lo = mid
        else:
            hi = mid
    w = (t - tt[lo]) / (tt[hi] - tt[lo])
    for i in range(Q.shape[0]):
        Q[i] += (1.0 - w) * F[lo, i] + w * F[hi, i]


@njit(cache=True)
def _pd_actuation(kp, kd, zref, z, zd, u):
    """u = kp (zref − z) − kd ż on the actuated coordinates 3 …; returns max |u| (N·m)."""
    umax = 0.0
    for j in range(u.shape[0]):
        u[j] = kp[j] * (zref[3 + j] - z[3 + j]) - kd[j] * zd[3 + j]
        if abs(u[j]) > umax:
            umax = abs(u[j])
    return umax


@njit(cache=True)
def _finish_residual(M, Q, zdd, r):
    """r = M z̈ − Q."""
    n = zdd.shape[0]
    for i in range(n):
        s = -Q[i]
        for j in range(n):
            s += M[i, j] * zdd[j]
        r[i] = s


@njit(cache=True)
def pd_residual(t, z, zd, zdd, params, ws, r):
    """r = M z̈ − Q − F(t) − B u with joint PD u = kp (z_ref − z) − kd ż; gravity only, no contact.

    params = (parent, joint, mass, com, inertia, g, kp, kd, z_ref, ff_t, ff, u_max) — see
    :func:`pd_params`; ws = :func:`residual_workspace`. Flags status 1 when max |u| > u_max.
    """
    parent, joint, mass, com, inertia, g, kp, kd, zref, ff_t, ff, u_max = params
    status, M, Q, u, dws = ws
    _mass_bias(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q)
    _table_force(ff_t, ff, t, Q)
    umax = _pd_actuation(kp, kd, zref, z, zd, u)
    for j in range(u.shape[0]):
        Q[3 + j] += u[j]
    if umax > u_max:
        status[0] = 1.0
        status[1] = umax
    _finish_residual(M, Q, zdd, r)


PD_STATUS = {1: "joint torque above the bound u_max"}


def pd_params(model: Model, kp=0.0, kd=0.0, z_ref=None, ff_t=None, ff=None,
              u_max: float = np.inf) -> tuple:
    """params for :func:`pd_residual`: gains kp (N·m/rad), kd (N·m·s/rad) scalars or (ndof − 3,),
    reference posture z_ref (ndof,) (default zeros), an optional feed-forward generalized force
    table ff (m, ndof) N / N·m at times ff_t (m,) s (linear interpolation), torque bound u_max N·m."""
    nd, na = model.ndof, model.ndof - 3
    kp = np.broadcast_to(np.asarray(kp, float), (na,)).copy()
    kd = np.broadcast_to(np.asarray(kd, float), (na,)).copy()
    z_ref = np.zeros(nd) if z_ref is None else _check_state(model, z_ref, "z_ref").copy()
    if ff is None:
        ff_t, ff = np.zeros(0), np.zeros((0, nd))
    else:
        ff = np.ascontiguousarray(ff, dtype=float)
        ff_t = np.ascontiguousarray(ff_t, dtype=float)
        if ff.ndim != 2 or ff.shape[1] != nd or ff_t.shape != (ff.shape[0],):
            raise ValueError(f"ff: shape {ff.shape}, expected (m, {nd}) with ff_t (m,)")
    return (*model_arrays(model), float(model.gravity), kp, kd, z_ref, ff_t, ff, float(u_max))


# ----------------------------------------------------------------------------- with foot contact

def contact_workspace(model: Model) -> tuple:
    """ws for :func:`contact_pd_residual`: residual_workspace + wrench (2, 4) [fx, fy, px, mz] +
    the feet's friction state (``gaitfd.contact.friction``)."""
    return (*residual_workspace(model), np.zeros((2, 4)), friction_state())


@njit(cache=True)
def contact_pd_residual(t, z, zd, zdd, params, ws, r):
    """:func:`pd_residual` plus both feet's volumetric ground contact (gaitfd.contact).

    params = pd params + (foot_seg, poly, toe, hinge, contact_params, f_max) — see :func:`contact_pd_params`;
    ws = :func:`contact_workspace` (ws[5] holds the feet's [fx, fy, px, mz] at the last call).
    Flags status 1 when max |u| > u_max, 2 when a foot's normal force exceeds f_max (N).
    """
    (parent, joint, mass, com, inertia, g, kp, kd, zref, ff_t, ff, u_max,
     foot_seg, poly, toe, hinge, cpar, f_max) = params
    status, M, Q, u, dws, wrench, fstate = ws
    _mass_bias(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q)
    _friction_advance(fstate, t, dws[0], dws[1], foot_seg)
    _add_contact_forces(parent, dws[0], dws[1], dws[2], dws[3], foot_seg, poly, toe, hinge, cpar,
                        fstate, Q,
                        wrench)
    _table_force(ff_t, ff, t, Q)
    umax = _pd_actuation(kp, kd, zref, z, zd, u)
    for j in range(u.shape[0]):
        Q[3 + j] += u[j]
    if umax > u_max:
        status[0] = 1.0
        status[1] = umax
    for i in range(wrench.shape[0]):
        if wrench[i, 1] > f_max:
            status[0] = 2.0
            status[1] = wrench[i, 1]
    _finish_residual(M, Q, zdd, r)


CONTACT_PD_STATUS = {1: "joint torque above the bound u_max",
                     2: "contact force above the bound f_max"}


def contact_pd_params(model: Model, feet, kp=0.0, kd=0.0, z_ref=None, ff_t=None, ff=None,
                      u_max: float = np.inf, f_max_bw: float = 10.0) -> tuple:
    """params for :func:`contact_pd_residual`: as :func:`pd_params`, plus ``feet``
    (gaitfd.contact Feet or FeetArrays) and the force bound f_max_bw (body weights per foot)."""
    fa = _arrays(model, feet)
    f_max = float(f_max_bw) * model.total_mass * model.gravity
    return (*pd_params(model, kp, kd, z_ref, ff_t, ff, u_max),
            np.ascontiguousarray(fa.seg, dtype=np.int64), np.ascontiguousarray(fa.poly, float),
            np.ascontiguousarray(fa.toe, float), np.ascontiguousarray(fa.hinge, float),
            np.ascontiguousarray(fa.params, float), f_max)
