"""Tests of kernels/raytrace.py: the Bresenham raytrace of Costmap2D::raytraceLine."""

import numba
import numpy as np
import pytest

from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.kernels import raytrace as rt

UINT_MAX = 4294967295


def _u32(value):
    return value & 0xFFFFFFFF


def _i32(value):
    value = _u32(value)
    return value - (1 << 32) if value >= (1 << 31) else value


def reference_raytrace(size_x, x0, y0, x1, y1, max_length=UINT_MAX):
    """A line-by-line Python transcription of raytraceLine + bresenham2D with
    explicit unsigned/int conversions; returns the visited offsets."""
    dx = _i32(_u32(x1) - _u32(x0))
    dy = _i32(_u32(y1) - _u32(y0))
    abs_dx = _u32(abs(dx))
    abs_dy = _u32(abs(dy))
    offset_dx = 1 if dx > 0 else -1
    offset_dy = _i32((1 if dy > 0 else -1) * size_x)
    offset = _u32(y0 * size_x + x0)
    dist = float(np.hypot(float(dx), float(dy)))
    scale = 1.0 if dist == 0.0 else min(1.0, float(max_length) / dist)
    if abs_dx >= abs_dy:
        args = (abs_dx, abs_dy, abs_dx // 2, offset_dx, offset_dy, offset, int(scale * abs_dx))
    else:
        args = (abs_dy, abs_dx, abs_dy // 2, offset_dy, offset_dx, offset, int(scale * abs_dy))
    abs_da, abs_db, error_b, offset_a, offset_b, offset, length = args
    visited = []
    end = min(length, abs_da)
    for _ in range(end):
        visited.append(offset)
        offset = _u32(offset + offset_a)
        error_b = _i32(error_b + abs_db)
        if _u32(error_b) >= abs_da:
            offset = _u32(offset + offset_b)
            error_b = _i32(error_b - abs_da)
    visited.append(offset)
    return visited


def cells(size_x, offsets):
    return [[o % size_x, o // size_x] for o in offsets]


def test_shallow_line_hand_traced():
    # error starts at 5 // 2 = 2 and grows by 2 per x step: y steps after x=1 and x=3
    offsets = rt.raytrace_line(10, 0, 0, 5, 2, UINT_MAX)
    assert cells(10, offsets) == [[0, 0], [1, 0], [2, 1], [3, 1], [4, 2], [5, 2]]


def test_error_term_starts_at_half_the_dominant_span():
    # (0,0)->(4,1): error 2, +1 per step, the y step happens on the second step
    assert cells(10, rt.raytrace_line(10, 0, 0, 4, 1, UINT_MAX)) == [[0, 0], [1, 0], [2, 1], [3, 1], [4, 1]]


def test_steep_line_is_y_dominant():
    assert cells(10, rt.raytrace_line(10, 2, 1, 3, 5, UINT_MAX)) == [[2, 1], [2, 2], [3, 3], [3, 4], [3, 5]]


def test_negative_directions():
    # x decreasing, y decreasing: steps of -1 and -size_x
    assert cells(10, rt.raytrace_line(10, 5, 5, 0, 3, UINT_MAX)) == [[5, 5], [4, 5], [3, 4], [2, 4], [1, 3], [0, 3]]


def test_diagonal_counts_as_x_dominant():
    assert cells(10, rt.raytrace_line(10, 0, 0, 3, 3, UINT_MAX)) == [[0, 0], [1, 1], [2, 2], [3, 3]]


def test_zero_length_ray_visits_its_cell_once():
    assert cells(10, rt.raytrace_line(10, 4, 6, 4, 6, UINT_MAX)) == [[4, 6]]
    assert rt.line_cell_count(4, 6, 4, 6, 0) == 1


def test_max_length_cuts_the_dominant_span():
    # horizontal: 4 steps, 5 cells
    assert cells(20, rt.raytrace_line(20, 0, 0, 10, 0, 4)) == [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]]
    # 3-4-5 triangle: dist 5, max 5 -> scale 1 -> the whole ray
    assert len(rt.raytrace_line(20, 0, 0, 3, 4, 5)) == 5
    # max 2 -> scale 0.4, (unsigned)(0.4 * 4) = 1 step
    assert cells(20, rt.raytrace_line(20, 0, 0, 3, 4, 2)) == [[0, 0], [1, 1]]
    # max 0 -> only the start cell
    assert cells(20, rt.raytrace_line(20, 7, 7, 0, 0, 0)) == [[7, 7]]
    # max longer than the ray changes nothing
    assert list(rt.raytrace_line(20, 1, 2, 9, 5, 1000)) == list(rt.raytrace_line(20, 1, 2, 9, 5, UINT_MAX))


def test_max_length_truncates_not_rounds():
    # (0,0)->(10,10): dist 14.142..., max 7 -> scale 0.49497, 4.9497 -> 4 steps
    assert len(rt.raytrace_line(20, 0, 0, 10, 10, 7)) == 5
    # max 8 -> 5.657 -> 5 steps
    assert len(rt.raytrace_line(20, 0, 0, 10, 10, 8)) == 6


def test_matches_transcription_on_random_rays():
    rng = np.random.default_rng(7)
    size_x = 97
    for _ in range(3000):
        x0, y0, x1, y1 = (int(v) for v in rng.integers(0, size_x, 4))
        max_length = int(rng.choice([UINT_MAX, int(rng.integers(0, 120))]))
        expected = reference_raytrace(size_x, x0, y0, x1, y1, max_length)
        got = rt.raytrace_line(size_x, x0, y0, x1, y1, max_length)
        assert list(got) == expected, (x0, y0, x1, y1, max_length)
        assert rt.line_cell_count(x0, y0, x1, y1, max_length) == len(expected)


def test_cells_append_at_fill_count():
    out = np.full(20, -1, dtype=np.int64)
    n = rt.raytrace_line_cells(10, 0, 0, 2, 0, UINT_MAX, out, 0)
    n = rt.raytrace_line_cells(10, 2, 0, 2, 2, UINT_MAX, out, n)
    assert n == 6
    assert list(out[:6]) == [0, 1, 2, 2, 12, 22]
    assert out[6] == -1


def test_line_set_marks_exactly_the_visited_cells():
    rng = np.random.default_rng(3)
    size_x, size_y = 31, 17
    for _ in range(200):
        grid = np.zeros(size_x * size_y, dtype=np.uint8)
        x0, x1 = (int(v) for v in rng.integers(0, size_x, 2))
        y0, y1 = (int(v) for v in rng.integers(0, size_y, 2))
        max_length = int(rng.integers(0, 40))
        rt.raytrace_line_set(grid, size_x, x0, y0, x1, y1, max_length, 254)
        expected = np.zeros_like(grid)
        expected[reference_raytrace(size_x, x0, y0, x1, y1, max_length)] = 254
        assert np.array_equal(grid, expected)


def test_line_set_skips_indices_outside_the_grid():
    grid = np.zeros(5 * 5, dtype=np.uint8)
    # the ray leaves the 5x5 grid through the top: the C++ would write past the end
    rt.raytrace_line_set(grid, 5, 2, 2, 2, 9, UINT_MAX, 7)
    assert np.flatnonzero(grid).tolist() == [12, 17, 22]


def test_lines_set_traces_every_ray():
    size_x = 21
    grid = np.zeros(size_x * size_x, dtype=np.uint8)
    ends_x = np.array([0, 20, 20, 3], dtype=np.int64)
    ends_y = np.array([0, 0, 20, 17], dtype=np.int64)
    rt.raytrace_lines_set(grid, size_x, 10, 10, ends_x, ends_y, 6, 1)
    expected = np.zeros_like(grid)
    for x1, y1 in zip(ends_x, ends_y):
        expected[reference_raytrace(size_x, 10, 10, int(x1), int(y1), 6)] = 1
    assert np.array_equal(grid, expected)


def test_unsigned_wrap_of_coordinates():
    # a negative cell is an enormous unsigned int in the C++; the difference wraps back
    assert list(rt.raytrace_line(10, -1 & 0xFFFFFFFF, 0, 2, 0, UINT_MAX)) == reference_raytrace(
        10, 0xFFFFFFFF, 0, 2, 0)
    assert list(rt.raytrace_line(10, -1, 0, 2, 0, UINT_MAX)) == reference_raytrace(10, 0xFFFFFFFF, 0, 2, 0)


@numba.njit
def _mark_box_edges(grid, size_x, x0, y0, x1, y1):
    rt.raytrace_line_set(grid, size_x, x0, y0, x1, y0, rt.UINT_MAX, 9)
    rt.raytrace_line_set(grid, size_x, x1, y0, x1, y1, rt.UINT_MAX, 9)
    out = np.empty(rt.line_cell_count(x0, y0, x1, y1, rt.UINT_MAX), dtype=np.int64)
    return rt.raytrace_line_cells(size_x, x0, y0, x1, y1, rt.UINT_MAX, out, 0), out


def test_kernels_compose_inside_other_njit_functions():
    grid = np.zeros(100, dtype=np.uint8)
    n, out = _mark_box_edges(grid, 10, 1, 1, 4, 3)
    assert n == 4
    assert list(out) == reference_raytrace(10, 1, 1, 4, 3)
    assert np.flatnonzero(grid).tolist() == [11, 12, 13, 14, 24, 34]


def test_costmap_raytrace_and_mark_line():
    costmap = Costmap2D(8, 6, 0.5, 0.0, 0.0, 0)
    assert costmap.raytrace_line(0, 0, 7, 5).tolist() == cells(8, reference_raytrace(8, 0, 0, 7, 5))
    assert costmap.raytrace_line(0, 0, 7, 5, max_length=3).tolist() == cells(8, reference_raytrace(8, 0, 0, 7, 5, 3))
    costmap.mark_line(7, 0, 0, 5, 200, max_length=4)
    marked = sorted([int(x), int(y)] for x, y in zip(*np.nonzero(costmap.costmap.T)))
    assert marked == sorted(cells(8, reference_raytrace(8, 7, 0, 0, 5, 4)))
    assert set(np.unique(costmap.costmap)) == {0, 200}
    with pytest.raises(ValueError):
        Costmap2D().raytrace_line(0, 0, 1, 1)


# -- Nav2's min_length ---------------------------------------------------------------
def set_cells_min(size_x, x0, y0, x1, y1, max_length, min_length):
    grid = np.zeros(size_x * 10, dtype=np.uint8)
    rt.raytrace_line_set_min(grid, size_x, x0, y0, x1, y1, max_length, min_length, 7)
    return sorted((int(i % size_x), int(i // size_x)) for i in np.flatnonzero(grid))


def test_min_length_moves_the_start_along_the_ray():
    # along x: the start moves 3 cells; the walk to 10 is cut with the whole
    # ray's length (scale 5 / 10 of the 7 steps left: 3 steps, 4 cells)
    assert set_cells_min(20, 0, 0, 10, 0, UINT_MAX, 3) == [(x, 0) for x in range(3, 11)]
    assert set_cells_min(20, 0, 0, 10, 0, 5, 3) == [(3, 0), (4, 0), (5, 0), (6, 0)]
    # a diagonal: start (int(6 / hypot(6, 3) * 2), int(3 / hypot(6, 3) * 2)) = (1, 0)
    assert set_cells_min(20, 0, 0, 6, 3, UINT_MAX, 2) == [(1, 0), (2, 1), (3, 1), (4, 2), (5, 2), (6, 3)]
    # backwards along y
    assert set_cells_min(20, 4, 9, 4, 1, UINT_MAX, 5) == [(4, y) for y in range(1, 5)]


def test_min_length_longer_than_the_ray_writes_nothing_and_zero_is_the_plain_ray():
    assert set_cells_min(20, 0, 0, 2, 2, UINT_MAX, 3) == []
    assert set_cells_min(20, 5, 5, 5, 5, UINT_MAX, 1) == []
    for x0, y0, x1, y1, max_length in ((0, 0, 7, 3, UINT_MAX), (9, 8, 1, 2, 4), (3, 3, 3, 3, 0)):
        plain = np.zeros(200, dtype=np.uint8)
        rt.raytrace_line_set(plain, 20, x0, y0, x1, y1, max_length, 7)
        assert set_cells_min(20, x0, y0, x1, y1, max_length, 0) == sorted(
            (int(i % 20), int(i // 20)) for i in np.flatnonzero(plain))
