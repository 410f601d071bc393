#!/usr/bin/python3
"""rostest node for docs_example_layer.test: the example third-party layer in the live node.

examples/marker_layer_params.yaml gives a 4 m x 4 m costmap at 0.1 m (40 x
40 cells, not tracking unknown space, so every cell starts free) with one
layer, example_layer_pkg::MarkerLayer at (1.25, 0.55): cell (12, 5), the
only cell published as 100 (lethal). Then `rosrun costmap_2d_py render
--topic ...` (doc/offline_tools.md) must write a picture of that grid.
"""

import os
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

PKG = "costmap_2d_py"
TOPIC = "/costmap_node/costmap/costmap"


class DocsExampleLayerTest(unittest.TestCase):
    def test_marker_layer_loaded_by_type_name(self):
        grids = []
        sub = rospy.Subscriber(TOPIC, OccupancyGrid, grids.append, queue_size=5)
        deadline = time.monotonic() + 180.0
        while not grids and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.1)
        sub.unregister()
        self.assertTrue(grids, "no grid on %s" % TOPIC)
        self.assertEqual(rospy.get_param("/costmap_node/costmap/plugins"),
                         [{"name": "marker", "type": "example_layer_pkg::MarkerLayer"}])
        grid = grids[-1]
        self.assertEqual((grid.info.width, grid.info.height), (40, 40))
        data = np.array(grid.data, dtype=np.int8).reshape(40, 40)
        expected = np.zeros((40, 40), dtype=np.int8)
        expected[5, 12] = 100
        np.testing.assert_array_equal(data, expected)

    def test_render_live_topic(self):
        out = os.path.join(tempfile.mkdtemp(prefix="docs_render_"), "costmap.png")
        result = subprocess.run(["rosrun", "costmap_2d_py", "render", "--topic", TOPIC, "--out", out,
                                 "--timeout", "120"], capture_output=True, text=True, timeout=180)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr[-3000:])
        self.assertEqual(result.stdout.strip().splitlines()[-1], "wrote %s (40 x 40 cells)" % out)
        from PIL import Image

        with Image.open(out) as image:
            self.assertEqual(image.format, "PNG")


if __name__ == "__main__":
    rospy.init_node("docs_example_layer_test")
    rostest.rosrun(PKG, "docs_example_layer", DocsExampleLayerTest, sys.argv)
