"""Polygon rasterisation in map cells (Costmap2D::polygonOutlineCells / convexFillCells).

Cells are (M, 2) int64 arrays of (mx, my). Outlines are traced with the
shared Bresenham kernel, one full-length ray per edge, the closing edge
last, and turned back into cells with the grid width, as the reference does.

The fill reproduces the reference's column walk, quirks included: the
outline is sorted by x with a stable sort (the reference's exchange sort
only swaps strictly greater neighbours, so equal-x cells keep their trace
order); each column then takes the first two cells left as its initial
lowest/highest pair (even when the second belongs to the next column),
widens it with the rest of the column, and adds every cell from the lowest
to the highest y, both included. The result is the sorted outline followed
by the column cells, so outline cells appear twice, as in the C++.
"""

import numba
import numpy as np

from costmap_2d_py.kernels.raytrace import UINT_MAX, line_cell_count, raytrace_line_cells


@numba.njit(cache=True, nogil=True)
def polygon_outline_cells(size_x, polygon_cells):
    """Cells on the outline of a polygon given in map cells, (N, 2) int64 -> (M, 2) int64.

    size_x must be > 0. An empty polygon gives no cells; a single vertex
    gives that cell (the closing ray from it to itself).
    """
    n_vertices = polygon_cells.shape[0]
    if n_vertices == 0:
        return np.zeros((0, 2), dtype=np.int64)
    no_limit = np.int64(UINT_MAX)
    total = 0
    for i in range(n_vertices):
        j = i + 1 if i + 1 < n_vertices else 0
        total += line_cell_count(polygon_cells[i, 0], polygon_cells[i, 1],
                                 polygon_cells[j, 0], polygon_cells[j, 1], no_limit)
    offsets = np.empty(total, dtype=np.int64)
    n = np.int64(0)
    for i in range(n_vertices - 1):
        n = raytrace_line_cells(size_x, polygon_cells[i, 0], polygon_cells[i, 1],
                                polygon_cells[i + 1, 0], polygon_cells[i + 1, 1], no_limit, offsets, n)
    last = n_vertices - 1
    n = raytrace_line_cells(size_x, polygon_cells[last, 0], polygon_cells[last, 1],
                            polygon_cells[0, 0], polygon_cells[0, 1], no_limit, offsets, n)
    cells = np.empty((n, 2), dtype=np.int64)
    width = np.int64(size_x)
    for k in range(n):
        my = offsets[k] // width
        cells[k, 0] = offsets[k] - my * width
        cells[k, 1] = my
    return cells


@numba.njit(cache=True, nogil=True)
def convex_fill_cells(size_x, polygon_cells):
    """Cells filling a convex polygon given in map cells, (N, 2) int64 -> (M, 2) int64.

    Fewer than 3 vertices give no cells. size_x must be > 0.
    """
    if polygon_cells.shape[0] < 3:
        return np.zeros((0, 2), dtype=np.int64)
    outline = polygon_outline_cells(size_x, polygon_cells)
    count = outline.shape[0]
    # the outline sorted by x, ties kept in outline order (a stable sort):
    # a counting sort over the outline's few columns
    low_x = outline[0, 0]
    high_x = outline[0, 0]
    for k in range(1, count):
        if outline[k, 0] < low_x:
            low_x = outline[k, 0]
        elif outline[k, 0] > high_x:
            high_x = outline[k, 0]
    starts = np.zeros(high_x - low_x + 2, dtype=np.int64)
    for k in range(count):
        starts[outline[k, 0] - low_x + 1] += 1
    for c in range(1, starts.shape[0]):
        starts[c] += starts[c - 1]
    ordered = np.empty((count, 2), dtype=np.int64)
    for k in range(count):
        slot = starts[outline[k, 0] - low_x]
        starts[outline[k, 0] - low_x] = slot + 1
        ordered[slot, 0] = outline[k, 0]
        ordered[slot, 1] = outline[k, 1]

    min_x = ordered[0, 0]
    max_x = ordered[count - 1, 0]
    n_columns = max_x - min_x + 1
    column_x = np.empty(n_columns, dtype=np.int64)
    column_lo = np.empty(n_columns, dtype=np.int64)
    column_hi = np.empty(n_columns, dtype=np.int64)
    used = 0
    fill = 0
    i = 0
    for x in range(min_x, max_x + 1):
        if i >= count - 1:
            break
        if ordered[i, 1] < ordered[i + 1, 1]:
            lo = ordered[i, 1]
            hi = ordered[i + 1, 1]
        else:
            lo = ordered[i + 1, 1]
            hi = ordered[i, 1]
        i += 2
        while i < count and ordered[i, 0] == x:
            if ordered[i, 1] < lo:
                lo = ordered[i, 1]
            elif ordered[i, 1] > hi:
                hi = ordered[i, 1]
            i += 1
        column_x[used] = x
        column_lo[used] = lo
        column_hi[used] = hi
        used += 1
        fill += hi - lo + 1

    cells = np.empty((count + fill, 2), dtype=np.int64)
    cells[:count, :] = ordered
    k = count
    for c in range(used):
        for y in range(column_lo[c], column_hi[c] + 1):
            cells[k, 0] = column_x[c]
            cells[k, 1] = y
            k += 1
    return cells


@numba.njit(cache=True, nogil=True, error_model="numpy")
def world_to_map_cells(wx, wy, origin_x, origin_y, resolution, size_x, size_y):
    """Costmap2D.worldToMap for flat float64 arrays of points: (mx, my) int32
    (0 where not valid) and valid bool. Valid when wx >= origin_x, wy >=
    origin_y and (w - origin) / resolution < size on each axis; the cell is
    that quotient truncated."""
    n = wx.shape[0]
    mx = np.zeros(n, dtype=np.int32)
    my = np.zeros(n, dtype=np.int32)
    valid = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        fx = (wx[i] - origin_x) / resolution
        fy = (wy[i] - origin_y) / resolution
        if wx[i] >= origin_x and wy[i] >= origin_y and fx < size_x and fy < size_y:
            valid[i] = True
            mx[i] = np.int32(fx)
            my[i] = np.int32(fy)
    return mx, my, valid


@numba.njit(cache=True, nogil=True)
def place_polygon(x, y, cos_th, sin_th, points):
    """Rotate the (N, 2+) float64 `points` by (cos_th, sin_th) and move them to
    (x, y): (N, 2) float64, in the reference's order of operations
    (x + (px cos - py sin), y + (px sin + py cos)), and the bounds of the
    result (min_x, min_y, max_x, max_y; +/-inf when there are no points)."""
    n = points.shape[0]
    out = np.empty((n, 2), dtype=np.float64)
    min_x = np.inf
    min_y = np.inf
    max_x = -np.inf
    max_y = -np.inf
    for i in range(n):
        px = points[i, 0]
        py = points[i, 1]
        wx = x + (px * cos_th - py * sin_th)
        wy = y + (px * sin_th + py * cos_th)
        out[i, 0] = wx
        out[i, 1] = wy
        min_x = min(min_x, wx)
        min_y = min(min_y, wy)
        max_x = max(max_x, wx)
        max_y = max(max_y, wy)
    return out, min_x, min_y, max_x, max_y


@numba.njit(cache=True, nogil=True, error_model="numpy")
def fill_convex_polygon(char_map, size_x, size_y, origin_x, origin_y, resolution, points, cost):
    """Costmap2D::setConvexPolygonCost in one pass: every vertex of the
    (N, 2+) float64 world `points` to its cell (world_to_map_cells), the
    convex fill of those cells (convex_fill_cells) set to `cost` in the flat
    uint8 `char_map`. Returns False, writing nothing, when a vertex is off
    the grid. size_x must be > 0."""
    n = points.shape[0]
    mx, my, valid = world_to_map_cells(np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1]),
                                       origin_x, origin_y, resolution, size_x, size_y)
    for i in range(n):
        if not valid[i]:
            return False
    if n < 3:
        return True
    cells = np.empty((n, 2), dtype=np.int64)
    for i in range(n):
        cells[i, 0] = mx[i]
        cells[i, 1] = my[i]
    filled = convex_fill_cells(size_x, cells)
    width = np.int64(size_x)
    for k in range(filled.shape[0]):
        char_map[filled[k, 1] * width + filled[k, 0]] = cost
    return True
