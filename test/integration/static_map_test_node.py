#!/usr/bin/python3
"""rostest node for static_map.test: the node's output on a small static map, cell by cell.

The expected grid is computed here from the map and the reference's rules,
independently of the package: the static layer's interpretation (lethal at
>= 100, -1 unknown, otherwise value / 100 * 254 since trinary_costmap is
off), the inflation cost of a cell at distance d cells from its lethal cell
(254 at 0; 253 while d * resolution <= inscribed radius; else
int(252 * exp(-factor * (d * resolution - inscribed)))), within
ceil(radius / resolution) cells, never lowering a cost and leaving an
unknown cell unknown unless the cost is >= 253; then costmap_2d's
translation table (0 -> 0, 1..252 -> 1 + 97 (c - 1) / 251, 253 -> 99,
254 -> 100, 255 -> -1). The two lethal cells are more than two radii
apart, so each inflated cell has one source, and the reference's wavefront
gives exactly these values.
"""

import math
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import PolygonStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

PKG = "costmap_2d_py"
NS = "/costmap_node/costmap"
F32 = lambda v: float(np.float32(v))  # noqa: E731

WIDTH, HEIGHT = 12, 10
RESOLUTION = 0.1
ORIGIN = (-0.5, -0.3)
LETHAL_CELLS = [(4, 5), (10, 1)]
UNKNOWN_CELLS = [(9, 3), (10, 2), (0, 0), (1, 0), (2, 0), (3, 0)]
SCALED_CELLS = {(7, 5): 50, (1, 8): 30, (6, 3): 99}
ROBOT_X, ROBOT_Y = 0.2, 0.1
FOOTPRINT = [(0.1, 0.1), (-0.1, 0.1), (-0.1, -0.1), (0.1, -0.1)]


def map_values():
    values = np.zeros((HEIGHT, WIDTH), dtype=np.int8)
    for x, y in LETHAL_CELLS:
        values[y, x] = 100
    for x, y in UNKNOWN_CELLS:
        values[y, x] = -1
    for (x, y), v in SCALED_CELLS.items():
        values[y, x] = v
    return values


def translate(cost):
    if cost == 0:
        return 0
    if cost == 253:
        return 99
    if cost == 254:
        return 100
    if cost == 255:
        return -1
    return 1 + (97 * (cost - 1)) // 251


def expected_costs(cost_scaling_factor):
    # the grid takes the message's float32 resolution; the footprint string is parsed as float
    resolution = F32(RESOLUTION)
    inscribed = F32(0.1)
    cell_radius = int(math.ceil(0.3 / resolution))
    static = np.zeros((HEIGHT, WIDTH), dtype=np.int64)
    values = map_values()
    for y in range(HEIGHT):
        for x in range(WIDTH):
            v = int(values[y, x]) & 0xFF
            if v == 255:
                static[y, x] = 255
            elif v >= 100:
                static[y, x] = 254
            else:
                static[y, x] = int(v / 100.0 * 254)
    costs = static.copy()
    for sx, sy in LETHAL_CELLS:
        for y in range(HEIGHT):
            for x in range(WIDTH):
                d = math.hypot(x - sx, y - sy)
                if d > cell_radius or d == 0:
                    continue
                if d * resolution <= inscribed:
                    cost = 253
                else:
                    cost = int(252 * math.exp(-1.0 * cost_scaling_factor * (d * resolution - inscribed)))
                old = costs[y, x]
                if old == 255:
                    if cost >= 253:
                        costs[y, x] = cost
                else:
                    costs[y, x] = max(old, cost)
    return costs


def expected_occupancy(cost_scaling_factor):
    costs = expected_costs(cost_scaling_factor)
    return np.vectorize(translate)(costs).astype(np.int8)


class StaticMapTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.grid = None
        cls.info = None
        cls.full_grids = []
        cls.updates = []
        cls.footprints = []
        msg = OccupancyGrid()
        msg.header.frame_id = "map"
        msg.header.stamp = rospy.Time.now()
        msg.info.resolution = RESOLUTION
        msg.info.width, msg.info.height = WIDTH, HEIGHT
        msg.info.origin.position.x, msg.info.origin.position.y = ORIGIN
        msg.info.origin.orientation.w = 1.0
        msg.data = map_values().reshape(-1).tolist()
        cls.map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        cls.map_pub.publish(msg)
        cls.subs = [
            rospy.Subscriber(NS + "/costmap", OccupancyGrid, cls.on_grid, queue_size=10),
            rospy.Subscriber(NS + "/costmap_updates", OccupancyGridUpdate, cls.on_update, queue_size=50),
            rospy.Subscriber(NS + "/footprint", PolygonStamped, cls.footprints.append, queue_size=10),
        ]

    @classmethod
    def on_grid(cls, msg):
        with cls.lock:
            cls.full_grids.append(msg)
            cls.info = msg.info
            cls.grid = np.array(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)

    @classmethod
    def on_update(cls, msg):
        with cls.lock:
            cls.updates.append(msg)
            if cls.grid is None:
                return
            window = np.array(msg.data, dtype=np.int8).reshape(msg.height, msg.width)
            cls.grid[msg.y:msg.y + msg.height, msg.x:msg.x + msg.width] = window

    def wait_for_grid(self, expected, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                if self.grid is not None and self.grid.shape == expected.shape and (self.grid == expected).all():
                    return
            time.sleep(0.05)
        with self.lock:
            got = None if self.grid is None else self.grid.copy()
        if got is None or got.shape != expected.shape:
            self.fail("no %s grid on %s/costmap (got %s)" % (expected.shape, NS, None if got is None else got.shape))
        diff = np.argwhere(got != expected)
        self.fail("%d cells differ, (row, col) got/expected: %s" % (
            len(diff), [(tuple(rc), int(got[tuple(rc)]), int(expected[tuple(rc)])) for rc in diff[:10]]))

    def test_1_costs_geometry_and_translation(self):
        expected = expected_occupancy(10.0)
        # the table is exercised: scaled static costs, inflation, inscribed, lethal, unknown
        self.assertEqual(expected[5, 7], translate(int(50 / 100.0 * 254)))
        self.assertEqual(sorted(set(expected.reshape(-1).tolist()) & {-1, 99, 100}), [-1, 99, 100])
        self.wait_for_grid(expected)
        info = self.info
        self.assertEqual((info.width, info.height), (WIDTH, HEIGHT))
        self.assertEqual(info.resolution, F32(RESOLUTION))
        resolution = F32(RESOLUTION)
        self.assertEqual(info.origin.position.x, (ORIGIN[0] + 0.5 * resolution) - resolution / 2)
        self.assertEqual(info.origin.position.y, (ORIGIN[1] + 0.5 * resolution) - resolution / 2)
        self.assertEqual(self.full_grids[-1].header.frame_id, "map")
        # a static map: the updated window is republished, the whole map
        deadline = time.monotonic() + 30.0
        while not self.updates and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(self.updates, "no costmap_updates")
        last = self.updates[-1]
        self.assertEqual((last.x, last.y, last.width, last.height), (0, 0, WIDTH, HEIGHT))

    def test_2_footprint(self):
        deadline = time.monotonic() + 30.0
        while not self.footprints and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(self.footprints, "no footprint published")
        msg = self.footprints[-1]
        self.assertEqual(msg.header.frame_id, "map")
        got = [(p.x, p.y, p.z) for p in msg.polygon.points]
        expected = [(F32(ROBOT_X + (F32(px) * 1.0 - F32(py) * 0.0)), F32(ROBOT_Y + (F32(px) * 0.0 + F32(py) * 1.0)),
                     0.0) for px, py in FOOTPRINT]
        self.assertEqual(got, expected)

    def test_3_reconfigure_layer_and_size_lock(self):
        client = Client(NS + "/inflation_layer", timeout=30)
        try:
            client.update_configuration({"cost_scaling_factor": 5.0})
        finally:
            client.close()
        self.assertEqual(rospy.get_param(NS + "/inflation_layer/cost_scaling_factor"), 5.0)
        self.wait_for_grid(expected_occupancy(5.0))
        # the static layer locked the size: a new width does not resize
        client = Client(NS, timeout=30)
        try:
            config = client.update_configuration({"width": 3})
            self.assertEqual(config["width"], 3)
        finally:
            client.close()
        time.sleep(1.0)
        with self.lock:
            self.assertEqual(self.grid.shape, (HEIGHT, WIDTH))
        self.assertEqual(rospy.get_param(NS + "/width"), 3)


if __name__ == "__main__":
    rospy.init_node("static_map_test")
    rostest.rosrun(PKG, "static_map", StaticMapTest)
