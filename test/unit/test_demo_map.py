"""Tests of costmap_2d_py.sim.demo_map: the bundled maps/demo_floor.* are what the generator makes, and the
generated map has the features the plan (the module's docstring) gives in numbers, measured on the grid: walls
where it says and 0.2 m thick, each door where it says and 1 m wide, the unknown border, which rooms the doors
join, the closed closet."""

import os

import numpy as np

from costmap_2d_py.sim import demo_map
from costmap_2d_py.map_io import load_map, parse_map_yaml

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUNDLED = os.path.join(REPO, "maps", "demo_floor.yaml")


def cell(grid, x, y):
    return int(grid.data[int((y - grid.origin_y) / grid.resolution), int((x - grid.origin_x) / grid.resolution)])


def test_bundled_files_are_the_generated_plan(tmp_path):
    bundled = load_map(BUNDLED)
    generated = demo_map.demo_floor_grid()
    np.testing.assert_array_equal(bundled.data, generated.data)
    assert (bundled.resolution, bundled.origin_x, bundled.origin_y, bundled.origin_yaw) == (0.05, -10.0, -7.5, 0.0)
    # and writing it again gives the same bytes
    path = demo_map.write_demo_map(str(tmp_path))
    for ext in (".yaml", ".pgm"):
        with open(os.path.splitext(path)[0] + ext, "rb") as a, open(os.path.splitext(BUNDLED)[0] + ext, "rb") as b:
            assert a.read() == b.read()


def test_bundled_yaml_is_trinary_map_saver_style():
    meta = parse_map_yaml(BUNDLED)
    assert (meta.mode, meta.negate, meta.occupied_thresh, meta.free_thresh) == ("trinary", False, 0.65, 0.196)
    assert meta.image == os.path.join(REPO, "maps", "demo_floor.pgm")


def test_plan_features():
    grid = demo_map.demo_floor_grid()
    assert (grid.width, grid.height) == (400, 300)
    assert set(np.unique(grid.data).tolist()) == {-1, 0, 100}
    assert cell(grid, -9.8, 0.0) == -1 and cell(grid, 0.0, 7.3) == -1  # outside the outer walls
    assert cell(grid, -9.4, 0.0) == 100 and cell(grid, 0.0, 6.9) == 100  # outer walls
    assert cell(grid, -8.0, 0.0) == 0  # the corridor
    assert cell(grid, -2.0, 1.1) == 100 and cell(grid, 0.0, 1.1) == 0  # corridor wall, and a door in it
    assert cell(grid, -8.0, -1.1) == 0 and cell(grid, 6.0, -1.1) == 0  # the south doors
    assert cell(grid, 3.0, 5.0) == 0 and cell(grid, 3.0, 3.0) == 100  # door between the north rooms
    assert cell(grid, 0.0, -4.5) == 0 and cell(grid, 0.0, -6.0) == 100  # door between the south rooms
    assert cell(grid, -6.5, -3.0) == 100 and cell(grid, -5.0, -3.0) == 0  # a pillar in the hall
    assert cell(grid, -1.5, 4.5) == 100  # the table
    assert cell(grid, 8.4, 6.0) == -1  # inside the closet
    # walls are 0.2 m: the corridor's north wall at x = -2 is rows 170..173 (y 1.0 .. 1.2)
    column = grid.data[:, int((-2.0 + 10.0) / 0.05)]
    assert (np.nonzero(column[150:200] == 100)[0] + 150).tolist() == [170, 171, 172, 173]


def test_bundled_keepout_mask_is_the_generated_one(tmp_path):
    bundled = load_map(os.path.join(REPO, "maps", "demo_keepout.yaml"))
    generated = demo_map.demo_keepout_grid()
    np.testing.assert_array_equal(bundled.data, generated.data)
    assert (bundled.resolution, bundled.origin_x, bundled.origin_y) == (0.05, -10.0, -7.5)
    # one 1.0 x 0.8 m zone of 100s, on free floor, the rest unknown (-1: leaves the map alone)
    assert set(np.unique(bundled.data).tolist()) == {-1, 100}
    assert int(np.count_nonzero(bundled.data == 100)) == 20 * 16
    floor = demo_map.demo_floor_grid()
    assert np.all(floor.data[bundled.data == 100] == 0)
    assert cell(bundled, -8.1, -5.8) == 100 and cell(bundled, -7.0, -5.8) == -1
    path = demo_map.write_demo_map(str(tmp_path), "demo_keepout", generated)
    for ext in (".yaml", ".pgm"):
        with open(os.path.splitext(path)[0] + ext, "rb") as a, \
                open(os.path.join(REPO, "maps", "demo_keepout" + ext), "rb") as b:
            assert a.read() == b.read()


RES, X0, Y0 = 0.05, -10.0, -7.5  # the plan: 0.05 m cells, origin (-10, -7.5)


def column_of(x):
    return int(round((x - X0) / RES - 0.5))


def row_of(y):
    return int(round((y - Y0) / RES - 0.5))


def area(x0, y0, x1, y1):
    """The cells whose centres lie in the rectangle (metres), as (rows, columns) slices."""
    return (slice(row_of(y0 + RES / 2), row_of(y1 - RES / 2) + 1),
            slice(column_of(x0 + RES / 2), column_of(x1 - RES / 2) + 1))


def runs(line, value):
    """[(first, last)] index runs where `line` == value."""
    hit = np.concatenate([[False], line == value, [False]])
    edges = np.flatnonzero(hit[1:] != hit[:-1])
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def doors(line, lo, hi, coordinate):
    """(centre metres, width metres) of the free gaps in a wall `line`
    (cells along x or y) between the metres lo and hi."""
    first, last = (int(round((v - coordinate) / RES - 0.5)) for v in (lo, hi))
    gaps = runs(line[first:last + 1], 0)
    return [(round(coordinate + (first + (a + b + 1) / 2.0) * RES, 3), round((b - a + 1) * RES, 3)) for a, b in gaps]


def reachable(free, start):
    """Cells of `free` 4-connected to `start` (row, column)."""
    seen = np.zeros_like(free)
    seen[start] = True
    while True:
        grown = seen.copy()
        grown[1:] |= seen[:-1]
        grown[:-1] |= seen[1:]
        grown[:, 1:] |= seen[:, :-1]
        grown[:, :-1] |= seen[:, 1:]
        grown &= free
        if (grown == seen).all():
            return seen
        seen = grown


def test_the_plans_numbers_on_the_grid():
    grid = demo_map.demo_floor_grid()
    data = grid.data
    assert (grid.width, grid.height, grid.resolution, grid.origin_x, grid.origin_y) == (400, 300, RES, X0, Y0)
    assert set(np.unique(data).tolist()) == {-1, 0, 100}
    # outer walls around x in [-9.5, 9.5], y in [-7, 7], 0.2 m thick; outside them unknown
    inside_y, inside_x = area(-9.5, -7.0, 9.5, 7.0)
    assert (data[row_of(-6.9), inside_x] == 100).all() and (data[row_of(6.9), inside_x] == 100).all()
    assert (data[inside_y, column_of(-9.4)] == 100).all() and (data[inside_y, column_of(9.4)] == 100).all()
    outside = np.ones(data.shape, dtype=bool)
    outside[inside_y, inside_x] = False
    assert (data[outside] == -1).all()
    for line in (data[:, column_of(0.5)], data[row_of(2.0), :]):  # through the outer walls
        walls = runs(line, 100)
        assert walls[0][1] - walls[0][0] + 1 == 4 and walls[-1][1] - walls[-1][0] + 1 == 4
    # the corridor, y in [-1, 1]: its walls are 0.2 m thick, outside it
    corridor = data[area(-9.3, -1.0, 9.3, 1.0)]
    assert (corridor == 0).all()
    # a north-south line clear of doors and furniture: four walls 0.2 m thick (cell edges, metres)
    column = data[:, column_of(-4.5)]
    walls = [(round(Y0 + a * RES, 6), round(Y0 + (b + 1) * RES, 6)) for a, b in runs(column, 100)]
    assert walls == [(-7.0, -6.8), (-1.2, -1.0), (1.0, 1.2), (6.8, 7.0)]
    # three doors to the north rooms (x = -6, 0, 6), two to the south ones (x = -8, 6), each 1 m
    assert doors(data[row_of(1.1)], -9.3, 9.3, X0) == [(-6.0, 1.0), (0.0, 1.0), (6.0, 1.0)]
    assert doors(data[row_of(-1.1)], -9.3, 9.3, X0) == [(-8.0, 1.0), (6.0, 1.0)]
    # north: rooms split at x = -3 (no door) and x = 3 (a door at y = 5)
    assert doors(data[:, column_of(-3.0)], 1.2, 6.8, Y0) == []
    assert doors(data[:, column_of(3.0)], 1.2, 6.8, Y0) == [(5.0, 1.0)]
    # south: the hall and the store room joined by a door at y = -4.5 (the wall at x = 0)
    assert doors(data[:, column_of(0.0)], -6.8, -1.2, Y0) == [(-4.5, 1.0)]
    # the doors join every room to the corridor; the closet in the north-east corner is closed, unknown inside
    joined = reachable(data == 0, (row_of(0.0), column_of(-8.0)))
    for x, y in ((-6.0, 4.0), (0.0, 4.0), (5.0, 6.0), (-5.0, -4.0), (5.0, -4.0), (8.0, 3.0)):
        assert joined[row_of(y), column_of(x)], (x, y)
    assert data[row_of(6.0), column_of(8.4)] == -1
    assert (data == 0).sum() == joined.sum()  # no free cell is shut off (the closet holds none)
    # the hall (x < 0, south) holds four pillars: occupied islands clear of every wall
    hall = data[area(-9.3, -6.8, -0.1, -1.2)]
    islands, left = 0, hall == 100
    while left.any():
        start = tuple(int(v) for v in np.argwhere(left)[0])
        island = reachable(hall == 100, start)
        assert not (island[0].any() or island[-1].any() or island[:, 0].any() or island[:, -1].any())
        left &= ~island
        islands += 1
    assert islands == 4
