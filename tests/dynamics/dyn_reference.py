"""Slow, obviously-correct NumPy references for the dynamics tests (no gaitfd kinematics used).

``rnea``: planar recursive Newton–Euler inverse dynamics of the model's tree, written from the
model parameters only: forward pass for segment angles, joint origins and accelerations, backward
pass for the joint reactions. Its result is τ = M z̈ − Q (gravity included), so it checks M and Q
independently of the matrix-R assembly.
"""

import numpy as np


def _rot(a, v):
    c, s = np.cos(a), np.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _cross(w, r):
    """ω × r for a scalar (out-of-plane) ω and a planar r."""
    return w * np.array([-r[1], r[0]])


def _cross2(r, f):
    """Out-of-plane component of r × f."""
    return r[0] * f[1] - r[1] * f[0]


def rnea(model, z, zd, zdd, g=None):
    """Generalized forces (ndof,) needed for accelerations zdd at state (z, zd), gravity g."""
    g = model.gravity if g is None else g
    n = model.nseg
    th, w, wd = np.zeros(n), np.zeros(n), np.zeros(n)
    o, ao = np.zeros((n, 2)), np.zeros((n, 2))
    c, ac = np.zeros((n, 2)), np.zeros((n, 2))
    for i in range(n):
        p = model.parent[i]
        if p < 0:
            th[i], w[i], wd[i] = z[2], zd[2], zdd[2]
            o[i] = z[:2]
            ao[i] = zdd[:2]
        else:
            th[i] = th[p] + z[2 + i]
            w[i] = w[p] + zd[2 + i]
            wd[i] = wd[p] + zdd[2 + i]
            r = _rot(th[p], model.joint[i])
            o[i] = o[p] + r
            ao[i] = ao[p] + _cross(wd[p], r) - w[p] ** 2 * r
        s = _rot(th[i], model.com[i])
        c[i] = o[i] + s
        ac[i] = ao[i] + _cross(wd[i], s) - w[i] ** 2 * s
    gvec = np.array([0.0, -g])
    F = np.zeros((n, 2))  # force the parent (or the base actuator) applies at o[i]
    N = np.zeros(n)       # moment about o[i] the parent applies
    for i in reversed(range(n)):
        f = model.mass[i] * (ac[i] - gvec)
        F[i] += f
        N[i] += model.inertia[i] * wd[i] + _cross2(c[i] - o[i], f)
        p = model.parent[i]
        if p >= 0:
            F[p] += F[i]
            N[p] += N[i] + _cross2(o[i] - o[p], F[i])
    tau = np.zeros(model.ndof)
    tau[:2] = F[0]
    tau[2:] = N
    return tau


def energy(model, z, zd, g=None):
    """Kinetic + potential energy (J), from positions by own kinematics and velocities by
    complex-step differentiation along zd (exact to round-off)."""
    g = model.gravity if g is None else g

    def coms(zz):
        n = model.nseg
        th = np.zeros(n, dtype=zz.dtype)
        o = np.zeros((n, 2), dtype=zz.dtype)
        out = np.zeros((n, 2), dtype=zz.dtype)
        for i in range(n):
            p = model.parent[i]
            if p < 0:
                th[i] = zz[2]
                o[i] = zz[:2]
            else:
                th[i] = th[p] + zz[2 + i]
                o[i] = o[p] + _rot(th[p], model.joint[i])
            out[i] = o[i] + _rot(th[i], model.com[i])
        return out, th

    h = 1e-30
    cz, th = coms(np.asarray(z, dtype=complex) + 1j * h * np.asarray(zd))
    v = cz.imag / h
    w = th.imag / h
    T = 0.5 * np.sum(model.mass * np.sum(v ** 2, axis=1)) + 0.5 * np.sum(model.inertia * w ** 2)
    V = g * np.sum(model.mass * cz.real[:, 1])
    return T + V
