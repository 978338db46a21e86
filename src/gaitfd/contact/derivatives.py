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
from .toe import TOE_DAMPING, _toe_chain, _toe_frame


@njit(cache=True)
def _foot_wrench_grad_core(poly, params, fs, ox, oy, th, vx, vy, om, damping, g):
    """``_foot_wrench_core``'s tuple (damping: as there); writes its partials into g (4, 6) (see
    _foot_wrench_grad).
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
    a_h = damping * params[2]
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
    r = _foot_wrench_grad_core(poly, params, fs, ox, oy, th, vx, vy, om, 1.0, g)
    for k in range(7):
        out[k] = r[k]


@njit(cache=True)
def _region_derivatives(parent, origin, omega, f, fx, fy, cx, cy, g, dWz, dWzd, dQ_dz, dQ_dzd):
    """Add one contact region's terms (force (fx, fy) N at (cx, cy) m on segment f's chain, its
    partials g (4, 6) w.r.t. the foot frame) into dWz, dWzd (4, ndof): d[fx, fy, cx·fy, −cy·fx]
    /dz and /dż, and into dQ_dz, dQ_dzd (ndof, ndof)."""
    ndof = dWz.shape[1]
    ox = origin[f, 0]
    oy = origin[f, 1]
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
        dWz[0, j] += dfx
        dWz[1, j] += dfy
        dWz[2, j] += dcx * fy + cx * dfy
        dWz[3, j] -= dcy * fx + cy * dfx
        dWzd[0, j] += vfx
        dWzd[1, j] += vfy
        dWzd[2, j] += cx * vfy
        dWzd[3, j] -= cy * vfx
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


@njit(cache=True)
def _contact_derivatives(parent, theta, origin, omega, vorigin, foot_seg, poly, toe, hinge, params,
                         fstate, wrench_out, fgrad, dW_dz, dW_dzd, dQ_dz, dQ_dzd):
    """Derivatives of the contact report and generalized forces with respect to z and ż.

    Inputs as ``_add_contact_forces`` (fstate: its committed part held fixed). Writes wrench_out
    (2, 4) (as there), fgrad (4, 4, 6) (per region — soles r, l, then toes r, l — its
    ``_foot_wrench_grad`` partials [fx, fy, cx, cy] w.r.t. the foot frame's [ox, oy, th, vx, vy,
    om]), dW_dz and dW_dzd (2, 4, ndof): d[fx, fy, px, mz]/dz and /dż per foot (fn = fy,
    ft = fx). *Adds* into dQ_dz and dQ_dzd (ndof, ndof): dQ_contact/dz and dQ_contact/dż, so the
    caller can accumulate a Newton tangent. Exact for the polygon model (no finite differences).
    """
    ndof = dW_dz.shape[2]
    nf = foot_seg.shape[0]
    for i in range(nf):
        f = foot_seg[i]
        ox, oy, th = origin[f, 0], origin[f, 1], theta[f]
        vx, vy, om = vorigin[f, 0], vorigin[f, 1], omega[f]
        dWz = dW_dz[i]
        dWzd = dW_dzd[i]
        for r in range(4):
            for j in range(ndof):
                dWz[r, j] = 0.0
                dWzd[r, j] = 0.0
            wrench_out[i, r] = 0.0
        fx, fy, cx, cy, A, vcn, vct = _foot_wrench_grad_core(
            poly[i], params, fstate[i], ox, oy, th, vx, vy, om, 1.0, fgrad[i])
        sfx = sfy = smx = smz = 0.0
        px = cx
        if fy > 0.0:
            _region_derivatives(parent, origin, omega, f, fx, fy, cx, cy, fgrad[i], dWz, dWzd,
                                dQ_dz, dQ_dzd)
            sfx, sfy, smx, smz = fx, fy, cx * fy, -cy * fx
        gt = fgrad[nf + i]
        for r in range(4):
            for c in range(6):
                gt[r, c] = 0.0
        if toe[i, 1, 0] > 0.0:
            t = _toe_frame(hinge[i], ox, oy, th, vx, vy, om)
            fx, fy, cx, cy, A, vcn, vct = _foot_wrench_grad_core(
                toe[i], params, fstate[nf + i], t[0], t[1], t[2], t[3], t[4], t[5], TOE_DAMPING,
                gt)
            if fy > 0.0:
                # gt is w.r.t. the toe frame: chain it to the foot frame in place, row by row
                _toe_chain(gt, om, t[6], t[7], t[8], t[9], gt)
                _region_derivatives(parent, origin, omega, f, fx, fy, cx, cy, gt, dWz, dWzd,
                                    dQ_dz, dQ_dzd)
                px = (smx + cx * fy) / (sfy + fy) if sfy > 0.0 else cx
                sfx += fx
                sfy += fy
                smz -= cy * fx
        if not sfy > 0.0:
            continue
        wrench_out[i, 0] = sfx
        wrench_out[i, 1] = sfy
        wrench_out[i, 2] = px
        wrench_out[i, 3] = smz
        # row 2 holds d(Σ cx·fy): px = Σ cx·fy / Σ fy
        for j in range(ndof):
            dWz[2, j] = (dWz[2, j] - px * dWz[1, j]) / sfy
            dWzd[2, j] = (dWzd[2, j] - px * dWzd[1, j]) / sfy
