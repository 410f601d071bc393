#!/usr/bin/python3
"""rostest node for speed_filter.test: the SpeedLimit messages of the live node, value for value.

The mask is 10 x 10 cells of 0.1 m at the origin with value y * 10 + x in
cell (x, y) (so cell (0, 0) is 0: no limit). Info: SPEED_FILTER_ABSOLUTE,
base 0.25, multiplier 0.01, both float32 on the wire. A robot in cell
(x, y) gets v * multiplier + base with v = y * 10 + x, in double from the
float32 values; a cell of value 0 gives 0.0 (no limit).
"""

import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from costmap_2d_py.msg import CostmapFilterInfo, SpeedLimit
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid

from nav2_layers_helpers import filter_info, latched, occupancy_grid

PKG = "costmap_2d_py"
BASE, MULTIPLIER = 0.25, 0.01
MASK = (np.arange(10)[:, None] * 10 + np.arange(10)[None, :]).astype(np.int8)


def expected_limit(x, y):
    return float(MASK[y, x]) * float(np.float32(MULTIPLIER)) + float(np.float32(BASE))


class SpeedFilterTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.limits = []
        self.sub = rospy.Subscriber("/speed_limit", SpeedLimit, self.on_limit, queue_size=20)
        self.tf = tf2_ros.StaticTransformBroadcaster()

    def on_limit(self, msg):
        with self.lock:
            self.limits.append(msg)

    def place_robot(self, x, y):
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id = "map"
        t.child_frame_id = "base_link"
        t.transform.translation.x, t.transform.translation.y = x, y
        t.transform.rotation.w = 1.0
        self.tf.sendTransform(t)

    def wait_for_limit(self, count, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                if len(self.limits) >= count:
                    return self.limits[count - 1]
            time.sleep(0.05)
        self.fail("speed limit message %d did not come (got %d)" % (count, len(self.limits)))

    def test_speed_limits_as_the_robot_moves(self):
        self.place_robot(0.35, 0.25)  # cell (3, 2): 23
        # the filter advertises speed_limit at start-up; be connected before
        # the mask lets it publish (it publishes on change only)
        deadline = time.monotonic() + 90.0
        while self.sub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.1)
        self.assertGreater(self.sub.get_num_connections(), 0, "the node never advertised speed_limit")
        info_pub = latched("/costmap_filter_info", CostmapFilterInfo, filter_info(2, "/speed_mask", BASE, MULTIPLIER))
        mask_pub = latched("/speed_mask", OccupancyGrid, occupancy_grid(MASK, 0.1))

        first = self.wait_for_limit(1)
        self.assertFalse(first.percentage)
        self.assertEqual(first.header.frame_id, "map")
        self.assertEqual(first.speed_limit, expected_limit(3, 2))

        self.place_robot(0.78, 0.91)  # cell (7, 9): 97
        self.assertEqual(self.wait_for_limit(2).speed_limit, expected_limit(7, 9))
        self.place_robot(0.05, 0.05)  # cell (0, 0): no limit
        self.assertEqual(self.wait_for_limit(3).speed_limit, 0.0)
        self.place_robot(0.35, 0.25)
        self.assertEqual(self.wait_for_limit(4).speed_limit, expected_limit(3, 2))
        with self.lock:
            values = [m.speed_limit for m in self.limits]
        # one message per change, none repeated
        self.assertEqual(values[:4], [expected_limit(3, 2), expected_limit(7, 9), 0.0, expected_limit(3, 2)])
        for pub in (info_pub, mask_pub):
            pub.unregister()


if __name__ == "__main__":
    rospy.init_node("speed_filter_test")
    rostest.rosrun(PKG, "speed_filter", SpeedFilterTest)
