#!/usr/bin/python3
"""rostest node for nav2_options.test: static footprint clearing and the min ranges, cell by cell.

Expected grids, worked out here from Nav2's rules:
* static_costmap: a 20 x 20 all-lethal map (0.1 m cells); the footprint
  (+-0.25 m around the robot at (1.03, 1.07)) covers the cells from
  int(corner / resolution) to int(corner / resolution) on each axis, which
  the layer clears to free; everything else stays lethal (100);
* scan_costmap (unknown space tracked, 40 x 40 cells): the scan's points
  (laser at the robot, beams at -0.5, 0, 0.5 rad, ranges 0.4, 1.5, 2.0 m)
  are marked unless nearer than obstacle_min_range (0.5 m), after the rays
  are cleared with Nav2's raytraceLine min_length (ceil(0.3 / res) = 3
  cells): the start moves 3 cells along the ray, the walk is Bresenham's.
The resolution is the float32 0.1 the grids carry.
"""

import math
import os
import sys
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan

from nav2_layers_helpers import GridListener, describe_difference, latched, occupancy_grid

# the unit tier's plain statement of Nav2's raytraceLine with min_length
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "unit"))
from costmap_test_helpers import nav2_raytrace_cells  # noqa: E402

PKG = "costmap_2d_py"
RES = float(np.float32(0.1))
ROBOT = (1.03, 1.07)
HALF = 0.25
ANGLES = (-0.5, 0.0, 0.5)
RANGES = (0.4, 1.5, 2.0)


def expected_static():
    grid = np.full((20, 20), 100, dtype=np.int8)
    x0, x1 = int((ROBOT[0] - HALF) / RES), int((ROBOT[0] + HALF) / RES)
    y0, y1 = int((ROBOT[1] - HALF) / RES), int((ROBOT[1] + HALF) / RES)
    grid[y0:y1 + 1, x0:x1 + 1] = 0
    return grid


def expected_scan():
    grid = np.full((40, 40), -1, dtype=np.int8)
    ox, oy = ROBOT
    origin_cell = (int(ox / RES), int(oy / RES))
    points = []
    for angle, rng in zip(ANGLES, RANGES):
        r, a = np.float32(rng), np.float32(angle)
        points.append((ox + float(r * np.float32(math.cos(float(a)))), oy + float(r * np.float32(math.sin(float(a))))))
    for px, py in points:
        for x, y in nav2_raytrace_cells(*origin_cell, int(px / RES), int(py / RES), math.ceil(3.0 / RES), math.ceil(0.3 / RES)):
            grid[y, x] = 0
    for (px, py), rng in zip(points, RANGES):
        if math.hypot(px - ox, py - oy) >= 0.5:
            grid[int(py / RES), int(px / RES)] = 100
    return grid


class Nav2OptionsTest(unittest.TestCase):
    def test_1_static_footprint_clearing(self):
        listener = GridListener("/costmap_node/static_costmap")
        pub = latched("/map", OccupancyGrid, occupancy_grid(np.full((20, 20), 100, dtype=np.int8), 0.1))
        expected = expected_static()
        self.assertEqual(int(np.count_nonzero(expected == 0)), 36)
        ok, got = listener.wait_for(expected, timeout=90.0)
        self.assertTrue(ok, describe_difference(got, expected))
        pub.unregister()

    def test_2_min_ranges_on_a_crafted_scan(self):
        listener = GridListener("/costmap_node/scan_costmap")
        pub = rospy.Publisher("/scan", LaserScan, queue_size=5)
        expected = expected_scan()
        # two points mark, the near one does not; the cells next to the laser stay unknown
        self.assertEqual(int(np.count_nonzero(expected == 100)), 2)
        self.assertEqual(expected[int(ROBOT[1] / RES), int(ROBOT[0] / RES)], -1)

        def send_scan():
            scan = LaserScan()
            scan.header.frame_id = "base_laser"
            scan.header.stamp = rospy.Time.now()
            scan.angle_min, scan.angle_max, scan.angle_increment = ANGLES[0], ANGLES[-1], 0.5
            scan.range_min, scan.range_max = 0.05, 5.0
            scan.ranges = list(RANGES)
            pub.publish(scan)

        ok, got = listener.wait_for(expected, timeout=90.0, poke=send_scan, poke_period=0.5)
        self.assertTrue(ok, describe_difference(got, expected))
        pub.unregister()


if __name__ == "__main__":
    rospy.init_node("nav2_options_test")
    rostest.rosrun(PKG, "nav2_options", Nav2OptionsTest)
