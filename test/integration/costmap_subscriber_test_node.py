#!/usr/bin/python3
"""rostest node for costmap_subscriber.test: the raw-cost mirror and the topic collision checker, live.

Publishers in this node (rospy, over TCPROS through the master) send a
latched full grid, bursts of random update windows, a resized full grid, an
update that does not fit, and the robot's footprint placed at its pose (the
static transform map -> base_link at (2.0, 1.5), yaw 0.6). Asserted:

* the mirror equals, in every cell and in its geometry, the grid this node
  published, after every burst (waited for by counting applied messages);
* the update that does not fit is dropped and changes nothing;
* the change callback saw every full grid and update;
* the footprint comes back in base_link, and the scores of
  CostmapTopicCollisionChecker are those of a FootprintCollisionChecker run
  here on the published grid.
"""

import math
import os
import subprocess
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Point32, PolygonStamped

from costmap_2d_py.collision import FootprintCollisionChecker
from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.footprint import transform_footprint
from costmap_2d_py.msg import Costmap, CostmapUpdate
from costmap_2d_py.ros import conversions
from costmap_2d_py.ros.costmap_subscriber import CostmapSubscriber
from costmap_2d_py.ros.costmap_topic_collision_checker import CostmapTopicCollisionChecker
from costmap_2d_py.ros.footprint_subscriber import FootprintSubscriber
from costmap_2d_py.ros.publisher import make_costmap_raw, make_costmap_update

PKG = "costmap_2d_py"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
TOPIC = "/remote/costmap/costmap_raw"
FOOTPRINT_TOPIC = "/remote/costmap/footprint"
ROBOT = np.array([[0.35, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.35, -0.25]])
POSE = (2.0, 1.5, 0.6)


def full_msg(costs, resolution, origin):
    """The node's own Costmap message of the (size_y, size_x) uint8 costs, stamped now."""
    now = rospy.get_time()
    return conversions.costmap_raw_message(make_costmap_raw(
        "map", now, "master", now, now, float(np.float32(resolution)), costs.shape[1], costs.shape[0],
        origin[0], origin[1], costs.reshape(-1)))


def update_msg(x, y, window):
    return conversions.costmap_update_message(make_costmap_update(
        "map", rospy.get_time(), x, y, window.shape[1], window.shape[0], np.ascontiguousarray(window).reshape(-1)))


def wait_for(condition, timeout_s=30.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline or rospy.is_shutdown():
            return False
        time.sleep(0.01)
    return True


class CostmapSubscriberTest(unittest.TestCase):
    def setUp(self):
        self.rng = np.random.default_rng(7)
        self.full_pub = rospy.Publisher(TOPIC, Costmap, queue_size=1, latch=True)
        self.update_pub = rospy.Publisher(TOPIC + "_updates", CostmapUpdate, queue_size=200)
        self.changes = []
        self.changes_lock = threading.Lock()

    def on_change(self, change):
        with self.changes_lock:
            self.changes.append(change)

    def burst(self, sub, grid, count):
        size_y, size_x = grid.shape
        before = sub.updates
        for _ in range(count):
            x, y = int(self.rng.integers(0, size_x)), int(self.rng.integers(0, size_y))
            w, h = int(self.rng.integers(1, size_x - x + 1)), int(self.rng.integers(1, size_y - y + 1))
            window = self.rng.integers(0, 256, size=(h, w), dtype=np.uint8)
            grid[y:y + h, x:x + w] = window
            self.update_pub.publish(update_msg(x, y, window))
            time.sleep(0.002)
        self.assertTrue(wait_for(lambda: sub.updates == before + count), "%d of %d updates applied"
                        % (sub.updates - before, count))

    def assert_mirror(self, sub, grid, resolution, origin):
        costmap = sub.get_costmap()
        self.assertEqual((costmap.size_x, costmap.size_y), (grid.shape[1], grid.shape[0]))
        self.assertEqual(costmap.resolution, float(np.float32(resolution)))
        self.assertEqual((costmap.origin_x, costmap.origin_y), origin)
        differ = int(np.count_nonzero(costmap.costmap != grid))
        self.assertEqual(differ, 0, "%d cells differ" % differ)
        self.assertEqual(sub.get_frame_id(), "map")

    def test_mirror_and_collision_checker(self):
        grid = self.rng.integers(0, 200, size=(120, 160), dtype=np.uint8)
        self.full_pub.publish(full_msg(grid, 0.05, (-1.0, -2.0)))  # latched: before the subscriber exists
        sub = CostmapSubscriber(TOPIC, callback=self.on_change)
        self.assertTrue(sub.wait_for_costmap(30.0), "no full grid from the latched topic")
        self.assert_mirror(sub, grid, 0.05, (-1.0, -2.0))
        self.assertTrue(wait_for(lambda: self.update_pub.get_num_connections() == 1))

        self.burst(sub, grid, 150)
        self.assert_mirror(sub, grid, 0.05, (-1.0, -2.0))

        grid = self.rng.integers(0, 256, size=(90, 70), dtype=np.uint8)
        grid[:, :] = np.minimum(grid, 252)
        self.full_pub.publish(full_msg(grid, 0.1, (0.5, -0.5)))
        self.assertTrue(wait_for(lambda: sub.full_grids == 2), "the resized full grid did not come")
        self.assert_mirror(sub, grid, 0.1, (0.5, -0.5))
        self.burst(sub, grid, 40)
        self.assert_mirror(sub, grid, 0.1, (0.5, -0.5))

        dropped = sub.dropped
        self.update_pub.publish(update_msg(65, 0, np.full((1, 10), 254, np.uint8)))  # 65 + 10 > 70
        self.assertTrue(wait_for(lambda: sub.dropped == dropped + 1), "the misfit update was not dropped")
        self.assert_mirror(sub, grid, 0.1, (0.5, -0.5))
        with self.changes_lock:
            kinds = [c.kind for c in self.changes]
        self.assertEqual((kinds.count("full"), kinds.count("update")), (2, 190))

        # the footprint topic, and scores on the mirror
        grid[20:24, 25:45] = 254  # a wall at y = 1.5 .. 1.9 m, x = 3.0 .. 5.0 m
        self.full_pub.publish(full_msg(grid, 0.1, (0.5, -0.5)))
        self.assertTrue(wait_for(lambda: sub.full_grids == 3))
        footprint_pub = rospy.Publisher(FOOTPRINT_TOPIC, PolygonStamped, queue_size=1, latch=True)
        placed = transform_footprint(*POSE, ROBOT)
        polygon = PolygonStamped()
        polygon.header.frame_id = "map"
        polygon.header.stamp = rospy.Time.now()
        polygon.polygon.points = [Point32(x=x, y=y, z=0.0) for x, y in placed]
        footprint_pub.publish(polygon)
        footprints = FootprintSubscriber(FOOTPRINT_TOPIC, "base_link", transform_tolerance=0.5)
        checker = CostmapTopicCollisionChecker(sub, footprints)
        self.assertTrue(wait_for(lambda: footprints.get_footprint_in_robot_frame() is not None),
                        "no footprint in base_link (footprint topic or tf missing)")
        in_robot, header = footprints.get_footprint_in_robot_frame()
        self.assertEqual(header.frame_id, "base_link")
        # float32 on the wire: the robot-frame footprint is ROBOT to float32 precision
        self.assertTrue(np.allclose(in_robot, ROBOT, rtol=0, atol=1e-6), in_robot.tolist())

        here = Costmap2D(70, 90, float(np.float32(0.1)), 0.5, -0.5)
        here.costmap[:, :] = grid
        reference = FootprintCollisionChecker(here)
        for x, y, theta in ((1.0, 1.0, 0.0), (4.0, 1.2, 0.0), (4.0, 1.0, math.pi / 2), (2.0, 3.0, 1.0),
                            (6.5, 8.0, 0.3)):
            want = reference.footprint_cost(transform_footprint(x, y, theta, in_robot))
            self.assertEqual(checker.score_pose((x, y, theta)), want, (x, y, theta))
            self.assertEqual(checker.is_collision_free((x, y, theta)), want < 254)
        self.assertFalse(checker.is_collision_free((4.0, 1.7, 0.0)))  # on the wall
        self.assertFalse(checker.is_collision_free((-3.0, 0.0, 0.0)))  # off the grid

        # doc/python_api.md's example, in its own process, on the same topics
        command = ["/usr/bin/python3", "examples/costmap_client.py", "/remote/costmap", "4.0", "1.7", "0.0",
                   "2.0", "3.0", "1.0"]
        result = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, 0, result.stderr[-3000:])
        want = ["/remote/costmap: 70 x 90 cells of %g m in map" % float(np.float32(0.1))]
        for pose in ((4.0, 1.7, 0.0), (2.0, 3.0, 1.0)):
            cost = reference.footprint_cost(transform_footprint(*pose, in_robot))
            want.append("pose (%g, %g, %g): footprint cost %d, collision free: %s" % (pose + (cost, cost < 254)))
        self.assertEqual(result.stdout.splitlines(), want)
        self.assertEqual(want[1], "pose (4, 1.7, 0): footprint cost 254, collision free: False")
        sub.shutdown()
        footprints.shutdown()


if __name__ == "__main__":
    rospy.init_node("costmap_subscriber_test")
    rostest.rosrun(PKG, "costmap_subscriber", CostmapSubscriberTest, sys.argv)
