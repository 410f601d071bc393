"""Cost -> occupancy translation kernel: one 256-entry table lookup per cell into a caller's int8 buffer.

numpy's take / fancy indexing with a uint8 index first widens the index to
intp (8 bytes a cell: 128 MB for a 4000 x 4000 grid); this reads the costs
as they are. Serial on purpose: the loop is bound by memory, and a parallel
version measured no faster on this 2-core machine.
"""

import numba


@numba.njit(cache=True, nogil=True)
def translate_rows(costs, table, out):
    """out[j, i] = table[costs[j, i]].

    costs: uint8 (h, w), any strides (a window of a grid); table: int8
    (256,); out: int8 (h, w), written in place.
    """
    h, w = costs.shape
    for j in range(h):
        row = costs[j]
        target = out[j]
        for i in range(w):
            target[i] = table[row[i]]
