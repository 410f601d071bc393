"""Shared set-ups for layer tests: costmap_2d's testing_helper.h and its TenByTen map.

The reference's tests run a node named after the test ("inflation_tests",
"obstacle_tests"), a map_server serving test/TenByTen.yaml, and build a
LayeredCostmap with the add*Layer helpers of testing_helper.h. Here:

* `TestNode(name)`: an in-memory host tree — `root` is the node's global
  namespace "/" (the reference's g_nh), `private` is "/<name>" (its "~");
  a layer called `layer_name` gets the host "/<name>/<layer_name>".
* `TEN_BY_TEN`: the cells of TenByTen.pgm as the static layer turns them
  into costs (the picture drawn in obstacle_tests.cpp, 20 lethal cells;
  resolution 1 m, origin (0, 0)); `ten_by_ten_map()` the OccupancyGrid that
  map_server publishes for it (100 for the dark cells, 0 elsewhere).
* `count_values`, `print_map`, `printable_cost`: as in testing_helper.h.
* `add_static_layer`, `add_obstacle_layer`, `add_inflation_layer`,
  `add_observation`: as in testing_helper.h, same layer names ("static",
  "obstacles", "inflation") and the same initialize/addPlugin order.

`add_obstacle_layer` gives this package's ObstacleLayer and
`add_observation` adds to it a static marking + clearing Observation of
one point, as testing_helper.h does.
"""

import math
from types import SimpleNamespace as NS

import numpy as np

from costmap_2d_py.cost_values import (
    FREE_SPACE,
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    NO_INFORMATION,
)
from costmap_2d_py.host import InMemoryHost

MAX_Z = 1.0

# TenByTen as costs, row y = 0 first ("upper left is 0,0, lower right is 9,9").
TEN_BY_TEN = np.array(
    [
        [0, 0, 0, 0, 0, 0, 0, 254, 254, 254],
        [0, 0, 0, 0, 0, 0, 0, 254, 254, 254],
        [0, 0, 0, 254, 254, 254, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 254, 0, 0, 254, 254, 254],
        [0, 0, 0, 0, 254, 0, 0, 254, 254, 254],
        [0, 0, 0, 0, 0, 0, 0, 254, 254, 254],
        [0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
    ],
    dtype=np.uint8,
)
TEN_BY_TEN_RESOLUTION = 1.0
TEN_BY_TEN_ORIGIN = (0.0, 0.0)


def ten_by_ten_map(frame="map"):
    """The nav_msgs/OccupancyGrid map_server publishes for TenByTen.yaml."""
    data = np.where(TEN_BY_TEN == LETHAL_OBSTACLE, 100, 0).astype(np.int8).ravel()
    return NS(
        header=NS(frame_id=frame, stamp=0.0, seq=0),
        info=NS(
            width=10,
            height=10,
            resolution=TEN_BY_TEN_RESOLUTION,
            origin=NS(
                position=NS(x=TEN_BY_TEN_ORIGIN[0], y=TEN_BY_TEN_ORIGIN[1], z=0.0),
                orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0),
            ),
        ),
        data=data,
    )


class TestNode:
    """The hosts of one test "node": `root` ("/") and `private` ("/<name>")."""

    __test__ = False  # not a pytest test class

    def __init__(self, name):
        self.name = name
        self.root = InMemoryHost("/")
        self.private = self.root.child(name)

    def layer_host(self, layer_name):
        return self.private.child(layer_name)

    def set_param(self, name, value):
        self.root.set_param(name, value)


# -- inspection (testing_helper.h) ---------------------------------------------
def printable_cost(cost):
    if cost == NO_INFORMATION:
        return "?"
    if cost == LETHAL_OBSTACLE:
        return "L"
    if cost == INSCRIBED_INFLATED_OBSTACLE:
        return "I"
    if cost == FREE_SPACE:
        return "."
    return chr(ord("0") + (10 * int(cost) // 255))


def print_map(costmap):
    """The grid as printMap prints it (rows y = 0.., "%4d" per cell); returns the text."""
    lines = ["map:"]
    for row in costmap.costmap:
        lines.append("".join("%4d" % int(c) for c in row))
        lines.append("")
    return "\n".join(lines)


def count_values(costmap, value, equal=True):
    """How many cells equal `value` (or differ from it, with equal=False)."""
    hits = costmap.costmap == value
    return int(np.count_nonzero(hits if equal else ~hits))


# -- testing_helper.h's builders -------------------------------------------------------
def add_static_layer(layers, node):
    """A StaticLayer "static" fed TenByTen on /map (latched, like map_server)."""
    from costmap_2d_py.layers.static_layer import StaticLayer

    publisher = node.root.advertise("/map", "nav_msgs/OccupancyGrid", latch=True)
    publisher.publish(ten_by_ten_map())
    layer = StaticLayer()
    layers.add_plugin(layer)
    layer.initialize(layers, "static", node.layer_host("static"), node.root)
    return layer


def add_obstacle_layer(layers, node):
    """An ObstacleLayer "obstacles" (default parameters, no sources),
    initialized before it is added, as testing_helper.h does."""
    from costmap_2d_py.layers.obstacle_layer import ObstacleLayer

    layer = ObstacleLayer()
    layer.initialize(layers, "obstacles", node.layer_host("obstacles"), node.root)
    layers.add_plugin(layer)
    return layer


def add_observation(olayer, x, y, z=0.0, ox=0.0, oy=0.0, oz=MAX_Z):
    """One point (x, y, z) seen from (ox, oy, oz); obstacle and raytrace range
    100 m; added as a static marking and clearing observation. The point is
    stored as float32, as the reference's PointCloud2 holds it."""
    from costmap_2d_py.observation import Observation

    cloud = np.array([[x, y, z]], dtype=np.float32)
    olayer.add_static_observation(Observation((ox, oy, oz), cloud, 100.0, 100.0), True, True)


def add_inflation_layer(layers, node):
    from costmap_2d_py.layers.inflation_layer import InflationLayer

    layer = InflationLayer()
    layer.initialize(layers, "inflation", node.layer_host("inflation"), node.root)
    layers.add_plugin(layer)
    return layer


def nav2_raytrace_cells(x0, y0, x1, y1, max_length, min_length):
    """The cells, in order, of Nav2's Costmap2D::raytraceLine with min_length,
    written out plainly: the start moves min_length cells along the ray
    (truncated), the Bresenham walk from there is cut with the whole ray's
    length; a ray shorter than min_length visits nothing."""
    dx_full, dy_full = x1 - x0, y1 - y0
    dist = math.hypot(dx_full, dy_full)
    if dist < min_length:
        return []
    sx, sy = (int(x0 + dx_full / dist * min_length), int(y0 + dy_full / dist * min_length)) if dist > 0 else (x0, y0)
    dx, dy = x1 - sx, y1 - sy
    scale = 1.0 if dist == 0 else min(1.0, max_length / dist)
    if abs(dx) >= abs(dy):
        da, db, step_a, step_b = abs(dx), abs(dy), (1 if dx > 0 else -1, 0), (0, 1 if dy > 0 else -1)
    else:
        da, db, step_a, step_b = abs(dy), abs(dx), (0, 1 if dy > 0 else -1), (1 if dx > 0 else -1, 0)
    error, x, y, cells = da // 2, sx, sy, []
    for _ in range(min(int(scale * da), da)):
        cells.append((x, y))
        x, y = x + step_a[0], y + step_a[1]
        error += db
        if error >= da:
            x, y = x + step_b[0], y + step_b[1]
            error -= da
    cells.append((x, y))
    return cells
