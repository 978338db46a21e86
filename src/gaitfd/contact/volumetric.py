"""2D volumetric foot-ground contact (Mouzo et al. 2015, eq. 3; Sharif Shourijeh & McPhee 2013).

Ground: the line y = 0 (solid below). For each foot, the penetrated region is the part of the foot
polygon below y = 0, computed exactly by ``gaitfd.contact.penetration`` (area A, centroid); the
forces are therefore continuous with continuous first derivatives in the foot pose, and
``gaitfd.contact.derivatives`` holds their exact derivatives.

Per foot, with V = A × 1 m (m³) and the centroid c = (cx, cy):
    v = velocity of the foot's material point at c;  v_cn = −v_y (> 0 penetrating), v_ct = v_x
    f_n = max(0, k_h V^h + a_h V v_cn),   f_t = −μ_f atan(v_ct / v_s) f_n   (the paper)
    force (fx, fy) = (f_t, f_n) applied at c.
With ``stiction_m`` δ > 0, f_t is instead the stick-slip law of ``gaitfd.contact.friction`` (an
elastic bristle per foot, whose state ``fstate`` every kernel takes and updates).
A foot with a toe (``gaitfd.contact.toe``) has a second such region, the toe plate, evaluated the
same way in the toe's frame; its force acts on the foot where it touches.
Report (grf.sto layout) per foot: [fx, fy, px, mz] summed over its regions, with px = Σ cx·fy / Σ fy
(centre of pressure on the ground line; 0 when the foot carries no force) and mz = −Σ cy·fx, the
moment about (px, 0). Thus fn = fy, ft = fx.

Kernels (numba, allocation-free; rows of per-foot arrays: 0 = right, 1 = left; see
``FeetArrays``): ``_foot_wrench``, ``_add_contact_forces`` (and, re-exported from
``gaitfd.contact.derivatives``, ``_contact_derivatives``), ``_contact_series``. Public façade:
``foot_wrenches``, ``contact_generalized_forces``, ``contact_details``, ``contact_derivatives``,
``contact_series``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from gaitfd.model.kinematics import _check_state, _frame_velocities, _frames, frame_trajectory
from gaitfd.model.segments import Model

from .derivatives import _contact_derivatives
from .foot import N_PARAMS, Feet, FeetArrays, feet_arrays
from .friction import _bristle, _friction_reset, _off_ground, _sat, friction_state
from .penetration import _penetration
from .toe import TOE_DAMPING, _toe_frame

N_DETAIL = 7   # _foot_wrench out: fx, fy, cx, cy, A, v_cn, v_ct


# --------------------------------------------------------------------------------------------
# one foot: the contact law
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _foot_wrench_core(poly, params, fs, ox, oy, th, vx, vy, om, damping):
    """(fx, fy, cx, cy, A, v_cn, v_ct) for one region (all 0 when it does not touch); fs (9,) its
    row of the friction state (its pending part is written); damping (−) scales a_h (1 for a sole,
    ``toe.TOE_DAMPING`` for a toe)."""
    A, Sx, Sy = _penetration(poly, oy, th)
    if not A > 0.0:
        _off_ground(fs, ox, oy, th)
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    rx = Sx / A
    cy = Sy / A
    vcn = -(vy + om * rx)
    vct = vx - om * (cy - oy)
    fn = params[0] * A ** params[1] + damping * params[2] * A * vcn
    if fn < 0.0:
        fn = 0.0
    delta = params[5]
    if delta > 0.0:
        s = _bristle(fs, delta, ox, oy, th, rx, cy - oy)[0]
        sat = _sat(s / delta + 2.0 / math.pi * vct / params[4])[0]
        ft = -0.5 * math.pi * params[3] * sat * fn
    else:
        _off_ground(fs, ox, oy, th)
        ft = -params[3] * math.atan(vct / params[4]) * fn
    return ft, fn, ox + rx, cy, A, vcn, vct


@njit(cache=True)
def _foot_wrench(poly, params, fs, ox, oy, th, vx, vy, om, out):
    """One foot's contact from its pose and velocity.

    poly (npoly, 2) m the foot polygon (``FeetArrays.poly[i]``); params (6,) [k_h, h, a_h, mu_f,
    v_s, stiction_m]; fs (9,) the foot's friction state row; (ox, oy) m the ankle (foot-frame
    origin), th rad the foot's absolute angle, (vx, vy) m/s and om rad/s their rates. Writes
    out (7,) = [fx N, fy N, cx m, cy m, A m², v_cn m/s, v_ct m/s] (all 0 off the ground).
    """
    r = _foot_wrench_core(poly, params, fs, ox, oy, th, vx, vy, om, 1.0)
    for k in range(7):
        out[k] = r[k]


# --------------------------------------------------------------------------------------------
# both feet on the model: generalized forces and report
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _apply(parent, origin, f, fx, fy, cx, cy, Q):
    """Q += Jᵀ f for a force (fx, fy) N at the world point (cx, cy) m of segment f's chain."""
    Q[0] += fx
    Q[1] += fy
    k = f
    while k >= 0:
        Q[2 + k] += (cx - origin[k, 0]) * fy - (cy - origin[k, 1]) * fx
        k = parent[k]


@njit(cache=True)
def _add_contact_forces(parent, theta, origin, omega, vorigin, foot_seg, poly, toe, hinge, params,
                        fstate, Q, wrench_out):
    """Add both feet's contact generalized forces Jᵀf into Q (ndof,) and write the report.

    parent (nseg,) int64; theta (nseg,), origin (nseg, 2), omega (nseg,), vorigin (nseg, 2): from
    ``_frames`` / ``_frame_velocities`` at (z, ż); foot_seg (2,) int64, poly (2, npoly, 2),
    toe (2, 4, 2), hinge (2, 4), params (6,): ``FeetArrays``; fstate (4, 9) ``friction_state``
    (advanced by the caller with ``_friction_advance``; its pending part is written). Q is *added
    to*. wrench_out (2, 4) is overwritten with per foot [fx N, fy N, px m, mz N·m] (row 0 right,
    row 1 left): the sums over the sole and the toe, px their force-weighted centre of pressure.
    J is the Jacobian of the foot's material point at each penetration centroid (a toe's force
    acts on the foot where it touches: ``gaitfd.contact.toe``).
    """
    nf = foot_seg.shape[0]
    for i in range(nf):
        f = foot_seg[i]
        ox, oy, th = origin[f, 0], origin[f, 1], theta[f]
        vx, vy, om = vorigin[f, 0], vorigin[f, 1], omega[f]
        fx, fy, cx, cy, A, vcn, vct = _foot_wrench_core(poly[i], params, fstate[i], ox, oy, th,
                                                        vx, vy, om, 1.0)
        sfx = sfy = smx = smz = 0.0
        px = cx
        if fy > 0.0:
            _apply(parent, origin, f, fx, fy, cx, cy, Q)
            sfx, sfy, smx, smz = fx, fy, cx * fy, -cy * fx
        if toe[i, 1, 0] > 0.0:
            t = _toe_frame(hinge[i], ox, oy, th, vx, vy, om)
            fx, fy, cx, cy, A, vcn, vct = _foot_wrench_core(toe[i], params, fstate[nf + i],
                                                            t[0], t[1], t[2], t[3], t[4], t[5],
                                                            TOE_DAMPING)
            if fy > 0.0:
                _apply(parent, origin, f, fx, fy, cx, cy, Q)
                px = (smx + cx * fy) / (sfy + fy) if sfy > 0.0 else cx
                sfx += fx
                sfy += fy
                smz -= cy * fx
        if sfy > 0.0:
            wrench_out[i, 0] = sfx
            wrench_out[i, 1] = sfy
            wrench_out[i, 2] = px
            wrench_out[i, 3] = smz
        else:
            for c in range(4):
                wrench_out[i, c] = 0.0


@njit(cache=True)
def _contact_series(parent, theta, origin, omega, vorigin, seg, poly, toe, hinge, params, W_out):
    """Per sample i the report W_out[i] (2, 4) of both feet along precomputed frames (theta (m,
    nseg), origin (m, nseg, 2), omega (m, nseg), vorigin (m, nseg, 2), e.g. ``frame_trajectory``),
    each sample stateless (stick-slip anchored where the foot is, as the façade's default)."""
    Q = np.zeros(parent.shape[0] + 2)
    fs = friction_state()
    for i in range(theta.shape[0]):
        _friction_reset(fs, theta[i], origin[i], seg)
        _add_contact_forces(parent, theta[i], origin[i], omega[i], vorigin[i], seg, poly, toe,
                            hinge, params, fs, Q, W_out[i])


def contact_series(model: Model, feet: Feet | FeetArrays, Z, ZD) -> np.ndarray:
    """(n, 2, 4) per sample and foot [fx N, fy N, px m, mz N·m] along (Z, ZD) (n, ndof), each
    sample evaluated statelessly (see ``_fresh_state``)."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = frame_trajectory(model, Z, ZD)
    W = np.empty((theta.shape[0], 2, 4))
    _contact_series(model.parent, theta, origin, omega, vorigin, fa.seg, fa.poly, fa.toe, fa.hinge,
                    fa.params, W)
    return W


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
        if feet.params.shape != (N_PARAMS,):
            raise ValueError(f"feet.params: shape {feet.params.shape}, expected ({N_PARAMS},)")
        if feet.toe.shape != (2, 4, 2) or feet.hinge.shape != (2, 4):
            raise ValueError(f"feet.toe, feet.hinge: shapes {feet.toe.shape}, {feet.hinge.shape}, "
                             "expected (2, 4, 2), (2, 4)")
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


def _fresh_state(fa: FeetArrays, theta, origin, fstate):
    """``fstate`` (a ``friction_state`` the caller advanced to this instant) if given, else a
    stateless one: each foot anchored at its current pose (f_t from the sliding speed alone). The
    façade functions below take it as their optional ``fstate``."""
    if fstate is not None:
        return fstate
    fs = friction_state()
    _friction_reset(fs, theta, origin, fa.seg)
    return fs


def contact_details(model: Model, feet: Feet | FeetArrays, z, zd, fstate=None) -> np.ndarray:
    """(2, 7) per foot's sole [fx N, fy N, cx m, cy m, A m², v_cn m/s, v_ct m/s] (0 off the
    ground; a toe's share is not in it: see ``foot_wrenches``)."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    fs = _fresh_state(fa, theta, origin, fstate)
    out = np.zeros((2, N_DETAIL))
    for i in range(2):
        f = int(fa.seg[i])
        _foot_wrench(fa.poly[i], fa.params, fs[i], origin[f, 0], origin[f, 1], theta[f],
                     vorigin[f, 0], vorigin[f, 1], omega[f], out[i])
    return out


def _forces(model: Model, feet, z, zd, fstate):
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    fs = _fresh_state(fa, theta, origin, fstate)
    Q = np.zeros(model.ndof)
    W = np.empty((2, 4))
    _add_contact_forces(model.parent, theta, origin, omega, vorigin, fa.seg, fa.poly, fa.toe,
                        fa.hinge, fa.params, fs, Q, W)
    return W, Q


def foot_wrenches(model: Model, feet: Feet | FeetArrays, z, zd, fstate=None) -> np.ndarray:
    """(2, 4) per foot [fx N, fy N, px m, mz N·m about (px, 0)] (the grf.sto layout)."""
    return _forces(model, feet, z, zd, fstate)[0]


def contact_generalized_forces(model: Model, feet: Feet | FeetArrays, z, zd,
                               fstate=None) -> np.ndarray:
    """(ndof,) generalized forces of both feet's contact forces, Σ Jᵀf (N and N·m)."""
    return _forces(model, feet, z, zd, fstate)[1]


def contact_derivatives(model: Model, feet: Feet | FeetArrays, z, zd,
                        fstate=None) -> ContactDerivatives:
    """Exact derivatives of ``foot_wrenches`` and ``contact_generalized_forces`` w.r.t. z and ż
    (at a given friction state: its committed part is held fixed)."""
    fa = _arrays(model, feet)
    theta, origin, omega, vorigin = _kin(model, z, zd)
    fs = _fresh_state(fa, theta, origin, fstate)
    n = model.ndof
    W = np.empty((2, 4))
    G = np.empty((4, 4, 6))
    dW_dz = np.empty((2, 4, n))
    dW_dzd = np.empty((2, 4, n))
    dQ_dz = np.zeros((n, n))
    dQ_dzd = np.zeros((n, n))
    _contact_derivatives(model.parent, theta, origin, omega, vorigin, fa.seg, fa.poly, fa.toe,
                         fa.hinge, fa.params, fs, W, G, dW_dz, dW_dzd, dQ_dz, dQ_dzd)
    return ContactDerivatives(dW_dz, dW_dzd, dQ_dz, dQ_dzd)
