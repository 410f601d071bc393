"""Tests of costmap_2d_py.sim.demo_map: the bundled maps/demo_floor.* are what the generator makes, and the plan's features."""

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
