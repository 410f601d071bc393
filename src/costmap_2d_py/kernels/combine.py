"""Kernels that merge a layer's private grid into the master grid over a window.

All take the flat uint8 arrays of two grids of the same size, the row span
(size_x) and the half-open window [min_i, max_i) x [min_j, max_j) in cells.
The caller clamps the window to the grid.
"""

import numba

from ..cost_values import INSCRIBED_INFLATED_OBSTACLE, NO_INFORMATION


@numba.njit(cache=True, nogil=True)
def update_with_max(master, layer, span, min_i, min_j, max_i, max_j):
    """master = max(master, layer) where layer knows the cell; unknown in master
    is always replaced by a known layer value."""
    for j in range(min_j, max_j):
        it = j * span + min_i
        for _ in range(min_i, max_i):
            value = layer[it]
            if value != NO_INFORMATION:
                old = master[it]
                if old == NO_INFORMATION or old < value:
                    master[it] = value
            it += 1


@numba.njit(cache=True, nogil=True)
def update_with_true_overwrite(master, layer, span, min_i, min_j, max_i, max_j):
    """master = layer, unknown included."""
    for j in range(min_j, max_j):
        start = j * span
        master[start + min_i:start + max_i] = layer[start + min_i:start + max_i]


@numba.njit(cache=True, nogil=True)
def update_with_overwrite(master, layer, span, min_i, min_j, max_i, max_j):
    """master = layer wherever the layer knows the cell."""
    for j in range(min_j, max_j):
        it = j * span + min_i
        for _ in range(min_i, max_i):
            value = layer[it]
            if value != NO_INFORMATION:
                master[it] = value
            it += 1


@numba.njit(cache=True, nogil=True)
def update_with_addition(master, layer, span, min_i, min_j, max_i, max_j):
    """master += layer, saturating one below INSCRIBED_INFLATED_OBSTACLE; an
    unknown master cell takes the layer's value as it is."""
    for j in range(min_j, max_j):
        it = j * span + min_i
        for _ in range(min_i, max_i):
            value = layer[it]
            if value != NO_INFORMATION:
                old = master[it]
                if old == NO_INFORMATION:
                    master[it] = value
                else:
                    total = numba.int32(old) + numba.int32(value)
                    if total >= INSCRIBED_INFLATED_OBSTACLE:
                        master[it] = INSCRIBED_INFLATED_OBSTACLE - 1
                    else:
                        master[it] = total
            it += 1
