"""Obstacle layer kernels: laser beam directions, marking and raytraced clearing of one observation.

Each kernel handles a whole observation (or scan) in one call. The
arithmetic is the reference's, operation for operation, in float64 on the
float32 cloud coordinates (promoted one at a time, as `double px = *iter_x`
does), so the cells and the bounds come out bit for bit the same:

- world -> map is Costmap2D::worldToMap: reject wx < origin_x (and y), then
  (int)((wx - origin_x) / resolution) must be below the size; a NaN or an
  infinite quotient is rejected too;
- bounds grow with CostmapLayer::touch, i.e. std::min(x, min_x) and
  std::max(x, max_x), whose NaN behaviour `_touch` keeps.

Compiled with error_model="numpy": a zero divisor gives the IEEE inf / NaN
the C++ gets (a ray whose end is its origin has hypot 0) instead of raising.
"""

import math

import numba
import numpy as np

from costmap_2d_py.kernels.raytrace import raytrace_line_set_min


@numba.njit(cache=True, nogil=True, error_model="numpy")
def scan_cos_sin(angle_min, angle_increment, count):
    """cos and sin of beam i's angle, angle_min + i * angle_increment, for
    i in [0, count): two float64 arrays of length count.

    angle_min and angle_increment are the message's float32 values promoted
    to float64. numba calls libm's cos / sin (as laser_geometry does);
    numpy's vectorised float64 cos / sin differ from libm in the last bit
    for many angles, which can move a point across a cell edge.
    """
    cos_out = np.empty(count, dtype=np.float64)
    sin_out = np.empty(count, dtype=np.float64)
    for i in range(count):
        angle = angle_min + float(i) * angle_increment
        cos_out[i] = math.cos(angle)
        sin_out[i] = math.sin(angle)
    return cos_out, sin_out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _world_to_map(wx, wy, origin_x, origin_y, resolution, size_x, size_y):
    """(ok, mx, my) for a world point, with worldToMap's rules."""
    if not (wx >= origin_x and wy >= origin_y):
        return False, 0, 0
    fx = (wx - origin_x) / resolution
    fy = (wy - origin_y) / resolution
    # fx >= 0 here, so (int) fx < size <=> fx < size; NaN and inf fail.
    if fx < size_x and fy < size_y:
        return True, int(fx), int(fy)
    return False, 0, 0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _touch(x, y, min_x, min_y, max_x, max_y):
    """Grow the bounds to hold (x, y) exactly as std::min / std::max do."""
    if not (min_x < x):
        min_x = x
    if not (min_y < y):
        min_y = y
    if not (x < max_x):
        max_x = x
    if not (y < max_y):
        max_y = y
    return min_x, min_y, max_x, max_y


@numba.njit(cache=True, nogil=True, error_model="numpy")
def mark_points(flat_map, size_x, size_y, origin_x, origin_y, resolution,
                cloud, ox, oy, oz, sq_obstacle_range, max_obstacle_height, value,
                min_x, min_y, max_x, max_y, sq_obstacle_min_range=0.0):
    """Mark every point of one observation that is low enough and near enough.

    flat_map: the layer's uint8 grid, flat (size_y * size_x).
    cloud: (N, 3) float32, global frame, metres. (ox, oy, oz): the sensor
    origin. A point is skipped when z > max_obstacle_height, when its
    squared distance to the origin is >= sq_obstacle_range or (Nav2's
    obstacle_min_range) < sq_obstacle_min_range, or when it lies off the
    grid; otherwise its cell gets `value` and the bounds grow to hold it.
    Returns the new (min_x, min_y, max_x, max_y).
    """
    for i in range(cloud.shape[0]):
        px = float(cloud[i, 0])
        py = float(cloud[i, 1])
        pz = float(cloud[i, 2])
        if pz > max_obstacle_height:
            continue
        sq_dist = (px - ox) * (px - ox) + (py - oy) * (py - oy) + (pz - oz) * (pz - oz)
        if sq_dist >= sq_obstacle_range:
            continue
        if sq_dist < sq_obstacle_min_range:
            continue
        ok, mx, my = _world_to_map(px, py, origin_x, origin_y, resolution, size_x, size_y)
        if not ok:
            continue
        flat_map[my * size_x + mx] = value
        min_x, min_y, max_x, max_y = _touch(px, py, min_x, min_y, max_x, max_y)
    return min_x, min_y, max_x, max_y


@numba.njit(cache=True, nogil=True, error_model="numpy")
def raytrace_points(flat_map, size_x, size_y, origin_x, origin_y, resolution, map_end_x, map_end_y,
                    cloud, ox, oy, x0, y0, cell_raytrace_range, raytrace_range, value,
                    min_x, min_y, max_x, max_y, cell_raytrace_min_range=0, raytrace_min_range=0.0):
    """Clear the ray from the sensor origin to every point of one observation.

    The origin (ox, oy) must lie on the grid, in cell (x0, y0); the caller
    has already touched it. Each end point (cloud[i, 0], cloud[i, 1]) is
    first pulled onto the grid along its ray, edge by edge in the
    reference's order (low x, low y, high x, high y; a high edge is
    approached to 1 mm short of map_end), then the ray is cut to
    cell_raytrace_range cells and its cells set to `value`; the bounds grow
    to the ray's end, itself cut to raytrace_range metres. Nav2's
    raytrace_min_range: the trace starts cell_raytrace_min_range cells along
    the ray (none for a shorter ray), and a ray shorter than
    raytrace_min_range metres does not grow the bounds. Returns the new
    (min_x, min_y, max_x, max_y).
    """
    for i in range(cloud.shape[0]):
        wx = float(cloud[i, 0])
        wy = float(cloud[i, 1])
        a = wx - ox
        b = wy - oy

        if wx < origin_x:
            t = (origin_x - ox) / a
            wx = origin_x
            wy = oy + b * t
        if wy < origin_y:
            t = (origin_y - oy) / b
            wx = ox + a * t
            wy = origin_y
        if wx > map_end_x:
            t = (map_end_x - ox) / a
            wx = map_end_x - 0.001
            wy = oy + b * t
        if wy > map_end_y:
            t = (map_end_y - oy) / b
            wx = ox + a * t
            wy = map_end_y - 0.001

        ok, x1, y1 = _world_to_map(wx, wy, origin_x, origin_y, resolution, size_x, size_y)
        if not ok:
            continue
        raytrace_line_set_min(flat_map, size_x, x0, y0, x1, y1, cell_raytrace_range, cell_raytrace_min_range, value)

        # updateRaytraceBounds: the end of the ray, no farther than the range
        dx = wx - ox
        dy = wy - oy
        full_distance = math.hypot(dx, dy)
        if full_distance < raytrace_min_range:
            continue
        ratio = raytrace_range / full_distance
        scale = ratio if ratio < 1.0 else 1.0
        min_x, min_y, max_x, max_y = _touch(ox + dx * scale, oy + dy * scale, min_x, min_y, max_x, max_y)
    return min_x, min_y, max_x, max_y
