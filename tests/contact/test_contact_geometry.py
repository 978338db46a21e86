"""Penetrated area / centroid / second moment against the NOTES.md closed form and a reference."""

import numpy as np
import pytest

from _contact_reference import (
    area_centroid, circle_cap, circle_polygon, clip_below_ground, second_moment_x, world_polygon,
)
from gaitfd.contact.foot import FootShape, default_feet, feet_arrays
from gaitfd.contact.penetration import _penetration
from gaitfd.model.human import generic_human

R = 0.3


def cap_errors(r, h, n, th=0.0):
    """Relative errors (area, centroid depth, J) of an inscribed n-gon vs the closed form."""
    A, depth, J = circle_cap(r, h)
    P = circle_polygon(r, n)
    a, sx, sy = _penetration(P, h, th)
    I = second_moment_x(clip_below_ground(world_polygon(P, 0.0, h, th)))
    cx, cy = sx / a, sy / a
    return (a - A) / A, (h - cy - depth) / depth, cx, (I - a * cx * cx - J) / J


@pytest.mark.parametrize("h_over_r", [0.9, 0.6, 0.2])
def test_circle_cap_matches_closed_form(h_over_r):
    eA, eD, cx, eJ = cap_errors(R, h_over_r * R, 400)
    assert abs(eA) < 4e-4
    assert abs(eD) < 4e-4
    assert abs(cx) < 1e-12            # centroid on the vertical through the centre
    assert abs(eJ) < 6e-4


@pytest.mark.parametrize("h_over_r", [0.9, 0.6, 0.2])
def test_circle_cap_error_shrinks_quadratically_with_sampling(h_over_r):
    errs = [cap_errors(R, h_over_r * R, n) for n in (100, 200, 400, 800)]
    for k in (0, 1, 3):
        e = np.abs([row[k] for row in errs])
        ratios = e[:-1] / e[1:]
        assert np.all(ratios > 3.5) and np.all(ratios < 4.5), (k, ratios)
    assert abs(errs[-1][0]) < 1e-4


def test_rotating_the_circle_about_its_centre_changes_nothing_but_sampling():
    h = 0.5 * R
    A, depth, _ = circle_cap(R, h)
    for th in (0.3, -1.1, 2.0):
        a, sx, sy = _penetration(circle_polygon(R, 2000), h, th)
        assert a == pytest.approx(A, rel=1e-5)
        assert sx / a == pytest.approx(0.0, abs=1e-7)
        assert sy / a == pytest.approx(h - depth, rel=1e-5)


def test_circular_sole_through_the_foot_spline():
    """A FootShape whose 10 ordinates lie on a circle of radius 0.5 m: area and centroid of its
    penetration within the spline's own interpolation error (≈ 4e-4) of the closed form."""
    Rs, xc, yb = 0.5, 0.07, -0.068
    x = np.linspace(-0.06, 0.2, 10)
    shape = FootShape(x, yb + Rs - np.sqrt(Rs * Rs - (x - xc) ** 2))
    poly = shape.polygon(400)
    for d in (0.002, 0.005):
        A, depth, _ = circle_cap(Rs, Rs - d)
        a, sx, sy = _penetration(poly, -d - yb, 0.0)
        assert a == pytest.approx(A, rel=1e-3)
        assert sx / a == pytest.approx(xc, abs=1e-9)
        # centroid height in world: circle centre at R − d, centroid `depth` below it
        assert sy / a == pytest.approx(Rs - d - depth, abs=1e-3 * depth)


def test_no_penetration_above_ground():
    P = circle_polygon(R, 64)
    assert _penetration(P, R + 1e-9, 0.0) == (0.0, 0.0, 0.0)
    fa = feet_arrays(generic_human(), default_feet(generic_human()))
    assert _penetration(fa.poly[0], 0.0685, 0.0) == (0.0, 0.0, 0.0)   # sole at −0.06825


@pytest.mark.parametrize("seed", range(6))
def test_kernel_matches_reference_clipping_on_nonconvex_soles(seed):
    rng = np.random.default_rng(seed)
    x = np.linspace(-0.06, 0.21, 10)
    shape = FootShape(x, -0.07 + rng.normal(0, 0.004, 10))      # wavy, non-convex sole
    poly = shape.polygon(53)
    for _ in range(20):
        oy = rng.uniform(0.06, 0.09)
        th = rng.normal(0, 0.25)
        a, sx, sy = _penetration(poly, oy, th)
        A, cx, cy = area_centroid(clip_below_ground(world_polygon(poly, 0.0, oy, th)))
        assert a == pytest.approx(A, rel=1e-12, abs=1e-18)
        if A > 1e-10:
            assert sx / a == pytest.approx(cx, abs=1e-12)
            assert sy / a == pytest.approx(cy, abs=1e-12)
