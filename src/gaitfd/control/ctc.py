"""The underactuated computed-torque controller (Mouzo et al. 2015, eqs. 6–9) as a numba residual.

Outputs y = (y1(z), y2(z, ż)): y1 selected coordinates (ÿ1 = S z̈, so A1 = 0, D1 = S); y2 ground
reactions of the contact model per foot (normal force fy, tangential force fx, moment about the
ankle), whose first derivative is ẏ2 = A2 ż + D2 z̈ with A2 = ∂y2/∂z, D2 = ∂y2/∂ż. With
P = D M⁻¹ B and b = ŷ* − A ż − D M⁻¹ Q (Q: gravity, velocity terms and contact), where
    ŷ*1 = ÿ1* + Cv (ẏ1* − ẏ1) + Cp (y1* − y1),    ŷ*2 = ẏ2* + Kp (y2* − y2),
the torques are u = (Pᵀ W P)⁻¹ Pᵀ W b (eq. 9; eq. 8 when P is square, where W drops out).
The dynamics residual handed to the integrator is r = M z̈ − Q − B u: the controller is part of the
dynamics and is evaluated in every Newton iteration.

Reference tables are sampled on the integrator's grid t0 + i·h (linear interpolation between).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..contact.friction import _friction_advance, friction_state
from ..contact.volumetric import _add_contact_forces, _contact_derivatives
from ..dynamics.integrate import _lu_factor, _lu_solve
from ..dynamics.matrix_r import _mass_bias, dynamics_workspace
from ..model.kinematics import _point_jacobian

# status codes flagged to the integrator (FORCE_BOUND, TRUNK_LOST, BASE_LOST: the motion is lost)
TORQUE_BOUND, FORCE_BOUND, SINGULAR, TRUNK_LOST, BASE_LOST = 1, 2, 3, 4, 5
LOST_CODES = (FORCE_BOUND, TRUNK_LOST, BASE_LOST)
STATUS_MESSAGES = {TORQUE_BOUND: "joint torque above the bound (N·m)",
                   FORCE_BOUND: "lost: a foot's normal force above the bound (N)",
                   SINGULAR: "the controller's least-squares system is singular",
                   TRUNK_LOST: "lost: trunk angle off the reference by more than the bound (deg)",
                   BASE_LOST: "lost: hip position off the reference by more than the bound (m)"}
N_GRF = 6  # y2 per foot: fn, ft, moment about the ankle


@njit(cache=True)
def _interp_row(t0, h, table, t, out):
    """out = table row at time t (uniform grid t0 + i h, linear, held at the ends)."""
    n = table.shape[0]
    s = (t - t0) / h
    if s <= 0.0:
        i, w = 0, 0.0
    elif s >= n - 1:
        i, w = n - 2, 1.0
    else:
        i = int(s)
        w = s - i
        if i >= n - 1:
            i, w = n - 2, 1.0
    for k in range(table.shape[1]):
        out[k] = (1.0 - w) * table[i, k] + w * table[i + 1, k]


@njit(cache=True)
def ctc_residual(t, z, zd, zdd, params, ws, r):
    """r = M z̈ − Q − Q_contact − B u(t, z, ż) with the CTC torques u (see module docstring).

    params = (parent, joint, mass, com, inertia, g, foot_seg, poly, toe, hinge, cpar, sel, w, cp, cv, kp,
              t0, h, zref, zdref, zddref, y2ref, y2dref, n2, u_max, f_max, grf_ramp,
              trunk_max, base_max)
    ws     = ctc_workspace(...) (status, M, Q, u, dws, wrench, ...).

    Solved without M⁻¹: the accelerations the joints can produce are exactly those with
    (M z̈ − Q)_base = 0 (the base has no actuator), so eq. 9 is the equality-constrained least
    squares  min ‖W^½ (D z̈ − c)‖²  s.t.  M[:3] z̈ = Q[:3]  (c = ŷ* − A ż), a (14 + 3)² KKT system,
    after which u = (M z̈ − Q)[3:]. For case 1 the joint rows are met exactly (eq. 8).
    """
    (parent, joint, mass, com, inertia, g, foot_seg, poly, toe, hinge, cpar, sel, w, cp, cv, kp,
     t0, h, zref, zdref, zddref, y2ref, y2dref, n2, u_max, f_max, grf_ramp, trunk_max, base_max) = params
    (status, M, Q, u, dws, wrench, K, piv, rhs, sol, zr, zdr, zddr, y2r, y2dr, fgrad, dWdz,
     dWdzd, dQdz, dQdzd, Ja, y2, dy2z, dy2zd, c2, fstate) = ws
    nd = z.shape[0]
    nb = 3
    nk = nd + nb
    ny1 = sel.shape[0]
    _mass_bias(parent, joint, mass, com, inertia, z, zd, g, dws, M, Q)
    theta, origin, omega, vorigin = dws[0], dws[1], dws[2], dws[3]
    _friction_advance(fstate, t, theta, origin, foot_seg)
    _add_contact_forces(parent, theta, origin, omega, vorigin, foot_seg, poly, toe, hinge, cpar,
                        fstate, Q,
                        wrench)
    _interp_row(t0, h, zref, t, zr)
    _interp_row(t0, h, zdref, t, zdr)
    _interp_row(t0, h, zddref, t, zddr)
    # KKT system [[Dᵀ W D, Cᵀ], [C, 0]] [z̈; λ] = [Dᵀ W c; Q_base] with C = M[:3]
    for i in range(nk):
        rhs[i] = 0.0
        for j in range(nk):
            K[i, j] = 0.0
    for k in range(ny1):
        ci = sel[k]
        K[ci, ci] += w[k]
        rhs[ci] += w[k] * (zddr[ci] + cv * (zdr[ci] - zd[ci]) + cp * (zr[ci] - z[ci]))
    if n2 > 0:
        _interp_row(t0, h, y2ref, t, y2r)
        _interp_row(t0, h, y2dref, t, y2dr)
        for i in range(nd):
            for j in range(nd):
                dQdz[i, j] = 0.0
                dQdzd[i, j] = 0.0
        _contact_derivatives(parent, theta, origin, omega, vorigin, foot_seg, poly, toe, hinge,
                             cpar, fstate,
                             wrench, fgrad, dWdz, dWdzd, dQdz, dQdzd)
        for f in range(foot_seg.shape[0]):
            s = foot_seg[f]
            ax = origin[s, 0]
            ay = origin[s, 1]
            _point_jacobian(parent, origin, s, ax, ay, Ja)
            fx, fy, px, mz = wrench[f, 0], wrench[f, 1], wrench[f, 2], wrench[f, 3]
            loaded = fy > 0.0
            # y2 = (fn, ft, m_ankle) with m_ankle = (px − ax) fy + ay fx + mz
            y2[3 * f] = fy
            y2[3 * f + 1] = fx
            y2[3 * f + 2] = ((px - ax) * fy + ay * fx + mz) if loaded else 0.0
            for j in range(nd):
                dy2z[3 * f, j] = dWdz[f, 1, j]
                dy2zd[3 * f, j] = dWdzd[f, 1, j]
                dy2z[3 * f + 1, j] = dWdz[f, 0, j]
                dy2zd[3 * f + 1, j] = dWdzd[f, 0, j]
                if loaded:
                    dy2z[3 * f + 2, j] = ((dWdz[f, 2, j] - Ja[0, j]) * fy + (px - ax) * dWdz[f, 1, j]
                                          + Ja[1, j] * fx + ay * dWdz[f, 0, j] + dWdz[f, 3, j])
                    dy2zd[3 * f + 2, j] = ((px - ax) * dWdzd[f, 1, j] + ay * dWdzd[f, 0, j]
                                           + dWdzd[f, 2, j] * fy + dWdzd[f, 3, j])
                else:
                    dy2z[3 * f + 2, j] = 0.0
                    dy2zd[3 * f + 2, j] = 0.0
        for k in range(n2):
            acc = y2dr[k] + kp * (y2r[k] - y2[k])
            for i in range(nd):
                acc -= dy2z[k, i] * zd[i]
            c2[k] = acc
        for k in range(n2):
            # a foot's reaction rows fade out as its own normal force drops below grf_ramp (N):
            # the law's V^h has an infinite slope at first/last contact, which would otherwise
            # make u jump (and Newton fail) at every heel strike and toe-off
            ramp = y2[3 * (k // 3)] / grf_ramp
            wk = w[ny1 + k] * (ramp * ramp if ramp < 1.0 else 1.0)
            for i in range(nd):
                dki = dy2zd[k, i]
                if dki != 0.0:
                    rhs[i] += wk * dki * c2[k]
                    for j in range(nd):
                        K[i, j] += wk * dki * dy2zd[k, j]
    for i in range(nb):
        for j in range(nd):
            K[nd + i, j] = M[i, j]
            K[j, nd + i] = M[i, j]
        rhs[nd + i] = Q[i]
    if not _lu_factor(K, piv):
        status[0] = SINGULAR
        for i in range(nd):
            r[i] = np.nan
        return
    _lu_solve(K, piv, rhs, sol)
    umax = 0.0
    for j in range(nd - nb):
        acc = -Q[nb + j]
        for i in range(nd):
            acc += M[nb + j, i] * sol[i]
        u[j] = acc
        Q[nb + j] += acc
        if abs(acc) > umax:
            umax = abs(acc)
    if umax > u_max:
        status[0] = TORQUE_BOUND
        status[1] = umax
    for f in range(wrench.shape[0]):
        if wrench[f, 1] > f_max:
            status[0] = FORCE_BOUND
            status[1] = wrench[f, 1]
    # the motion is lost when the unactuated base is far off its reference (the paper has no such
    # check: without it a falling model "completes" the window)
    if abs(z[2] - zr[2]) > trunk_max:
        status[0] = TRUNK_LOST
        status[1] = np.rad2deg(z[2] - zr[2])
    dx = z[0] - zr[0]
    dy = z[1] - zr[1]
    if dx * dx + dy * dy > base_max * base_max:
        status[0] = BASE_LOST
        status[1] = np.sqrt(dx * dx + dy * dy)
    for i in range(nd):
        acc = -Q[i]
        for j in range(nd):
            acc += M[i, j] * zdd[j]
        r[i] = acc


WS_U, WS_WRENCH, WS_Y2, WS_DY2Z, WS_DY2ZD = 3, 5, 21, 22, 23  # ws entries callers read


def ctc_workspace(model, ny1: int = 14, n2: int = 0) -> tuple:
    """Scratch for :func:`ctc_residual`: ws[0] status, ws[1] M, ws[2] Q, ws[WS_U] u (11,),
    ws[WS_WRENCH] (2, 4) [fx, fy, px, mz] and ws[WS_Y2] (6,) at the last call; the last entry is
    the feet's friction state (``gaitfd.contact.friction``), which carries over between steps."""
    nd = model.ndof
    nk = nd + 3
    z = np.zeros
    return (z(4), z((nd, nd)), z(nd), z(nd - 3), dynamics_workspace(model), z((2, 4)),
            z((nk, nk)), z(nk, np.int64), z(nk), z(nk), z(nd), z(nd), z(nd), z(N_GRF), z(N_GRF),
            z((4, 4, 6)), z((2, 4, nd)), z((2, 4, nd)), z((nd, nd)), z((nd, nd)), z((2, nd)),
            z(N_GRF), z((N_GRF, nd)), z((N_GRF, nd)), z(N_GRF), friction_state())


@njit(cache=True)
def replay(params, ws, T, Z, ZD, ZDD, U, W, Y2):
    """Re-evaluate the residual on an accepted trajectory to record u (n, 11), wrench (n, 2, 4)
    and y2 (n, 6) at every step."""
    r = np.zeros(Z.shape[1])
    for i in range(T.shape[0]):
        ws[0][0] = 0.0
        ctc_residual(T[i], Z[i], ZD[i], ZDD[i], params, ws, r)
        U[i, :] = ws[3]
        W[i, :, :] = ws[5]
        Y2[i, :] = ws[21]
