#!/usr/bin/python3
"""rostest node for fault_recovery.test: a costmap that loses its tf, a sensor or its clock becomes current again by itself.

Runs a Costmap2DROS in this process (costmap_2d_py.ros.Costmap2DROS over a
RosHost, as move_base runs its costmaps), so that is_current() can be asked
directly while the costmap receives real topics and tf. Simulated time:
this node is the clock (/clock at 100 Hz, advancing with the wall clock),
the tf tree and the sensors (scan 10 Hz, expected_update_rate 0.5 s; cloud
5 Hz, expected_update_rate 1.0 s), and publishes the static map.

The reference's rule for is_current: every enabled layer is current; an
obstacle layer is current when each of its marking (and, with them
current, clearing) buffers was updated within its expected_update_rate.
On top of it, a costmap whose update cycle cannot get the robot pose is
not current (the reference would keep reporting the last cycle's verdict
while it cannot update at all). Checked:

1. a stale sensor: the scan stops for 2 s -> is_current() false within a
   second, one throttled "has not been updated" line a second; the scan
   resumes -> true again within a second;
2. tf stops for 10 s -> false within a second, publishing goes on, the
   transform timeout line at most once a second; tf back -> true again;
3. a bag restart: simulated time jumps back 20 s -> the tf buffer is
   cleared (tf2_ros says so), the costmap keeps publishing at its rate
   from the new time on, and is current again.

After each, every cell of the published grid is what it was before.
"""

import os
import re
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan, PointCloud2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_graph as fg  # noqa: E402

PKG = "costmap_2d_py"
NAME = "fault_recovery"
UPDATE_FREQUENCY = 10.0
T0 = 1000.0


class SimWorld(threading.Thread):
    """The clock, the tf tree and the sensors, in simulated time."""

    def __init__(self):
        super().__init__(daemon=True)
        self.lock = threading.Lock()
        self.offset = T0
        self.wall0 = time.monotonic()
        self.stop = threading.Event()
        self.tf_on = True
        self.scan_on = True
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.scan_pub = rospy.Publisher("/scan", LaserScan, queue_size=10)
        self.cloud_pub = rospy.Publisher("/cloud", PointCloud2, queue_size=10)
        self.map_pub = rospy.Publisher("/map", fg.NumpyOccupancyGrid, queue_size=1, latch=True)
        self.cloud = fg.cloud_points()
        self.sim_now = T0

    def jump(self, seconds):
        with self.lock:
            self.offset += seconds

    def now(self):
        with self.lock:
            return self.offset + (time.monotonic() - self.wall0)

    def run(self):
        tick = 0
        zero = rospy.Time(0)
        while not self.stop.is_set() and not rospy.is_shutdown():
            sim = self.now()
            stamp = rospy.Time.from_sec(sim)
            self.clock_pub.publish(Clock(clock=stamp))
            self.sim_now = sim
            if tick == 0:
                self.static_tf.sendTransform([
                    fg.transform("map", "odom", zero, (0.0, 0.0, 0.0)),
                    fg.transform("base_link", "laser", zero, fg.LASER_IN_BASE),
                    fg.transform("base_link", "camera", zero, fg.CAMERA_IN_BASE),
                ])
                self.map_pub.publish(fg.occupancy_grid())
            if tick % 5 == 0 and self.tf_on:
                x, y, yaw = fg.ROBOT
                self.tf.sendTransform(fg.transform("odom", "base_link", stamp, (x, y, 0.0), yaw))
            sensor_stamp = rospy.Time.from_sec(sim - 0.02)
            if tick % 10 == 3 and self.scan_on:
                self.scan_pub.publish(fg.laser_scan(sensor_stamp))
            if tick % 20 == 7:
                self.cloud_pub.publish(fg.point_cloud2(sensor_stamp, self.cloud))
            tick += 1
            time.sleep(0.01)


class RecoveryTest(unittest.TestCase):
    world = None
    costmap = None
    mirror = None
    rosout = None

    @classmethod
    def setUpClass(cls):
        cls.world = SimWorld()
        cls.world.start()
        from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS
        from costmap_2d_py.ros.ros_host import RosHost

        cls.mirror = fg.GridMirror("/%s/costmap" % NAME)
        cls.rosout = fg.RosoutLog("/" + NAME)
        cls.costmap = Costmap2DROS("costmap", RosHost())
        cls.steady = cls.mirror.wait_steady(quiet_s=1.5, timeout=90.0)

    @classmethod
    def tearDownClass(cls):
        if cls.costmap is not None:
            cls.costmap.shutdown()
        if cls.world is not None:
            cls.world.stop.set()

    def setUp(self):
        self.assertIsNotNone(self.steady, "no steady grid within 90 s")
        self.assertTrue(fg.wait_for(self.costmap.is_current, 5.0), "the costmap is not current to begin with")

    def assert_grid_unchanged(self, what):
        grid = self.mirror.snapshot()
        self.assertEqual(grid.shape, self.steady.shape)
        changed = int(np.count_nonzero(grid != self.steady))
        self.assertEqual(changed, 0, "%s: %d cells changed" % (what, changed))
        self.assertEqual(self.mirror.finish(), [], "%s: inconsistent messages" % what)

    def assert_publishing(self, what, start, end, fraction=0.6):
        count = self.mirror.messages_between(start, end)
        self.assertGreaterEqual(count / (end - start), fraction * UPDATE_FREQUENCY,
                                "%s: %d grid messages in %.1f s" % (what, count, end - start))

    def lines(self, start, pattern):
        return [(t, text) for t, _, text in self.rosout.between(start, time.monotonic()) if re.search(pattern, text)]

    def assert_throttled(self, times, period=1.0):
        self.assertTrue(all(b - a > 0.8 * period for a, b in zip(times, times[1:])), "unthrottled: %s" % times)

    def test_1_a_stale_sensor_makes_the_costmap_not_current_until_it_resumes(self):
        start = time.monotonic()
        self.world.scan_on = False
        stale_at = fg.wait_for(lambda: not self.costmap.is_current() and time.monotonic(), 2.0)
        self.assertTrue(stale_at, "is_current() stayed true with the scan stopped")
        self.assertLess(stale_at - start, 1.2, "is_current() turned false only after %.2f s" % (stale_at - start))
        time.sleep(2.0 - (time.monotonic() - start))
        self.world.scan_on = True
        resumed = time.monotonic()
        current_at = fg.wait_for(lambda: self.costmap.is_current() and time.monotonic(), 3.0)
        self.assertTrue(current_at, "is_current() did not come back after the scan resumed")
        self.assertLess(current_at - resumed, 1.0)
        time.sleep(0.5)
        self.assert_grid_unchanged("stale scan")
        self.assert_publishing("stale scan", start, time.monotonic())
        warned = self.lines(start, r"The /scan observation buffer has not been updated for \d+\.\d\d seconds, "
                                   r"and it should be updated every 0\.50 seconds")
        self.assertTrue(1 <= len(warned) <= 3, warned)
        self.assert_throttled([t for t, _ in warned])

    def test_2_tf_stops_for_10_s_and_comes_back(self):
        start = time.monotonic()
        self.world.tf_on = False
        stale_at = fg.wait_for(lambda: not self.costmap.is_current() and time.monotonic(), 3.0)
        self.assertTrue(stale_at, "is_current() stayed true without tf")
        self.assertLess(stale_at - start, 1.5)
        # still not current, and still publishing, all through the outage
        samples = []
        while time.monotonic() - start < 10.0:
            samples.append(self.costmap.is_current())
            time.sleep(0.1)
        self.assertFalse(any(samples[15:]), "is_current() flickered true during the tf outage")
        self.assert_publishing("tf outage", start + 1.0, time.monotonic())
        self.world.tf_on = True
        back = time.monotonic()
        current_at = fg.wait_for(lambda: self.costmap.is_current() and time.monotonic(), 5.0)
        self.assertTrue(current_at, "is_current() did not come back with tf")
        self.assertLess(current_at - back, 2.0)
        time.sleep(0.5)
        self.assert_grid_unchanged("tf outage")
        timeouts = self.lines(start, r"Costmap2DROS transform timeout")
        self.assertTrue(5 <= len(timeouts) <= 12, timeouts)
        self.assert_throttled([t for t, _ in timeouts])

    def test_3_simulated_time_jumps_back_20_s(self):
        start = time.monotonic()
        before = self.world.now()
        self.world.jump(-20.0)
        time.sleep(3.0)
        end = time.monotonic()
        self.assertTrue(fg.wait_for(self.costmap.is_current, 3.0), "not current after the jump")
        self.assert_publishing("after the jump back", start + 1.0, end)
        # the messages after the jump carry the new time
        self.assertLess(self.costmap.host.now(), before - 15.0)
        self.assert_grid_unchanged("time jump")
        self.assertTrue(self.lines(start, r"Detected jump back in time of (19|20)\.\d+s\. Clearing TF buffer"),
                        "tf2_ros did not report the jump")


if __name__ == "__main__":
    rospy.init_node(NAME)
    rostest.rosrun(PKG, NAME, RecoveryTest)
