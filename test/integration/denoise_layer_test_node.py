#!/usr/bin/python3
"""rostest node for denoise_layer.test: the denoised grid the node publishes, cell by cell.

Expected: Nav2's rule for minimal_group_size 3 and 4-connectivity, worked
out here by hand for the map drawn below: the lone cell and the pair go,
the 4-connected triple stays, the diagonal triple (three groups of one
under 4-connectivity) goes.
"""

import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

from nav2_layers_helpers import GridListener, describe_difference, latched, occupancy_grid

PKG = "costmap_2d_py"
MAP = [
    "..........",
    ".x........",
    "..........",
    "....xx....",
    "..........",
    "..xxx.....",
    "..........",
    "......x...",
    ".......x..",
    "........x.",
]
KEPT = {(2, 5), (3, 5), (4, 5)}  # (x, y) of the 4-connected triple


class DenoiseLayerTest(unittest.TestCase):
    def test_isolated_groups_are_removed(self):
        values = np.array([[100 if c == "x" else 0 for c in row] for row in MAP], dtype=np.int8)
        self.assertEqual(int(np.count_nonzero(values)), 9)
        listener = GridListener()
        publisher = latched("/map", OccupancyGrid, occupancy_grid(values, 0.1))
        expected = np.zeros((10, 10), dtype=np.int8)
        for x, y in KEPT:
            expected[y, x] = 100  # LETHAL_OBSTACLE -> 100 on the wire
        ok, got = listener.wait_for(expected, timeout=90.0)
        self.assertTrue(ok, describe_difference(got, expected))
        publisher.unregister()


if __name__ == "__main__":
    rospy.init_node("denoise_layer_test")
    rostest.rosrun(PKG, "denoise_layer", DenoiseLayerTest)
