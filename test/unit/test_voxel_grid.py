"""Tests of the column-bit voxel grid (voxel_grid.py and kernels/voxel.py).

test_basic_marking_and_clearing is voxel_grid_tests.cpp's TEST(voxel_grid,
basicMarkingAndClearing) with its numbers; test_plain_clearing_diagonal_ray is
the plain-clearing half of plainAndCornerClearing (the test of a later
voxel_grid with pluggable clearers; noetic has no corner clearer). The rest
pin down the reference's encoding, thresholds and Bresenham rules.
"""

import math

import numpy as np
import pytest

from costmap_2d_py import voxel_grid
from costmap_2d_py.voxel_grid import FREE, MARKED, UNKNOWN, VoxelGrid


def counts(vg):
    statuses = vg.voxel_statuses()
    return int((statuses == MARKED).sum()), int((statuses == FREE).sum()), int((statuses == UNKNOWN).sum())


def total(vg):
    return vg.size_x() * vg.size_y() * vg.size_z()


# -- the reference's TESTs ------------------------------------------------------


def test_basic_marking_and_clearing():
    vg = VoxelGrid(50, 10, 16)
    table_z = 12
    table_x_min, table_x_max = 5, 15
    table_y_min, table_y_max = 0, 3
    for x in range(table_x_min, table_x_max + 1):
        vg.mark_voxel_line(x, table_y_min, table_z, x, table_y_max, table_z)

    for i in range(table_x_min, table_x_max + 1):
        for j in range(table_y_min, table_y_max + 1):
            assert vg.get_voxel(i, j, table_z) == MARKED

    mark_count, _, unknown_count = counts(vg)
    assert mark_count == 44
    assert unknown_count == total(vg) - 44

    vg.clear_voxel_line(table_x_min, table_y_min, table_z, table_x_max, table_y_min, table_z)
    mark_count, free_count, unknown_count = counts(vg)
    assert mark_count == 33
    assert free_count == 11
    assert unknown_count == total(vg) - 44

    for i in range(vg.size_z()):
        vg.mark_voxel(0, 0, i)
        assert vg.get_voxel(0, 0, i) == MARKED

    vg.clear_voxel_line(0, 0, 0, 0, 0, vg.size_z() - 1)
    for i in range(vg.size_z()):
        assert vg.get_voxel(0, 0, i) == FREE


def test_plain_clearing_diagonal_ray():
    size = 3
    vg = VoxelGrid(size, size, 16)
    costmap = np.zeros(size * size, dtype=np.uint8)
    z_min, z_max = 12, 12 + size - 1
    for x in range(size):
        for z in range(z_min, z_max + 1):
            vg.mark_voxel_line(x, 0, z, x, size - 1, z)
    assert counts(vg) == (27, 0, total(vg) - 27)

    vg.clear_voxel_line_in_map(0, 0, z_min, size - 1, size - 1, z_max, costmap, 1, 1)
    assert counts(vg) == (24, 3, total(vg) - 27)
    for i in range(size):
        assert vg.get_voxel(i, i, z_min + i) == FREE


# -- encoding, sizes, single voxels ------------------------------------------------


def test_fresh_grid_is_unknown_in_the_low_half():
    vg = VoxelGrid(4, 3, 10)
    data = vg.get_data()
    assert data.dtype == np.uint32 and data.shape == (12,)
    assert np.all(data == 0x0000FFFF)
    assert counts(vg) == (0, 0, 120)


def test_mark_sets_both_bits_and_clear_clears_both():
    vg = VoxelGrid(4, 3, 16)
    vg.mark_voxel(2, 1, 5)
    assert vg.get_data()[1 * 4 + 2] == 0x0000FFFF | (1 << 21)
    vg.clear_voxel(2, 1, 5)
    assert vg.get_data()[1 * 4 + 2] == 0x0000FFFF & ~(1 << 5)
    assert vg.get_voxel(2, 1, 5) == FREE
    vg.clear_voxel(2, 1, 15)
    vg.mark_voxel(2, 1, 15)
    assert vg.get_data()[6] == (0x0000FFFF & ~(1 << 5)) | (1 << 31)
    assert vg.get_voxel(2, 1, 15) == MARKED


def test_out_of_bounds_voxels_are_ignored_and_unknown():
    vg = VoxelGrid(4, 3, 8)
    before = vg.get_data().copy()
    vg.mark_voxel(4, 0, 0)
    vg.mark_voxel(0, 3, 0)
    vg.mark_voxel(0, 0, 8)
    vg.mark_voxel(-1, 0, 0)
    vg.clear_voxel(0, 0, 8)
    assert np.array_equal(vg.get_data(), before)
    assert vg.get_voxel(0, 0, 8) == UNKNOWN
    assert vg.get_voxel(4, 0, 0) == UNKNOWN
    assert not vg.mark_voxel_in_map(0, 0, 8, 0)
    assert vg.get_voxel_column(4, 0) == UNKNOWN


def test_size_z_is_capped_at_16():
    vg = VoxelGrid(2, 2, 20)
    assert vg.size_z() == 16
    vg.resize(3, 2, 17)
    assert (vg.size_x(), vg.size_y(), vg.size_z()) == (3, 2, 16)


def test_resize_and_reset_make_everything_unknown():
    vg = VoxelGrid(3, 3, 4)
    vg.mark_voxel(1, 1, 1)
    vg.resize(3, 3, 4)  # same size: a reset
    assert vg.get_voxel(1, 1, 1) == UNKNOWN
    vg.mark_voxel(1, 1, 1)
    vg.reset()
    assert np.all(vg.get_data() == 0xFFFF)
    vg.resize(5, 2, 4)
    assert vg.get_data().shape == (10,)
    assert np.all(vg.get_data() == 0xFFFF)


def test_num_bits_and_bits_below_threshold():
    assert voxel_grid.num_bits(0) == 0
    assert voxel_grid.num_bits(0xFFFFFFFF) == 32
    assert VoxelGrid.num_bits(0b101101) == 4
    assert voxel_grid.bits_below_threshold(0b111, 3)
    assert not voxel_grid.bits_below_threshold(0b111, 2)
    assert voxel_grid.bits_below_threshold(0, 0)
    assert not voxel_grid.bits_below_threshold(1, 0)


def test_get_voxel_column_thresholds():
    vg = VoxelGrid(2, 1, 16)
    # column 0: 2 marked, 3 free, 11 unknown
    vg.mark_voxel(0, 0, 0)
    vg.mark_voxel(0, 0, 1)
    for z in (2, 3, 4):
        vg.clear_voxel(0, 0, z)
    assert vg.get_voxel_column(0, 0) == MARKED
    assert vg.get_voxel_column(0, 0, 16, 1) == MARKED
    assert vg.get_voxel_column(0, 0, 11, 2) == FREE
    assert vg.get_voxel_column(0, 0, 10, 2) == UNKNOWN
    assert vg.get_voxel_column(1, 0, 16, 0) == FREE
    assert vg.get_voxel_column(1, 0, 15, 0) == UNKNOWN
    assert np.array_equal(vg.column_statuses(10, 2), [[UNKNOWN, UNKNOWN]])
    assert np.array_equal(vg.column_statuses(11, 1), [[MARKED, UNKNOWN]])
    assert np.array_equal(vg.column_statuses(16, 2), [[FREE, FREE]])


def test_mark_voxel_in_map_reports_columns_over_the_threshold():
    vg = VoxelGrid(2, 2, 16)
    assert vg.mark_voxel_in_map(1, 1, 3, 0)
    assert not vg.mark_voxel_in_map(0, 1, 3, 1)
    assert vg.mark_voxel_in_map(0, 1, 4, 1)
    assert vg.get_voxel(0, 1, 4) == MARKED


def test_clear_voxel_in_map_frees_nearly_known_columns():
    vg = VoxelGrid(2, 1, 2)
    costmap = np.full(2, 77, dtype=np.uint8)
    vg.clear_voxel_line_in_map(0, 0, 0, 0, 0, 0, costmap, 16, 16)  # remembers the map
    costmap[:] = 77
    # a fresh column has 16 unknown bits: clearing one leaves 15, too many
    vg.clear_voxel_in_map(1, 0, 0)
    assert costmap[1] == 77
    data = vg.get_data()
    data[1] = 0b11  # two unknown voxels left
    vg.clear_voxel_in_map(1, 0, 0, costmap)
    assert data[1] == 0b10
    assert costmap[1] == 0
    with pytest.raises(ValueError):
        VoxelGrid(2, 1, 2).clear_voxel_in_map(0, 0, 0)


def test_clear_voxel_column():
    vg = VoxelGrid(3, 2, 4)
    vg.mark_voxel(2, 1, 3)
    vg.clear_voxel_column(5)
    assert vg.get_data()[5] == 0
    assert all(vg.get_voxel(2, 1, z) == FREE for z in range(4))
    with pytest.raises(IndexError):
        vg.clear_voxel_column(6)


def test_static_get_voxel_reads_bare_message_data():
    vg = VoxelGrid(3, 2, 4)
    vg.mark_voxel(1, 1, 2)
    vg.clear_voxel(0, 1, 3)
    data = vg.get_data().copy()
    assert voxel_grid.get_voxel(1, 1, 2, 3, 2, 4, data) == MARKED
    assert voxel_grid.get_voxel(0, 1, 3, 3, 2, 4, data) == FREE
    assert voxel_grid.get_voxel(0, 0, 0, 3, 2, 4, data) == UNKNOWN
    assert voxel_grid.get_voxel(0, 0, 4, 3, 2, 4, data) == UNKNOWN


def test_voxel_statuses_agree_with_get_voxel():
    rng = np.random.default_rng(3)
    vg = VoxelGrid(7, 5, 9)
    vg.get_data()[:] = rng.integers(0, 2**32, size=35, dtype=np.uint64).astype(np.uint32)
    statuses = vg.voxel_statuses()
    assert statuses.shape == (9, 5, 7)
    for x, y, z in rng.integers(0, [7, 5, 9], size=(60, 3)):
        assert statuses[z, y, x] == vg.get_voxel(x, y, z)


# -- the 3D Bresenham ------------------------------------------------------------


def marked_cells(vg):
    z, y, x = np.nonzero(vg.voxel_statuses() == MARKED)
    return sorted(zip(x.tolist(), y.tolist(), z.tolist()))


@pytest.mark.parametrize(
    "line, cells",
    [
        # x dominant, fractional endpoints truncate
        ((0.5, 0.5, 0.5, 4.7, 2.2, 1.9), [(0, 0, 0), (1, 1, 0), (2, 1, 1), (3, 2, 1), (4, 2, 1)]),
        # y dominant
        ((0, 0, 0, 1, 3, 2), [(0, 0, 0), (0, 1, 1), (1, 2, 1), (1, 3, 2)]),
        # z dominant, going down in x and y
        ((2, 2, 0, 0, 1, 5), [(2, 2, 0), (2, 2, 1), (1, 2, 2), (1, 1, 3), (0, 1, 4), (0, 1, 5)]),
        # all spans equal: x is taken as dominant
        ((0, 0, 0, 2, 2, 2), [(0, 0, 0), (1, 1, 1), (2, 2, 2)]),
        # a single voxel
        ((1.2, 1.9, 3.3, 1.8, 1.1, 3.9), [(1, 1, 3)]),
    ],
)
def test_line_cells(line, cells):
    vg = VoxelGrid(6, 4, 6)
    vg.mark_voxel_line(*line)
    assert marked_cells(vg) == sorted(cells)


def test_max_length_scales_the_dominant_span():
    vg = VoxelGrid(6, 4, 6)
    # length sqrt(4.2^2 + 1.7^2 + 1.4^2) = 4.742..: 2 / 4.742 * 4 = 1.69 -> one step
    vg.mark_voxel_line(0.5, 0.5, 0.5, 4.7, 2.2, 1.9, 2)
    assert marked_cells(vg) == [(0, 0, 0), (1, 1, 0)]
    vg.reset()
    vg.mark_voxel_line(0.5, 0.5, 0.5, 4.7, 2.2, 1.9, 0)
    assert marked_cells(vg) == [(0, 0, 0)]
    vg.reset()
    vg.mark_voxel_line(0.5, 0.5, 0.5, 4.7, 2.2, 1.9, 5)
    assert len(marked_cells(vg)) == 5
    vg.reset()
    vg.mark_voxel_line(3, 3, 3, 3, 3, 3, 0)  # zero length: 0 / 0 leaves scale 1
    assert marked_cells(vg) == [(3, 3, 3)]


def test_lines_with_an_endpoint_outside_are_ignored():
    vg = VoxelGrid(6, 4, 6)
    vg.mark_voxel_line(0, 0, 0, 6, 1, 1)
    vg.mark_voxel_line(0, 0, 0, 1, 4, 1)
    vg.mark_voxel_line(0, 0, 6, 1, 1, 1)
    vg.mark_voxel_line(0, 0, 0, 5.99, 3.99, 5.99 + 0.01)
    vg.mark_voxel_line(-1, 0, 0, 1, 1, 1)
    vg.mark_voxel_line(0, 0, 0, float("nan"), 1, 1)
    assert marked_cells(vg) == []
    vg.mark_voxel_line(-0.5, 0, 0, 1, 0, 0)  # truncates to cell 0, as in C
    assert marked_cells(vg) == [(0, 0, 0), (1, 0, 0)]


def slow_line(size_x, x0, y0, z0, x1, y1, z1, max_length):
    """voxel_grid.h's raytraceLine + bresenham3D, one voxel at a time."""
    p = [int(x0), int(y0), int(z0)]
    d = [int(x1) - p[0], int(y1) - p[1], int(z1) - p[2]]
    ad = [abs(v) for v in d]
    step = [1 if v > 0 else -1 for v in d]
    dist = math.sqrt((x0 - x1) ** 2 + (y0 - y1) ** 2 + (z0 - z1) ** 2)
    scale = 1.0 if dist == 0 else min(1.0, max_length / dist)
    if ad[0] >= max(ad[1], ad[2]):
        a, b, c = 0, 1, 2
    elif ad[1] >= ad[2]:
        a, b, c = 1, 0, 2
    else:
        a, b, c = 2, 0, 1
    err_b = err_c = ad[a] // 2
    cells = []
    for _ in range(min(int(scale * ad[a]), ad[a])):
        cells.append(tuple(p))
        p[a] += step[a]
        err_b += ad[b]
        err_c += ad[c]
        if err_b >= ad[a]:
            p[b] += step[b]
            err_b -= ad[a]
        if err_c >= ad[a]:
            p[c] += step[c]
            err_c -= ad[a]
    cells.append(tuple(p))
    return cells


def test_lines_match_a_slow_reference():
    rng = np.random.default_rng(11)
    size = (23, 17, 16)
    vg = VoxelGrid(*size)
    for _ in range(300):
        start = rng.uniform(0, size)
        end = rng.uniform(0, size)
        max_length = int(rng.choice([0, 1, 3, 7, 12, 100, voxel_grid.UINT_MAX]))
        vg.reset()
        vg.mark_voxel_line(*start, *end, max_length)
        expected = slow_line(size[0], *start, *end, max_length)
        assert marked_cells(vg) == sorted(set(expected))


# -- clearing with a costmap -----------------------------------------------------


def test_clear_voxel_line_in_map_free_unknown_and_marked_columns():
    # size_z 4: a fresh column still has 16 unknown bits (12 above the grid),
    # which is why the voxel layer adds 16 - z_voxels to unknown_threshold.
    vg = VoxelGrid(3, 1, 4)
    costmap = np.full(3, 100, dtype=np.uint8)
    vg.clear_voxel_line_in_map(0, 0, 0, 2, 0, 0, costmap, 15, 0, 0, 255)
    assert costmap.tolist() == [0, 0, 0]

    vg.reset()
    costmap[:] = 100
    vg.clear_voxel_line_in_map(0, 0, 0, 2, 0, 0, costmap, 14, 0, 0, 255)
    assert costmap.tolist() == [255, 255, 255]

    vg.reset()
    costmap[:] = 100
    vg.mark_voxel(1, 0, 2)
    vg.clear_voxel_line_in_map(0, 0, 0, 2, 0, 0, costmap, 15, 0, 3, 200)
    assert costmap.tolist() == [3, 100, 3]  # the marked column keeps its cost
    vg.clear_voxel_line_in_map(0, 0, 1, 2, 0, 1, costmap, 15, 1, 3, 200)
    assert costmap.tolist() == [3, 3, 3]
    assert vg.get_voxel(1, 0, 2) == MARKED


def test_clear_voxel_line_in_map_accepts_a_2d_map_and_none():
    vg = VoxelGrid(4, 2, 3)
    grid = np.full((2, 4), 9, dtype=np.uint8)
    vg.clear_voxel_line_in_map(0, 1, 0, 3, 1, 0, grid, 16, 0)
    assert grid.tolist() == [[9, 9, 9, 9], [0, 0, 0, 0]]
    vg.mark_voxel(0, 0, 1)
    vg.clear_voxel_line_in_map(0, 0, 1, 0, 0, 1, None, 16, 0)
    assert vg.get_voxel(0, 0, 1) == FREE
    with pytest.raises(ValueError):
        vg.clear_voxel_line_in_map(0, 0, 0, 1, 0, 0, np.zeros(7, dtype=np.uint8), 16, 0)
    with pytest.raises(TypeError):
        vg.clear_voxel_line_in_map(0, 0, 0, 1, 0, 0, np.zeros(8, dtype=np.int32), 16, 0)


def test_clear_voxel_line_in_map_respects_max_length():
    vg = VoxelGrid(10, 1, 2)
    costmap = np.full(10, 50, dtype=np.uint8)
    vg.clear_voxel_line_in_map(0.5, 0.5, 0.5, 9.5, 0.5, 0.5, costmap, 16, 0, 0, 255, 4)
    assert costmap.tolist() == [0, 0, 0, 0, 0, 50, 50, 50, 50, 50]


# -- printing ----------------------------------------------------------------------


def test_print_helpers():
    vg = VoxelGrid(3, 2, 2)
    vg.mark_voxel(1, 0, 1)
    assert vg.voxel_grid_string() == "Layer z = 0:\n   |\n   |\nLayer z = 1:\n # |\n   |\n"
    assert vg.column_grid_string() == "Column view:\n # |\n   |\n"


def test_the_constant_time_bit_count_and_threshold_match_the_counting_loop():
    from costmap_2d_py.kernels import voxel as kernels

    def counting_loop(n, threshold):
        # the reference's bitsBelowThreshold: count set bits, stop once past the threshold
        count = 0
        while n:
            count += 1
            if count > threshold:
                return False
            n &= n - 1
        return True

    rng = np.random.default_rng(17)
    values = [0, 1, 0xFFFF, 0x10000, 0xFFFFFFFF, 0x80000001] + rng.integers(0, 2 ** 32, 5000).tolist()
    for value in values:
        assert kernels.num_bits(value) == bin(value).count("1")
        for threshold in (-1, 0, 1, 5, 15, 16, 32):
            assert kernels.bits_below_threshold(value, threshold) == counting_loop(value, threshold), \
                (value, threshold)


def _random_columns_and_costs(rng, cells):
    """Random voxel columns (uint32) and 2D costs (uint8) for `cells` cells."""
    return (rng.integers(0, 2 ** 32, cells, dtype=np.uint64).astype(np.uint32),
            rng.integers(0, 256, cells).astype(np.uint8))


def test_clearing_lines_with_the_2d_update_deferred_gives_the_per_voxel_update():
    # clear_observation sets each crossed column's 2D cell once, after all its rays;
    # the reference sets it at every voxel cleared: same data, same costmap
    from costmap_2d_py.kernels import voxel as kernels

    rng = np.random.default_rng(23)
    size_x, size_y, size_z = 30, 20, 10
    for _ in range(40):
        start, costmap_start = _random_columns_and_costs(rng, size_x * size_y)
        unknown_threshold, mark_threshold = int(rng.integers(0, 17)), int(rng.integers(0, 4))
        lines = [(*rng.uniform(0, [size_x, size_y, size_z]), *rng.uniform(0, [size_x, size_y, size_z]))
                 for _ in range(25)]
        data_a, costmap_a = start.copy(), costmap_start.copy()
        for line in lines:
            kernels.raytrace_line(data_a, costmap_a, size_x, *line, 40, kernels.ACTION_CLEAR_IN_MAP,
                                  unknown_threshold, mark_threshold, 0, 255, 0)
        data_b, costmap_b = start.copy(), costmap_start.copy()
        seen = np.zeros(size_x * size_y, dtype=np.uint8)
        crossed = np.empty(size_x * size_y, dtype=np.int64)
        count = 0
        for line in lines:
            count = kernels._walk_line(data_b, costmap_b, size_x, *line, 40, kernels.ACTION_CLEAR_DEFERRED,
                                       unknown_threshold, mark_threshold, 0, 255, 0, seen, crossed, count,
                                       NO_DONE_TABLE)
        assert np.array_equal(data_a, data_b)
        assert len(set(crossed[:count].tolist())) == count  # each column listed once
        for offset in crossed[:count]:
            kernels._column_to_map(data_b, costmap_b, offset, unknown_threshold, mark_threshold, 0, 255)
        assert np.array_equal(costmap_a, costmap_b)


NO_DONE_TABLE = np.zeros(0, dtype=np.int32)


def test_a_walk_already_made_is_skipped_and_changes_nothing():
    # many lines from one start to few end voxels (a dense cloud): with the
    # done table the repeated walks are skipped, and data, costmap and the
    # crossed columns are what walking every line gives
    from costmap_2d_py.kernels import voxel as kernels

    rng = np.random.default_rng(29)
    size_x, size_y, size_z = 30, 20, 10
    for trial in range(30):
        start, costmap_start = _random_columns_and_costs(rng, size_x * size_y)
        origin = rng.uniform(0, [size_x, size_y, size_z])
        ends = rng.uniform(0, [size_x, size_y, size_z], (12, 3))
        # 400 lines to points inside those 12 end voxels: same cell, other fractions
        lines = [(*origin, *(np.floor(ends[k]) + rng.uniform(0, 1, 3))) for k in rng.integers(0, 12, 400)]
        max_length = int(rng.integers(3, 40))
        results = []
        for done in (NO_DONE_TABLE, np.zeros(size_x * size_y * 16, dtype=np.int32)):
            data, costmap = start.copy(), costmap_start.copy()
            seen = np.zeros(size_x * size_y, dtype=np.uint8)
            crossed = np.empty(size_x * size_y, dtype=np.int64)
            count = 0
            for line in lines:
                if kernels.line_in_grid(size_x, size_y, size_z, *line):
                    count = kernels._walk_line(data, costmap, size_x, *line, max_length,
                                               kernels.ACTION_CLEAR_DEFERRED, 15, 0, 0, 255, 0, seen, crossed,
                                               count, done)
            results.append((data, costmap, sorted(crossed[:count].tolist()), done))
        (data_a, costmap_a, crossed_a, _), (data_b, costmap_b, crossed_b, done) = results
        assert np.array_equal(data_a, data_b) and np.array_equal(costmap_a, costmap_b) and crossed_a == crossed_b
        assert 0 < np.count_nonzero(done) <= 12


def test_clearing_a_dense_cloud_gives_what_clearing_it_in_small_parts_gives():
    # clear_observation remembers the walks made when the cloud has more
    # points than a quarter of the voxels; parts below that walk every ray.
    # Clearing is the same whatever the order and however often, so the
    # parts one after another must leave the same grids, bounds and ends.
    from costmap_2d_py.kernels import voxel as kernels

    rng = np.random.default_rng(31)
    size_x, size_y, size_z = 24, 20, 10
    n_voxels = size_x * size_y * 16
    for trial in range(6):
        data0, costmap0 = _random_columns_and_costs(rng, size_x * size_y)
        # a camera's cloud: points on a few surfaces, many per voxel at 0.05 m
        n = n_voxels // 4 + 500
        patches = rng.uniform([0.1, 0.1, 0.0], [1.1, 0.9, 1.8], (20, 3))
        cloud = (patches[rng.integers(0, 20, n)] + rng.normal(0, 0.03, (n, 3))).astype(np.float32)
        args = (0.6, 0.5, 0.4, 0.0, 0.0, 0.0, 0.05, 0.2, size_x * 0.05, size_y * 0.05, 1.9, 15, 0, 0, 255, 3.0, 60)
        bounds = (1e30, 1e30, -1e30, -1e30)

        def clear(data, costmap, part, bounds):
            ends = np.empty((part.shape[0], 3), dtype=np.float64)
            *bounds, traced = kernels.clear_observation(data, costmap, size_x, size_y, size_z, part, *args,
                                                        *bounds, ends)
            return tuple(bounds), ends[:traced]

        data_a, costmap_a = data0.copy(), costmap0.copy()
        bounds_a, ends_a = clear(data_a, costmap_a, cloud, bounds)
        data_b, costmap_b = data0.copy(), costmap0.copy()
        bounds_b, ends_b = bounds, []
        step = n_voxels // 4 - 1  # each part below the threshold
        for first in range(0, n, step):
            bounds_b, ends = clear(data_b, costmap_b, cloud[first:first + step], bounds_b)
            ends_b.append(ends)
        assert np.array_equal(data_a, data_b) and np.array_equal(costmap_a, costmap_b)
        assert bounds_a == bounds_b
        assert np.array_equal(ends_a, np.concatenate(ends_b))
        assert not np.array_equal(data_a, data0)  # something was cleared
