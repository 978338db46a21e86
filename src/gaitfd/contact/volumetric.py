"""2D volumetric foot-ground contact (Mouzo et al. 2015, eq. 3; Sharif Shourijeh & McPhee 2013).

Ground: the line y = 0 (solid below). For each foot, the penetrated region is the part of the foot
polygon (``gaitfd.contact.foot``: the sole sampled at ``n_sole_points`` points, closed above) below
y = 0, computed *exactly* for that polygon: every edge is clipped against y = 0 (crossings by linear
interpolation) and the area A and first moments follow from Green's theorem edge by edge
(A = −∮ y dx, ∫x dA = ∮ x²/2 dy, ∫y dA = −∮ y²/2 dx; the closing pieces along y = 0 contribute
nothing). A, the centroid and the forces are therefore continuous with continuous first
derivatives in the foot pose (second derivatives jump only when a sample point crosses the
ground), and the derivative kernels below are exact derivatives of the same polygon model.

Per foot, with V = A × 1 m (m³) and the centroid c = (cx, cy):
    v = velocity of the foot's material point at c;  v_cn = −v_y (> 0 penetrating), v_ct = v_x
    f_n = max(0, k_h V^h + a_h V v_cn),   f_t = −μ_f atan(v_ct / v_s) f_n
    force (fx, fy) = (f_t, f_n) applied at c.
Report (grf.sto layout) per foot: [fx, fy, px, mz] with px = cx (centre of pressure on the ground
line; 0 when the foot carries no force) and mz = −cy·fx, the moment about (px, 0). Thus fn = fy,
ft = fx.

Kernels (numba, allocation-free; rows of per-foot arrays: 0 = right, 1 = left; see
``FeetArrays``): ``_penetration``, ``_penetration_grad``, ``_foot_wrench``, ``_foot_wrench_grad``,
``_add_contact_forces``, ``_contact_derivatives``. Public façade: ``foot_wrenches``,
``contact_generalized_forces``, ``contact_details``, ``contact_derivatives``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from gaitfd.model.kinematics import _check_state, _frame_velocities, _frames
from gaitfd.model.segments import Model

from .foot import Feet, FeetArrays, feet_arrays

N_DETAIL = 7   # _foot_wrench out: fx, fy, cx, cy, A, v_cn, v_ct


# --------------------------------------------------------------------------------------------
# geometry: the part of a rigidly placed polygon below y = 0
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _penetration(poly, oy, th):
    """(A m², Sx m³, Sy m³) of the polygon's part below y = 0.

    poly (npoly, 2) m: CCW polygon in the body frame; the body frame's origin is at height oy (m)
    and rotated by th (rad). Sx = ∫ (x − ox) dA (x relative to the frame origin, so the origin's x
    is not needed), Sy = ∫ y dA (world y). Centroid: (ox + Sx/A, Sy/A).
    """
    c = math.cos(th)
    s = math.sin(th)
    n = poly.shape[0]
    A = 0.0
    Sx = 0.0
    Sy = 0.0
    x0 = c * poly[n - 1, 0] - s * poly[n - 1, 1]
    y0 = oy + s * poly[n - 1, 0] + c * poly[n - 1, 1]
    for j in range(n):
        x1 = c * poly[j, 0] - s * poly[j, 1]
        y1 = oy + s * poly[j, 0] + c * poly[j, 1]
        if y0 <= 0.0 or y1 <= 0.0:
            ax = x0
            ay = y0
            bx = x1
            by = y1
            if y1 > 0.0:            # leaving the ground: end at the crossing
                t = y0 / (y0 - y1)
                bx = x0 + t * (x1 - x0)
                by = 0.0
            elif y0 > 0.0:          # entering the ground: start at the crossing
                t = y0 / (y0 - y1)
                ax = x0 + t * (x1 - x0)
                ay = 0.0
            dx = bx - ax
            A -= dx * (ay + by)
            Sx += (by - ay) * (ax * ax + ax * bx + bx * bx)
            Sy -= dx * (ay * ay + ay * by + by * by)
        x0 = x1
        y0 = y1
    return 0.5 * A, Sx / 6.0, Sy / 6.0


@njit(cache=True)
def _penetration_second_moment(poly, oy, th):
    """∫ (x − ox)² dA (m⁴) of the polygon's part below y = 0 (diagnostic; see ``_penetration``)."""
    c = math.cos(th)
    s = math.sin(th)
    n = poly.shape[0]
    I = 0.0
    x0 = c * poly[n - 1, 0] - s * poly[n - 1, 1]
    y0 = oy + s * poly[n - 1, 0] + c * poly[n - 1, 1]
    for j in range(n):
        x1 = c * poly[j, 0] - s * poly[j, 1]
        y1 = oy + s * poly[j, 0] + c * poly[j, 1]
        if y0 <= 0.0 or y1 <= 0.0:
            ax, ay, bx, by = x0, y0, x1, y1
            if y1 > 0.0:
                bx = x0 + y0 / (y0 - y1) * (x1 - x0)
                by = 0.0
            elif y0 > 0.0:
                ax = x0 + y0 / (y0 - y1) * (x1 - x0)
                ay = 0.0
            I += (by - ay) * (ax * ax * ax + ax * ax * bx + ax * bx * bx + bx * bx * bx)
        x0 = x1
        y0 = y1
    return I / 12.0


@njit(cache=True)
def _penetration_grad(poly, oy, th):
    """(A, Sx, Sy, dA/doy, dSx/doy, dSy/doy, dA/dth, dSx/dth, dSy/dth) — see ``_penetration``.

    Exact derivatives of the clipped polygon (forward mode through the crossings); A, Sx, Sy do
    not depend on the origin's x.
    """
    c = math.cos(th)
    s = math.sin(th)
    n = poly.shape[0]
    A = Sx = Sy = 0.0
    A1 = Sx1 = Sy1 = 0.0    # d/doy
    A2 = Sx2 = Sy2 = 0.0    # d/dth
    lx = poly[n - 1, 0]
    ly = poly[n - 1, 1]
    x0 = c * lx - s * ly
    y0 = oy + s * lx + c * ly
    # tangents: d/doy of (x, y) = (0, 1); d/dth = (−(y − oy), x)
    x0t = -(y0 - oy)
    y0t = x0
    for j in range(n):
        lx = poly[j, 0]
        ly = poly[j, 1]
        x1 = c * lx - s * ly
        y1 = oy + s * lx + c * ly
        x1t = -(y1 - oy)
        y1t = x1
        if y0 <= 0.0 or y1 <= 0.0:
            ax, ay, bx, by = x0, y0, x1, y1
            ax1, ay1, bx1, by1 = 0.0, 1.0, 0.0, 1.0
            ax2, ay2, bx2, by2 = x0t, y0t, x1t, y1t
            if y1 > 0.0 or y0 > 0.0:
                den = y0 - y1
                t = y0 / den
                # dt for each direction: (y0 dy1 − y1 dy0) / den²
                t1 = (y0 - y1) / (den * den)
                t2 = (y0 * y1t - y1 * y0t) / (den * den)
                cx_ = x0 + t * (x1 - x0)
                cx1 = t1 * (x1 - x0)
                cx2 = x0t + t2 * (x1 - x0) + t * (x1t - x0t)
                if y1 > 0.0:
                    bx, by, bx1, by1, bx2, by2 = cx_, 0.0, cx1, 0.0, cx2, 0.0
                else:
                    ax, ay, ax1, ay1, ax2, ay2 = cx_, 0.0, cx1, 0.0, cx2, 0.0
            dx = bx - ax
            sy = ay + by
            qx = ax * ax + ax * bx + bx * bx
            qy = ay * ay + ay * by + by * by
            dyy = by - ay
            A -= dx * sy
            Sx += dyy * qx
            Sy -= dx * qy
            # direction 1 (oy)
            dx1 = bx1 - ax1
            A1 -= dx1 * sy + dx * (ay1 + by1)
            Sx1 += (by1 - ay1) * qx + dyy * (2 * ax * ax1 + ax1 * bx + ax * bx1 + 2 * bx * bx1)
            Sy1 -= dx1 * qy + dx * (2 * ay * ay1 + ay1 * by + ay * by1 + 2 * by * by1)
            # direction 2 (th)
            dx2 = bx2 - ax2
            A2 -= dx2 * sy + dx * (ay2 + by2)
            Sx2 += (by2 - ay2) * qx + dyy * (2 * ax * ax2 + ax2 * bx + ax * bx2 + 2 * bx * bx2)
            Sy2 -= dx2 * qy + dx * (2 * ay * ay2 + ay2 * by + ay * by2 + 2 * by * by2)
        x0, y0, x0t, y0t = x1, y1, x1t, y1t
    return (0.5 * A, Sx / 6.0, Sy / 6.0, 0.5 * A1, Sx1 / 6.0, Sy1 / 6.0,
            0.5 * A2, Sx2 / 6.0, Sy2 / 6.0)


# --------------------------------------------------------------------------------------------
# one foot: the contact law
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _foot_wrench_core(poly, params, ox, oy, th, vx, vy, om):
    """(fx, fy, cx, cy, A, v_cn, v_ct) for one foot (all 0 when it does not touch)."""
    A, Sx, Sy = _penetration(poly, oy, th)
    if not A > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    rx = Sx / A
    cy = Sy / A
    vcn = -(vy + om * rx)
    vct = vx - om * (cy - oy)
    fn = params[0] * A ** params[1] + params[2] * A * vcn
    if fn < 0.0:
        fn = 0.0
    ft = -params[3] * math.atan(vct / params[4]) * fn
    return ft, fn, ox + rx, cy, A, vcn, vct


@njit(cache=True)
def _foot_wrench(poly, params, ox, oy, th, vx, vy, om, out):
    """One foot's contact from its pose and velocity.

    poly (npoly, 2) m the foot polygon (``FeetArrays.poly[i]``); params (5,) [k_h, h, a_h, mu_f,
    v_s]; (ox, oy) m the ankle (foot-frame origin), th rad the foot's absolute angle, (vx, vy) m/s
    and om rad/s their rates. Writes out (7,) = [fx N, fy N, cx m, cy m, A m², v_cn m/s, v_ct m/s]
    (all 0 when the foot is off the ground).
    """
    r = _foot_wrench_core(poly, params, ox, oy, th, vx, vy, om)
    for k in range(7):
        out[k] = r[k]


@njit(cache=True)
def _foot_wrench_grad_core(poly, params, ox, oy, th, vx, vy, om, g):
    """``_foot_wrench_core``'s tuple; writes its partials into g (4, 6) (see _foot_wrench_grad)."""
    for r in range(4):
        for c in range(6):
            g[r, c] = 0.0
    A, Sx, Sy, A1, Sx1, Sy1, A2, Sx2, Sy2 = _penetration_grad(poly, oy, th)
    if not A > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    k_h = params[0]
    h = params[1]
    a_h = params[2]
    mu_f = params[3]
    v_s = params[4]
    rx = Sx / A
    cy = Sy / A
    ry = cy - oy
    # centroid partials (ox: cx moves with it, cy does not)
    rx1 = (Sx1 - rx * A1) / A
    rx2 = (Sx2 - rx * A2) / A
    cy1 = (Sy1 - cy * A1) / A
    cy2 = (Sy2 - cy * A2) / A
    g[2, 0] = 1.0
    g[2, 1] = rx1
    g[2, 2] = rx2
    g[3, 1] = cy1
    g[3, 2] = cy2
    vcn = -(vy + om * rx)
    vct = vx - om * ry
    fn = k_h * A ** h + a_h * A * vcn
    ft = 0.0
    if fn > 0.0:
        at = math.atan(vct / v_s)
        mu = mu_f * at
        ft = -mu * fn
        dmu = mu_f / (v_s * (1.0 + (vct / v_s) ** 2))
        # partials of v_cn, v_ct: q = (ox, oy, th), w = (vx, vy, om)
        vcn_q1 = -om * rx1
        vcn_q2 = -om * rx2
        vct_q1 = -om * (cy1 - 1.0)
        vct_q2 = -om * cy2
        dV = k_h * h * A ** (h - 1.0) + a_h * vcn
        fn_q1 = dV * A1 + a_h * A * vcn_q1
        fn_q2 = dV * A2 + a_h * A * vcn_q2
        fn_vy = -a_h * A
        fn_om = -a_h * A * rx
        g[1, 1] = fn_q1
        g[1, 2] = fn_q2
        g[1, 4] = fn_vy
        g[1, 5] = fn_om
        # ft = −mu(vct) fn
        g[0, 1] = -(dmu * vct_q1 * fn + mu * fn_q1)
        g[0, 2] = -(dmu * vct_q2 * fn + mu * fn_q2)
        g[0, 3] = -dmu * fn
        g[0, 4] = -mu * fn_vy
        g[0, 5] = -(dmu * (-ry) * fn + mu * fn_om)
    else:
        fn = 0.0
    return ft, fn, ox + rx, cy, A, vcn, vct


@njit(cache=True)
def _foot_wrench_grad(poly, params, ox, oy, th, vx, vy, om, out, g):
    """``_foot_wrench`` (out (7,)) plus its partials g (4, 6): rows [fx, fy, cx, cy], columns
    d/d[ox, oy, th, vx, vy, om] (exact for the polygon model; 0 off the ground and where f_n is
    clamped to 0)."""
    r = _foot_wrench_grad_core(poly, params, ox, oy, th, vx, vy, om, g)
    for k in range(7):
        out[k] = r[k]


# --------------------------------------------------------------------------------------------
# both feet on the model: generalized forces, report, derivatives
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _add_contact_forces(parent, theta, origin, omega, vorigin, foot_seg, poly, params, Q,
                        wrench_out):
    """Add both feet's contact generalized forces Jᵀf into Q (ndof,) and write the report.

    parent (nseg,) int64; theta (nseg,), origin (nseg, 2), omega (nseg,), vorigin (nseg, 2): from
    ``_frames`` / ``_frame_velocities`` at (z, ż); foot_seg (2,) int64, poly (2, npoly, 2),
    params (5,): ``FeetArrays``. Q is *added to*. wrench_out (2, 4) is overwritten with per foot
    [fx N, fy N, px m, mz N·m] (row 0 right, row 1 left). J is the Jacobian of the foot's material
    point at the penetration centroid.
    """
    for i in range(foot_seg.shape[0]):
        f = foot_seg[i]
        fx, fy, cx, cy, A, vcn, vct = _foot_wrench_core(
            poly[i], params, origin[f, 0], origin[f, 1], theta[f], vorigin[f, 0],
            vorigin[f, 1], omega[f])
        if fy > 0.0:
            Q[0] += fx
            Q[1] += fy
            k = f
            while k >= 0:
                Q[2 + k] += (cx - origin[k, 0]) * fy - (cy - origin[k, 1]) * fx
                k = parent[k]
            wrench_out[i, 0] = fx
            wrench_out[i, 1] = fy
            wrench_out[i, 2] = cx
            wrench_out[i, 3] = -cy * fx
        else:
            for c in range(4):
                wrench_out[i, c] = 0.0


@njit(cache=True)
def _contact_derivatives(parent, theta, origin, omega, vorigin, foot_seg, poly, params,
                         wrench_out, fgrad, dW_dz, dW_dzd, dQ_dz, dQ_dzd):
    """Derivatives of the contact report and generalized forces with respect to z and ż.

    Inputs as ``_add_contact_forces``. Writes wrench_out (2, 4) (as there), fgrad (2, 4, 6) (per
    foot ``_foot_wrench_grad``'s g: rows [fx, fy, cx, cy], cols d/d[ox, oy, th, vx, vy, om] of the
    foot frame), dW_dz and dW_dzd (2, 4, ndof): d[fx, fy, px, mz]/dz and /dż per foot (fn = fy,
    ft = fx). *Adds* into dQ_dz and dQ_dzd (ndof, ndof): dQ_contact/dz and dQ_contact/dż, so the
    caller can accumulate a Newton tangent. Exact for the polygon model (no finite differences).
    """
    ndof = dW_dz.shape[2]
    for i in range(foot_seg.shape[0]):
        f = foot_seg[i]
        g = fgrad[i]
        ox = origin[f, 0]
        oy = origin[f, 1]
        for r in range(4):
            for j in range(ndof):
                dW_dz[i, r, j] = 0.0
                dW_dzd[i, r, j] = 0.0
            wrench_out[i, r] = 0.0
        fx, fy, cx, cy, A, vcn, vct = _foot_wrench_grad_core(
            poly[i], params, ox, oy, theta[f], vorigin[f, 0], vorigin[f, 1], omega[f], g)
        if not fy > 0.0:
            continue
        wrench_out[i, 0] = fx
        wrench_out[i, 1] = fy
        wrench_out[i, 2] = cx
        wrench_out[i, 3] = -cy * fx
        for j in range(ndof):
            # column j of the foot-frame Jacobian Jq (3,) and of H = d(v_ankle)/dz (2,)
            if j == 0:
                q0, q1, q2, h0, h1 = 1.0, 0.0, 0.0, 0.0, 0.0
            elif j == 1:
                q0, q1, q2, h0, h1 = 0.0, 1.0, 0.0, 0.0, 0.0
            else:
                m = j - 2
                # is m on the foot's chain?
                k = f
                while k >= 0 and k != m:
                    k = parent[k]
                if k < 0:
                    continue
                q0 = -(oy - origin[m, 1])
                q1 = ox - origin[m, 0]
                q2 = 1.0
                # H[:, j] = −Σ_{k ∈ chain} ż_{2+k} (o − origin_{max(m, k)})
                h0 = 0.0
                h1 = 0.0
                k = f
                while k >= 0:
                    zk = omega[k] - omega[parent[k]] if k > 0 else omega[0]
                    d = k if k > m else m
                    h0 -= zk * (ox - origin[d, 0])
                    h1 -= zk * (oy - origin[d, 1])
                    k = parent[k]
            dfx = g[0, 0] * q0 + g[0, 1] * q1 + g[0, 2] * q2 + g[0, 3] * h0 + g[0, 4] * h1
            dfy = g[1, 0] * q0 + g[1, 1] * q1 + g[1, 2] * q2 + g[1, 3] * h0 + g[1, 4] * h1
            dcx = g[2, 0] * q0 + g[2, 1] * q1 + g[2, 2] * q2
            dcy = g[3, 0] * q0 + g[3, 1] * q1 + g[3, 2] * q2
            vfx = g[0, 3] * q0 + g[0, 4] * q1 + g[0, 5] * q2
            vfy = g[1, 3] * q0 + g[1, 4] * q1 + g[1, 5] * q2
            dW_dz[i, 0, j] = dfx
            dW_dz[i, 1, j] = dfy
            dW_dz[i, 2, j] = dcx
            dW_dz[i, 3, j] = -(dcy * fx + cy * dfx)
            dW_dzd[i, 0, j] = vfx
            dW_dzd[i, 1, j] = vfy
            dW_dzd[i, 3, j] = -cy * vfx
            dQ_dz[0, j] += dfx
            dQ_dz[1, j] += dfy
            dQ_dzd[0, j] += vfx
            dQ_dzd[1, j] += vfy
            k = f
            while k >= 0:
                okx = origin[k, 0]
                oky = origin[k, 1]
                # d(origin_k)/dz_j
                if j == 0:
                    dox, doy = 1.0, 0.0
                elif j == 1:
                    dox, doy = 0.0, 1.0
                elif j - 2 < k:          # m is a strict ancestor of k (both on the chain)
                    m = j - 2
                    dox = -(oky - origin[m, 1])
                    doy = okx - origin[m, 0]
                else:
                    dox, doy = 0.0, 0.0
                dQ_dz[2 + k, j] += ((dcx - dox) * fy + (cx - okx) * dfy
                                    - (dcy - doy) * fx - (cy - oky) * dfx)
                dQ_dzd[2 + k, j] += (cx - okx) * vfy - (cy - oky) * vfx
                k = parent[k]


# --------------------------------------------------------------------------------------------
# Python façade (checks once, allocates; for tests, scripts and the calibration)
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ContactDerivatives:
    """Derivatives of the contact at (z, ż).

    dW_dz, dW_dzd (2, 4, ndof): d[fx, fy, px, mz]/dz and /dż per foot (row 0 right, 1 left;
    fn = fy, ft = fx); dQ_dz, dQ_dzd (ndof, ndof): of the contact generalized forces.
    """

    dW_dz: np.ndarray
    dW_dzd: np.ndarray
    dQ_dz: np.ndarray
    dQ_dzd: np.ndarray


def _arrays(model: Model, feet) -> FeetArrays:
    if isinstance(feet, FeetArrays):
        if feet.poly.ndim != 3 or feet.poly.shape[0] != 2 or feet.poly.shape[2] != 2:
            raise ValueError(f"feet.poly: shape {feet.poly.shape}, expected (2, npoly, 2)")
        if feet.params.shape != (5,):
            raise ValueError(f"feet.params: shape {feet.params.shape}, expected (5,)")
        if feet.seg.shape != (2,) or np.any(feet.seg < 0) or np.any(feet.seg >= model.nseg):
            raise ValueError(f"feet.seg: {feet.seg} is not two segment indices of the model")
        return feet
    if isinstance(feet, Feet):
        return feet_arrays(model, feet)
    raise TypeError(f"feet: expected Feet or FeetArrays, got {type(feet).__name__}")


def _kin(model: Model, z, zd):
    z = _check_state(model, z)
    zd = _check_state(model, zd, "zd")
    theta = np.empty(model.nseg)
    origin = np.empty((model.nseg, 2))
    omega = np.empty(model.nseg)
    vorigin = np.empty((model.nseg, 2))
    _frames(model.parent, model.joint, z, theta, origin)
    _frame_velocities(model.parent, model.joint, theta, zd, omega, vorigin)
    return theta, origin, omega, vorigin


def contact_details(model: Model, feet: Feet | FeetArrays, z, zd) -> np.ndarray:
    """(2, 7) per foot [fx N, fy N, cx m, cy m, A m², v_cn m/s, v_ct m/s] (0 off the ground)."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    out = np.zeros((2, N_DETAIL))
    for i in range(2):
        f = int(fa.seg[i])
        _foot_wrench(fa.poly[i], fa.params, origin[f, 0], origin[f, 1], theta[f],
                     vorigin[f, 0], vorigin[f, 1], omega[f], out[i])
    return out


def foot_wrenches(model: Model, feet: Feet | FeetArrays, z, zd) -> np.ndarray:
    """(2, 4) per foot [fx N, fy N, px m, mz N·m about (px, 0)] (the grf.sto layout)."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    Q = np.zeros(model.ndof)
    W = np.empty((2, 4))
    _add_contact_forces(model.parent, theta, origin, omega, vorigin, fa.seg, fa.poly, fa.params,
                        Q, W)
    return W


def contact_generalized_forces(model: Model, feet: Feet | FeetArrays, z, zd) -> np.ndarray:
    """(ndof,) generalized forces of both feet's contact forces, Σ Jᵀf (N and N·m)."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    Q = np.zeros(model.ndof)
    W = np.empty((2, 4))
    _add_contact_forces(model.parent, theta, origin, omega, vorigin, fa.seg, fa.poly, fa.params,
                        Q, W)
    return Q


def contact_derivatives(model: Model, feet: Feet | FeetArrays, z, zd) -> ContactDerivatives:
    """Exact derivatives of ``foot_wrenches`` and ``contact_generalized_forces`` w.r.t. z and ż."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    n = model.ndof
    W = np.empty((2, 4))
    G = np.empty((2, 4, 6))
    dW_dz = np.empty((2, 4, n))
    dW_dzd = np.empty((2, 4, n))
    dQ_dz = np.zeros((n, n))
    dQ_dzd = np.zeros((n, n))
    _contact_derivatives(model.parent, theta, origin, omega, vorigin, fa.seg, fa.poly, fa.params,
                         W, G, dW_dz, dW_dzd, dQ_dz, dQ_dzd)
    return ContactDerivatives(dW_dz, dW_dzd, dQ_dz, dQ_dzd)
