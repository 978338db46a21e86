"""Slow, obviously-correct NumPy references for the contact kernels (tests only).

The penetrated region is built explicitly (Sutherland–Hodgman clipping of the world polygon by the
half-plane y <= 0) and measured with the shoelace formulas; the contact law is eq. 3 written out.
"""

import numpy as np


def world_polygon(poly, ox, oy, th):
    c, s = np.cos(th), np.sin(th)
    R = np.array([[c, -s], [s, c]])
    return poly @ R.T + np.array([ox, oy])


def clip_below_ground(P):
    """Vertices of polygon P (n, 2) clipped to y <= 0 (Sutherland–Hodgman, one edge)."""
    out = []
    n = len(P)
    for j in range(n):
        a, b = P[j - 1], P[j]
        ina, inb = a[1] <= 0, b[1] <= 0
        if ina and inb:
            out.append(b)
        elif ina and not inb:
            t = a[1] / (a[1] - b[1])
            out.append(a + t * (b - a))
        elif not ina and inb:
            t = a[1] / (a[1] - b[1])
            out.append(a + t * (b - a))
            out.append(b)
    return np.array(out).reshape(-1, 2)


def area_centroid(P):
    """(A, cx, cy) of a simple polygon (shoelace); (0, nan, nan) if empty."""
    if len(P) < 3:
        return 0.0, np.nan, np.nan
    x, y = P[:, 0], P[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    A = cr.sum() / 2
    if A == 0:
        return 0.0, np.nan, np.nan
    return A, ((x + x1) * cr).sum() / (6 * A), ((y + y1) * cr).sum() / (6 * A)


def second_moment_x(P):
    """∫ x² dA (m⁴) of a simple counter-clockwise polygon (shoelace-type formula)."""
    if len(P) < 3:
        return 0.0
    x, y = P[:, 0], P[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    return ((x * y1 - x1 * y) * (x * x + x * x1 + x1 * x1)).sum() / 12


def reference_wrench(poly, params, ox, oy, th, vx, vy, om):
    """[fx, fy, cx, cy, A, v_cn, v_ct] by the slow route (stick-slip friction: stateless, i.e. the
    foot anchored where it is, so f_t comes from the sliding speed alone)."""
    k_h, h, a_h, mu_f, v_s, delta = params
    A, cx, cy = area_centroid(clip_below_ground(world_polygon(poly, ox, oy, th)))
    if A <= 0:
        return np.zeros(7)
    v = np.array([vx - om * (cy - oy), vy + om * (cx - ox)])
    vcn, vct = -v[1], v[0]
    fn = max(0.0, k_h * A ** h + a_h * A * vcn)
    if delta > 0:
        u = 2 / np.pi * vct / v_s
        a = abs(u)
        sat = u if a <= 0.8 else np.sign(u) * (0.8 + 0.2 * np.tanh((a - 0.8) / 0.2))
        ft = -np.pi / 2 * mu_f * sat * fn
    else:
        ft = -mu_f * np.arctan(vct / v_s) * fn
    return np.array([ft, fn, cx, cy, A, vcn, vct])


def close(D, Dfd, rtol=2e-6, floor=0.0):
    """Exact derivatives D against finite differences Dfd, to rtol of the largest entry (and at
    least ``floor``, in D's units, for derivatives that are legitimately ~0)."""
    scale = max(np.abs(Dfd).max(), 1e-12)
    np.testing.assert_allclose(D, Dfd, rtol=rtol, atol=max(rtol * scale, floor))


def fd(fun, x, eps):
    """Central finite differences of fun at x (step eps): the last axis indexes x."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = eps
        cols.append((fun(x + e) - fun(x - e)) / (2 * eps))
    return np.stack(cols, axis=-1)


def circle_polygon(r, n, center=(0.0, 0.0), phase=0.0):
    """CCW n-gon inscribed in the circle of radius r."""
    a = phase + 2 * np.pi * np.arange(n) / n
    return np.column_stack([center[0] + r * np.cos(a), center[1] + r * np.sin(a)])


def circle_cap(r, h):
    """NOTES.md closed form: circle of radius r, centre at height h (0 < h < r) above y = 0.

    Returns (A, depth of the centroid below the centre, J second moment about the vertical
    through the centroid)."""
    c = np.sqrt(r * r - h * h)
    A = r * r * np.arccos(h / r) - h * c
    depth = 2 * c ** 3 / (3 * A)
    J = (c * h / 4) * (2 * c * c - r * r) + (r ** 4 / 4) * np.arcsin(c / r) - (2 / 3) * h * c ** 3
    return A, depth, J


def lowered_random_state(model, fa, seed, depth=0.004, angle_sd=0.05, speed_sd=0.1):
    """A random posture (z, ż) lowered until its lowest foot-polygon vertex is ``depth`` m deep."""
    from gaitfd.model.human import standing_state
    from gaitfd.model.kinematics import frames

    rng = np.random.default_rng(seed)
    z = standing_state(model) + rng.normal(0, angle_sd, model.ndof)
    z[0] = rng.uniform(-1, 1)
    theta, origin = frames(model, z)
    low = min(world_polygon(fa.poly[i], *origin[fa.seg[i]], theta[fa.seg[i]])[:, 1].min()
              for i in range(2))
    z[1] -= low + depth
    return z, rng.normal(0, speed_sd, model.ndof)
