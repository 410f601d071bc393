"""Cost -> occupancy translation kernel: one 256-entry table lookup per cell into a caller's int8 buffer.

numpy's take / fancy indexing with a uint8 index first widens the index to
intp (8 bytes a cell: 128 MB for a 4000 x 4000 grid); this reads the costs
as they are. Serial on purpose: the loop is bound by memory, and a parallel
version measured no faster on this 2-core machine.
"""

import numba
from numba.core import types


# One signature, given up front: a read-only grid (the replay's char_map_view)
# and a writable one (the node's) take the same compiled code, where numba
# would otherwise compile one specialization for each.
_COSTS = types.Array(types.uint8, 1, "C", readonly=True)
_TABLE = types.Array(types.int8, 1, "C", readonly=True)
_OUT = types.Array(types.int8, 1, "C")
_SIGNATURE = types.void(_COSTS, types.int64, types.int64, types.int64, types.int64, _TABLE, _OUT)


@numba.njit([_SIGNATURE], cache=True, nogil=True)
def translate_window(costs, row_stride, first, height, width, table, out):
    """out[j * width + i] = table[costs[first + j * row_stride + i]].

    costs: uint8, flat (a whole grid, row-major, rows `row_stride` cells
    apart); first: the flat index of the window's first cell; table: int8
    (256,); out: int8, flat (height * width,), written in place. One
    signature for whole grids and windows alike: numba compiles it once.
    """
    for j in range(height):
        # rows as slices: indices from 0 need no wraparound check, which the
        # flat index (first + j * row_stride + i) would cost on every cell
        base = first + j * row_stride
        row = costs[base:base + width]
        target = out[j * width:(j + 1) * width]
        for i in range(width):
            target[i] = table[row[i]]
