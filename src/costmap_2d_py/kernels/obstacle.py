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
        # float64 as the reference's doubles (float() of a float32 stays float32 in numba,
        # and would give _world_to_map and _touch a second specialization to compile)
        px = np.float64(cloud[i, 0])
        py = np.float64(cloud[i, 1])
        pz = np.float64(cloud[i, 2])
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
        wx = np.float64(cloud[i, 0])
        wy = np.float64(cloud[i, 1])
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


@numba.njit(cache=True, nogil=True, error_model="numpy")
def transform_points_f32(points, matrix, translation):
    """(N, 3) float32 points through a float32 rotation `matrix` (3, 3) and
    `translation` (3,): out[i, r] = ((m[r,0] * x + m[r,1] * y) + m[r,2] * z) + t[r],
    every product and sum rounded to float32 (tf2_sensor_msgs' doTransform,
    as observation.transform_cloud specifies). A new (N, 3) float32 array."""
    n = points.shape[0]
    out = np.empty((n, 3), dtype=np.float32)
    for i in range(n):
        x = points[i, 0]
        y = points[i, 1]
        z = points[i, 2]
        for r in range(3):
            out[i, r] = ((matrix[r, 0] * x + matrix[r, 1] * y) + matrix[r, 2] * z) + translation[r]
    return out


@numba.njit(cache=True, nogil=True)
def quaternion_matrix_f32(qx, qy, qz, qw):
    """Eigen's Quaternion<float>::toRotationMatrix of the quaternion cast to
    float32: (3, 3) float32, every product and sum rounded to float32."""
    x = np.float32(qx)
    y = np.float32(qy)
    z = np.float32(qz)
    w = np.float32(qw)
    two = np.float32(2.0)
    one = np.float32(1.0)
    tx, ty, tz = two * x, two * y, two * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    m = np.empty((3, 3), dtype=np.float32)
    m[0, 0] = one - (tyy + tzz)
    m[0, 1] = txy - twz
    m[0, 2] = txz + twy
    m[1, 0] = txy + twz
    m[1, 1] = one - (txx + tzz)
    m[1, 2] = tyz - twx
    m[2, 0] = txz - twy
    m[2, 1] = tyz + twx
    m[2, 2] = one - (txx + tyy)
    return m


@numba.njit(cache=True, nogil=True)
def transform_points_quaternion_f32(points, qx, qy, qz, qw, tx, ty, tz, filter_z, min_z, max_z):
    """transform_points_f32 through quaternion_matrix_f32(q) and the float32
    translation (tx, ty, tz); with filter_z, only the points whose
    transformed z (as a double) is within [min_z, max_z] (NaN is not) are
    kept: (M, 3) float32, in order."""
    m = quaternion_matrix_f32(qx, qy, qz, qw)
    t = np.empty(3, dtype=np.float32)
    t[0] = np.float32(tx)
    t[1] = np.float32(ty)
    t[2] = np.float32(tz)
    out = transform_points_f32(points, m, t)
    if not filter_z:
        return out
    n = out.shape[0]
    kept = 0
    for i in range(n):
        z = np.float64(out[i, 2])
        if z <= max_z and z >= min_z:
            if kept != i:
                out[kept, 0] = out[i, 0]
                out[kept, 1] = out[i, 1]
                out[kept, 2] = out[i, 2]
            kept += 1
    return out[:kept].copy() if kept != n else out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def project_scan(ranges, cos_a, sin_a, range_min, range_max, replace_inf, inf_replacement):
    """LaserProjection of float32 `ranges` in one pass: (N, 3) float32 points
    of the beams with range_min <= r < range_max (float32 comparisons), beam
    i along (cos_a[i], sin_a[i]) (scan_cos_sin of the scan's angles),
    x = float32(double(r) * cos), y = float32(double(r) * sin), z = 0. With
    replace_inf, +inf readings are taken as `inf_replacement` first."""
    n = ranges.shape[0]
    keep = np.empty(n, dtype=np.bool_)
    values = np.empty(n, dtype=np.float32)
    count = 0
    for i in range(n):
        r = ranges[i]
        if replace_inf and r == np.inf:
            r = inf_replacement
        values[i] = r
        keep[i] = r < range_max and r >= range_min
        if keep[i]:
            count += 1
    points = np.zeros((count, 3), dtype=np.float32)
    k = 0
    for i in range(n):
        if keep[i]:
            r64 = np.float64(values[i])
            points[k, 0] = r64 * cos_a[i]
            points[k, 1] = r64 * sin_a[i]
            k += 1
    return points


@numba.njit(cache=True, nogil=True)
def count_no_return(ranges, range_min, range_max):
    """Of float32 `ranges`: (NaN, +inf, -inf, finite below range_min, finite
    at or above range_max) counts, in one pass."""
    nan = pos_inf = neg_inf = below = at_or_above = 0
    for i in range(ranges.shape[0]):
        r = ranges[i]
        if r != r:
            nan += 1
        elif r == np.inf:
            pos_inf += 1
        elif r == -np.inf:
            neg_inf += 1
        elif r < range_min:
            below += 1
        elif r >= range_max:
            at_or_above += 1
    return nan, pos_inf, neg_inf, below, at_or_above
