"""Costmap filter kernels: a filter mask's values written into a window of the master grid (Nav2's KeepoutFilter::process).

The mask is sampled at the centre of every master cell of the window
(Costmap2D::mapToWorld), taken into the mask's frame with the 2D part of a
tf2 transform when the frames differ, and looked up with
Costmap2D::worldToMap's rules (kernels.obstacle's world-to-map).
"""

import numba

from costmap_2d_py.cost_values import NO_INFORMATION
from costmap_2d_py.kernels.obstacle import _world_to_map


@numba.njit(cache=True, nogil=True, error_model="numpy")
def apply_keepout(master, master_origin_x, master_origin_y, master_resolution,
                  mask_costs, mask_origin_x, mask_origin_y, mask_resolution,
                  min_i, min_j, max_i, max_j, transformed, r00, r01, r02, t0, r10, r11, r12, t1):
    """Raise master cells of [min_i, max_i) x [min_j, max_j) to the mask's cost.

    master: (size_y, size_x) uint8, changed in place; mask_costs: the mask
    as costs, (mask_size_y, mask_size_x) uint8. A master cell whose centre
    falls on a known mask cell (not NO_INFORMATION) takes that cost when it
    is larger, or when the master cell is NO_INFORMATION. With `transformed`
    the centre (x, y, 0) goes through the rotation rows (r00, r01, r02),
    (r10, r11, r12) and translation (t0, t1) first. Returns how many cells
    were written.
    """
    mask_size_y, mask_size_x = mask_costs.shape
    written = 0
    for i in range(min_i, max_i):
        for j in range(min_j, max_j):
            old = master[j, i]
            wx = master_origin_x + (i + 0.5) * master_resolution
            wy = master_origin_y + (j + 0.5) * master_resolution
            if transformed:
                px = (r00 * wx + r01 * wy + r02 * 0.0) + t0
                py = (r10 * wx + r11 * wy + r12 * 0.0) + t1
                wx = px
                wy = py
            ok, mx, my = _world_to_map(wx, wy, mask_origin_x, mask_origin_y, mask_resolution,
                                       mask_size_x, mask_size_y)
            if not ok:
                continue
            value = mask_costs[my, mx]
            if value == NO_INFORMATION:
                continue
            if value > old or old == NO_INFORMATION:
                master[j, i] = value
                written += 1
    return written
