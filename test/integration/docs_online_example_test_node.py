#!/usr/bin/python3
"""rostest node for docs_online_example.test: runs examples/get_cost_online.py as doc/python_api.md says.

The map is examples/get_cost_offline.py's (40 x 20 cells of 0.1 m, a lethal
wall in column 20), published latched on /map. The example runs in its own
process against this master; its printed cost must be the offline example's,
136 = int(252 * exp(-3.0 * (0.4 - 0.2 cos(pi / 16)))): 4 cells (0.4 m) from
the wall, inscribed radius of the 16-gon of radius 0.2 m, cost_scaling_factor 3.
"""

import math
import os
import subprocess
import sys
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

PKG = "costmap_2d_py"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
EXPECTED_COST = int(252 * math.exp(-3.0 * (0.4 - 0.2 * math.cos(math.pi / 16))))


def wall_map():
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.header.stamp = rospy.Time.now()
    msg.info.resolution = 0.1
    msg.info.width, msg.info.height = 40, 20
    msg.info.origin.orientation.w = 1.0
    cells = np.zeros((20, 40), dtype=np.int8)
    cells[:, 20] = 100
    msg.data = cells.ravel().tolist()
    return msg


class DocsOnlineExampleTest(unittest.TestCase):
    def run_documented(self, command, timeout):
        result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=timeout)
        self.assertEqual(result.returncode, 0, "%s failed:\n%s\n%s" % (" ".join(command), result.stdout,
                                                                        result.stderr[-3000:]))
        return result.stdout

    def test_get_cost_online(self):
        self.assertEqual(EXPECTED_COST, 136)
        publisher = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        publisher.publish(wall_map())
        self.run_documented(["rosparam", "load", "examples/get_cost_online.yaml", "/get_cost_online"], 60)
        self.assertEqual(rospy.get_param("/get_cost_online/costmap/robot_radius"), 0.2)
        out = self.run_documented(["/usr/bin/python3", "examples/get_cost_online.py"], 180)
        self.assertEqual(out.strip().splitlines()[-1], "cost at (2.45, 1.05), cell (24, 10): %d" % EXPECTED_COST)
        # a point given on the command line: next to the wall, inscribed (253)
        out = self.run_documented(["/usr/bin/python3", "examples/get_cost_online.py", "2.15", "1.05"], 180)
        self.assertEqual(out.strip().splitlines()[-1], "cost at (2.15, 1.05), cell (21, 10): 253")


if __name__ == "__main__":
    rospy.init_node("docs_online_example_test")
    rostest.rosrun(PKG, "docs_online_example", DocsOnlineExampleTest, sys.argv)
