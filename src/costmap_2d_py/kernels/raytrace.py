"""The one 2D Bresenham raytrace (Costmap2D::raytraceLine / bresenham2D), as numba kernels.

Every cell a ray touches is visited as a flat index (my * size_x + mx) of a
grid `size_x` cells wide. The rules are the reference's:

- the dominant axis is x when |dx| >= |dy|, its error term starts at
  |d_dominant| / 2 (integer division);
- a ray is cut to `max_length` cells by scaling the dominant span:
  scale = min(1, max_length / hypot(dx, dy)) (1 for a zero-length ray) and
  end = min((unsigned) (scale * |d_dominant|), |d_dominant|);
- `end` steps are taken, visiting the cell before each step, and then the
  cell reached is visited too, so a ray visits end + 1 cells.

Coordinates and indices follow the C++ unsigned int arithmetic (modulo
2**32): differences are wrapped to signed 32-bit, a negative step is -1 or
-size_x. For rays whose ends lie inside the grid this is ordinary integer
arithmetic. Kernels that write into a grid skip indices outside it (the C++
would write out of bounds).

Other kernels may call these functions (they are all njit).
"""

import math

import numba
import numpy as np

UINT_MAX = 4294967295
# A module constant passed to another kernel is typed as its literal value,
# and each literal signature is one more compile at a cold start: callers
# pass np.int64(UINT_MAX) (and np.int64 of other constants) instead.
_MASK32 = 0xFFFFFFFF
_TWO_POW_31 = 2147483648
_TWO_POW_32 = 4294967296


@numba.njit(cache=True, nogil=True)
def _signed32(value):
    value = value & _MASK32
    if value >= _TWO_POW_31:
        value -= _TWO_POW_32
    return value


@numba.njit(cache=True, nogil=True)
def _unsigned_args(size_x, x0, y0, x1, y1, max_length):
    """The ray's arguments as the C++ unsigned ints (int64 holding 32 bits)."""
    return (np.int64(size_x), np.int64(x0) & _MASK32, np.int64(y0) & _MASK32, np.int64(x1) & _MASK32,
            np.int64(y1) & _MASK32, np.int64(max_length) & _MASK32)


@numba.njit(cache=True, nogil=True)
def line_setup(size_x, x0, y0, x1, y1, max_length):
    """The Bresenham state for the ray (x0, y0) -> (x1, y1), cut to max_length cells.

    Returns (abs_da, abs_db, error_b, offset_a, offset_b, offset, end): the
    dominant and minor spans, the initial error, the index steps along the
    dominant and minor axes, the start index and the number of steps.
    """
    size_x, x0, y0, x1, y1, max_length = _unsigned_args(size_x, x0, y0, x1, y1, max_length)

    dx = _signed32(x1 - x0)
    dy = _signed32(y1 - y0)
    return _line_setup_scaled(size_x, x0, y0, dx, dy, max_length, math.hypot(float(dx), float(dy)))


@numba.njit(cache=True, nogil=True)
def _line_setup_scaled(size_x, x0, y0, dx, dy, max_length, dist):
    """line_setup from the start (x0, y0) and the span (dx, dy) to the end,
    the cut to max_length cells measured against `dist` (Nav2 measures it
    on the whole ray when the start has moved for a min_length)."""
    abs_dx = abs(dx)
    abs_dy = abs(dy)
    # sign() in the reference maps 0 to -1
    offset_dx = np.int64(1) if dx > 0 else np.int64(-1)
    offset_dy = size_x if dy > 0 else -size_x
    offset = (y0 * size_x + x0) & _MASK32

    scale = 1.0
    if dist != 0.0:
        scale = min(1.0, float(max_length) / dist)

    if abs_dx >= abs_dy:
        abs_da, abs_db = abs_dx, abs_dy
        offset_a, offset_b = offset_dx, offset_dy
    else:
        abs_da, abs_db = abs_dy, abs_dx
        offset_a, offset_b = offset_dy, offset_dx
    error_b = abs_da // 2
    scaled = np.int64(scale * float(abs_da))
    end = min(scaled, abs_da)
    return abs_da, abs_db, error_b, offset_a, offset_b, offset, end


@numba.njit(cache=True, nogil=True)
def line_cell_count(x0, y0, x1, y1, max_length):
    """How many cells the ray visits (end + 1); independent of the grid width."""
    _, _, _, _, _, _, end = line_setup(np.int64(1), x0, y0, x1, y1, max_length)
    return end + 1


@numba.njit(cache=True, nogil=True)
def raytrace_line_cells(size_x, x0, y0, x1, y1, max_length, out_indices, n):
    """Append the flat indices the ray visits to out_indices[n:], in order.

    out_indices: int64 array with room for line_cell_count(...) more entries.
    Returns the new fill count.
    """
    abs_da, abs_db, error_b, offset_a, offset_b, offset, end = line_setup(size_x, x0, y0, x1, y1, max_length)
    for _ in range(end):
        out_indices[n] = offset
        n += 1
        offset = (offset + offset_a) & _MASK32
        error_b += abs_db
        if error_b >= abs_da:
            offset = (offset + offset_b) & _MASK32
            error_b -= abs_da
    out_indices[n] = offset
    return n + 1


@numba.njit(cache=True, nogil=True)
def raytrace_line_set(flat_map, size_x, x0, y0, x1, y1, max_length, value):
    """Write `value` into every cell of flat_map the ray visits (MarkCell)."""
    abs_da, abs_db, error_b, offset_a, offset_b, offset, end = line_setup(size_x, x0, y0, x1, y1, max_length)
    _walk_set(flat_map, abs_da, abs_db, error_b, offset_a, offset_b, offset, end, value)


@numba.njit(cache=True, nogil=True)
def raytrace_line_set_min(flat_map, size_x, x0, y0, x1, y1, max_length, min_length, value):
    """raytrace_line_set with Nav2's min_length (cells): a ray shorter than
    min_length (hypot of the cell span) writes nothing; otherwise the start
    moves min_length cells along the ray, (unsigned) (x0 + dx / dist *
    min_length), and the walk from there is cut to max_length cells scaled
    on the whole ray. min_length 0 is raytrace_line_set exactly."""
    if min_length == 0:
        raytrace_line_set(flat_map, size_x, x0, y0, x1, y1, max_length, value)
        return
    size_x, x0, y0, x1, y1, max_length = _unsigned_args(size_x, x0, y0, x1, y1, max_length)
    dx_full = _signed32(x1 - x0)
    dy_full = _signed32(y1 - y0)
    dist = math.hypot(float(dx_full), float(dy_full))
    if dist < float(min_length):
        return
    # dist >= min_length > 0 here; the moved start lies between the ends
    start_x = np.int64(float(x0) + float(dx_full) / dist * float(min_length)) & _MASK32
    start_y = np.int64(float(y0) + float(dy_full) / dist * float(min_length)) & _MASK32
    abs_da, abs_db, error_b, offset_a, offset_b, offset, end = _line_setup_scaled(
        size_x, start_x, start_y, _signed32(x1 - start_x), _signed32(y1 - start_y), max_length, dist)
    _walk_set(flat_map, abs_da, abs_db, error_b, offset_a, offset_b, offset, end, value)


@numba.njit(cache=True, nogil=True)
def _walk_set(flat_map, abs_da, abs_db, error_b, offset_a, offset_b, offset, end, value):
    length = flat_map.shape[0]
    for _ in range(end):
        if offset < length:
            flat_map[offset] = value
        offset = (offset + offset_a) & _MASK32
        error_b += abs_db
        if error_b >= abs_da:
            offset = (offset + offset_b) & _MASK32
            error_b -= abs_da
    if offset < length:
        flat_map[offset] = value


@numba.njit(cache=True, nogil=True)
def raytrace_lines_set(flat_map, size_x, x0, y0, x1s, y1s, max_length, value):
    """raytrace_line_set for many rays from one origin, in array order.

    x1s, y1s: integer arrays of the same length (end cells).
    """
    for k in range(x1s.shape[0]):
        raytrace_line_set(flat_map, size_x, x0, y0, x1s[k], y1s[k], max_length, value)


@numba.njit(cache=True, nogil=True)
def raytrace_line(size_x, x0, y0, x1, y1, max_length):
    """The flat indices the ray visits, as a new int64 array."""
    out = np.empty(line_cell_count(x0, y0, x1, y1, max_length), dtype=np.int64)
    raytrace_line_cells(size_x, x0, y0, x1, y1, max_length, out, np.int64(0))
    return out
