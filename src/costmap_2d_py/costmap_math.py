"""Small geometry helpers shared by footprints and layers (costmap_math.h).

Scalar functions follow the C++ arithmetic exactly: the same operation order,
IEEE division by zero instead of Python's ZeroDivisionError, libm's hypot
(numpy calls it; Python's own math.hypot rounds differently in the last bit),
and single precision where the reference computes in `float`.

Polygons are (N, 2) arrays of x, y in metres (or anything np.asarray turns
into that shape).
"""

import math

import numpy as np


def sign(x):
    """-1.0 for x < 0, else +1.0 (zero counts as positive, as in the C++)."""
    return -1.0 if x < 0.0 else 1.0


def sign0(x):
    """-1.0, 0.0 or +1.0; NaN gives 0.0 because neither comparison holds."""
    return -1.0 if x < 0.0 else (1.0 if x > 0.0 else 0.0)


def distance(x0, y0, x1, y1):
    """Euclidean distance between (x0, y0) and (x1, y1), via libm hypot."""
    return float(np.hypot(x1 - x0, y1 - y0))


def _ieee_divide(numerator, denominator):
    """numerator / denominator with IEEE results for a zero denominator."""
    if denominator != 0.0:
        return numerator / denominator
    if numerator != numerator or numerator == 0.0:
        return math.nan
    negative = (numerator < 0.0) != (math.copysign(1.0, denominator) < 0.0)
    return -math.inf if negative else math.inf


def distance_to_line(px, py, x0, y0, x1, y1):
    """Distance from point (px, py) to the segment (x0, y0)-(x1, y1).

    A zero-length segment yields NaN (0/0), as in the reference; callers that
    take min/max with std::min/std::max semantics then ignore it.
    """
    a = px - x0
    b = py - y0
    c = x1 - x0
    d = y1 - y0
    dot = a * c + b * d
    len_sq = c * c + d * d
    param = _ieee_divide(dot, len_sq)
    if param < 0:
        xx, yy = x0, y0
    elif param > 1:
        xx, yy = x1, y1
    else:
        xx = x0 + param * c
        yy = y0 + param * d
    return distance(px, py, xx, yy)


def _as_polygon32(polygon):
    pts = np.asarray(polygon, dtype=np.float64)
    if pts.size == 0:
        return np.zeros((0, 2), dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] < 2:
        raise ValueError("a polygon must be an (N, 2) array of x, y; got shape %s" % (pts.shape,))
    # the reference copies the double coordinates into floats before testing
    return pts[:, :2].astype(np.float32)


def _inside_mask(poly32, test_x32, test_y32):
    """Even-odd crossing test of many points against one polygon, in float32.

    poly32: (N, 2) float32; test_x32, test_y32: (M,) float32. Returns (M,) bool.
    """
    n = poly32.shape[0]
    m = test_x32.shape[0]
    if n == 0 or m == 0:
        return np.zeros(m, dtype=bool)
    xi = poly32[:, 0][None, :]
    yi = poly32[:, 1][None, :]
    # edge i runs from vertex i-1 (j) to vertex i, j starting at the last vertex
    xj = np.roll(poly32[:, 0], 1)[None, :]
    yj = np.roll(poly32[:, 1], 1)[None, :]
    tx = test_x32[:, None]
    ty = test_y32[:, None]
    straddles = (yi > ty) != (yj > ty)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # only straddling edges are divided in the C++ (short-circuit &&);
        # elsewhere the value is masked out below
        crossing_x = (xj - xi) * (ty - yi) / (yj - yi) + xi
    crossings = straddles & (tx < crossing_x)
    return (np.count_nonzero(crossings, axis=1) % 2) == 1


def intersects(polygon, test_x, test_y=None):
    """Is (test_x, test_y) inside `polygon` (even-odd rule, float32 maths)?

    With test_y omitted, `test_x` is taken as a second polygon and the
    polygon/polygon test of intersects_polygons is done, mirroring the two
    C++ overloads.
    """
    if test_y is None:
        return intersects_polygons(polygon, test_x)
    poly32 = _as_polygon32(polygon)
    tx = np.array([test_x], dtype=np.float32)
    ty = np.array([test_y], dtype=np.float32)
    return bool(_inside_mask(poly32, tx, ty)[0])


def intersects_helper(polygon1, polygon2):
    """True when any vertex of polygon1 lies inside polygon2."""
    p1 = _as_polygon32(polygon1)
    p2 = _as_polygon32(polygon2)
    # the vertices are passed to the point test as float already
    return bool(np.any(_inside_mask(p2, p1[:, 0], p1[:, 1])))


def intersects_polygons(polygon1, polygon2):
    """True when a vertex of either polygon lies inside the other."""
    return intersects_helper(polygon1, polygon2) or intersects_helper(polygon2, polygon1)
