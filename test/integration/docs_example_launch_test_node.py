#!/usr/bin/python3
"""rostest node for docs_example_launch.test: launch/example.launch runs as README.md says.

config/example_params.yaml has no `plugins`: the node migrates it (map_type
voxel, static_map false) into obstacle_layer (VoxelLayer) + inflation_layer,
and publishes a 6 m x 6 m rolling window at 0.025 m (240 x 240 cells)
centred on base_link at (1, 2) in map (to a cell), and, with publish_voxel_map moved into
the voxel layer, its voxel grid.
"""

import sys
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

PKG = "costmap_2d_py"
NS = "/costmap_node/costmap"


def wait_message(topic, msg_class, accept=lambda msg: True, timeout=180.0):
    """The first message on `topic` that `accept` takes, or the last one seen, or None."""
    got = []
    sub = rospy.Subscriber(topic, msg_class, got.append, queue_size=5)
    deadline = time.monotonic() + timeout
    while not any(accept(m) for m in got) and time.monotonic() < deadline and not rospy.is_shutdown():
        time.sleep(0.1)
    sub.unregister()
    accepted = [m for m in got if accept(m)]
    return accepted[0] if accepted else (got[-1] if got else None)


class DocsExampleLaunchTest(unittest.TestCase):
    def test_example_launch(self):
        # the grid a new subscriber gets at once may predate the first cycle at the robot's pose
        grid = wait_message(NS + "/costmap", OccupancyGrid, lambda g: g.info.origin.position.x != 0.0)
        self.assertIsNotNone(grid, "no grid on %s/costmap" % NS)
        self.assertEqual(rospy.get_param(NS + "/plugins"),
                         [{"name": "obstacle_layer", "type": "costmap_2d::VoxelLayer"},
                          {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}])
        self.assertEqual(rospy.get_param(NS + "/obstacle_layer/publish_voxel_map"), True)
        self.assertEqual((grid.info.width, grid.info.height), (240, 240))
        self.assertEqual(grid.header.frame_id, "map")
        # the window moves by whole cells (truncated, as costmap_2d's updateOrigin): within a cell of robot - 3 m
        self.assertLessEqual(abs(grid.info.origin.position.x - (1.0 - 3.0)), 0.025 + 1e-6)
        self.assertLessEqual(abs(grid.info.origin.position.y - (2.0 - 3.0)), 0.025 + 1e-6)
        from costmap_2d_py.msg import VoxelGrid

        voxels = wait_message(NS + "/obstacle_layer/voxel_grid", VoxelGrid)
        self.assertIsNotNone(voxels, "no voxel grid")
        self.assertEqual((voxels.size_x, voxels.size_y, voxels.size_z), (240, 240, 10))


if __name__ == "__main__":
    rospy.init_node("docs_example_launch_test")
    rostest.rosrun(PKG, "docs_example_launch", DocsExampleLaunchTest, sys.argv)
