"""The toes: a contact plate hinged where the sole ends (beyond the paper).

Marker sets that put the foot's toe landmark on the metatarsal heads (Plug-in Gait's TOE, CGM's,
ISB's FM1/FM5) end the model's rigid foot there, where a real foot bends. At push-off the real toes
stay on the ground while the heel rises; the rigid foot balances on its front edge instead, leaves
the ground early and cannot carry its measured load. Here each foot may carry a toe: a thin plate
``toe_m`` long whose bottom edge starts at the hinge (the sole's end, x̄ₑ, ȳₑ), pointing along the
model's heel → toe line (angle β = ``toe_angle_rad`` in the foot frame). Its absolute angle is a smooth function of the
foot's, u = θ_foot + β (0: sole line horizontal):

    θ_toe = g(u) = ½(1 + κ) u + ½(1 − κ) √(u² + ε²)      (κ = ``toe_ratio``)

i.e. the toe turns with the foot (g → u) when it dorsiflexes and follows only κ of its
plantarflexion (g → κ u) when the heel rises; ε smooths the switch over a few degrees (at u = 0
the toe is tilted up by ½(1 − κ) ε, under 1°). The toe is
massless and its contact force is carried to the foot where it acts (so the toe's joint transmits
the moment: a shoe's bending stiffness, or the toe flexors). κ comes from the walk:
``gaitfd.contact.sole_height.toes_from_walk`` sets it so that the toe leaves the ground when the
plates say the foot does.

The toe's contact law is the sole's with a quarter of its damping (TOE_DAMPING). At heel-off the
hinge rises at ≈ 0.5 m/s, and a rigid plate lifting with it would make the damping term cancel the
elastic force of a toe still pressed into the ground (f_n = 0 once v_cn < −k_h V^(h−1) / a_h,
≈ −0.3 m/s), while a real toe rolls about its tip and stays loaded; measured along the captured
motion of btk's trial, full damping ended the toes' contact 43–44 ms before the plates, a quarter
of it 1–3 ms, none 0–2 ms (none made the simulated corpus worse).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

EPS_RAD = 0.03          # g's smoothing (rad)
THICKNESS_M = 0.02      # the plate's height (it never penetrates that deep)
TOE_DAMPING = 0.25      # the toe's a_h as a fraction of the sole's (see the module)


def toe_plate(length_m: float) -> np.ndarray:
    """(4, 2) m the toe plate (CCW rectangle, origin at the hinge, x̄ along the toe); zeros when
    length_m is 0 (no toe)."""
    if not length_m > 0:
        return np.zeros((4, 2))
    L, T = float(length_m), THICKNESS_M
    return np.array([[0.0, 0.0], [L, 0.0], [L, T], [0.0, T]])


def heel_toe_angle(heel, toe) -> float:
    """β (rad): the angle of the heel → toe line in the foot frame (heel, toe (2,) m)."""
    return math.atan2(toe[1] - heel[1], toe[0] - heel[0])


@njit(cache=True)
def _toe_frame(hinge, ox, oy, th, vx, vy, om):
    """The toe frame's pose and velocity from the foot's: (ox, oy, th, vx, vy, om) of the toe,
    then (rx, ry) the hinge's offset from the ankle (m, world axes), g' and g'' (see the module)."""
    hx = hinge[0]
    hy = hinge[1]
    kap = hinge[3]
    c = math.cos(th)
    s = math.sin(th)
    rx = c * hx - s * hy
    ry = s * hx + c * hy
    u = th + hinge[2]
    sq = math.sqrt(u * u + EPS_RAD * EPS_RAD)
    g = 0.5 * (1.0 + kap) * u + 0.5 * (1.0 - kap) * sq
    g1 = 0.5 * (1.0 + kap) + 0.5 * (1.0 - kap) * u / sq
    g2 = 0.5 * (1.0 - kap) * EPS_RAD * EPS_RAD / (sq * sq * sq)
    return ox + rx, oy + ry, g, vx - om * ry, vy + om * rx, g1 * om, rx, ry, g1, g2


@njit(cache=True)
def _toe_chain(gt, om, rx, ry, g1, g2, gf):
    """gf (4, 6) := gt (4, 6) (partials w.r.t. the toe frame's [ox, oy, th, vx, vy, om]) chained to
    the foot frame's (see ``_toe_frame``)."""
    for r in range(4):
        a0, a1, a2, a3, a4, a5 = gt[r, 0], gt[r, 1], gt[r, 2], gt[r, 3], gt[r, 4], gt[r, 5]
        gf[r, 0] = a0
        gf[r, 1] = a1
        gf[r, 2] = -ry * a0 + rx * a1 + g1 * a2 - om * rx * a3 - om * ry * a4 + g2 * om * a5
        gf[r, 3] = a3
        gf[r, 4] = a4
        gf[r, 5] = -ry * a3 + rx * a4 + g1 * a5
