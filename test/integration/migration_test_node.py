#!/usr/bin/python3
"""rostest node for pre_hydro.test and move_base_legacy.test: pre-Hydro parameters, migrated and served.

The .test file gives, in the private parameter ~costmaps, a list with one
entry per costmap: its namespace `ns` (a list, not a mapping keyed by
namespace: roslaunch would set a key starting with "/" as a global
parameter) and what the parameter server must show once the node has
started (costmap_2d's loadOldParameters + copyParentParameters):

  plugins  the exact `plugins` list written
  moved    parameter (relative to the costmap) -> value, after the move
  gone     parameters that the move deleted from the costmap's namespace
  kept     parameters still at the costmap level, with their values
  size     "map" (the static map's size) or [width, height] in cells

and the costmap must be published on <ns>/costmap at that size. This node
publishes the static map (~map_width x ~map_height cells at 0.05 m) latched
on /map.
"""

import time
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid

PKG = "costmap_2d_py"
RESOLUTION = 0.05


def publish_map(width, height):
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.header.stamp = rospy.Time.now()
    msg.info.resolution = RESOLUTION
    msg.info.width, msg.info.height = width, height
    msg.info.origin.position.x, msg.info.origin.position.y = -1.0, -0.5
    msg.info.origin.orientation.w = 1.0
    data = np.zeros((height, width), dtype=np.int8)
    data[height // 2, :] = 100
    data[0, :] = -1
    msg.data = data.reshape(-1).tolist()
    pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
    pub.publish(msg)
    return pub


def wait_for(predicate, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


class MigrationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.map_width = rospy.get_param("~map_width")
        cls.map_height = rospy.get_param("~map_height")
        cls.expectations = rospy.get_param("~costmaps")
        cls.map_pub = publish_map(cls.map_width, cls.map_height)

    def each_costmap(self):
        self.assertTrue(self.expectations, "no costmaps to check in ~costmaps")
        for expected in self.expectations:
            ns = expected["ns"]
            # The node writes `plugins` before it loads the first layer.
            self.assertTrue(wait_for(lambda: rospy.has_param(ns + "/plugins"), 120.0),
                            "%s/plugins never appeared" % ns)
            yield ns, expected

    def test_1_plugins_written(self):
        for ns, expected in self.each_costmap():
            self.assertEqual(rospy.get_param(ns + "/plugins"), expected["plugins"], ns)

    def test_2_parameters_moved(self):
        for ns, expected in self.each_costmap():
            # the reconfigure server writes the costmap's own fields back last
            self.assertTrue(wait_for(lambda: rospy.has_param(ns + "/robot_radius"), 120.0))
            for name, value in expected["moved"].items():
                self.assertEqual(rospy.get_param(ns + "/" + name), value, "%s/%s" % (ns, name))
            for name in expected["gone"]:
                self.assertFalse(rospy.has_param(ns + "/" + name), "%s/%s should have been moved" % (ns, name))
            for name, value in expected["kept"].items():
                self.assertEqual(rospy.get_param(ns + "/" + name), value, "%s/%s" % (ns, name))

    def test_3_costmaps_published(self):
        for ns, expected in self.each_costmap():
            size = expected["size"]
            want = (self.map_width, self.map_height) if size == "map" else tuple(size)
            grids = []
            sub = rospy.Subscriber(ns + "/costmap", OccupancyGrid, grids.append, queue_size=10)
            try:
                ok = wait_for(lambda: any((g.info.width, g.info.height) == want for g in grids), 120.0)
                self.assertTrue(ok, "%s/costmap: no %s grid (got %s)"
                                % (ns, want, [(g.info.width, g.info.height) for g in grids]))
                grid = [g for g in grids if (g.info.width, g.info.height) == want][-1]
                self.assertEqual(len(grid.data), want[0] * want[1])
                if size == "map":
                    # the static map's lethal row is in it, as 100
                    row = np.array(grid.data, dtype=np.int8).reshape(want[1], want[0])[self.map_height // 2]
                    self.assertTrue((row == 100).all(), row)
            finally:
                sub.unregister()


if __name__ == "__main__":
    rospy.init_node("migration_test")
    rostest.rosrun(PKG, "migration", MigrationTest)
