"""The demo's floor plan: a 20 m x 15 m office drawn with numpy and saved in map_server's format.

`make demo` publishes maps/demo_floor.yaml + maps/demo_floor.pgm, which
`write_demo_map` makes (scripts/make_demo_map). The plan, in map metres
(origin (-10, -7.5), 0.05 m cells, 400 x 300):

* outer walls around x in [-9.5, 9.5], y in [-7, 7]; outside them the map is
  unknown (as a SLAM map's unexplored border);
* an east-west corridor, y in [-1, 1], with three doors to the north rooms
  (x = -6, 0, 6) and two to the south ones (x = -8, 6);
* north: three rooms split at x = -3 (no door) and x = 3 (a door at y = 5),
  a table in the middle room and, in the north-east corner, a closed
  closet whose inside is unknown;
* south: a hall with four pillars (x < 0) and a store room with a shelf
  along its east wall, joined by a door at y = -4.5.

Pixel values are map_saver's: 254 free, 0 occupied, 205 unknown (read in
trinary mode with occupied_thresh 0.65, free_thresh 0.196).

maps/demo_keepout.yaml + .pgm is the demo's keepout mask (a Nav2 filter
mask for the global costmap's KeepoutFilter): the floor's geometry, unknown
everywhere but one keepout zone in the south-west corner of the hall
(KEEPOUT_ZONES), away from the robot's loop.
"""

import os

import numpy as np

from costmap_2d_py.map_io import PIXEL_FREE, PIXEL_OCCUPIED, PIXEL_UNKNOWN, MapGrid, save_map

RESOLUTION = 0.05
ORIGIN_X, ORIGIN_Y = -10.0, -7.5
WIDTH_CELLS, HEIGHT_CELLS = 400, 300
WALL = 0.2

# Everything drawn: (x0, y0, x1, y1) rectangles in metres.
FREE_AREAS = [(-9.3, -6.8, 9.3, 6.8)]
WALLS = [
    # outer walls
    (-9.5, -7.0, 9.5, -6.8), (-9.5, 6.8, 9.5, 7.0), (-9.5, -7.0, -9.3, 7.0), (9.3, -7.0, 9.5, 7.0),
    # corridor, north side (doors at x -6.5..-5.5, -0.5..0.5, 5.5..6.5)
    (-9.3, 1.0, -6.5, 1.2), (-5.5, 1.0, -0.5, 1.2), (0.5, 1.0, 5.5, 1.2), (6.5, 1.0, 9.3, 1.2),
    # corridor, south side (doors at x -8.5..-7.5 and 5.5..6.5)
    (-9.3, -1.2, -8.5, -1.0), (-7.5, -1.2, 5.5, -1.0), (6.5, -1.2, 9.3, -1.0),
    # north rooms: x = -3 solid, x = 3 with a door at y 4.5..5.5
    (-3.1, 1.2, -2.9, 6.8), (2.9, 1.2, 3.1, 4.5), (2.9, 5.5, 3.1, 6.8),
    # south rooms: x = 0 with a door at y -5..-4
    (-0.1, -6.8, 0.1, -5.0), (-0.1, -4.0, 0.1, -1.2),
    # closet in the north-east corner
    (7.3, 4.8, 9.3, 5.0), (7.3, 4.8, 7.5, 6.8),
]
FURNITURE = [
    (-2.1, 4.1, -0.9, 4.9),  # table, north room
    (8.5, -6.0, 9.3, -2.0),  # shelf, store room
    # pillars, hall
    (-6.7, -3.2, -6.3, -2.8), (-3.7, -3.2, -3.3, -2.8), (-6.7, -5.9, -6.3, -5.5), (-3.7, -5.9, -3.3, -5.5),
]
UNKNOWN_AREAS = [(7.5, 5.0, 9.3, 6.8)]  # inside the closet
KEEPOUT_ZONES = [(-8.6, -6.2, -7.6, -5.4)]  # the keepout mask's occupied zone


def _cell_range(lo, hi, origin, size):
    """Cells whose centres lie in [lo, hi] metres along one axis -> slice."""
    first = int(np.ceil((lo - origin) / RESOLUTION - 0.5 - 1e-9))
    last = int(np.floor((hi - origin) / RESOLUTION - 0.5 + 1e-9))
    return slice(max(first, 0), min(last + 1, size))


def _fill(grid, rect, value):
    x0, y0, x1, y1 = rect
    grid[_cell_range(y0, y1, ORIGIN_Y, HEIGHT_CELLS), _cell_range(x0, x1, ORIGIN_X, WIDTH_CELLS)] = value


def demo_floor_pixels():
    """The plan as map_saver pixels: uint8 (300, 400), row 0 at the bottom
    (y = -7.5); 254 free, 0 occupied, 205 unknown."""
    grid = np.full((HEIGHT_CELLS, WIDTH_CELLS), PIXEL_UNKNOWN, dtype=np.uint8)
    for rect in FREE_AREAS:
        _fill(grid, rect, PIXEL_FREE)
    for rect in UNKNOWN_AREAS:
        _fill(grid, rect, PIXEL_UNKNOWN)
    for rect in WALLS + FURNITURE:
        _fill(grid, rect, PIXEL_OCCUPIED)
    return grid


def demo_floor_grid():
    """The plan as map_server publishes it (MapGrid, int8 0 / 100 / -1)."""
    pixels = demo_floor_pixels()
    data = np.full(pixels.shape, -1, dtype=np.int8)
    data[pixels == PIXEL_FREE] = 0
    data[pixels == PIXEL_OCCUPIED] = 100
    return MapGrid(data, RESOLUTION, ORIGIN_X, ORIGIN_Y, 0.0)


def demo_keepout_grid():
    """The keepout mask as map_server publishes it (MapGrid, int8): 100 in
    KEEPOUT_ZONES, -1 (unknown) elsewhere, on the floor's cells. Unknown, not
    free: the KeepoutFilter writes a free mask cell over an unknown master
    cell, and the floor's unknown border is to stay unknown."""
    pixels = np.full((HEIGHT_CELLS, WIDTH_CELLS), PIXEL_UNKNOWN, dtype=np.uint8)
    for rect in KEEPOUT_ZONES:
        _fill(pixels, rect, PIXEL_OCCUPIED)
    data = np.where(pixels == PIXEL_OCCUPIED, 100, -1).astype(np.int8)
    return MapGrid(data, RESOLUTION, ORIGIN_X, ORIGIN_Y, 0.0)


def write_demo_map(directory, name="demo_floor", grid=None):
    """Write <directory>/<name>.yaml and .pgm (the floor, or `grid`); returns the YAML path."""
    os.makedirs(directory, exist_ok=True)
    yaml_path, _ = save_map(os.path.join(directory, name + ".yaml"), demo_floor_grid() if grid is None else grid)
    return yaml_path


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(prog="make_demo_map", description=__doc__.split("\n\n")[0])
    parser.add_argument("directory", nargs="?", default="maps", help="where to write demo_floor.yaml/.pgm and demo_keepout.yaml/.pgm")
    args = parser.parse_args(argv)
    for name, grid in (("demo_floor", None), ("demo_keepout", demo_keepout_grid())):
        path = write_demo_map(args.directory, name, grid)
        print("wrote %s (%d x %d cells at %.2f m)" % (path, WIDTH_CELLS, HEIGHT_CELLS, RESOLUTION))
    return 0
