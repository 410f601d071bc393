#!/usr/bin/python3
"""rostest node for thread_safety.test: resize, reconfigure and swap footprints while the node publishes; no torn map.

The node under test (/costmap_node, costmap "costmap", non-rolling, no
static layer, so that reconfigure resizes it) runs an obstacle, a voxel and
an inflation layer, fed scans and clouds by this node at 10 and 5 Hz, and
publishes at 20 Hz. For RUN_SECONDS, several threads at once:

* a dynamic_reconfigure client of the costmap changes width, height,
  resolution and origin, the footprint string, robot_radius and
  footprint_padding;
* clients of each layer toggle enabled, footprint_clearing_enabled,
  combination_method, z_voxels / max_obstacle_height (voxel) and
  inflation_radius / cost_scaling_factor (inflation);
* a publisher sends footprint polygons of changing size on the footprint topic.

Every OccupancyGrid and OccupancyGridUpdate received is checked as it
arrives (fault_graph.GridMirror): data length = width * height, every value
in {-1, 0..100}, every update's window inside the last full grid published
before it. The test also asserts that every full grid has a geometry that
was configured, that the node kept publishing (no gap longer than 2 s, the
longest a reconfigure may hold the update loop here), that it logged no
error (an exception in the update loop is logged as one), and that it is
still up at the end.
"""

import itertools
import os
import random
import re
import sys
import threading
import time
import unittest

import rosnode
import rospy
import rostest
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import Polygon

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_graph as fg  # noqa: E402
from fault_injector_node import Feeder  # noqa: E402

PKG = "costmap_2d_py"
NODE = "/costmap_node"
NS = NODE + "/costmap"
RUN_SECONDS = 40.0
INITIAL = {"width": 6, "height": 6, "resolution": 0.05, "origin_x": 2.0, "origin_y": 2.0}
GEOMETRIES = [
    {"width": 6, "height": 6, "resolution": 0.05, "origin_x": 2.0, "origin_y": 2.0},
    {"width": 8, "height": 4, "resolution": 0.1, "origin_x": 1.0, "origin_y": 3.0},
    {"width": 4, "height": 8, "resolution": 0.025, "origin_x": 3.0, "origin_y": 1.0},
    {"width": 10, "height": 10, "resolution": 0.05, "origin_x": 0.0, "origin_y": 0.0},
    {"width": 5, "height": 7, "resolution": 0.07, "origin_x": 2.5, "origin_y": 1.5},
]
FOOTPRINT_STRINGS = ["[[0.2, 0.15], [-0.2, 0.15], [-0.2, -0.15], [0.2, -0.15]]",
                     "[[0.4, 0.0], [0.1, 0.3], [-0.3, 0.2], [-0.3, -0.2], [0.1, -0.3]]", "[]"]


_TOOK = re.compile(r"missed its desired rate .* the loop actually took ([0-9.]+) seconds")
_POSE_AGE = re.compile(r"Costmap2DROS transform timeout\. Current time: ([0-9.]+), global_pose stamp: ([0-9.]+)")
STALL_S = 1.0


def explained_by_a_stall(t, text, lines):
    """A transform timeout that a stalled cycle explains. numba compiles a
    kernel on its first use (from an empty cache, as in CI), holding the
    GIL for up to a few seconds: the tf thread cannot take the transforms
    that come meanwhile, and the cycle after it finds the pose as old as
    the stall. The loop says so itself ("missed its desired rate ... took
    N seconds", N >= STALL_S) within a second; the pose may be no older
    than N + 0.5 s. Any other transform timeout is a failure."""
    age = _POSE_AGE.search(text)
    if age is None:
        return False
    pose_age = float(age.group(1)) - float(age.group(2))
    for other_t, _, other in lines:
        took = _TOOK.search(other)
        if took and float(took.group(1)) >= STALL_S and abs(other_t - t) <= 1.0 \
                and pose_age <= float(took.group(1)) + 0.5:
            return True
    return False


def cells(geometry):
    # Costmap2DROS: (unsigned int)(metres / resolution)
    return int(geometry["width"] / geometry["resolution"]), int(geometry["height"] / geometry["resolution"])


class ThreadSafetyTest(unittest.TestCase):
    def setUp(self):
        self.mirror = fg.GridMirror(NS)
        self.rosout = fg.RosoutLog(NODE)
        self.feeder = Feeder()
        self.feeder.start()
        self.errors = []
        self.stop = threading.Event()
        self.reconfigures = 0
        self.lock = threading.Lock()

    def tearDown(self):
        self.stop.set()
        self.feeder.stop.set()

    def guarded(self, name, body):
        def run():
            try:
                body()
            except Exception as exc:  # noqa: BLE001  a failure of the driver is a test failure
                self.errors.append("%s: %s: %s" % (name, type(exc).__name__, exc))
        thread = threading.Thread(target=run, name=name, daemon=True)
        thread.start()
        return thread

    def count(self):
        with self.lock:
            self.reconfigures += 1

    def costmap_driver(self, client):
        rng = random.Random(1)
        for step in itertools.count():
            if self.stop.is_set():
                return
            change = {}
            if step % 2 == 0:
                change.update(GEOMETRIES[(step // 2) % len(GEOMETRIES)])
            if step % 3 == 0:
                change["footprint"] = FOOTPRINT_STRINGS[(step // 3) % len(FOOTPRINT_STRINGS)]
            if step % 5 == 0:
                change["robot_radius"] = rng.choice([0.2, 0.3, 0.46])
            if step % 4 == 1:
                change["footprint_padding"] = rng.choice([0.0, 0.01, 0.05])
            if not change:
                change["transform_tolerance"] = rng.choice([0.3, 0.5])
            client.update_configuration(change)
            self.count()
            time.sleep(rng.uniform(0.05, 0.3))

    def layer_driver(self, client, changes):
        rng = random.Random(hash(client.name) & 0xFFFF)
        for step in itertools.count():
            if self.stop.is_set():
                return
            name, values = changes[step % len(changes)]
            client.update_configuration({name: rng.choice(values)})
            self.count()
            time.sleep(rng.uniform(0.02, 0.15))

    def footprint_driver(self):
        pub = rospy.Publisher(NS + "/footprint", Polygon, queue_size=5)
        rng = random.Random(3)
        while not self.stop.is_set():
            a, b = rng.uniform(0.1, 0.5), rng.uniform(0.1, 0.4)
            pub.publish(fg.polygon([(a, b), (-a, b), (-a, -b), (a, -b)]))
            time.sleep(0.05)

    def test_no_torn_maps_under_resize_reconfigure_and_footprint_changes(self):
        steady = self.mirror.wait_steady(quiet_s=0.5, timeout=90.0)
        self.assertIsNotNone(steady, "no grid from the node within 90 s")
        costmap = Client(NS, timeout=30.0)
        costmap.update_configuration(INITIAL)
        layers = {
            "obstacle_layer": [("enabled", [True, False]), ("footprint_clearing_enabled", [True, False]),
                               ("combination_method", [0, 1, 2]), ("max_obstacle_height", [0.5, 2.0])],
            "voxel_layer": [("z_voxels", [4, 10, 16]), ("enabled", [True, False]),
                            ("max_obstacle_height", [1.0, 2.0]), ("footprint_clearing_enabled", [True, False])],
            "inflation_layer": [("inflation_radius", [0.2, 0.55, 1.0]), ("cost_scaling_factor", [1.0, 10.0]),
                                ("enabled", [True, False])],
        }
        clients = {name: Client(NS + "/" + name, timeout=30.0) for name in layers}
        start = time.monotonic()
        threads = [self.guarded("costmap reconfigure", lambda: self.costmap_driver(costmap)),
                   self.guarded("footprint topic", self.footprint_driver)]
        threads += [self.guarded(name + " reconfigure", lambda c=clients[name], ch=changes: self.layer_driver(c, ch))
                    for name, changes in layers.items()]
        time.sleep(RUN_SECONDS)
        self.stop.set()
        for thread in threads:
            thread.join(10.0)
        # back to a known state: everything enabled, the first geometry
        for name, client in clients.items():
            client.update_configuration({"enabled": True})
        costmap.update_configuration(GEOMETRIES[0])
        time.sleep(2.0)
        end = time.monotonic()

        self.assertEqual(self.errors, [])
        problems = self.mirror.finish()
        self.assertEqual(problems, [], "inconsistent messages (%d), first: %s" % (len(problems), problems[:5]))
        n_full, n_updates = self.mirror.counts()
        print("thread safety: %d reconfigure requests, %d full grids, %d updates in %.0f s"
              % (self.reconfigures, n_full, n_updates, end - start))
        self.assertGreater(self.reconfigures, 100)
        self.assertGreater(n_full, 20, "the resizes should have produced many full grids")

        allowed = {cells(g) + (g["resolution"],) for g in GEOMETRIES}
        with self.mirror.lock:
            geometries = list(self.mirror.geometries)
        for _, width, height, resolution, _, _ in geometries:
            self.assertTrue(any((width, height) == (w, h) and abs(resolution - r) < 1e-6 for w, h, r in allowed),
                            "a full grid of a geometry never configured: %dx%d at %g" % (width, height, resolution))
        self.assertEqual(geometries[-1][1:3], cells(GEOMETRIES[0]))

        # it kept publishing: no silence longer than 2 s
        with self.mirror.lock:
            times = sorted(t for t in self.mirror.full_times + self.mirror.update_times if t >= start)
        gaps = [b - a for a, b in zip(times, times[1:])]
        self.assertTrue(times and max(gaps) < 2.0, "longest gap between grid messages %.2f s" % max(gaps or [0]))
        self.assertGreater(times[-1], end - 1.0, "the node stopped publishing")

        bad = [(level, text) for _, level, text in self.rosout.all(("error", "fatal"))]
        self.assertEqual(bad, [], "the node logged errors")
        lines = self.rosout.all(("warn",))
        warnings = [text for t, _, text in lines
                    if "missed its desired rate" not in text and not explained_by_a_stall(t, text, lines)]
        self.assertEqual(warnings, [], "the node logged warnings")
        self.assertTrue(rosnode.rosnode_ping(NODE, max_count=1, verbose=False))


if __name__ == "__main__":
    rospy.init_node("thread_safety_test")
    rostest.rosrun(PKG, "thread_safety", ThreadSafetyTest)
