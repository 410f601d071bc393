#!/usr/bin/python3
"""rostest node for range_sensor_layer.test: sonar readings through the live node, published costs cell by cell.

The expected grid is computed here, independently of the package, with
range_sensor_layer 0.5.0's cone update as test/unit/range_sensor_reference.py
writes it out: every reading updates the box of its origin and cone sides
(1.2 times the range), the layer's probabilities start at 127, and the
published costs are LETHAL (100) above to_cost(0.8), FREE (0) below
to_cost(0.2), unknown (-1) between (track_unknown_space). The three sonars'
boxes do not meet, so the order in which the node receives the topics does
not matter; the sensors point along +x, so their transforms are exact.
"""

import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import Range

HERE = os.path.dirname(os.path.realpath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "unit"))
from range_sensor_reference import ref_cone, ref_master_cost  # noqa: E402

PKG = "costmap_2d_py"
NS = "/costmap_node/costmap"
RES = 0.05
SIZE = 80
F32 = lambda v: float(np.float32(v))  # noqa: E731
FOV = 0.5
MAX_ANGLE = F32(FOV) / 2
REPEATS = 8

# topic: frame, sensor position in map (x, y), min_range, max_range, range, how many readings
SENSORS = {
    "/sonar/front": ("sonar_front", (0.5, 3.0), 0.02, 3.0, 1.0, REPEATS),
    "/sonar/ir": ("ir_front", (0.5, 1.5), 0.4, 0.4, float("-inf"), REPEATS),
    "/sonar/rear": ("sonar_rear", (2.0, 0.6), 0.02, 1.0, 1.0, 1),
}


def expected_grid():
    layer = np.full((SIZE, SIZE), 127, dtype=np.int64)
    for _topic, (_frame, (ox, oy), min_range, max_range, value, count) in sorted(SENSORS.items()):
        clear = False
        if min_range == max_range:  # a fixed ranger: -inf is an object at min_range
            r = F32(min_range)
        else:
            r = F32(value)
            clear = F32(value) == F32(max_range)  # clear_on_max_reading
        for _ in range(count):
            ref_cone(layer, RES, (0.0, 0.0), ox, oy, ox + r, oy, r, MAX_ANGLE, clear)
    out = np.full((SIZE, SIZE), -1, dtype=np.int8)
    for my in range(SIZE):
        for mx in range(SIZE):
            cost = ref_master_cost(int(layer[my, mx]))
            if cost is not None:
                out[my, mx] = 100 if cost == 254 else 0
    return out


class RangeSensorLayerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.grid = None
        cls.subs = [
            rospy.Subscriber(NS + "/costmap", OccupancyGrid, cls.on_grid, queue_size=10),
            rospy.Subscriber(NS + "/costmap_updates", OccupancyGridUpdate, cls.on_update, queue_size=50),
        ]
        cls.pubs = {topic: rospy.Publisher(topic, Range, queue_size=50) for topic in SENSORS}

    @classmethod
    def on_grid(cls, msg):
        with cls.lock:
            cls.grid = np.array(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)

    @classmethod
    def on_update(cls, msg):
        with cls.lock:
            if cls.grid is not None:
                window = np.array(msg.data, dtype=np.int8).reshape(msg.height, msg.width)
                cls.grid[msg.y:msg.y + msg.height, msg.x:msg.x + msg.width] = window

    def wait(self, predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if predicate():
                return
            time.sleep(0.05)
        self.fail("timed out waiting for %s" % what)

    def test_1_published_costs(self):
        expected = expected_grid()
        # every kind of outcome is there: lethal, free (cone and cleared box), unknown
        self.assertEqual(sorted(set(expected.reshape(-1).tolist())), [-1, 0, 100])
        self.assertTrue(np.all(expected[6:18, 40:64] == 0))  # the cleared box of the rear sonar
        self.wait(lambda: all(p.get_num_connections() > 0 for p in self.pubs.values()), 60.0,
                  "the node to subscribe to the sonar topics")
        self.wait(lambda: self.grid is not None, 60.0, "the first costmap")
        for topic, (frame, _xy, min_range, max_range, value, count) in sorted(SENSORS.items()):
            for _ in range(count):
                msg = Range()
                msg.header.frame_id = frame
                msg.header.stamp = rospy.Time.now()
                msg.radiation_type = Range.ULTRASOUND if min_range != max_range else Range.INFRARED
                msg.field_of_view, msg.min_range, msg.max_range, msg.range = FOV, min_range, max_range, value
                self.pubs[topic].publish(msg)
                time.sleep(0.02)

        def matches():
            with self.lock:
                return self.grid is not None and np.array_equal(self.grid, expected)

        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not matches():
            time.sleep(0.05)
        with self.lock:
            got = self.grid.copy()
        diff = np.argwhere(got != expected)
        self.assertEqual(len(diff), 0, "%d cells differ, (row, col) live/expected: %s" % (
            len(diff), [(tuple(rc), int(got[tuple(rc)]), int(expected[tuple(rc)])) for rc in diff[:10]]))

    def test_2_reconfigure_server(self):
        client = Client(NS + "/sonar_layer", timeout=30)
        try:
            config = client.get_configuration(timeout=30)
            self.assertEqual({k: config[k] for k in ("enabled", "phi", "inflate_cone", "no_readings_timeout",
                                                     "clear_threshold", "mark_threshold", "clear_on_max_reading")},
                             {"enabled": True, "phi": 1.2, "inflate_cone": 1.0, "no_readings_timeout": 0.0,
                              "clear_threshold": 0.2, "mark_threshold": 0.8, "clear_on_max_reading": True})
            config = client.update_configuration({"mark_threshold": 1.7, "phi": 2.5})
            self.assertEqual((config["mark_threshold"], config["phi"]), (1.0, 2.5))  # the cfg's limit
        finally:
            client.close()
        self.assertEqual(rospy.get_param(NS + "/sonar_layer/mark_threshold"), 1.0)


if __name__ == "__main__":
    rospy.init_node("range_sensor_layer_test")
    rostest.rosrun(PKG, "range_sensor_layer", RangeSensorLayerTest)
