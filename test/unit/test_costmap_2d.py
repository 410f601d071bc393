"""Tests of costmap_2d.py: the grid, world <-> map, windows, polygons, PGM output.

The two CostmapCoordinates tests are the reference's coordinates_test.cpp;
the rest pin the behaviour of costmap_2d.cpp (noetic) that layers rely on.
"""

import math
import os
import struct
import threading

import numpy as np
import pytest

from costmap_2d_py.costmap_2d import Costmap2D, c_int, c_uint, copy_map_region

UINT_MAX = 4294967295


def _ulps(a, b):
    def key(v):
        bits = struct.unpack("<q", struct.pack("<d", v))[0]
        return bits if bits >= 0 else -(bits & 0x7FFFFFFFFFFFFFFF)
    return abs(key(a) - key(b))


def expect_double_eq(actual, expected):
    """gtest's EXPECT_DOUBLE_EQ: equal to within 4 units in the last place."""
    assert _ulps(actual, expected) <= 4, (actual, expected)


def numbered(size_x, size_y, resolution=1.0, origin_x=0.0, origin_y=0.0, default_value=255):
    """A grid whose cell (mx, my) holds (my * size_x + mx) % 250."""
    costmap = Costmap2D(size_x, size_y, resolution, origin_x, origin_y, default_value)
    costmap.costmap[:, :] = (np.arange(size_x * size_y) % 250).reshape(size_y, size_x)
    return costmap


# --------------------------------------------------------------------------
# coordinates_test.cpp


def test_coordinates_test_easy_coordinates_test():
    costmap = Costmap2D(2, 3, 1.0, 0, 0)

    wx, wy = costmap.map_to_world(0, 0)
    expect_double_eq(wx, 0.5)
    expect_double_eq(wy, 0.5)
    wx, wy = costmap.map_to_world(1, 2)
    expect_double_eq(wx, 1.5)
    expect_double_eq(wy, 2.5)

    assert costmap.world_to_map(wx, wy) == (1, 2)
    assert costmap.world_to_map_no_bounds(wx, wy) == (1, 2)

    # invalid coordinate
    wx = 2.5
    assert costmap.world_to_map(wx, wy) is None
    assert costmap.world_to_map_enforce_bounds(wx, wy) == (1, 2)
    assert costmap.world_to_map_no_bounds(wx, wy) == (2, 2)

    # border cases
    for x, expected_mx in ((0.0, 0), (0.25, 0), (0.75, 0), (0.9999, 0),
                           (1.0, 1), (1.25, 1), (1.75, 1), (1.9999, 1)):
        cell = costmap.world_to_map(x, wy)
        assert cell is not None
        assert cell[0] == expected_mx
    assert costmap.world_to_map(2.0, wy) is None
    assert costmap.world_to_map_enforce_bounds(2.0, wy)[0] == 1


def test_coordinates_test_hard_coordinates_test():
    costmap = Costmap2D(2, 3, 0.1, -0.2, 0.2)

    wx, wy = costmap.map_to_world(0, 0)
    expect_double_eq(wx, -0.15)
    expect_double_eq(wy, 0.25)
    wx, wy = costmap.map_to_world(1, 2)
    expect_double_eq(wx, -0.05)
    expect_double_eq(wy, 0.45)

    assert costmap.world_to_map(wx, wy) == (1, 2)
    assert costmap.world_to_map_no_bounds(wx, wy) == (1, 2)

    # invalid coordinate
    wx = 2.5
    assert costmap.world_to_map(wx, wy) is None
    assert costmap.world_to_map_enforce_bounds(wx, wy) == (1, 2)
    assert costmap.world_to_map_no_bounds(wx, wy) == (27, 2)


# --------------------------------------------------------------------------
# geometry and conversions


def test_sizes_and_accessors():
    costmap = Costmap2D(40, 30, 0.05, -1.0, 2.5, 255)
    assert (costmap.get_size_in_cells_x(), costmap.get_size_in_cells_y()) == (40, 30)
    assert costmap.get_size_in_meters_x() == (40 - 1 + 0.5) * 0.05
    assert costmap.get_size_in_meters_y() == (30 - 1 + 0.5) * 0.05
    assert (costmap.get_origin_x(), costmap.get_origin_y(), costmap.get_resolution()) == (-1.0, 2.5, 0.05)
    assert costmap.get_default_value() == 255
    assert costmap.costmap.shape == (30, 40) and costmap.costmap.dtype == np.uint8
    assert costmap.costmap.flags.c_contiguous
    assert np.all(costmap.costmap == 255)
    costmap.set_default_value(7)
    assert costmap.default_value == 7
    # size - 1 is unsigned in the reference: an empty grid wraps round
    assert Costmap2D(0, 0, 0.5).get_size_in_meters_x() == 4294967295.5 * 0.5


def test_index_conversions_and_cell_access():
    costmap = Costmap2D(7, 5, 1.0)
    assert costmap.get_index(3, 2) == 17
    assert costmap.index_to_cells(17) == (3, 2)
    costmap.set_cost(3, 2, 99)
    assert costmap.get_cost(3, 2) == 99
    assert costmap.get_char_map()[17] == 99
    assert costmap.costmap[2, 3] == 99


def test_char_map_views():
    costmap = Costmap2D(4, 3, 1.0)
    flat = costmap.get_char_map()
    assert flat.shape == (12,) and flat.dtype == np.uint8
    flat[5] = 42  # writes through
    assert costmap.get_cost(1, 1) == 42
    view = costmap.char_map_view()
    assert view.shape == (3, 4) and view[1, 1] == 42
    with pytest.raises(ValueError):
        view[0, 0] = 1
    assert costmap.costmap.flags.writeable


def test_world_to_map_truncates_toward_zero_without_bounds():
    costmap = Costmap2D(10, 10, 1.0, 0.0, 0.0)
    # (int)(-0.5) is 0 in C++, not -1
    assert costmap.world_to_map_no_bounds(-0.5, -1.5) == (0, -1)
    assert costmap.world_to_map(-0.5, 0.5) is None
    assert costmap.world_to_map(-0.0, 0.0) == (0, 0)
    assert costmap.world_to_map_enforce_bounds(-100.0, 1e300) == (0, 9)
    assert costmap.world_to_map_enforce_bounds(9.999, 10.0) == (9, 9)
    # overflowing casts give INT_MIN, as on x86
    assert costmap.world_to_map_no_bounds(1e12, math.nan) == (-2147483648, -2147483648)
    assert costmap.world_to_map(math.nan, 1.0) is None
    assert costmap.world_to_map(math.inf, 1.0) is None


def test_c_casts():
    assert c_int(2.9999999999999996) == 2
    assert c_int(-2.7) == -2
    assert c_int(2147483647.9) == 2147483647
    assert c_int(2147483648.0) == -2147483648
    assert c_uint(3.7) == 3
    assert c_uint(4294967296.0 + 5) == 5
    assert c_uint(math.inf) == 0


def test_cell_distance():
    costmap = Costmap2D(10, 10, 0.05)
    assert costmap.cell_distance(0.55) == 11
    assert costmap.cell_distance(0.5) == 10
    assert costmap.cell_distance(0.501) == 11
    assert costmap.cell_distance(-1.0) == 0
    assert costmap.cell_distance(0.0) == 0
    assert isinstance(costmap.cell_distance(0.3), int)


def test_world_to_map_array_matches_scalar():
    costmap = Costmap2D(37, 23, 0.05, -0.4, 0.3)
    rng = np.random.default_rng(11)
    wx = rng.uniform(-1.0, 2.5, 5000)
    wy = rng.uniform(-0.5, 1.8, 5000)
    wx[:4] = [math.nan, math.inf, -0.4, -0.4 + 37 * 0.05]
    wy[:4] = [0.5, 0.5, 0.3, 0.3]
    mx, my, valid = costmap.world_to_map_array(wx, wy)
    assert mx.dtype == np.int32 and my.dtype == np.int32 and valid.dtype == bool
    for k in range(wx.shape[0]):
        cell = costmap.world_to_map(wx[k], wy[k])
        assert valid[k] == (cell is not None)
        if cell is not None:
            assert (mx[k], my[k]) == cell
    nbx, nby = costmap.world_to_map_no_bounds_array(wx, wy)
    for k in range(wx.shape[0]):
        assert (nbx[k], nby[k]) == costmap.world_to_map_no_bounds(wx[k], wy[k])
    cwx, cwy = costmap.map_to_world_array(np.array([0, 36]), np.array([0, 22]))
    assert (cwx[1], cwy[1]) == costmap.map_to_world(36, 22)


def test_resize_and_reset():
    costmap = numbered(6, 4, default_value=9)
    costmap.reset_map(1, 1, 4, 3)
    expected = (np.arange(24) % 250).reshape(4, 6)
    expected[1:3, 1:4] = 9
    assert np.array_equal(costmap.costmap, expected)
    costmap.reset_maps()
    assert np.all(costmap.costmap == 9)
    costmap.resize_map(3, 8, 0.2, 1.0, -1.0)
    assert costmap.costmap.shape == (8, 3)
    assert (costmap.size_x, costmap.size_y, costmap.resolution, costmap.origin_x, costmap.origin_y) == \
        (3, 8, 0.2, 1.0, -1.0)
    assert np.all(costmap.costmap == 9)
    with pytest.raises(ValueError):
        costmap.reset_map(-1, 0, 2, 2)


def test_copy_and_copy_from_are_independent():
    source = numbered(5, 4, 0.1, 1.0, 2.0, default_value=17)
    duplicate = source.copy()
    assert (duplicate.size_x, duplicate.size_y, duplicate.resolution, duplicate.origin_x,
            duplicate.origin_y, duplicate.default_value) == (5, 4, 0.1, 1.0, 2.0, 17)
    assert np.array_equal(duplicate.costmap, source.costmap)
    duplicate.set_cost(0, 0, 200)
    assert source.get_cost(0, 0) == 0
    target = Costmap2D(2, 2, 1.0)
    assert target.copy_from(source) is target
    assert np.array_equal(target.costmap, source.costmap) and target.default_value == 17
    assert target.copy_from(target) is target


def test_mutex_is_reentrant():
    """The grid's mutex is one re-entrant lock: the thread holding it takes it
    again (reset_maps inside an outer hold does its work), another thread
    cannot take it until every hold is released."""
    costmap = Costmap2D(3, 3, 1.0, default_value=7)
    costmap.set_cost(1, 1, 200)
    mutex = costmap.get_mutex()
    assert costmap.get_mutex() is mutex

    def taken_elsewhere():
        result = []

        def attempt():
            result.append(mutex.acquire(blocking=False))
            if result[0]:
                mutex.release()

        thread = threading.Thread(target=attempt)
        thread.start()
        thread.join()
        return result[0]

    with mutex:
        with costmap.get_mutex():
            costmap.reset_maps()
            assert np.all(costmap.costmap == 7)
            assert not taken_elsewhere()
        assert not taken_elsewhere()  # still held once
    assert taken_elsewhere()


# --------------------------------------------------------------------------
# update_origin


def reference_update_origin(costmap, new_origin_x, new_origin_y):
    """The pre-optimisation costmap_2d algorithm (copy the overlap out, reset,
    copy it back), written independently: returns (grid, origin_x, origin_y)."""
    cell_ox = c_int((new_origin_x - costmap.origin_x) / costmap.resolution)
    cell_oy = c_int((new_origin_y - costmap.origin_y) / costmap.resolution)
    new_ox = costmap.origin_x + cell_ox * costmap.resolution
    new_oy = costmap.origin_y + cell_oy * costmap.resolution
    size_x, size_y = costmap.size_x, costmap.size_y
    lower_left_x = min(max(cell_ox, 0), size_x)
    lower_left_y = min(max(cell_oy, 0), size_y)
    upper_right_x = min(max(cell_ox + size_x, 0), size_x)
    upper_right_y = min(max(cell_oy + size_y, 0), size_y)
    grid = np.full((size_y, size_x), costmap.default_value, dtype=np.uint8)
    for my in range(lower_left_y, upper_right_y):
        for mx in range(lower_left_x, upper_right_x):
            grid[my - cell_oy, mx - cell_ox] = costmap.costmap[my, mx]
    return grid, new_ox, new_oy


def test_update_origin_fractional_shift_truncates_toward_zero():
    costmap = numbered(6, 5, 0.5, 1.0, 2.0, default_value=255)
    before = costmap.costmap.copy()
    # (2.3 - 1.0) / 0.5 = 2.6 -> 2 cells; (1.3 - 2.0) / 0.5 = -1.4 -> -1 cell (not -2)
    costmap.update_origin(2.3, 1.3)
    assert (costmap.origin_x, costmap.origin_y) == (2.0, 1.5)
    expected = np.full((5, 6), 255, dtype=np.uint8)
    expected[1:5, 0:4] = before[0:4, 2:6]
    assert np.array_equal(costmap.costmap, expected)


def test_update_origin_less_than_a_cell_changes_nothing():
    costmap = numbered(6, 5, 0.5, 1.0, 2.0)
    before = costmap.costmap.copy()
    costmap.update_origin(1.4, 2.2)
    assert (costmap.origin_x, costmap.origin_y) == (1.0, 2.0)
    assert np.array_equal(costmap.costmap, before)


def test_update_origin_negative_shift():
    costmap = numbered(6, 5, 0.5, 1.0, 2.0, default_value=255)
    before = costmap.costmap.copy()
    # (-0.3 - 1.0) / 0.5 = -2.6 -> -2 cells; y by +2 cells exactly
    costmap.update_origin(-0.3, 3.0)
    assert (costmap.origin_x, costmap.origin_y) == (0.0, 3.0)
    expected = np.full((5, 6), 255, dtype=np.uint8)
    expected[0:3, 2:6] = before[2:5, 0:4]
    assert np.array_equal(costmap.costmap, expected)


def test_update_origin_rounding_of_the_cell_count():
    # 0.15 / 0.05 is 2.9999999999999996 in doubles: the grid moves 2 cells, not 3
    costmap = numbered(10, 10, 0.05, 0.0, 0.0)
    before = costmap.costmap.copy()
    costmap.update_origin(0.15, 0.0)
    assert costmap.origin_x == 2 * 0.05
    assert np.array_equal(costmap.costmap[:, :8], before[:, 2:])


def test_update_origin_larger_than_the_map():
    costmap = numbered(6, 5, 0.5, 1.0, 2.0, default_value=255)
    costmap.update_origin(1.0 + 10 * 0.5, 2.0)
    assert (costmap.origin_x, costmap.origin_y) == (6.0, 2.0)
    assert np.all(costmap.costmap == 255)

    costmap = numbered(6, 5, 0.5, 1.0, 2.0, default_value=255)
    costmap.update_origin(1.0, 2.0 - 100.0)
    assert costmap.origin_y == 2.0 - 200 * 0.5
    assert np.all(costmap.costmap == 255)

    # a shift of exactly the size leaves no overlap either
    costmap = numbered(6, 5, 0.5, 1.0, 2.0, default_value=255)
    costmap.update_origin(1.0 + 6 * 0.5, 2.0)
    assert np.all(costmap.costmap == 255)


def test_update_origin_matches_reference_algorithm():
    rng = np.random.default_rng(5)
    for _ in range(300):
        size_x, size_y = (int(v) for v in rng.integers(1, 12, 2))
        resolution = float(rng.choice([0.05, 0.1, 0.25, 1.0]))
        costmap = numbered(size_x, size_y, resolution, float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)),
                           default_value=int(rng.integers(0, 256)))
        new_x = costmap.origin_x + float(rng.uniform(-14, 14)) * resolution
        new_y = costmap.origin_y + float(rng.uniform(-14, 14)) * resolution
        grid, ox, oy = reference_update_origin(costmap, new_x, new_y)
        costmap.update_origin(new_x, new_y)
        assert (costmap.origin_x, costmap.origin_y) == (ox, oy)
        assert np.array_equal(costmap.costmap, grid)


# --------------------------------------------------------------------------
# windows


def test_copy_cost_map_window():
    source = numbered(10, 8, 0.5, -1.0, -2.0)
    window = Costmap2D(1, 1, 1.0, 0.0, 0.0, default_value=33)
    # corners: (0.2, -0.9) -> cell (2, 2); (2.2, 0.7) -> cell (6, 5)
    assert window.copy_cost_map_window(source, 0.2, -0.9, 2.0, 1.6)
    assert (window.size_x, window.size_y) == (4, 3)
    assert window.resolution == 0.5
    # the origin is the requested one, not snapped to the source grid
    assert (window.origin_x, window.origin_y) == (0.2, -0.9)
    assert window.default_value == 33
    assert np.array_equal(window.costmap, source.costmap[2:5, 2:6])
    assert window.costmap.flags.c_contiguous
    window.set_cost(0, 0, 1)
    assert source.get_cost(2, 2) == 22


def test_copy_cost_map_window_failures_leave_the_map_alone():
    source = numbered(10, 8, 0.5, -1.0, -2.0)
    target = numbered(3, 3)
    before = target.costmap.copy()
    # the upper-right corner lands one cell past the edge
    assert not target.copy_cost_map_window(source, -1.0, -2.0, 5.0, 1.0)
    assert not target.copy_cost_map_window(source, -1.5, -2.0, 1.0, 1.0)
    assert not source.copy_cost_map_window(source, 0.0, 0.0, 1.0, 1.0)
    assert (target.size_x, target.size_y) == (3, 3)
    assert np.array_equal(target.costmap, before)


def test_copy_map_region_helper():
    source = (np.arange(30) % 250).astype(np.uint32)
    dest = np.zeros(20, dtype=np.uint32)
    copy_map_region(source, 1, 2, 6, dest, 2, 1, 5, 3, 2)
    expected = np.zeros((4, 5), dtype=np.uint32)
    expected[1:3, 2:5] = source.reshape(5, 6)[2:4, 1:4]
    assert np.array_equal(dest.reshape(4, 5), expected)


# --------------------------------------------------------------------------
# polygons


def _u32(value):
    return value & 0xFFFFFFFF


def _i32(value):
    value = _u32(value)
    return value - (1 << 32) if value >= (1 << 31) else value


def reference_raytrace(size_x, x0, y0, x1, y1):
    """raytraceLine with its default max_length, transcribed with explicit
    unsigned/int conversions; returns the visited offsets."""
    dx = _i32(_u32(x1) - _u32(x0))
    dy = _i32(_u32(y1) - _u32(y0))
    abs_dx, abs_dy = abs(dx), abs(dy)
    offset_dx = 1 if dx > 0 else -1
    offset_dy = (1 if dy > 0 else -1) * size_x
    offset = _u32(y0 * size_x + x0)
    if abs_dx >= abs_dy:
        abs_da, abs_db, offset_a, offset_b = abs_dx, abs_dy, offset_dx, offset_dy
    else:
        abs_da, abs_db, offset_a, offset_b = abs_dy, abs_dx, offset_dy, offset_dx
    error_b = abs_da // 2
    visited = []
    for _ in range(abs_da):
        visited.append(offset)
        offset = _u32(offset + offset_a)
        error_b += abs_db
        if error_b >= abs_da:
            offset = _u32(offset + offset_b)
            error_b -= abs_da
    visited.append(offset)
    return visited


def reference_convex_fill(size_x, polygon):
    """A line-by-line Python transcription of polygonOutlineCells +
    convexFillCells (noetic), with its exchange sort."""
    outline = []
    for i in range(len(polygon) - 1):
        outline += reference_raytrace(size_x, polygon[i][0], polygon[i][1], polygon[i + 1][0], polygon[i + 1][1])
    outline += reference_raytrace(size_x, polygon[-1][0], polygon[-1][1], polygon[0][0], polygon[0][1])
    cells = [(o - (o // size_x) * size_x, o // size_x) for o in outline]
    if len(polygon) < 3:
        return cells, []
    result = list(cells)
    i = 0
    while i < len(result) - 1:
        if result[i][0] > result[i + 1][0]:
            result[i], result[i + 1] = result[i + 1], result[i]
            if i > 0:
                i -= 1
        else:
            i += 1
    i = 0
    min_x, max_x = result[0][0], result[-1][0]
    for x in range(min_x, max_x + 1):
        if i >= len(result) - 1:
            break
        if result[i][1] < result[i + 1][1]:
            min_pt, max_pt = result[i], result[i + 1]
        else:
            min_pt, max_pt = result[i + 1], result[i]
        i += 2
        while i < len(result) and result[i][0] == x:
            if result[i][1] < min_pt[1]:
                min_pt = result[i]
            elif result[i][1] > max_pt[1]:
                max_pt = result[i]
            i += 1
        for y in range(min_pt[1], max_pt[1] + 1):
            result.append((x, y))
    return cells, result


TRIANGLE = [(1, 1), (5, 1), (5, 4)]


def test_polygon_outline_cells_triangle():
    costmap = Costmap2D(10, 10, 1.0)
    outline = costmap.polygon_outline_cells(TRIANGLE)
    assert outline.dtype == np.int64
    assert [tuple(c) for c in outline.tolist()] == [
        (1, 1), (2, 1), (3, 1), (4, 1), (5, 1),    # (1,1) -> (5,1)
        (5, 1), (5, 2), (5, 3), (5, 4),            # (5,1) -> (5,4)
        (5, 4), (4, 3), (3, 2), (2, 2), (1, 1),    # closing edge (5,4) -> (1,1)
    ]


def test_polygon_outline_cells_small_polygons():
    costmap = Costmap2D(10, 10, 1.0)
    assert costmap.polygon_outline_cells([(3, 4)]).tolist() == [[3, 4]]
    assert costmap.polygon_outline_cells([(0, 0), (2, 0)]).tolist() == [[0, 0], [1, 0], [2, 0], [2, 0], [1, 0], [0, 0]]
    assert costmap.polygon_outline_cells(np.zeros((0, 2))).shape == (0, 2)


def test_convex_fill_cells_triangle_in_reference_order():
    costmap = Costmap2D(10, 10, 1.0)
    filled = [tuple(c) for c in costmap.convex_fill_cells(TRIANGLE).tolist()]
    sorted_outline = [(1, 1), (1, 1), (2, 1), (2, 2), (3, 1), (3, 2), (4, 1), (4, 3),
                      (5, 1), (5, 1), (5, 2), (5, 3), (5, 4), (5, 4)]
    columns = [(1, 1), (2, 1), (2, 2), (3, 1), (3, 2), (4, 1), (4, 2), (4, 3),
               (5, 1), (5, 2), (5, 3), (5, 4)]
    assert filled == sorted_outline + columns
    assert costmap.convex_fill_cells(TRIANGLE[:2]).shape == (0, 2)


def rotated_rectangle_cells(costmap, cx, cy, half_length, half_width, theta):
    corners = np.array([(half_length, half_width), (-half_length, half_width),
                        (-half_length, -half_width), (half_length, -half_width)])
    c, s = math.cos(theta), math.sin(theta)
    world = np.stack([cx + corners[:, 0] * c - corners[:, 1] * s, cy + corners[:, 0] * s + corners[:, 1] * c], 1)
    return world, [costmap.world_to_map(x, y) for x, y in world]


def test_convex_fill_cells_rotated_rectangle():
    costmap = Costmap2D(40, 40, 0.1, 0.0, 0.0)
    _, corners = rotated_rectangle_cells(costmap, 2.0, 2.0, 1.2, 0.5, math.radians(30.0))
    assert corners == [(27, 30), (7, 18), (12, 9), (32, 21)]
    filled = costmap.convex_fill_cells(corners)
    outline, expected = reference_convex_fill(40, corners)
    assert [tuple(c) for c in filled.tolist()] == expected
    assert filled.shape[0] == len(expected) == 332
    unique = {tuple(c) for c in filled.tolist()}
    assert len(unique) == 270
    # the outline is part of the fill; nothing lies outside the corners' box
    assert set(outline) <= unique
    xs, ys = zip(*unique)
    assert (min(xs), max(xs), min(ys), max(ys)) == (7, 32, 9, 30)


def test_convex_fill_cells_matches_transcription_on_random_polygons():
    rng = np.random.default_rng(21)
    costmap = Costmap2D(30, 25, 1.0)
    for _ in range(300):
        n = int(rng.integers(3, 7))
        polygon = [(int(x), int(y)) for x, y in zip(rng.integers(0, 30, n), rng.integers(0, 25, n))]
        filled = costmap.convex_fill_cells(polygon)
        assert [tuple(c) for c in filled.tolist()] == reference_convex_fill(30, polygon)[1], polygon
        outline = costmap.polygon_outline_cells(polygon)
        assert [tuple(c) for c in outline.tolist()] == reference_convex_fill(30, polygon)[0]


def test_set_convex_polygon_cost():
    costmap = Costmap2D(40, 40, 0.1, 0.0, 0.0, default_value=0)
    world, corners = rotated_rectangle_cells(costmap, 2.0, 2.0, 1.2, 0.5, math.radians(30.0))
    assert costmap.set_convex_polygon_cost(world, 254)
    marked = {(int(x), int(y)) for y, x in zip(*np.nonzero(costmap.costmap))}
    assert marked == {tuple(c) for c in costmap.convex_fill_cells(corners).tolist()}
    assert len(marked) == 270
    assert set(np.unique(costmap.costmap)) == {0, 254}


def test_set_convex_polygon_cost_outside_changes_nothing():
    costmap = Costmap2D(10, 10, 0.1, 0.0, 0.0, default_value=0)
    assert not costmap.set_convex_polygon_cost([(0.1, 0.1), (0.5, 0.1), (1.2, 0.5)], 254)
    assert not costmap.set_convex_polygon_cost([(0.1, 0.1), (0.5, 0.1), (0.5, -0.01)], 254)
    assert np.all(costmap.costmap == 0)
    # two points: nothing to fill, but the reference still reports success
    assert costmap.set_convex_polygon_cost([(0.1, 0.1), (0.5, 0.1)], 254)
    assert np.all(costmap.costmap == 0)


# --------------------------------------------------------------------------
# save_map


def test_save_map_exact_text(tmp_path):
    costmap = Costmap2D(3, 2, 0.05)
    costmap.costmap[:, :] = [[0, 254, 7], [255, 1, 100]]
    path = tmp_path / "map.pgm"
    assert costmap.save_map(str(path))
    assert path.read_bytes() == b"P2\n3\n2\n255\n0 254 7 \n255 1 100 \n"


def test_save_map_large_grid_matches_fprintf_loop(tmp_path):
    rng = np.random.default_rng(2)
    costmap = Costmap2D(57, 31, 0.05)
    costmap.costmap[:, :] = rng.integers(0, 256, (31, 57))
    path = tmp_path / "big.pgm"
    assert costmap.save_map(str(path))
    expected = "P2\n57\n31\n255\n" + "".join(
        "".join("%d " % costmap.get_cost(ix, iy) for ix in range(57)) + "\n" for iy in range(31))
    assert path.read_text() == expected


def test_save_map_empty_and_unwritable(tmp_path):
    path = tmp_path / "empty.pgm"
    assert Costmap2D().save_map(str(path))
    assert path.read_bytes() == b"P2\n0\n0\n255\n"
    assert not Costmap2D(2, 2, 1.0).save_map(os.path.join(str(tmp_path), "no_such_dir", "map.pgm"))


def test_set_convex_polygon_cost_is_the_fill_of_the_vertices_cells_and_writes_nothing_off_the_grid():
    rng = np.random.default_rng(5)
    for _ in range(200):
        costmap = Costmap2D(37, 29, 0.05, -0.4, 0.3, default_value=0)
        n = int(rng.integers(1, 8))
        world = np.column_stack([rng.uniform(-0.4, 1.45, n), rng.uniform(0.3, 1.75, n)])
        mx, my, valid = costmap.world_to_map_array(world[:, 0], world[:, 1])
        expected = np.zeros_like(costmap.costmap)
        if valid.all():
            for cx, cy in costmap.convex_fill_cells(np.column_stack([mx, my])).tolist():
                expected[cy, cx] = 77
        assert costmap.set_convex_polygon_cost(world, 77) == bool(valid.all())
        assert np.array_equal(costmap.costmap, expected)
    # a vertex just off the grid: nothing is written
    costmap = Costmap2D(10, 10, 1.0, 0.0, 0.0, default_value=0)
    assert not costmap.set_convex_polygon_cost([(1.0, 1.0), (5.0, 1.0), (5.0, 10.0)], 254)
    # a vertex that is not a number is off every grid
    for bad in (float("nan"), float("inf"), -float("inf")):
        assert not costmap.set_convex_polygon_cost([(1.0, 1.0), (5.0, 1.0), (5.0, bad)], 254)
        assert not costmap.set_convex_polygon_cost([(bad, 1.0), (5.0, 1.0), (5.0, 5.0)], 254)
    assert not costmap.costmap.any()
