"""Kernels of the column-bit voxel grid: single voxels, the one 3D Bresenham, and
the voxel layer's per-observation marking and clearing passes.

Encoding of one (x, y) column, a uint32, for a voxel at height z (z < 16):
  bit z       ("seen" bit)   set while the voxel is unknown or marked
  bit z + 16  ("marked" bit) set while the voxel is marked
so marked = both bits (11), unknown = low bit only (01), free = neither (00).
A fresh column is 0x0000FFFF: every voxel unknown. A column's marked voxels
are `col >> 16`; its unknown voxels are `(col >> 16) ^ (col & 0xFFFF)`.

Every kernel takes the flat uint32 column array `data` (index y * size_x + x)
and, where a 2D grid is updated, the flat uint8 costmap of the same size.
Callers validate shapes and dtypes. Arithmetic follows voxel_grid.h and
voxel_layer.cpp of costmap_2d (noetic) so that results match cell for cell:
C truncating casts, std::min / std::max argument order (which decides what
a NaN does), and IEEE division (hence error_model="numpy" where a division
by zero can happen, as it can in C++).
"""

import math

import numba
import numpy as np

UNKNOWN_COLUMN = 0x0000FFFF
"""A column in which every voxel is unknown."""

FREE = 0
UNKNOWN = 1
MARKED = 2

ACTION_MARK = 0
"""Raytrace action: mark every voxel on the line."""
ACTION_CLEAR = 1
"""Raytrace action: clear every voxel on the line."""
ACTION_CLEAR_IN_MAP = 2
"""Raytrace action: clear the voxels and update the 2D costmap cell of each column."""
ACTION_CLEAR_DEFERRED = 3
"""Raytrace action: clear the voxels and list each column crossed once (its
2D cell is set afterwards from its final state: see clear_observation)."""

UINT_MAX = 4294967295

_LOW16 = 0xFFFF


# --------------------------------------------------------------------------
# helpers


@numba.njit(cache=True, nogil=True)
def num_bits(n):
    """Number of set bits of a 32-bit value (a voxel column), without a loop (SWAR)."""
    v = np.int64(n) & 0xFFFFFFFF  # int64 throughout: no step can overflow it
    v = v - ((v >> 1) & 0x55555555)
    v = (v & 0x33333333) + ((v >> 2) & 0x33333333)
    v = (v + (v >> 4)) & 0x0F0F0F0F
    return ((v * 0x01010101) & 0xFFFFFFFF) >> 24


@numba.njit(cache=True, nogil=True)
def bits_below_threshold(n, bit_threshold):
    """True when the 32-bit `n` has at most `bit_threshold` bits set (0 bits
    always passes, as the reference's early-stopping count does)."""
    return n == 0 or num_bits(n) <= bit_threshold


@numba.njit(cache=True, nogil=True)
def _cmin(a, b):
    # std::min(a, b): b only when b < a, so a NaN in b is ignored, one in a kept.
    return b if b < a else a


@numba.njit(cache=True, nogil=True)
def _cmax(a, b):
    # std::max(a, b): b only when a < b.
    return b if a < b else a


@numba.njit(cache=True, nogil=True)
def fill_unknown(data):
    """Set every column of `data` to unknown."""
    data[:] = UNKNOWN_COLUMN


# --------------------------------------------------------------------------
# single voxels and columns


@numba.njit(cache=True, nogil=True)
def _in_grid(size_x, size_y, size_z, x, y, z):
    return 0 <= x < size_x and 0 <= y < size_y and 0 <= z < size_z


@numba.njit(cache=True, nogil=True)
def get_voxel(data, size_x, size_y, size_z, x, y, z):
    """FREE / UNKNOWN / MARKED of voxel (x, y, z); UNKNOWN outside the grid."""
    if not _in_grid(size_x, size_y, size_z, x, y, z):
        return UNKNOWN
    full_mask = (np.int64(1) << (z + 16)) | (np.int64(1) << z)
    bits = num_bits(np.int64(data[y * size_x + x]) & full_mask)
    if bits < 1:
        return FREE
    if bits < 2:
        return UNKNOWN
    return MARKED


@numba.njit(cache=True, nogil=True)
def get_voxel_column(data, size_x, size_y, x, y, unknown_threshold, marked_threshold):
    """Column status: MARKED when it has more than `marked_threshold` marked
    voxels, else UNKNOWN when more than `unknown_threshold` unknown ones, else
    FREE; UNKNOWN outside the grid."""
    if not (0 <= x < size_x and 0 <= y < size_y):
        return UNKNOWN
    col = np.int64(data[y * size_x + x])
    marked_bits = col >> 16
    unknown_bits = (col >> 16) ^ (col & _LOW16)
    if not bits_below_threshold(marked_bits, marked_threshold):
        return MARKED
    if not bits_below_threshold(unknown_bits, unknown_threshold):
        return UNKNOWN
    return FREE


@numba.njit(cache=True, nogil=True)
def mark_voxel(data, size_x, size_y, size_z, x, y, z):
    """Mark one voxel; returns False (and does nothing) outside the grid."""
    if not _in_grid(size_x, size_y, size_z, x, y, z):
        return False
    full_mask = (np.int64(1) << (z + 16)) | (np.int64(1) << z)
    index = y * size_x + x
    data[index] = np.int64(data[index]) | full_mask
    return True


@numba.njit(cache=True, nogil=True)
def mark_voxel_in_map(data, size_x, size_y, size_z, x, y, z, marked_threshold):
    """Mark one voxel; True when its column now holds more than
    `marked_threshold` marked voxels (the 2D cell should become lethal).
    False outside the grid."""
    if not _in_grid(size_x, size_y, size_z, x, y, z):
        return False
    full_mask = (np.int64(1) << (z + 16)) | (np.int64(1) << z)
    index = y * size_x + x
    col = np.int64(data[index]) | full_mask
    data[index] = col
    return not bits_below_threshold(col >> 16, marked_threshold)


@numba.njit(cache=True, nogil=True)
def clear_voxel(data, size_x, size_y, size_z, x, y, z):
    """Make one voxel known free; returns False outside the grid."""
    if not _in_grid(size_x, size_y, size_z, x, y, z):
        return False
    full_mask = (np.int64(1) << (z + 16)) | (np.int64(1) << z)
    index = y * size_x + x
    data[index] = np.int64(data[index]) & ~full_mask
    return True


@numba.njit(cache=True, nogil=True)
def clear_voxel_in_map(data, costmap, size_x, size_y, size_z, x, y, z):
    """Make one voxel free; when its column is left with at most one unknown
    and at most one marked voxel, the 2D cell becomes 0 (free). Returns False
    outside the grid."""
    if not _in_grid(size_x, size_y, size_z, x, y, z):
        return False
    full_mask = (np.int64(1) << (z + 16)) | (np.int64(1) << z)
    index = y * size_x + x
    col = np.int64(data[index]) & ~full_mask
    data[index] = col
    unknown_bits = (col >> 16) ^ (col & _LOW16)
    if bits_below_threshold(unknown_bits, 1) and bits_below_threshold(col >> 16, 1):
        costmap[index] = 0
    return True


# --------------------------------------------------------------------------
# the 3D Bresenham


@numba.njit(cache=True, nogil=True)
def line_in_grid(size_x, size_y, size_z, x0, y0, z0, x1, y1, z1):
    """Whether both (fractional, cell unit) endpoints may be raytraced.

    The reference only rejects coordinates >= size. A coordinate <= -1 or NaN
    would make its unsigned casts undefined, so it is rejected too; values in
    (-1, 0) truncate to cell 0 exactly as in C.
    """
    if x0 >= size_x or y0 >= size_y or z0 >= size_z:
        return False
    if x1 >= size_x or y1 >= size_y or z1 >= size_z:
        return False
    if not (x0 > -1.0 and y0 > -1.0 and z0 > -1.0 and x1 > -1.0 and y1 > -1.0 and z1 > -1.0):
        return False
    return True


@numba.njit(cache=True, nogil=True)
def _column_to_map(data, costmap, offset, unknown_threshold, mark_threshold, free_cost, unknown_cost):
    # clearVoxelLineInMap's 2D update of one column: free or unknown unless too many voxels are marked
    col = np.int64(data[offset])
    marked_bits = col >> 16
    unknown_bits = (col >> 16) ^ (col & _LOW16)
    if bits_below_threshold(marked_bits, mark_threshold):
        if bits_below_threshold(unknown_bits, unknown_threshold):
            costmap[offset] = free_cost
        else:
            costmap[offset] = unknown_cost


@numba.njit(cache=True, nogil=True)
def _visit(action, data, costmap, offset, z_mask, unknown_threshold, mark_threshold, free_cost, unknown_cost,
           seen, crossed, n_crossed):
    col = np.int64(data[offset])
    if action == ACTION_MARK:
        data[offset] = col | z_mask
        return n_crossed
    data[offset] = col & ~z_mask
    if action == ACTION_CLEAR_IN_MAP:
        _column_to_map(data, costmap, offset, unknown_threshold, mark_threshold, free_cost, unknown_cost)
    elif action == ACTION_CLEAR_DEFERRED and seen[offset] == 0:
        seen[offset] = 1
        crossed[n_crossed] = offset
        n_crossed += 1
    return n_crossed


@numba.njit(cache=True, nogil=True, error_model="numpy")
def raytrace_line(data, costmap, size_x, x0, y0, z0, x1, y1, z1, max_length, action,
                  unknown_threshold, mark_threshold, free_cost, unknown_cost, min_length=0):
    """Walk the 3D Bresenham line (see _walk_line) with ACTION_MARK, ACTION_CLEAR
    or ACTION_CLEAR_IN_MAP."""
    _walk_line(data, costmap, size_x, x0, y0, z0, x1, y1, z1, max_length, action, unknown_threshold,
               mark_threshold, free_cost, unknown_cost, min_length, np.zeros(0, dtype=np.uint8),
               np.zeros(0, dtype=np.int64), np.int64(0), np.zeros(0, dtype=np.int32))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _walk_line(data, costmap, size_x, x0, y0, z0, x1, y1, z1, max_length, action,
               unknown_threshold, mark_threshold, free_cost, unknown_cost, min_length, seen, crossed, n_crossed,
               done):
    """Walk the 3D Bresenham line from cell (x0, y0, z0) to (x1, y1, z1)
    (fractional cell coordinates, already checked with `line_in_grid`) and
    apply `action` to every voxel on it, the start and the last one included.

    max_length (cells) shortens the walk along the dominant axis to
    trunc(min(1, max_length / euclidean length) * steps). For
    ACTION_CLEAR_IN_MAP each visited column updates `costmap`: when it has at
    most `mark_threshold` marked voxels its cell becomes `free_cost` if it has
    at most `unknown_threshold` unknown voxels, else `unknown_cost`. For the
    other actions `costmap` is not touched (pass an empty uint8 array).

    min_length (cells, Nav2's raytrace_min_range): a line whose truncated
    length is below it visits nothing; otherwise the walk starts min_length
    cells along the line (the cut to max_length still measured on the whole
    line). 0 leaves the line as it is.

    ACTION_CLEAR_DEFERRED appends each column first crossed (seen[offset]
    still 0) to `crossed` from index n_crossed on; returns the new count
    (the other actions return n_crossed unchanged).

    done: empty, or a table of size_x * size_y * 16 entries for a batch of
    lines that all start at (x0, y0, z0) with min_length 0. The walk is set
    by the start cell, the end cell and the step count alone, and every
    action gives the same voxels the same result when applied again; so a
    line whose end voxel's entry holds its step count + 1 is skipped, and
    otherwise its entry is set to that.
    """
    dist = math.sqrt((x0 - x1) * (x0 - x1) + (y0 - y1) * (y0 - y1) + (z0 - z1) * (z0 - z1))
    if min_length > 0:
        if np.int64(dist) < min_length:
            return n_crossed
        # dist >= min_length >= 1 here
        x0 = x0 + (x1 - x0) / dist * min_length
        y0 = y0 + (y1 - y0) / dist * min_length
        z0 = z0 + (z1 - z0) / dist * min_length
    # Endpoints truncate toward zero, as C's int() does.
    ix0 = np.int64(x0)
    iy0 = np.int64(y0)
    iz0 = np.int64(z0)
    dx = np.int64(x1) - ix0
    dy = np.int64(y1) - iy0
    dz = np.int64(z1) - iz0
    abs_dx = abs(dx)
    abs_dy = abs(dy)
    abs_dz = abs(dz)

    # The reference's sign(): zero counts as negative (harmless: no step is
    # ever taken along an axis with no extent).
    step_x = np.int64(1) if dx > 0 else np.int64(-1)
    step_y = (np.int64(1) if dy > 0 else np.int64(-1)) * size_x
    step_z = np.int64(1) if dz > 0 else np.int64(-1)

    z_mask = ((np.int64(1) << 16) | np.int64(1)) << iz0
    offset = iy0 * size_x + ix0

    scale = _cmin(1.0, np.float64(max_length) / dist)

    # Choose the dominant axis: x on ties with either, then y over z.
    if abs_dx >= max(abs_dy, abs_dz):
        axis = 0
        abs_da = abs_dx
        abs_db = abs_dy
        abs_dc = abs_dz
    elif abs_dy >= abs_dz:
        axis = 1
        abs_da = abs_dy
        abs_db = abs_dx
        abs_dc = abs_dz
    else:
        axis = 2
        abs_da = abs_dz
        abs_db = abs_dx
        abs_dc = abs_dy
    error_b = abs_da // 2
    error_c = abs_da // 2

    # (unsigned int)(scale * abs_da), then capped at abs_da.
    scaled = scale * abs_da
    steps = np.int64(scaled) if scaled < 4294967296.0 else np.int64(UINT_MAX)
    if steps > abs_da:
        steps = abs_da
    if done.shape[0] != 0:
        end_voxel = ((np.int64(y1) * size_x + np.int64(x1)) << 4) | np.int64(z1)
        if done[end_voxel] == steps + 1:
            return n_crossed
        done[end_voxel] = steps + 1

    for _ in range(steps):
        n_crossed = _visit(action, data, costmap, offset, z_mask, unknown_threshold, mark_threshold, free_cost,
                           unknown_cost, seen, crossed, n_crossed)
        error_b += abs_db
        error_c += abs_dc
        if axis == 0:
            offset += step_x
            if error_b >= abs_da:
                offset += step_y
                error_b -= abs_da
            if error_c >= abs_da:
                z_mask = z_mask << 1 if step_z > 0 else z_mask >> 1
                error_c -= abs_da
        elif axis == 1:
            offset += step_y
            if error_b >= abs_da:
                offset += step_x
                error_b -= abs_da
            if error_c >= abs_da:
                z_mask = z_mask << 1 if step_z > 0 else z_mask >> 1
                error_c -= abs_da
        else:
            z_mask = z_mask << 1 if step_z > 0 else z_mask >> 1
            if error_b >= abs_da:
                offset += step_x
                error_b -= abs_da
            if error_c >= abs_da:
                offset += step_y
                error_c -= abs_da
    return _visit(action, data, costmap, offset, z_mask, unknown_threshold, mark_threshold, free_cost,
                  unknown_cost, seen, crossed, n_crossed)


# --------------------------------------------------------------------------
# the voxel layer's passes over one observation


@numba.njit(cache=True, nogil=True, error_model="numpy")
def world_to_map_3d(wx, wy, wz, origin_x, origin_y, origin_z, resolution, z_resolution,
                    size_x, size_y, size_z):
    """World metres -> integer voxel (mx, my, mz, valid), as the voxel layer's
    worldToMap3D: below the origin on any axis, or at/after the size, is invalid."""
    if wx < origin_x or wy < origin_y or wz < origin_z:
        return 0, 0, 0, False
    fx = (wx - origin_x) / resolution
    fy = (wy - origin_y) / resolution
    fz = (wz - origin_z) / z_resolution
    # trunc(f) < size  <=>  f < size for f >= 0; comparing first also keeps
    # huge values and NaN away from the integer cast.
    if fx < size_x and fy < size_y and fz < size_z:
        return np.int64(fx), np.int64(fy), np.int64(fz), True
    return 0, 0, 0, False


@numba.njit(cache=True, nogil=True, error_model="numpy")
def world_to_map_3d_float(wx, wy, wz, origin_x, origin_y, origin_z, resolution, z_resolution,
                          size_x, size_y, size_z):
    """World metres -> fractional voxel coordinates (mx, my, mz, valid), as the
    voxel layer's worldToMap3DFloat."""
    if wx < origin_x or wy < origin_y or wz < origin_z:
        return 0.0, 0.0, 0.0, False
    fx = (wx - origin_x) / resolution
    fy = (wy - origin_y) / resolution
    fz = (wz - origin_z) / z_resolution
    if fx < size_x and fy < size_y and fz < size_z:
        return fx, fy, fz, True
    return 0.0, 0.0, 0.0, False


@numba.njit(cache=True, nogil=True, error_model="numpy")
def mark_observation(data, costmap, size_x, size_y, size_z, cloud, ox, oy, oz,
                     sq_obstacle_range, max_obstacle_height, origin_x, origin_y, origin_z,
                     resolution, z_resolution, mark_threshold, lethal_cost,
                     min_x, min_y, max_x, max_y, sq_obstacle_min_range=0.0):
    """Mark one observation's points (cloud: (N, 3) float32, metres, global
    frame) into the voxel grid, in order, as VoxelLayer::updateBounds does.

    A point is skipped when z > max_obstacle_height or its squared distance to
    the sensor origin (ox, oy, oz) is >= sq_obstacle_range or (Nav2's
    obstacle_min_range) < sq_obstacle_min_range, or it is outside
    the grid; a point below origin_z is marked in the bottom voxel. When the
    column then has more than `mark_threshold` marked voxels the 2D cell gets
    `lethal_cost` and the bounds grow to the point. Returns the new
    (min_x, min_y, max_x, max_y).
    """
    for i in range(cloud.shape[0]):
        # the float32 coordinates widen to double, as in the C++ comparisons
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
        wz = origin_z if pz < origin_z else pz
        mx, my, mz, ok = world_to_map_3d(px, py, wz, origin_x, origin_y, origin_z, resolution,
                                         z_resolution, size_x, size_y, size_z)
        if not ok:
            continue
        if mark_voxel_in_map(data, size_x, size_y, size_z, mx, my, mz, mark_threshold):
            costmap[my * size_x + mx] = lethal_cost
            min_x = _cmin(px, min_x)
            min_y = _cmin(py, min_y)
            max_x = _cmax(px, max_x)
            max_y = _cmax(py, max_y)
    return min_x, min_y, max_x, max_y


@numba.njit(cache=True, nogil=True, error_model="numpy")
def clear_observation(data, costmap, size_x, size_y, size_z, cloud, ox, oy, oz,
                      origin_x, origin_y, origin_z, resolution, z_resolution,
                      map_end_x, map_end_y, max_obstacle_height, unknown_threshold, mark_threshold,
                      free_cost, unknown_cost, raytrace_range, cell_raytrace_range,
                      min_x, min_y, max_x, max_y, endpoints, cell_raytrace_min_range=0, raytrace_min_range=0.0):
    """Clear the voxels between the sensor origin (ox, oy, oz) and each point
    of one observation (cloud: (N, 3) float32, metres, global frame), as
    VoxelLayer::raytraceFreespace does.

    The sensor origin must already be inside the grid. Each ray stops two
    cells short of its point, is clipped to [origin_z, max_obstacle_height -
    0.01] in z and to the map's x / y extent (map_end_x / map_end_y: the
    origin plus getSizeInMeters, which is half a cell short of the edge), and
    is traced with
    ACTION_CLEAR_IN_MAP limited to `cell_raytrace_range` cells; the bounds grow
    to the ray end capped at `raytrace_range` metres (updateRaytraceBounds).
    Nav2's raytrace_min_range: each line starts cell_raytrace_min_range
    cells along (see raytrace_line), and a ray shorter than
    raytrace_min_range metres in x / y does not grow the bounds.
    `endpoints` ((N, 3) float64) receives the clipped end of every ray traced.
    Returns (min_x, min_y, max_x, max_y, rays traced).
    """
    sensor_x, sensor_y, sensor_z, ok = world_to_map_3d_float(
        ox, oy, oz, origin_x, origin_y, origin_z, resolution, z_resolution, size_x, size_y, size_z)
    if not ok:
        return min_x, min_y, max_x, max_y, 0
    traced = 0
    # A column's 2D cell depends only on the column's state after its last
    # clearing, and clearing only removes bits: setting each crossed column's
    # cell once, after every ray, gives what setting it at every voxel gives.
    seen = np.zeros(size_x * size_y, dtype=np.uint8)
    crossed = np.empty(size_x * size_y, dtype=np.int64)
    # int64, not the literal 0: a literal would compile _walk_line and _visit twice
    n_crossed = np.int64(0)
    # A dense cloud sends many rays to one end voxel, and each such ray walks
    # the voxels the first one did (see _walk_line's `done`): with more points
    # than a quarter of the voxels, remember the walks made. Lines that start
    # min_length along differ ray by ray, so not with raytrace_min_range.
    n_voxels = size_x * size_y * 16
    dedupe = cell_raytrace_min_range <= 0 and cloud.shape[0] * 4 >= n_voxels
    done = np.zeros(n_voxels if dedupe else 0, dtype=np.int32)
    for i in range(cloud.shape[0]):
        wpx = np.float64(cloud[i, 0])
        wpy = np.float64(cloud[i, 1])
        wpz = np.float64(cloud[i, 2])

        distance = math.sqrt((wpx - ox) * (wpx - ox) + (wpy - oy) * (wpy - oy) + (wpz - oz) * (wpz - oz))
        scaling_fact = _cmax(_cmin(1.0, (distance - 2 * resolution) / distance), 0.0)
        wpx = scaling_fact * (wpx - ox) + ox
        wpy = scaling_fact * (wpy - oy) + oy
        wpz = scaling_fact * (wpz - oz) + oz

        a = wpx - ox
        b = wpy - oy
        c = wpz - oz
        t = 1.0
        if wpz > max_obstacle_height:
            t = _cmax(0.0, _cmin(t, (max_obstacle_height - 0.01 - oz) / c))
        elif wpz < origin_z:
            t = _cmin(t, (origin_z - oz) / c)
        if wpx < origin_x:
            t = _cmin(t, (origin_x - ox) / a)
        if wpy < origin_y:
            t = _cmin(t, (origin_y - oy) / b)
        if wpx > map_end_x:
            t = _cmin(t, (map_end_x - ox) / a)
        if wpy > map_end_y:
            t = _cmin(t, (map_end_y - oy) / b)

        wpx = ox + a * t
        wpy = oy + b * t
        wpz = oz + c * t

        point_x, point_y, point_z, inside = world_to_map_3d_float(
            wpx, wpy, wpz, origin_x, origin_y, origin_z, resolution, z_resolution, size_x, size_y, size_z)
        if not inside:
            continue
        if line_in_grid(size_x, size_y, size_z, sensor_x, sensor_y, sensor_z, point_x, point_y, point_z):
            n_crossed = _walk_line(data, costmap, size_x, sensor_x, sensor_y, sensor_z, point_x, point_y, point_z,
                                   cell_raytrace_range, ACTION_CLEAR_DEFERRED, unknown_threshold, mark_threshold,
                                   free_cost, unknown_cost, cell_raytrace_min_range, seen, crossed, n_crossed, done)

        # updateRaytraceBounds: the ray's end, no further than raytrace_range.
        dx = wpx - ox
        dy = wpy - oy
        full_distance = math.hypot(dx, dy)
        if not full_distance < raytrace_min_range:
            scale = _cmin(1.0, raytrace_range / full_distance)
            ex = ox + dx * scale
            ey = oy + dy * scale
            min_x = _cmin(ex, min_x)
            min_y = _cmin(ey, min_y)
            max_x = _cmax(ex, max_x)
            max_y = _cmax(ey, max_y)

        endpoints[traced, 0] = wpx
        endpoints[traced, 1] = wpy
        endpoints[traced, 2] = wpz
        traced += 1
    for k in range(n_crossed):
        _column_to_map(data, costmap, crossed[k], unknown_threshold, mark_threshold, free_cost, unknown_cost)
    return min_x, min_y, max_x, max_y, traced
