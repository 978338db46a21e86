"""Exact derivatives of the volumetric contact (``gaitfd.contact.volumetric``) with respect to the
foot pose and velocity (``_foot_wrench_grad``) and to the model's z and ż
(``_contact_derivatives``): forward mode through the clipped polygon of
``gaitfd.contact.penetration``, no finite differences. Kernels: numba, allocation-free.
"""

from __future__ import annotations

import math

from numba import njit

from .friction import _bristle, _off_ground, _sat
from .penetration import _penetration_grad


@njit(cache=True)
def _foot_wrench_grad_core(poly, params, fs, ox, oy, th, vx, vy, om, g):
    """``_foot_wrench_core``'s tuple; writes its partials into g (4, 6) (see _foot_wrench_grad).
    With stick-slip friction the partials are at the friction state's committed part."""
    for r in range(4):
        for c in range(6):
            g[r, c] = 0.0
    A, Sx, Sy, A1, Sx1, Sy1, A2, Sx2, Sy2 = _penetration_grad(poly, oy, th)
    if not A > 0.0:
        _off_ground(fs, ox, oy, th)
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
    delta = params[5]
    # partials of v_ct: q = (ox, oy, th), w = (vx, vy, om)
    vct_q1 = -om * (cy1 - 1.0)
    vct_q2 = -om * cy2
    kap = sat = dsat = mu_s = u_q0 = u_q1 = u_q2 = 0.0
    if delta > 0.0:
        # stick-slip: ft = −μ fn S(u), u = s/δ + κ v_ct (gaitfd.contact.friction)
        s, ds, _, _, _, d_th, d_rx, d_ry = _bristle(fs, delta, ox, oy, th, rx, ry)
        kap = 2.0 / (math.pi * v_s)
        sat, dsat = _sat(s / delta + kap * vct)
        mu_s = 0.5 * math.pi * mu_f
        u_q0 = ds / delta
        u_q1 = ds * (d_rx * rx1 + d_ry * (cy1 - 1.0)) / delta + kap * vct_q1
        u_q2 = ds * (d_th + d_rx * rx2 + d_ry * cy2) / delta + kap * vct_q2
    else:
        _off_ground(fs, ox, oy, th)
    if fn > 0.0:
        if delta > 0.0:
            mu = mu_s * sat
            dmu = mu_s * dsat * kap          # d mu / d v_ct
        else:
            mu = mu_f * math.atan(vct / v_s)
            dmu = mu_f / (v_s * (1.0 + (vct / v_s) ** 2))
        ft = -mu * fn
        # partials of v_cn
        vcn_q1 = -om * rx1
        vcn_q2 = -om * rx2
        dV = k_h * h * A ** (h - 1.0) + a_h * vcn
        fn_q1 = dV * A1 + a_h * A * vcn_q1
        fn_q2 = dV * A2 + a_h * A * vcn_q2
        fn_vy = -a_h * A
        fn_om = -a_h * A * rx
        g[1, 1] = fn_q1
        g[1, 2] = fn_q2
        g[1, 4] = fn_vy
        g[1, 5] = fn_om
        # ft = −mu fn, mu = mu(v_ct) (and, with stick-slip, of the bristle's s)
        if delta > 0.0:
            g[0, 0] = -mu_s * dsat * u_q0 * fn
            g[0, 1] = -(mu_s * dsat * u_q1 * fn + mu * fn_q1)
            g[0, 2] = -(mu_s * dsat * u_q2 * fn + mu * fn_q2)
        else:
            g[0, 1] = -(dmu * vct_q1 * fn + mu * fn_q1)
            g[0, 2] = -(dmu * vct_q2 * fn + mu * fn_q2)
        g[0, 3] = -dmu * fn
        g[0, 4] = -mu * fn_vy
        g[0, 5] = -(dmu * (-ry) * fn + mu * fn_om)
    else:
        fn = 0.0
    return ft, fn, ox + rx, cy, A, vcn, vct


@njit(cache=True)
def _foot_wrench_grad(poly, params, fs, ox, oy, th, vx, vy, om, out, g):
    """``_foot_wrench`` (out (7,)) plus its partials g (4, 6): rows [fx, fy, cx, cy], columns
    d/d[ox, oy, th, vx, vy, om] (exact for the polygon model; 0 off the ground and where f_n is
    clamped to 0)."""
    r = _foot_wrench_grad_core(poly, params, fs, ox, oy, th, vx, vy, om, g)
    for k in range(7):
        out[k] = r[k]


@njit(cache=True)
def _contact_derivatives(parent, theta, origin, omega, vorigin, foot_seg, poly, params, fstate,
                         wrench_out, fgrad, dW_dz, dW_dzd, dQ_dz, dQ_dzd):
    """Derivatives of the contact report and generalized forces with respect to z and ż.

    Inputs as ``_add_contact_forces`` (fstate: its committed part held fixed). Writes wrench_out (2, 4) (as there), fgrad (2, 4, 6) (per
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
            poly[i], params, fstate[i], ox, oy, theta[f], vorigin[f, 0], vorigin[f, 1], omega[f], g)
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
