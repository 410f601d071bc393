#!/usr/bin/python3
"""rostest node for services.test: the clearing and get_cost services, and the raw costs, on a live node.

Everything expected is computed here: the static map's costs (lethal 254
where the map says 100, else free), the obstacle marks (254 at every cell
of BLOCK whose centre got a point), and each service's window from the
robot pose, the resolution and reset_distance by Nav2's rule (corners
x -/+ d / 2 to cells, clamped into the grid, the far one excluded). The
node's exact costs are mirrored from costmap_raw + costmap_raw_updates; the
OccupancyGrid mirror must be their translation.
"""

import math
import os
import subprocess
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PolygonStamped, PoseStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs import point_cloud2
from std_msgs.msg import Header
from std_srvs.srv import Empty

from costmap_2d_py.msg import Costmap, CostmapUpdate
from costmap_2d_py.srv import ClearCostmapAroundRobot, ClearCostmapExceptRegion, ClearEntireCostmap, GetCosts
from map_msgs.msg import OccupancyGridUpdate
from sensor_msgs.msg import PointCloud2

PKG = "costmap_2d_py"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
NODE = "/costmap_node"
NS = NODE + "/costmap"
WIDTH, HEIGHT, RES = 20, 16, 0.1
ROBOT = (1.13, 0.87)
LETHAL_MAP_CELLS = [(3, 3), (12, 8)]
BLOCK = (2, 18, 2, 14)  # x0, x1, y0, y1 of the marked cells
FOOTPRINT = [(0.25, 0.15), (-0.25, 0.15), (-0.25, -0.15), (0.25, -0.15)]
DEADLINE_S = 30.0


def static_costs():
    costs = np.zeros((HEIGHT, WIDTH), dtype=np.uint8)
    for x, y in LETHAL_MAP_CELLS:
        costs[y, x] = 254
    return costs


def nav2_window(reset_distance):
    def cell(v, n):
        if v < 0.0:
            return 0
        return min(int(math.floor(v / RES + 1e-9)), n - 1)
    return (cell(ROBOT[0] - reset_distance / 2, WIDTH), cell(ROBOT[1] - reset_distance / 2, HEIGHT),
            cell(ROBOT[0] + reset_distance / 2, WIDTH), cell(ROBOT[1] + reset_distance / 2, HEIGHT))


def marks():
    grid = np.zeros((HEIGHT, WIDTH), dtype=bool)
    x0, x1, y0, y1 = BLOCK
    grid[y0:y1, x0:x1] = True
    return grid


def combine(obstacle_marks):
    costs = static_costs()
    costs[obstacle_marks] = 254
    return costs


def translate(cost):
    return {0: 0, 253: 99, 254: 100, 255: -1}.get(int(cost), 1 + (97 * (int(cost) - 1)) // 251)


def bresenham(x0, y0, x1, y1):
    cells = []
    dx, dy = abs(x1 - x0), abs(y1 - y0)
    sx, sy = (1 if x1 >= x0 else -1), (1 if y1 >= y0 else -1)
    major, minor = (dx, dy) if dx >= dy else (dy, dx)
    err, a, b = major // 2, 0, 0
    for i in range(major + 1):
        cells.append((x0 + sx * i, y0 + sy * b) if dx >= dy else (x0 + sx * b, y0 + sy * i))
        err += minor
        if err >= major:
            err -= major
            b += 1
    return cells


class Mirror:
    """The node's costs from costmap_raw + costmap_raw_updates (and the OccupancyGrid pair)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.raw = None
        self.occ = None
        self.footprints = 0
        rospy.Subscriber(NS + "/costmap_raw_updates", CostmapUpdate, self.on_raw_update, queue_size=50)
        rospy.Subscriber(NS + "/costmap_updates", OccupancyGridUpdate, self.on_occ_update, queue_size=50)
        rospy.Subscriber(NS + "/costmap_raw", Costmap, self.on_raw, queue_size=5)
        rospy.Subscriber(NS + "/costmap", OccupancyGrid, self.on_occ, queue_size=5)
        rospy.Subscriber(NS + "/footprint", PolygonStamped, self.on_footprint, queue_size=50)

    def on_raw(self, msg):
        with self.lock:
            self.meta = msg.metadata
            self.raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.metadata.size_y,
                                                                       msg.metadata.size_x).copy()

    def on_raw_update(self, msg):
        with self.lock:
            if self.raw is not None:
                window = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.size_y, msg.size_x)
                self.raw[msg.y:msg.y + msg.size_y, msg.x:msg.x + msg.size_x] = window

    def on_occ(self, msg):
        with self.lock:
            self.occ = np.array(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)

    def on_occ_update(self, msg):
        with self.lock:
            if self.occ is not None:
                window = np.array(msg.data, dtype=np.int8).reshape(msg.height, msg.width)
                self.occ[msg.y:msg.y + msg.height, msg.x:msg.x + msg.width] = window

    def on_footprint(self, msg):
        with self.lock:
            self.footprints += 1

    def costs(self):
        with self.lock:
            return None if self.raw is None else self.raw.copy()


class ServicesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("services_test")
        cls.map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        cls.cloud_pub = rospy.Publisher("/test_cloud", PointCloud2, queue_size=5)
        grid = OccupancyGrid()
        grid.header.frame_id = "map"
        grid.info.resolution, grid.info.width, grid.info.height = RES, WIDTH, HEIGHT
        grid.info.origin.orientation.w = 1.0
        data = np.zeros((HEIGHT, WIDTH), dtype=np.int8)
        for x, y in LETHAL_MAP_CELLS:
            data[y, x] = 100
        grid.data = data.reshape(-1).tolist()
        cls.map_pub.publish(grid)
        cls.mirror = Mirror()
        for name in ("clear_entirely", "clear_around_robot", "clear_except_region", "get_cost"):
            rospy.wait_for_service(NS + "/" + name, 60.0)
        rospy.wait_for_service(NODE + "/clear_costmaps", 60.0)
        cls.clear_around = rospy.ServiceProxy(NS + "/clear_around_robot", ClearCostmapAroundRobot)
        cls.clear_except = rospy.ServiceProxy(NS + "/clear_except_region", ClearCostmapExceptRegion)
        cls.clear_entirely = rospy.ServiceProxy(NS + "/clear_entirely", ClearEntireCostmap)
        cls.get_cost = rospy.ServiceProxy(NS + "/get_cost", GetCosts)
        cls.clear_costmaps = rospy.ServiceProxy(NODE + "/clear_costmaps", Empty)

    # -- helpers ---------------------------------------------------------------------
    def wait_for_costs(self, expected, what):
        deadline = time.time() + DEADLINE_S
        costs = None
        while time.time() < deadline and not rospy.is_shutdown():
            costs = self.mirror.costs()
            if costs is not None and costs.shape == expected.shape and (costs == expected).all():
                return costs
            time.sleep(0.05)
        if costs is None:
            self.fail("%s: no costmap_raw received" % what)
        diff = np.argwhere(costs != expected)
        self.fail("%s: %d cells differ, first (x, y, got, want): %s" % (
            what, len(diff), [(int(x), int(y), int(costs[y, x]), int(expected[y, x])) for y, x in diff[:8]]))

    def poll_costs(self, expected, seconds):
        deadline = time.time() + seconds
        while time.time() < deadline:
            costs = self.mirror.costs()
            if costs is not None and costs.shape == expected.shape and (costs == expected).all():
                return True
            time.sleep(0.05)
        return False

    def wait_cycles(self, count=3):
        start = self.mirror.footprints
        deadline = time.time() + DEADLINE_S
        while self.mirror.footprints < start + count and time.time() < deadline:
            time.sleep(0.02)

    def publish_cloud(self, cells):
        header = Header(frame_id="map", stamp=rospy.Time.now())
        points = [((x + 0.5) * RES, (y + 0.5) * RES, 0.5) for x, y in cells]
        self.cloud_pub.publish(point_cloud2.create_cloud_xyz32(header, points))

    def mark_block(self):
        """Mark every BLOCK cell, then make the newest observation empty, so
        the marks stay but are not made again."""
        x0, x1, y0, y1 = BLOCK
        deadline = time.time() + DEADLINE_S
        while self.cloud_pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)
        block = [(x, y) for y in range(y0, y1) for x in range(x0, x1)]
        expected = combine(marks())
        # a sensor publishes again and again: so does this one until its marks are in
        while time.time() < deadline:
            self.publish_cloud(block)
            if self.poll_costs(expected, 1.0):
                break
        self.wait_for_costs(expected, "the marked block")
        self.publish_cloud([])
        self.wait_cycles()

    # -- the tests, in order ----------------------------------------------------------
    def test_1_clear_except_region(self):
        self.mark_block()
        response = self.clear_except(reset_distance=0.4, plugins=[])
        self.assertTrue(response.success)
        x0, y0, x1, y1 = nav2_window(0.4)
        self.assertEqual((x0, y0, x1, y1), (9, 6, 13, 10))
        kept = np.zeros((HEIGHT, WIDTH), dtype=bool)
        kept[y0:y1, x0:x1] = True
        self.wait_for_costs(combine(marks() & kept), "after clear_except_region 0.4")

    def test_2_clear_around_robot(self):
        self.mark_block()
        # doc/topics.md's command
        command = ["rosservice", "call", "/costmap_node/costmap/clear_around_robot", "{reset_distance: 0.8, plugins: []}"]
        self.assertEqual(self.run_command(command).strip(), "success: True")
        x0, y0, x1, y1 = nav2_window(0.8)
        self.assertEqual((x0, y0, x1, y1), (7, 4, 15, 12))
        cleared = np.zeros((HEIGHT, WIDTH), dtype=bool)
        cleared[y0:y1, x0:x1] = True
        # the static layer is not clearable: its lethal cell (12, 8) stays inside the square
        self.wait_for_costs(combine(marks() & ~cleared), "after clear_around_robot 0.8")

    def test_3_bad_requests_change_nothing(self):
        before = self.mirror.costs()
        self.assertFalse(self.clear_around(reset_distance=float("nan"), plugins=[]).success)
        self.assertFalse(self.clear_around(reset_distance=-1.0, plugins=[]).success)
        self.assertFalse(self.clear_except(reset_distance=float("inf"), plugins=[]).success)
        self.assertFalse(self.clear_around(reset_distance=1.0, plugins=["no_such_layer"]).success)
        self.assertFalse(self.clear_entirely(plugins=["obstacle_layer", "no_such_layer"]).success)
        self.assertFalse(self.get_cost(use_footprint=False, poses=[]).success)
        self.wait_cycles(5)
        self.assertTrue((self.mirror.costs() == before).all())

    def pose(self, x, y, yaw=0.0):
        msg = PoseStamped()
        msg.header.frame_id = "map"
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        return msg

    def test_4_get_cost_equals_the_published_raw_cells(self):
        costs = self.mirror.costs()
        cells = [(3, 3), (2, 2), (10, 6), (17, 13), (0, 0), (12, 8)]
        poses = [self.pose((x + 0.3) * RES, (y + 0.6) * RES) for x, y in cells] + [self.pose(-0.5, 0.2)]
        response = self.get_cost(use_footprint=False, poses=poses)
        self.assertEqual(list(response.costs), [float(costs[y, x]) for x, y in cells] + [254.0])
        self.assertFalse(response.success)  # the last pose is off the map
        # footprint: the highest cost on the outline of the footprint placed at the pose
        for x, y, yaw in ((0.75, 0.55, 0.0), (1.13, 0.87, 0.3), (0.45, 0.45, -0.7)):
            c, s = math.cos(yaw), math.sin(yaw)
            corners = [(int((x + c * px - s * py) // RES), int((y + s * px + c * py) // RES)) for px, py in FOOTPRINT]
            outline = [cell for i in range(4) for cell in bresenham(*corners[i], *corners[(i + 1) % 4])]
            expected = max(int(costs[cy, cx]) for cx, cy in outline)
            response = self.get_cost(use_footprint=True, poses=[self.pose(x, y, yaw)])
            self.assertTrue(response.success)
            self.assertEqual(list(response.costs), [float(expected)], (x, y, yaw))

    def test_4b_the_documented_example(self):
        # examples/costmap_services.py (doc/python_api.md) against the mirrored costs
        self.mark_block()
        costs = self.mirror.costs()
        out = self.run_command(["/usr/bin/python3", "examples/costmap_services.py"]).splitlines()
        self.assertEqual(out[0], "cost at (0.45, 0.35): %d (success True)" % costs[3, 4])
        yaw = 0.5
        c, s = math.cos(yaw), math.sin(yaw)
        corners = [(int((0.45 + c * px - s * py) // RES), int((0.35 + s * px + c * py) // RES)) for px, py in FOOTPRINT]
        if all(0 <= x < WIDTH and 0 <= y < HEIGHT for x, y in corners):
            outline = [cell for i in range(4) for cell in bresenham(*corners[i], *corners[(i + 1) % 4])]
            expected = max(int(costs[cy, cx]) for cx, cy in outline)
        else:
            expected = 254
        self.assertEqual(out[1], "footprint cost at (0.45, 0.35, 0.5): %d" % expected)
        self.assertEqual(out[2], "clear_around_robot 1.0: success True")
        x0, y0, x1, y1 = nav2_window(1.0)
        cleared = np.zeros((HEIGHT, WIDTH), dtype=bool)
        cleared[y0:y1, x0:x1] = True
        self.wait_for_costs(combine(marks() & ~cleared), "after the example's clear_around_robot 1.0")

    def run_command(self, command):
        result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, 0, "%s: %s %s" % (command, result.stdout, result.stderr))
        return result.stdout

    def test_5_clear_entirely(self):
        self.mark_block()
        self.assertTrue(self.clear_entirely(plugins=["obstacle_layer"]).success)
        self.wait_for_costs(static_costs(), "after clear_entirely [obstacle_layer]")
        self.mark_block()
        self.assertTrue(self.clear_entirely(plugins=[]).success)
        self.wait_for_costs(static_costs(), "after clear_entirely")

    def test_6_node_clear_costmaps(self):
        self.mark_block()
        self.run_command(["rosservice", "call", "/costmap_node/clear_costmaps"])  # doc/topics.md's command
        self.wait_for_costs(static_costs(), "after ~clear_costmaps")

    def test_7_occupancy_grid_is_the_translation_of_the_raw_costs(self):
        self.wait_cycles(3)
        with self.mirror.lock:
            raw, occ, meta = self.mirror.raw.copy(), self.mirror.occ.copy(), self.mirror.meta
        self.assertEqual(occ.tolist(), np.vectorize(translate)(raw).astype(np.int8).tolist())
        self.assertEqual((meta.layer, meta.size_x, meta.size_y), ("master", WIDTH, HEIGHT))
        self.assertAlmostEqual(meta.resolution, RES, places=6)


if __name__ == "__main__":
    rostest.rosrun(PKG, "services", ServicesTest)
