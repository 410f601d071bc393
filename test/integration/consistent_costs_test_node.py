#!/usr/bin/python3
"""rostest node for consistent_costs.test: costmap_2d's costmap_tester.cpp (checkConsistentCosts).

The noetic costmap_tester has its expectations commented out (every
expected lowest cost is 0, so it cannot fail); this node checks what the
original tester meant, with the inflation layer's own cost function:

* a neighbour of a lethal cell, at cell distance d, costs at least
  compute_cost(d), unless d is beyond the cell inflation radius and the
  neighbour is free;
* a neighbour of an inscribed cell costs at least
  compute_cost(cell inscribed radius + d + 1), with the same exception.

The static map has blobs, walls and unknown patches; a LaserScan on
base_scan adds marked obstacles in the voxel layer.
"""

import math
import time
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan

from costmap_2d_py import cost_values
from costmap_2d_py.layers.inflation_layer import InflationLayer
from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS
from costmap_2d_py.ros.ros_host import RosHost

PKG = "costmap_2d_py"


def make_map():
    rng = np.random.default_rng(7)
    width, height = 120, 90
    data = np.zeros((height, width), dtype=np.int8)
    data[0, :] = data[-1, :] = 100
    data[:, 0] = data[:, -1] = 100
    data[30:33, 20:70] = 100
    data[50:80, 90] = 100
    for _ in range(25):
        x, y = rng.integers(5, width - 5), rng.integers(5, height - 5)
        data[y:y + rng.integers(1, 4), x:x + rng.integers(1, 4)] = 100
    data[60:70, 10:25] = -1
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.header.stamp = rospy.Time.now()
    msg.info.resolution = 0.05
    msg.info.width, msg.info.height = width, height
    msg.info.origin.orientation.w = 1.0
    msg.data = data.reshape(-1).tolist()
    return msg


class CostmapTester(unittest.TestCase):
    def test_check_consistent_costs(self):
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        map_pub.publish(make_map())
        scan_pub = rospy.Publisher("/base_scan", LaserScan, queue_size=10)
        costmap_ros = Costmap2DROS("test_costmap", RosHost())
        try:
            deadline = time.monotonic() + rospy.get_param("~wait_time", 30.0)
            while time.monotonic() < deadline and not rospy.is_shutdown():
                scan = LaserScan()
                scan.header.frame_id = "base_link"
                scan.header.stamp = rospy.Time.now()
                scan.angle_min, scan.angle_max = -1.5, 1.5
                scan.angle_increment = 3.0 / 60
                scan.range_min, scan.range_max = 0.1, 5.0
                scan.ranges = [1.0 + 0.01 * i for i in range(61)]
                scan_pub.publish(scan)
                time.sleep(0.1)
            self.check_consistent_costs(costmap_ros)
        finally:
            costmap_ros.shutdown()

    def check_consistent_costs(self, costmap_ros):
        layered = costmap_ros.get_layered_costmap()
        inflation = [p for p in layered.get_plugins() if isinstance(p, InflationLayer)]
        self.assertEqual(len(inflation), 1, "the pre-Hydro migration gives one inflation layer")
        inflation = inflation[0]
        costmap = costmap_ros.get_costmap()
        with costmap.get_mutex():
            grid = costmap.costmap.astype(np.int64)
        self.assertEqual(grid.shape, (90, 120))
        self.assertGreater(int((grid == cost_values.LETHAL_OBSTACLE).sum()), 100)
        self.assertGreater(int((grid == cost_values.INSCRIBED_INFLATED_OBSTACLE).sum()), 100)
        cell_inflation_radius = inflation.cell_inflation_radius
        cell_inscribed_radius = inflation.inscribed_radius / costmap.resolution
        failures = []
        height, width = grid.shape
        for oy in (-1, 0, 1):
            for ox in (-1, 0, 1):
                distance = math.hypot(ox, oy)
                # cell (x, y) and its neighbour (x + ox, y + oy), wherever both are in the map
                cell = grid[max(0, -oy):height - max(0, oy), max(0, -ox):width - max(0, ox)]
                neighbour = grid[max(0, oy):height - max(0, -oy), max(0, ox):width - max(0, -ox)]
                for cost, lowest_at in ((cost_values.LETHAL_OBSTACLE, distance),
                                        (cost_values.INSCRIBED_INFLATED_OBSTACLE,
                                         cell_inscribed_radius + distance + 1)):
                    expected = inflation.compute_cost(lowest_at)
                    excused = (lowest_at > cell_inflation_radius) & (neighbour == cost_values.FREE_SPACE)
                    bad = (cell == cost) & (neighbour < expected) & ~excused
                    for y, x in np.argwhere(bad)[:5]:
                        failures.append("cell (%d, %d) cost %d, neighbour offset (%d, %d) cost %d < %d"
                                        % (x, y, cost, ox, oy, neighbour[y, x], expected))
        self.assertEqual(failures, [])


if __name__ == "__main__":
    rospy.init_node("costmap_tester_node")
    rostest.rosrun(PKG, "simple_driving_test", CostmapTester)
