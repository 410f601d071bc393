#!/usr/bin/python3
"""rostest node for rolling_sim_time.test: a rolling window following a moving tf, in simulated time.

This node is the clock: it publishes /clock only at the ticks
T0 + k / update_frequency and the odom -> base_link transform stamped at each
tick before the tick. After a pre-roll at the first pose (until the node
cycles), it steps in lockstep: tf at t_k, then /clock = t_k, then waits for
the footprint stamped t_k, which the node publishes right after each
LayeredCostmap update. So the node's k-th cycle sees exactly pose k, and:

* each footprint is the padded footprint placed at pose k (float32), stamped t_k;
* each full grid's origin follows costmap_2d's Costmap2D::updateOrigin
  applied once a cycle to robot - size_in_metres / 2 (size in metres being
  (cells - 1 + 0.5) * resolution), truncated to whole cells;
* when the tf stops, the cycle at a tick more than transform_tolerance after
  the last transform logs the reference's timeout warning and publishes no
  footprint.
"""

import math
import threading
import time
import unittest
from xmlrpc.client import ServerProxy

import numpy as np
import rosgraph
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PolygonStamped, TransformStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Clock, Log

PKG = "costmap_2d_py"
NS = "/costmap_node/costmap"
F32 = lambda v: float(np.float32(v))  # noqa: E731

T0_NS = 100 * 10 ** 9
TICK_NS = 200000000  # 1 / update_frequency
CELLS = 40  # 2 m / 0.05
RESOLUTION = 0.05
FOOTPRINT = [(0.2, 0.15), (-0.2, 0.15), (-0.2, -0.15), (0.2, -0.15)]
P0 = (1.0, 2.0, 0.0)
STEPS = 25


def pose(k):
    """The robot pose of lockstep step k (k = 0 is the pre-roll pose)."""
    return P0[0] + 0.037 * k, P0[1] - 0.021 * k, P0[2] + 0.05 * k


def update_origin(origin, robot):
    """Costmap2D::updateOrigin for one axis, as the rolling LayeredCostmap calls it."""
    size_m = (CELLS - 1 + 0.5) * RESOLUTION
    new_origin = robot - size_m / 2
    cells = int((new_origin - origin) / RESOLUTION)
    if cells == 0:
        return origin
    return origin + cells * RESOLUTION


def published_origin(origin):
    # the publisher: centre of cell (0, 0) less half a cell
    return (origin + (0 + 0.5) * RESOLUTION) - RESOLUTION / 2


class RollingSimTimeTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.footprints = []
        self.grids = []
        self.updates = []
        self.rosout = []
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.tf = tf2_ros.TransformBroadcaster()
        self.subs = [
            rospy.Subscriber(NS + "/footprint", PolygonStamped, self.keep(self.footprints), queue_size=100),
            rospy.Subscriber(NS + "/costmap", OccupancyGrid, self.keep(self.grids), queue_size=100),
            rospy.Subscriber(NS + "/costmap_updates", OccupancyGridUpdate, self.keep(self.updates), queue_size=100),
            rospy.Subscriber("/rosout", Log, self.keep(self.rosout), queue_size=1000),
        ]

    def keep(self, store):
        def callback(msg):
            with self.lock:
                store.append(msg)
        return callback

    def send_tf(self, t_ns, p):
        ts = TransformStamped()
        ts.header.stamp = rospy.Time(t_ns // 10 ** 9, t_ns % 10 ** 9)
        ts.header.frame_id = "odom"
        ts.child_frame_id = "base_link"
        ts.transform.translation.x, ts.transform.translation.y = p[0], p[1]
        ts.transform.rotation.z, ts.transform.rotation.w = math.sin(p[2] / 2), math.cos(p[2] / 2)
        self.tf.sendTransform(ts)

    def send_clock(self, t_ns):
        self.clock_pub.publish(Clock(clock=rospy.Time(t_ns // 10 ** 9, t_ns % 10 ** 9)))

    def footprint_at(self, t_ns):
        with self.lock:
            for msg in self.footprints:
                if msg.header.stamp.to_nsec() == t_ns:
                    return msg
        return None

    def wait(self, predicate, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            result = predicate()
            if result:
                return result
            time.sleep(0.005)
        return predicate()

    def test_rolling_window_in_sim_time(self):
        # Pre-roll: the robot stands at P0; the clock ticks until the node cycles.
        t_ns = T0_NS
        deadline = time.monotonic() + 120.0
        seen_at = None
        while time.monotonic() < deadline:
            self.send_tf(t_ns, pose(0))
            time.sleep(0.02)
            self.send_clock(t_ns)
            time.sleep(0.03)
            with self.lock:
                if self.footprints and seen_at is None:
                    seen_at = t_ns
            if seen_at is not None and t_ns >= seen_at + 10 * TICK_NS:
                break
            t_ns += TICK_NS
        self.assertIsNotNone(seen_at, "the node published no footprint within 120 s")
        # let the last pre-roll cycle finish before the lockstep starts
        self.wait(lambda: self.footprint_at(t_ns), 5.0)

        # Where the pre-roll leaves the origin: the fixed point at P0 from (0, 0).
        origin = [0.0, 0.0]
        for _ in range(100):
            origin = [update_origin(origin[0], P0[0]), update_origin(origin[1], P0[1])]
        origins_expected = []
        first_lockstep_grid = None

        # Lockstep.
        for k in range(1, STEPS + 1):
            t_ns += TICK_NS
            p = pose(k)
            self.send_tf(t_ns, p)
            time.sleep(0.05)
            with self.lock:
                n_grids = len(self.grids)
            if first_lockstep_grid is None:
                first_lockstep_grid = n_grids
            self.send_clock(t_ns)
            msg = self.wait(lambda: self.footprint_at(t_ns), 20.0)
            self.assertIsNotNone(msg, "no footprint stamped %d ns (step %d)" % (t_ns, k))
            self.assertEqual(msg.header.frame_id, "odom")
            got = np.array([(q.x, q.y) for q in msg.polygon.points])
            expected = np.array([(F32(p[0] + (fx * math.cos(p[2]) - fy * math.sin(p[2]))),
                                  F32(p[1] + (fx * math.sin(p[2]) + fy * math.cos(p[2]))))
                                 for fx, fy in [(F32(a), F32(b)) for a, b in FOOTPRINT]])
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6, err_msg="footprint at step %d" % k)
            new_origin = [update_origin(origin[0], p[0]), update_origin(origin[1], p[1])]
            if new_origin != origin:
                origins_expected.append(tuple(published_origin(v) for v in new_origin))
            origin = new_origin
            # the cycle's publication (a full grid when the origin moved) before the next tick
            self.wait(lambda: self.published_since(t_ns), 2.0)

        self.assertGreater(len(origins_expected), 3, "the test path should move the window several times")
        with self.lock:
            grids = self.grids[first_lockstep_grid:]
        got_origins = [(g.info.origin.position.x, g.info.origin.position.y) for g in grids]
        self.assertEqual(got_origins, origins_expected)
        for g in grids:
            self.assertEqual((g.info.width, g.info.height), (CELLS, CELLS))
            self.assertEqual(g.header.frame_id, "odom")

        # The tf stops; the clock goes on.
        last_tf_ns = t_ns
        t_ns += TICK_NS
        self.send_clock(t_ns)  # 0.2 s old: within the 0.3 s tolerance, the latest pose is used
        self.assertIsNotNone(self.wait(lambda: self.footprint_at(t_ns), 20.0))
        t_ns += TICK_NS
        self.send_clock(t_ns)  # 0.4 s old: timeout
        text = ("Costmap2DROS transform timeout. Current time: %.4f, global_pose stamp: %.4f, tolerance: %.4f"
                % (t_ns / 1e9, last_tf_ns / 1e9, 0.3))

        def warned():
            with self.lock:
                return any(m.msg == text and m.level == Log.WARN for m in self.rosout)

        self.assertTrue(self.wait(warned, 20.0), "no warning %r on /rosout" % text)
        time.sleep(0.5)
        self.assertIsNone(self.footprint_at(t_ns), "a footprint was published without a valid pose")

        # The node publishes PolygonStamped and subscribes Polygon on one
        # footprint name. roscpp refuses that connection; the node closes it
        # on its first message, so its own footprints stop crossing a socket
        # back to it: on that topic it keeps only this node as a subscriber.
        node = ServerProxy(rosgraph.Master(rospy.get_name()).lookupNode("/costmap_node"))

        def footprint_peers():
            code, _, bus = node.getBusInfo(rospy.get_name())
            self.assertEqual(code, 1)
            return sorted((entry[1], entry[2]) for entry in bus if entry[4] == NS + "/footprint")

        peers = footprint_peers()
        for _ in range(50):
            if peers == [(rospy.get_name(), "o")]:
                break
            time.sleep(0.2)
            peers = footprint_peers()
        self.assertEqual(peers, [(rospy.get_name(), "o")], "the node's connections on its footprint topic")

    def published_since(self, t_ns):
        with self.lock:
            return any(m.header.stamp.to_nsec() >= t_ns for m in self.grids[-3:] + self.updates[-3:])


if __name__ == "__main__":
    rospy.init_node("rolling_test")
    rostest.rosrun(PKG, "rolling_sim_time", RollingSimTimeTest)
