#!/usr/bin/python3
"""rostest node for footprint_tests.test: costmap_2d's footprint_tests.cpp in Python.

Each TEST of the reference is a test method here with the same name and
the same expectations: a Costmap2DROS is built inside this node (so the
parameters are the test's private ones, /footprint_tests/<name>/...), on
the real parameter server, with a tf2_ros.Buffer that holds one identity
map -> base_link transform set by hand, as the reference does. No
`plugins` parameter is set, so every costmap also goes through the pre-Hydro
migration and loads the reference's default layers.

Beyond the reference: the footprint topics. geometry_msgs/Polygon in and
geometry_msgs/PolygonStamped out share the name ~<costmap>/footprint; a
Polygon published there must become the footprint, and the node's own
PolygonStamped must keep flowing to PolygonStamped subscribers.
"""

import subprocess
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PolygonStamped, TransformStamped

from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS
from costmap_2d_py.ros.ros_host import RosHost

PKG = "costmap_2d_py"
F32 = lambda v: float(np.float32(v))  # noqa: E731

_buffer = None
_host = None


def make_costmap(name):
    return Costmap2DROS(name, _host)


class FootprintTests(unittest.TestCase):
    def setUp(self):
        self.costmaps = []

    def tearDown(self):
        for cm in self.costmaps:
            cm.shutdown()

    def costmap(self, name):
        cm = make_costmap(name)
        self.costmaps.append(cm)
        return cm

    def test_unpadded_footprint_from_string_param(self):
        footprint = self.costmap("unpadded/string").get_robot_footprint()
        self.assertEqual(footprint.tolist(), [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]])

    def test_padded_footprint_from_string_param(self):
        footprint = self.costmap("padded/string").get_robot_footprint()
        self.assertEqual(footprint.tolist(), [[1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5]])

    def test_radius_param(self):
        footprint = self.costmap("radius/sub").get_robot_footprint()
        # a circular robot gets a 16-point footprint
        self.assertEqual(footprint.shape, (16, 2))
        self.assertEqual(footprint[0].tolist(), [10.0, 0.0])
        self.assertAlmostEqual(footprint[4, 0], 0.0, delta=1e-4)
        self.assertAlmostEqual(footprint[4, 1], 10.0, delta=1e-4)

    def test_footprint_from_xmlrpc_param(self):
        footprint = self.costmap("xmlrpc").get_robot_footprint()
        self.assertEqual(footprint.shape, (4, 2))
        expected = [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]]
        np.testing.assert_allclose(footprint, expected, atol=1e-4)
        # written back to the parameter server as a string, then read again
        self.assertEqual(rospy.get_param("~xmlrpc/footprint"), "[[0.1,0.1],[-0.1,0.1],[-0.1,-0.1],[0.1,-0.1]]")
        self.assertEqual(footprint[0, 0], F32(0.1))

    def test_footprint_from_same_level_param(self):
        footprint = self.costmap("same_level").get_robot_footprint()
        self.assertEqual(footprint.tolist(), [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])

    def test_footprint_from_xmlrpc_param_failure(self):
        with self.assertRaises(ValueError):
            self.costmap("xmlrpc_fail")

    def test_footprint_empty(self):
        footprint = self.costmap("empty").get_robot_footprint()
        # no footprint nor radius: 0.46 m radius plus 0.01 m padding
        self.assertEqual(footprint.shape, (16, 2))
        self.assertAlmostEqual(footprint[0, 0], 0.47, delta=1e-4)
        self.assertAlmostEqual(footprint[0, 1], 0.0, delta=1e-4)

    def test_pre_hydro_defaults_were_loaded(self):
        cm = self.costmap("same_level")
        names = [p.get_name() for p in cm.get_layered_costmap().get_plugins()]
        self.assertEqual(names, ["same_level/obstacle_layer", "same_level/inflation_layer"])
        self.assertEqual(rospy.get_param("~same_level/plugins"), [
            {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
            {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"},
        ])

    def test_footprint_topics_share_one_name(self):
        # Keep the one transform fresh so that the update loop runs and publishes.
        stop = threading.Event()

        def keep_transform_fresh():
            while not stop.is_set() and not rospy.is_shutdown():
                set_identity_transform()
                time.sleep(0.05)

        feeder = threading.Thread(target=keep_transform_fresh, daemon=True)
        feeder.start()
        try:
            cm = self.costmap("topics")
            topic = rospy.resolve_name("~topics/footprint")
            publisher = None
            stamped = []
            # In one rospy process every subscriber of a topic shares the first
            # one's message class, here the costmap's AnyMsg (see ros_host.py):
            # keep the PolygonStamped messages and decode them.
            sub = rospy.Subscriber(topic, rospy.AnyMsg, lambda raw: keep_stamped(raw, stamped), queue_size=10)
            try:
                self.assertTrue(wait_for(lambda: len(stamped) >= 2, 30.0), "no PolygonStamped on %s" % topic)
                first = stamped[-1]
                self.assertEqual(first.header.frame_id, "map")
                expected = [[0.5 + F32(0.1), 0.25 + F32(0.1)], [-0.5 - F32(0.1), 0.25 + F32(0.1)],
                            [-0.5 - F32(0.1), -0.25 - F32(0.1)], [0.5 + F32(0.1), -0.25 - F32(0.1)]]
                got = [[p.x, p.y] for p in first.polygon.points]
                np.testing.assert_array_equal(np.array(got, dtype=np.float32), np.array(expected, dtype=np.float32))

                # From another process: rospy would push a Polygon published in
                # this one through the process's PolygonStamped publication.
                publisher = subprocess.Popen(
                    ["rostopic", "pub", "-l", topic, "geometry_msgs/Polygon",
                     "{points: [{x: 1.0, y: 0.0, z: 0.0}, {x: 0.0, y: 1.0, z: 0.0}, {x: -1.0, y: 0.0, z: 0.0}]}"],
                    stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
                self.assertTrue(wait_for(lambda: cm.get_unpadded_robot_footprint().tolist()
                                         == [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]], 30.0),
                                "the Polygon published on %s did not become the footprint" % topic)
                self.assertEqual(cm.get_robot_footprint().tolist(),
                                 [[1.0 + F32(0.1), 0.0], [0.0, 1.0 + F32(0.1)], [-1.0 - F32(0.1), 0.0]])
                count = len(stamped)
                self.assertTrue(wait_for(lambda: len(stamped) > count + 1, 30.0))
                last = stamped[-1]
                self.assertEqual(len(last.polygon.points), 3)
                self.assertAlmostEqual(last.polygon.points[0].x, 1.0 + F32(0.1), places=6)
            finally:
                sub.unregister()
                if publisher is not None:
                    publisher.terminate()
                    publisher.wait(10)
        finally:
            stop.set()
            feeder.join()


def keep_stamped(raw, out):
    if isinstance(raw, PolygonStamped):
        out.append(raw)
    elif raw._connection_header.get("type") == "geometry_msgs/PolygonStamped":
        msg = PolygonStamped()
        msg.deserialize(raw._buff)
        out.append(msg)


def wait_for(predicate, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


def set_identity_transform():
    # What the reference's main() does: an identity map -> base_link, stamped now.
    ts = TransformStamped()
    ts.header.frame_id = "map"
    ts.header.stamp = rospy.Time.now()
    ts.child_frame_id = "base_link"
    ts.transform.rotation.w = 1.0
    _buffer.set_transform(ts, "footprint_tests")


if __name__ == "__main__":
    rospy.init_node("footprint_tests")
    _buffer = tf2_ros.Buffer(rospy.Duration(10))
    set_identity_transform()
    _host = RosHost(tf_buffer=_buffer)
    rostest.rosrun(PKG, "footprint_tests", FootprintTests)
