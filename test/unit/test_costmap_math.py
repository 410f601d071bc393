"""Tests of costmap_math.py (costmap_math.h / costmap_math.cpp)."""

import math

import numpy as np

from costmap_2d_py import costmap_math as cm

SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]


def test_sign_and_sign0():
    assert (cm.sign(-2.0), cm.sign(0.0), cm.sign(3.0), cm.sign(-0.0)) == (-1.0, 1.0, 1.0, 1.0)
    assert (cm.sign0(-2.0), cm.sign0(0.0), cm.sign0(3.0), cm.sign0(-0.0)) == (-1.0, 0.0, 1.0, 0.0)
    assert cm.sign0(math.nan) == 0.0


def test_distance_uses_libm_hypot():
    assert cm.distance(1.0, 1.0, 4.0, 5.0) == 5.0
    rng = np.random.default_rng(4)
    a = rng.normal(size=(500, 4)) * 100
    for x0, y0, x1, y1 in a:
        assert cm.distance(x0, y0, x1, y1) == float(np.hypot(x1 - x0, y1 - y0))


def test_distance_to_line():
    # foot of the perpendicular inside the segment
    assert cm.distance_to_line(0.5, 2.0, 0.0, 0.0, 1.0, 0.0) == 2.0
    # beyond either end: distance to that end
    assert cm.distance_to_line(-3.0, 4.0, 0.0, 0.0, 1.0, 0.0) == 5.0
    assert cm.distance_to_line(4.0, 4.0, 0.0, 0.0, 1.0, 0.0) == 5.0
    # a zero-length segment divides 0 by 0, like the C++
    assert math.isnan(cm.distance_to_line(1.0, 1.0, 2.0, 2.0, 2.0, 2.0))
    # diagonal segment, point at the origin
    assert cm.distance_to_line(0.0, 0.0, 1.0, -1.0, 1.0, 1.0) == 1.0


def test_intersects_point_in_polygon():
    assert cm.intersects(SQUARE, 0.5, 0.5)
    assert not cm.intersects(SQUARE, 1.5, 0.5)
    assert not cm.intersects(SQUARE, 0.5, -0.5)
    # the half-open crossing rule: the left and bottom edges are inside, right and top are not
    assert cm.intersects(SQUARE, 0.0, 0.5)
    assert not cm.intersects(SQUARE, 1.0, 0.5)
    assert cm.intersects(SQUARE, 0.5, 0.0)
    assert not cm.intersects(SQUARE, 0.5, 1.0)
    assert not cm.intersects([], 0.0, 0.0)


def test_intersects_computes_in_single_precision():
    square = [(0.1, 0.0), (1.0, 0.0), (1.0, 1.0), (0.1, 1.0)]
    x = 0.1 - 1e-10
    # in doubles x is left of the edge at 0.1: outside
    assert x < 0.1
    # as floats both are 0.1f, so the left edge is not crossed: inside, as in the C++
    assert cm.intersects(square, x, 0.5)


def test_intersects_concave_polygon():
    # a U shape: the notch is outside
    u_shape = [(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]
    assert cm.intersects(u_shape, 0.5, 2.0)
    assert not cm.intersects(u_shape, 1.5, 2.0)
    assert cm.intersects(u_shape, 1.5, 0.5)


def test_polygon_intersections():
    inner = [(0.2, 0.2), (0.4, 0.2), (0.3, 0.4)]
    far = [(5.0, 5.0), (6.0, 5.0), (6.0, 6.0)]
    overlapping = [(0.5, 0.5), (2.0, 0.5), (2.0, 2.0)]
    # the helper is one-sided: a vertex of the first inside the second
    assert cm.intersects_helper(inner, SQUARE)
    assert not cm.intersects_helper(SQUARE, inner)
    assert cm.intersects_polygons(SQUARE, inner)
    assert cm.intersects_polygons(inner, SQUARE)
    assert cm.intersects(SQUARE, overlapping)
    assert not cm.intersects_polygons(SQUARE, far)
    # crossing edges with no vertex inside the other are not detected by the reference
    bar_x = [(-1.0, 0.4), (2.0, 0.4), (2.0, 0.6), (-1.0, 0.6)]
    bar_y = [(0.4, -1.0), (0.6, -1.0), (0.6, 2.0), (0.4, 2.0)]
    assert not cm.intersects_polygons(bar_x, bar_y)
