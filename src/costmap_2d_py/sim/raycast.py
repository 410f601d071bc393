"""Ray casting for the simulated robot's sensors: rays against a 2.5D height grid with a floor, as numba kernels.

The world is a grid of columns: cell (ix, iy) of a float32 (size_y, size_x)
array holds the height in metres of a solid column standing on the floor
z = 0 (0 = nothing there). A ray walks the cells it crosses in order
(Amanatides & Woo's traversal, exact to the cell boundaries) and stops at
the first of: the side of a column whose top is above the ray's height where
it enters the cell, the top of a column it comes down on, the floor, or its
maximum length. Out of the grid nothing is hit.
"""

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def raycast_one(heights, origin_x, origin_y, resolution, max_height, ox, oy, oz, dx, dy, dz, max_range):
    """Distance in metres along the unit direction (dx, dy, dz) from
    (ox, oy, oz) to the first surface, or inf when nothing is hit within
    max_range (or the ray starts outside the grid)."""
    size_y, size_x = heights.shape
    gx = (ox - origin_x) / resolution
    gy = (oy - origin_y) / resolution
    ix = int(math.floor(gx))
    iy = int(math.floor(gy))
    if ix < 0 or iy < 0 or ix >= size_x or iy >= size_y:
        return np.inf

    inf = np.inf
    # The next cell boundary on each axis, as a grid line index; its distance
    # is recomputed from the index at every step, so no error accumulates.
    step_x = 1 if dx > 0.0 else (-1 if dx < 0.0 else 0)
    step_y = 1 if dy > 0.0 else (-1 if dy < 0.0 else 0)
    line_x = ix + 1 if step_x > 0 else ix
    line_y = iy + 1 if step_y > 0 else iy
    t_max_x = (line_x - gx) * resolution / dx if step_x != 0 else inf
    t_max_y = (line_y - gy) * resolution / dy if step_y != 0 else inf

    t_floor = -oz / dz if dz < 0.0 else inf
    t_enter = 0.0
    while True:
        t_exit = min(t_max_x, t_max_y)
        height = heights[iy, ix]
        hit = inf
        if height > 0.0:
            z_enter = oz + dz * t_enter
            if z_enter <= height:
                hit = t_enter
            elif dz < 0.0:
                t_top = (height - oz) / dz
                if t_top <= t_exit:
                    hit = t_top
        if hit == inf and t_floor <= t_exit:
            hit = max(t_floor, t_enter)
        if hit != inf:
            return hit if hit <= max_range else inf
        if t_exit > max_range:
            return inf
        if dz >= 0.0 and oz + dz * t_exit > max_height:
            return inf  # climbing above every column: nothing left to hit
        if t_max_x < t_max_y:
            ix += step_x
            line_x += step_x
            t_enter = t_max_x
            t_max_x = (line_x - gx) * resolution / dx
        else:
            iy += step_y
            line_y += step_y
            t_enter = t_max_y
            t_max_y = (line_y - gy) * resolution / dy
        if ix < 0 or iy < 0 or ix >= size_x or iy >= size_y:
            return inf


@numba.njit(cache=True, nogil=True)
def raycast(heights, origin_x, origin_y, resolution, ox, oy, oz, directions, max_range, ranges):
    """raycast_one for every row of directions ((N, 3) float64 unit vectors)
    from the one origin; writes ranges ((N,) float64, inf = no hit)."""
    max_height = 0.0
    for value in heights.ravel():
        if value > max_height:
            max_height = value
    for i in range(directions.shape[0]):
        ranges[i] = raycast_one(heights, origin_x, origin_y, resolution, max_height, ox, oy, oz,
                                directions[i, 0], directions[i, 1], directions[i, 2], max_range)


@numba.njit(cache=True, nogil=True)
def polygon_clearance(heights, origin_x, origin_y, resolution, polygon, max_distance):
    """Distance in metres from a closed polygon ((N, 2) float64, N >= 3) to the
    nearest cell centre of a column (height > 0): 0 when a centre lies inside
    it, max_distance when none is within max_distance."""
    size_y, size_x = heights.shape
    n = polygon.shape[0]
    low_x, high_x = polygon[:, 0].min() - max_distance, polygon[:, 0].max() + max_distance
    low_y, high_y = polygon[:, 1].min() - max_distance, polygon[:, 1].max() + max_distance
    x0 = max(0, int(math.floor((low_x - origin_x) / resolution)))
    x1 = min(size_x - 1, int(math.floor((high_x - origin_x) / resolution)))
    y0 = max(0, int(math.floor((low_y - origin_y) / resolution)))
    y1 = min(size_y - 1, int(math.floor((high_y - origin_y) / resolution)))
    best = max_distance
    for iy in range(y0, y1 + 1):
        py = origin_y + (iy + 0.5) * resolution
        for ix in range(x0, x1 + 1):
            if heights[iy, ix] <= 0.0:
                continue
            px = origin_x + (ix + 0.5) * resolution
            inside = False
            nearest = np.inf
            for i in range(n):
                ax, ay = polygon[i, 0], polygon[i, 1]
                bx, by = polygon[(i + 1) % n, 0], polygon[(i + 1) % n, 1]
                if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                    inside = not inside
                ex, ey = bx - ax, by - ay
                length_sq = ex * ex + ey * ey
                f = 0.0 if length_sq == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / length_sq))
                d = math.hypot(px - (ax + f * ex), py - (ay + f * ey))
                if d < nearest:
                    nearest = d
            if inside:
                return 0.0
            if nearest < best:
                best = nearest
    return best
