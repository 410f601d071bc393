"""Footprint and line costs over a grid (Nav2's FootprintCollisionChecker), as numba kernels.

Lines are walked with the package's one 2D Bresenham (kernels/raytrace.py,
full length): it visits the same cells, in the same order, as Nav2's
nav2_util::LineIterator (dominant axis x when |dx| >= |dy|, error term
starting at half the dominant span, both end cells visited).

The cost rules are Nav2's, order of evaluation included, since it decides
the result when unknown and lethal cells meet:

- a line's cost is the highest cell cost along it; it returns LETHAL_OBSTACLE
  as soon as it meets one (an earlier NO_INFORMATION on that line is then
  forgotten); with `unknown_is_valid` NO_INFORMATION cells are passed over;
- a polygon's cost is the highest of its edges' costs (edge i -> i + 1, the
  closing edge last); it stops after the first edge whose cost is exactly
  LETHAL_OBSTACLE, so NO_INFORMATION (255, above lethal) on an earlier edge
  makes the result 255 even when a later edge is lethal.

Callers validate: every vertex must be a cell of the grid.
"""

import numba
import numpy as np

from costmap_2d_py.cost_values import LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.kernels.raytrace import UINT_MAX, line_setup

_MASK32 = 0xFFFFFFFF


@numba.njit(cache=True, nogil=True)
def line_cost(flat_map, size_x, x0, y0, x1, y1, unknown_is_valid):
    """The cost of the line of cells (x0, y0) -> (x1, y1), both ends included.

    flat_map: uint8 (size_x * size_y,) costs; the ends must be in the grid.
    Returns an int 0..255.
    """
    abs_da, abs_db, error_b, offset_a, offset_b, offset, end = line_setup(size_x, x0, y0, x1, y1, np.int64(UINT_MAX))
    cost = np.int64(0)
    for step in range(end + 1):
        cell = np.int64(flat_map[offset])
        if cell == LETHAL_OBSTACLE:
            return cell
        if not (unknown_is_valid and cell == NO_INFORMATION) and cell > cost:
            cost = cell
        if step == end:
            break
        offset = (offset + offset_a) & _MASK32
        error_b += abs_db
        if error_b >= abs_da:
            offset = (offset + offset_b) & _MASK32
            error_b -= abs_da
    return cost


@numba.njit(cache=True, nogil=True)
def polygon_outline_cost(flat_map, size_x, polygon_cells, unknown_is_valid):
    """The cost of a closed polygon's outline, (N, 2) int64 cells (N >= 1) in the grid.

    One vertex is the line from it to itself (its cell's cost).
    """
    n_vertices = polygon_cells.shape[0]
    cost = np.int64(0)
    for i in range(n_vertices - 1):
        edge = line_cost(flat_map, size_x, polygon_cells[i, 0], polygon_cells[i, 1],
                         polygon_cells[i + 1, 0], polygon_cells[i + 1, 1], unknown_is_valid)
        if edge > cost:
            cost = edge
        if cost == LETHAL_OBSTACLE:
            return cost
    last = n_vertices - 1
    edge = line_cost(flat_map, size_x, polygon_cells[0, 0], polygon_cells[0, 1],
                     polygon_cells[last, 0], polygon_cells[last, 1], unknown_is_valid)
    return max(edge, cost)
