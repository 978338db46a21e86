"""The part of a rigidly placed foot polygon below the ground line y = 0 (solid below).

The penetrated region is computed *exactly* for the polygon (``gaitfd.contact.foot``: the sole
sampled at ``n_sole_points`` points, closed above): every edge is clipped against y = 0 (crossings
by linear interpolation) and the area A and first moments follow from Green's theorem edge by edge
(A = −∮ y dx, ∫x dA = ∮ x²/2 dy, ∫y dA = −∮ y²/2 dx; the closing pieces along y = 0 contribute
nothing). A and the centroid are therefore continuous with continuous first derivatives in the
foot pose (second derivatives jump only when a sample point crosses the ground), and
``_penetration_grad`` gives those exact first derivatives. Kernels: numba, allocation-free.
"""

from __future__ import annotations

import math

from numba import njit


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
