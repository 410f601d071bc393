#!/usr/bin/python3
"""rostest node for conformance_live.test: each recorded C++ case, played through a live node, gives the golden outputs.

For each case of test/data/conformance/, in sequence: the case's parameters
go under /costmap_node, `rosrun costmap_2d_py node` starts in a session of
its own, the package's lockstep player (costmap_2d_py.sim.lockstep_player)
plays input.bag to it in simulated time (a tick's messages, then the tick,
then the footprint stamped with it), and the node is stopped and its
parameters deleted. Asserted per case:

* the final grid (the full OccupancyGrid a new subscriber gets) equals
  golden_costmap.npy in every cell;
* width, height, resolution, origin, frame and stamp equal golden_info.json;
* the last footprint equals golden_footprint.json's last polygon in float32,
  with its stamp and frame;
* voxel_cloud: the voxel grid's data (and size) equal voxel_grid.npz's;
* ~costmap/costmap and ~costmap/costmap_updates are nav_msgs/OccupancyGrid
  and map_msgs/OccupancyGridUpdate, as the master lists them and in the
  connection header of every message seen (type and md5sum);
* where the case keeps golden_updates.npz (range_sonar_ring): every
  costmap_updates message stamped from T0 on, as a subscriber of this
  process received it, has the golden stamp, window and data (crc32).
"""

import os
import sys
import threading
import time
import unittest
import zlib

import numpy as np
import rospkg
import rospy
import rostest
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

from costmap_2d_py.ros.conversions import NumpyOccupancyGridUpdate
from costmap_2d_py.sim import lockstep_player

PKG = "costmap_2d_py"
HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
DATA = os.path.join(REPO, "test", "data", "conformance")
NS = "/costmap_node/costmap"
NODE_CMD = ["rosrun", PKG, "node"]
T0_NS = 1000 * 10 ** 9  # every case's bag starts here; the stream is compared from it on
EXPECTED_TYPES = {
    NS + "/costmap": (OccupancyGrid._type, OccupancyGrid._md5sum),
    NS + "/costmap_updates": (OccupancyGridUpdate._type, OccupancyGridUpdate._md5sum),
}


def say(text):
    print("[conformance_live] %s" % text, flush=True)


def node_env():
    env = dict(os.environ)
    # the numba cache of the build space (as `make` sets it), so no node recompiles
    cache = os.path.join(REPO, "build", "numba_cache")
    if os.path.isdir(cache):
        env.setdefault("NUMBA_CACHE_DIR", cache)
    env["PYTHONUNBUFFERED"] = "1"
    return env


class _UpdateStream:
    """(stamp_ns, (x, y, width, height), crc32 of the data) of every costmap_updates
    message stamped from T0 on."""

    def __init__(self):
        self.lock = threading.Lock()
        self.updates = []

    def on_update(self, raw):
        msg = NumpyOccupancyGridUpdate()
        msg.deserialize_numpy(raw._buff, np)
        stamp = msg.header.stamp.secs * 10 ** 9 + msg.header.stamp.nsecs
        if stamp < T0_NS:
            return
        key = (stamp, (int(msg.x), int(msg.y), int(msg.width), int(msg.height)),
               zlib.crc32(np.ascontiguousarray(msg.data, dtype=np.int8).tobytes()))
        with self.lock:
            self.updates.append(key)


class ConformanceLiveTest(unittest.TestCase):
    def play(self, case, stream=None):
        folder = os.path.join(DATA, case)
        log_dir = os.path.join(rospkg.get_log_dir(), "conformance_live")
        os.makedirs(log_dir, exist_ok=True)
        started = time.monotonic()
        subscriber = None
        if stream is not None:
            # this process's subscription of the topic (shared with the player's)
            subscriber = rospy.Subscriber(NS + "/costmap_updates", rospy.AnyMsg, stream.on_update, queue_size=None,
                                          buff_size=1 << 24)
        try:
            result = lockstep_player.play_case(folder, NODE_CMD, log_path=os.path.join(log_dir, case + "_node.log"),
                                               env=node_env(), log=lambda text: say("%s: %s" % (case, text)))
        except lockstep_player.PlayError as error:
            self.fail(str(error))
        finally:
            if subscriber is not None:
                subscriber.unregister()
        say("%s: played %d ticks in %.1f s (pre-roll %.1f s, lockstep %.1f s; tick -> footprint %s s; "
            "%d full grids, %d updates; settle by %s; %d idle timeouts)"
            % (case, result.stats["ticks"], time.monotonic() - started, result.stats["preroll_s"],
               result.stats["lockstep_s"], result.stats["tick_to_footprint_s"], result.stats["full_grids"],
               result.stats["updates"], result.stats["settle"], result.stats["idle_timeouts"]))
        return result, lockstep_player.load_golden(folder)

    def check_grid(self, case, result, golden):
        grid, want = result.grid, golden["grid"]
        self.assertEqual(grid.dtype, np.int8)
        self.assertEqual(grid.shape, want.shape, "%s: grid shape" % case)
        equal = int(np.count_nonzero(grid == want))
        say("%s: %d / %d cells equal" % (case, equal, want.size))
        if equal != want.size:
            rows, cols = np.nonzero(grid != want)
            sample = [(int(r), int(c), int(grid[r, c]), int(want[r, c])) for r, c in zip(rows[:10], cols[:10])]
            self.fail("%s: %d cells differ (row, col, live, golden): %s" % (case, want.size - equal, sample))

    def check_info(self, case, result, golden):
        info, want = result.info, golden["info"]
        for key in ("width", "height", "resolution", "frame", "stamp_ns"):
            self.assertEqual(info[key], want[key], "%s: info %s" % (case, key))
        self.assertEqual(info["origin"], [float(v) for v in want["origin"]], "%s: info origin" % case)

    def check_footprint(self, case, result, golden):
        want = golden["footprint"]["last"]
        got = result.footprint
        self.assertIsNotNone(got, "%s: no footprint" % case)
        self.assertEqual((got["stamp_ns"], got["frame"]), (want["stamp_ns"], want["frame"]),
                         "%s: last footprint stamp / frame" % case)
        expected = np.asarray(want["points"], dtype=np.float32)
        self.assertEqual(got["points"].shape, expected.shape, "%s: footprint points" % case)
        self.assertTrue(np.array_equal(got["points"], expected),
                        "%s: last footprint %s, golden %s" % (case, got["points"].tolist(), expected.tolist()))

    def check_types(self, case, result):
        for topic, (type_name, md5sum) in sorted(EXPECTED_TYPES.items()):
            self.assertEqual(result.master_types.get(topic), type_name, "%s: %s as the master lists it" % (case, topic))
        seen = {topic: header for topic, header in result.headers.items()
                if topic.split(" ")[0] in EXPECTED_TYPES}
        self.assertIn(NS + "/costmap (new subscriber)", seen, "%s: no full grid to a new subscriber" % case)
        for topic, header in sorted(seen.items()):
            self.assertEqual(tuple(header), EXPECTED_TYPES[topic.split(" ")[0]],
                             "%s: connection header of %s" % (case, topic))

    def check_stream(self, case, stream):
        with np.load(os.path.join(DATA, case, "golden_updates.npz")) as golden:
            want = sorted((int(st), tuple(int(v) for v in xywh), int(crc))
                          for st, xywh, crc in zip(golden["update_stamp_ns"], golden["update_xywh"],
                                                   golden["update_crc32"]) if st >= T0_NS)
        got = sorted(stream.updates)
        say("%s: %d costmap_updates from T0 on, golden %d" % (case, len(got), len(want)))
        differing = [(a, b) for a, b in zip(got, want) if a != b]
        self.assertEqual(differing, [], "%s: %d updates differ (live, golden), first %s"
                         % (case, len(differing), differing[:3]))
        self.assertEqual(len(got), len(want), "%s: number of updates from T0 on" % case)

    def check_case(self, case):
        stream = None
        if os.path.isfile(os.path.join(DATA, case, "golden_updates.npz")):
            stream = _UpdateStream()
        result, golden = self.play(case, stream)
        self.check_grid(case, result, golden)
        self.check_info(case, result, golden)
        self.check_footprint(case, result, golden)
        self.check_types(case, result)
        if golden["voxel"] is not None:
            topic = str(golden["voxel"]["topic"])
            self.assertIn(topic, result.voxels, "%s: no voxel grid on %s" % (case, topic))
            voxel = result.voxels[topic]
            self.assertEqual(voxel["stamp_ns"], int(golden["voxel"]["stamp_ns"]), "%s: voxel grid stamp" % case)
            self.assertEqual(voxel["size"].tolist(), golden["voxel"]["size"].tolist(), "%s: voxel grid size" % case)
            want = golden["voxel"]["data"]
            equal = int(np.count_nonzero(voxel["data"] == want)) if voxel["data"].shape == want.shape else 0
            say("%s: voxel grid %d / %d columns equal" % (case, equal, want.size))
            self.assertTrue(np.array_equal(voxel["data"], want), "%s: voxel grid data differ" % case)
        if stream is not None:
            self.check_stream(case, stream)

    # unittest runs these in name order: the cases in sequence, one node each
    def test_1_static_only(self):
        self.check_case("static_only")

    def test_2_local_laser(self):
        self.check_case("local_laser")

    def test_3_voxel_cloud(self):
        self.check_case("voxel_cloud")

    def test_4_pre_hydro(self):
        self.check_case("pre_hydro")

    def test_5_range_sonar_ring(self):
        self.check_case("range_sonar_ring")


if __name__ == "__main__":
    rospy.init_node("conformance_live_test")
    rostest.rosrun(PKG, "conformance_live", ConformanceLiveTest, sys.argv)
