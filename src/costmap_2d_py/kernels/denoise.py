"""Denoise kernels: removing small groups of obstacle cells from a window of the master grid (Nav2's DenoiseLayer).

A cell is an obstacle when its cost is LETHAL_OBSTACLE or
INSCRIBED_INFLATED_OBSTACLE, or NO_INFORMATION when the caller says unknown
counts as an obstacle (Nav2 does so when the master's default value is not
NO_INFORMATION, i.e. unknown space is not tracked). Every other value is
background and is never changed. A removed obstacle cell becomes FREE_SPACE.

Only the window [min_i, max_i) x [min_j, max_j) is looked at: a cell outside
it is background for the neighbourhoods and the groups, as Nav2 wraps the
window alone in an image whose outside reads as zero.
"""

import numba
import numpy as np

from costmap_2d_py.cost_values import FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION


@numba.njit(cache=True, nogil=True)
def _is_obstacle(value, unknown_is_obstacle):
    return (value == LETHAL_OBSTACLE or value == INSCRIBED_INFLATED_OBSTACLE
            or (unknown_is_obstacle and value == NO_INFORMATION))


@numba.njit(cache=True, nogil=True)
def _neighbour_offsets(eight_connected):
    """(row offsets, column offsets) of the 4 or 8 neighbours of a cell."""
    if eight_connected:
        return (np.array([-1, -1, -1, 0, 0, 1, 1, 1], dtype=np.int64),
                np.array([-1, 0, 1, -1, 1, -1, 0, 1], dtype=np.int64))
    return np.array([-1, 0, 0, 1], dtype=np.int64), np.array([0, -1, 1, 0], dtype=np.int64)


@numba.njit(cache=True, nogil=True)
def remove_single_cells(grid, min_i, min_j, max_i, max_j, eight_connected, unknown_is_obstacle):
    """The minimal_group_size 2 pass: free every obstacle cell of the window
    with no obstacle among its 4 (or 8) neighbours inside the window.

    grid: (size_y, size_x) uint8, changed in place. Neighbours are judged on
    the window as it was before the pass. Returns how many cells were freed.
    """
    height = max_j - min_j
    width = max_i - min_i
    keep = np.zeros((height, width), dtype=np.bool_)
    row_offsets, col_offsets = _neighbour_offsets(eight_connected)
    for j in range(height):
        for i in range(width):
            if not _is_obstacle(grid[min_j + j, min_i + i], unknown_is_obstacle):
                continue
            for k in range(row_offsets.shape[0]):
                nj = j + row_offsets[k]
                ni = i + col_offsets[k]
                if nj < 0 or nj >= height or ni < 0 or ni >= width:
                    continue
                if _is_obstacle(grid[min_j + nj, min_i + ni], unknown_is_obstacle):
                    keep[j, i] = True
                    break
    freed = 0
    for j in range(height):
        for i in range(width):
            if not keep[j, i] and _is_obstacle(grid[min_j + j, min_i + i], unknown_is_obstacle):
                grid[min_j + j, min_i + i] = FREE_SPACE
                freed += 1
    return freed


@numba.njit(cache=True, nogil=True)
def remove_small_groups(grid, min_i, min_j, max_i, max_j, eight_connected, unknown_is_obstacle, minimal_group_size):
    """Free every obstacle cell of the window whose connected group (4- or
    8-connected, inside the window) has fewer than minimal_group_size cells.

    grid: (size_y, size_x) uint8, changed in place. Returns how many cells
    were freed.
    """
    height = max_j - min_j
    width = max_i - min_i
    seen = np.zeros((height, width), dtype=np.bool_)
    queue = np.empty(height * width, dtype=np.int64)
    row_offsets, col_offsets = _neighbour_offsets(eight_connected)
    freed = 0
    for start_j in range(height):
        for start_i in range(width):
            if seen[start_j, start_i] or not _is_obstacle(grid[min_j + start_j, min_i + start_i],
                                                          unknown_is_obstacle):
                continue
            # breadth-first flood of one group; queue[0:count] holds its cells
            seen[start_j, start_i] = True
            queue[0] = start_j * width + start_i
            count = 1
            head = 0
            while head < count:
                cell = queue[head]
                head += 1
                j = cell // width
                i = cell - j * width
                for k in range(row_offsets.shape[0]):
                    nj = j + row_offsets[k]
                    ni = i + col_offsets[k]
                    if nj < 0 or nj >= height or ni < 0 or ni >= width or seen[nj, ni]:
                        continue
                    if _is_obstacle(grid[min_j + nj, min_i + ni], unknown_is_obstacle):
                        seen[nj, ni] = True
                        queue[count] = nj * width + ni
                        count += 1
            if count < minimal_group_size:
                for k in range(count):
                    j = queue[k] // width
                    i = queue[k] - j * width
                    grid[min_j + j, min_i + i] = FREE_SPACE
                freed += count
    return freed
