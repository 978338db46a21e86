"""Stick-slip foot friction: an elastic bristle anchored where the contact sticks (beyond the paper).

The paper's law f_t = −μ_f atan(v_ct / v_s) f_n is purely viscous: it carries no tangential force
at zero sliding speed, so a loaded stance foot must creep to hold any horizontal force. Here each
foot carries a bristle deflection s (m): the horizontal displacement of the contact's material point
from where it stuck, bounded by δ (``ContactParams.stiction_m``). Per integration step, with Δ the
displacement over the step of the foot's material point at the penetration centroid (measured from
the foot's pose at the step's start, so rolling about the centroid does not count as slip),

    s = (s₀ + Δ) / (1 + ψ(Δ)/δ),    ψ(Δ) = √(Δ² + ε²) − ε          (LuGre, backward Euler in Δ)
    u = s/δ + (2/π) v_ct / v_s,     f_t = −μ f_n S(u),   μ = μ_f π/2

S is the identity for |u| ≤ 0.8 and saturates smoothly (C²) to ±1. Thus: no drift at rest (Δ = 0
leaves s unchanged); the static force holds up to S(1) ≈ 0.95 μ f_n; sliding goes at μ f_n (the
paper's law's asymptote); the slope at s = 0 is the paper's (μ_f f_n / v_s); |f_t| ≤ μ f_n always,
also while f_n drops at toe-off (the bristle's stiffness μ f_n / δ scales with the load). δ = 0
selects the paper's law. Public design read, not copied: Simbody's ExponentialSpringForce (an
elastic anchor, a sliding state, no drift).

State (``friction_state``), an auto-update discrete state in the manner of Simbody: per foot
[s₀, pose₀ (ox, oy, th)] committed, [s, pose] pending (written by every contact evaluation) and the
time of the step being evaluated. ``_friction_advance`` commits the pending values when the time
moves forward, so a residual evaluated many times within a step (Newton, line search, finite
differences) always starts from the accepted state of the step before: the integrator's last
evaluation of a step is at its accepted solution. A time that moves backwards (a new run) resets.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SAT_LINEAR = 0.8        # S(u) = u for |u| <= this
EPS_M = 1e-7            # ψ's smoothing length (m): smaller than any step's slip that matters
# fstate columns (per foot row): committed s, ox, oy, th; pending s, ox, oy, th; time of the step
S0, OX0, OY0, TH0, S1, OX1, OY1, TH1, T_STEP = range(9)


@njit(cache=True)
def friction_state():
    """(4, 9) a fresh friction state (rows: right, left foot, then their toes,
    ``gaitfd.contact.toe``); resets at its first use."""
    fs = np.zeros((4, 9))
    fs[:, T_STEP] = np.nan
    return fs


@njit(cache=True)
def _friction_advance(fstate, t, theta, origin, foot_seg):
    """Commit the pending bristles when t (s) moves past the step in hand; reset when t moves back
    (or on a fresh state), anchoring each foot at its current pose (each toe where it is first
    evaluated: its pose is left unknown, NaN)."""
    ts = fstate[0, T_STEP]
    if ts == ts and t == ts:
        return
    reset = not (ts == ts) or t < ts
    nf = foot_seg.shape[0]
    for i in range(fstate.shape[0]):
        if reset:
            fstate[i, S0] = 0.0
            if i < nf:
                f = foot_seg[i]
                fstate[i, OX0] = origin[f, 0]
                fstate[i, OY0] = origin[f, 1]
                fstate[i, TH0] = theta[f]
            else:
                fstate[i, OX0] = np.nan
                fstate[i, OY0] = np.nan
                fstate[i, TH0] = np.nan
        else:
            for c in range(4):
                fstate[i, S0 + c] = fstate[i, S1 + c]
        fstate[i, T_STEP] = t


@njit(cache=True)
def _friction_reset(fstate, theta, origin, foot_seg):
    """Anchor both feet at their current pose with zero deflection (a stateless evaluation)."""
    fstate[0, T_STEP] = np.nan
    _friction_advance(fstate, 0.0, theta, origin, foot_seg)


@njit(cache=True)
def _sat(u):
    """(S(u), S'(u)): identity for |u| ≤ SAT_LINEAR, then a tanh blend to ±1."""
    a = abs(u)
    if a <= SAT_LINEAR:
        return u, 1.0
    w = 1.0 - SAT_LINEAR
    th = math.tanh((a - SAT_LINEAR) / w)
    return math.copysign(SAT_LINEAR + w * th, u), 1.0 - th * th


@njit(cache=True)
def _bristle(fs, delta, ox, oy, th, rx, ry):
    """(s m, ds/dΔ, Δ m, dΔ/dox, dΔ/doy|r, dΔ/dth|r, dΔ/drx, dΔ/dry) for the foot's material point at
    the centroid offset (rx, ry) m from the ankle (ox, oy) at angle th; records the pending state.
    A committed pose not yet known (NaN: a toe after a reset) is taken as this one."""
    if not fs[OX0] == fs[OX0]:
        fs[OX0] = ox
        fs[OY0] = oy
        fs[TH0] = th
    phi = fs[TH0] - th
    c = math.cos(phi)
    s_ = math.sin(phi)
    d = ox - fs[OX0] + rx - (c * rx - s_ * ry)
    psi = math.sqrt(d * d + EPS_M * EPS_M)
    num = fs[S0] + d
    den = 1.0 + (psi - EPS_M) / delta
    s = num / den
    ds = (den - num * (d / psi) / delta) / (den * den)
    fs[S1] = s
    fs[OX1] = ox
    fs[OY1] = oy
    fs[TH1] = th
    # Δ = ox − ox₀ + rx − (cos φ rx − sin φ ry), φ = th₀ − th
    return s, ds, d, 1.0, 0.0, -(s_ * rx + c * ry), 1.0 - c, s_


@njit(cache=True)
def _off_ground(fs, ox, oy, th):
    """Record a foot off the ground: no deflection, its pose for the next step's Δ."""
    fs[S1] = 0.0
    fs[OX1] = ox
    fs[OY1] = oy
    fs[TH1] = th
