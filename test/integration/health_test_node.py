#!/usr/bin/python3
"""rostest node for health.test: /diagnostics content and the latched is_current, as a scan source starts and stops."""

import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool

PKG = "costmap_2d_py"
NS = "/costmap_node/costmap"
COSTMAP_STATUS = "costmap_node: costmap"
SOURCE_STATUS = "costmap_node: costmap/obstacle_layer/scan"
DEADLINE_S = 40.0


class HealthTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("health_test")
        cls.lock = threading.Lock()
        cls.statuses = {}
        cls.is_current = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=20)
        rospy.Subscriber(NS + "/is_current", Bool, cls.on_is_current, queue_size=20)
        cls.scan_pub = rospy.Publisher("/health_scan", LaserScan, queue_size=5)
        cls.scanning = False
        threading.Thread(target=cls.scan_loop, daemon=True).start()

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            for status in msg.status:
                cls.statuses[status.name] = (status, {kv.key: kv.value for kv in status.values}, time.time())

    @classmethod
    def on_is_current(cls, msg):
        with cls.lock:
            cls.is_current.append(msg.data)

    @classmethod
    def scan_loop(cls):
        rate = rospy.Rate(10)
        while not rospy.is_shutdown():
            if cls.scanning:
                scan = LaserScan()
                scan.header.frame_id = "base_link"
                scan.header.stamp = rospy.Time.now()
                scan.angle_min, scan.angle_max, scan.angle_increment = -0.5, 0.5, 0.1
                scan.range_min, scan.range_max = 0.1, 5.0
                scan.ranges = [1.0] * 11
                cls.scan_pub.publish(scan)
            rate.sleep()

    def wait_status(self, name, predicate, what):
        deadline = time.time() + DEADLINE_S
        since = time.time()
        while time.time() < deadline:
            with self.lock:
                entry = self.statuses.get(name)
            if entry is not None and entry[2] > since and predicate(entry[0], entry[1]):
                return entry[0], entry[1]
            time.sleep(0.05)
        self.fail("%s: last status %r" % (what, entry and (entry[0].level, entry[0].message, entry[1])))

    def wait_is_current(self, value):
        deadline = time.time() + DEADLINE_S
        while time.time() < deadline:
            with self.lock:
                if self.is_current and self.is_current[-1] == value:
                    return
            time.sleep(0.05)
        self.fail("is_current never became %r: %r" % (value, self.is_current))

    def test_1_stale_source_then_receiving_then_stale_again(self):
        # no scan yet: the source is older than its 0.5 s, the costmap not current
        status, values = self.wait_status(
            SOURCE_STATUS, lambda s, v: s.level == DiagnosticStatus.WARN, "stale source before any scan")
        self.assertEqual((values["topic"], values["expected_update_rate (s)"], values["is_current"]),
                         ("/health_scan", "0.500", "False"))
        self.assertGreater(float(values["last message age (s)"]), 0.5)
        status, values = self.wait_status(
            COSTMAP_STATUS, lambda s, v: v["is_current"] == "False", "costmap not current before any scan")
        self.assertEqual(status.level, DiagnosticStatus.WARN)
        self.assertEqual(values["update_frequency (Hz)"], "5.000")
        self.assertIn("not current", status.message)
        self.wait_is_current(False)

        self.__class__.scanning = True
        self.wait_is_current(True)
        status, values = self.wait_status(
            SOURCE_STATUS, lambda s, v: s.level == DiagnosticStatus.OK, "receiving source")
        self.assertLessEqual(float(values["last message age (s)"]), 0.5)
        status, values = self.wait_status(
            COSTMAP_STATUS, lambda s, v: v["is_current"] == "True" and v["update rate achieved (Hz)"] != "-",
            "current costmap")
        self.assertGreater(float(values["update rate achieved (Hz)"]), 0.0)
        self.assertGreater(int(values["update cycles"]), 0)
        self.assertEqual(values["robot pose available"], "True")

        self.__class__.scanning = False
        self.wait_is_current(False)
        # published on change only: False, True, False (the first cycle may have seen True before the
        # 0.5 s ran out: then it starts True, False, True, False)
        with self.lock:
            seen = list(self.is_current)
        self.assertTrue(all(a != b for a, b in zip(seen, seen[1:])), seen)

    def test_2_is_current_is_latched_for_a_late_subscriber(self):
        got = []
        sub = rospy.Subscriber(NS + "/is_current", Bool, lambda msg: got.append(msg.data), queue_size=5)
        deadline = time.time() + DEADLINE_S
        while not got and time.time() < deadline:
            time.sleep(0.05)
        sub.unregister()
        self.assertEqual(got[:1], [False])


if __name__ == "__main__":
    rostest.rosrun(PKG, "health", HealthTest)
