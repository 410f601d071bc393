#!/usr/bin/python3
"""rostest node for conformance_mirror.test: CostmapSubscriber mirrors the live node through a whole conformance case.

The local_laser case (a rolling window: its origin moves, so full grids and
updates both come) is played with costmap_2d_py.sim.lockstep_player to
`rosrun costmap_2d_py node`. A CostmapSubscriber made before the node
starts mirrors /costmap_node/costmap/costmap_raw(+_updates) the whole time.
Asserted once the last message is in: the mirror's size, resolution,
origin and frame are golden_info.json's, and its costs, turned into
occupancy values by the node's own table (publisher.translate_costs), equal
golden_costmap.npy in every cell; the mirror saw full grids (the window
moves) and updates, and dropped nothing.
"""

import os
import sys
import time
import unittest

import numpy as np
import rospkg
import rospy
import rostest

from costmap_2d_py.sim import lockstep_player
from costmap_2d_py.ros.costmap_subscriber import CostmapSubscriber
from costmap_2d_py.ros.publisher import translate_costs

PKG = "costmap_2d_py"
HERE = os.path.dirname(os.path.realpath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
CASE = os.path.join(REPO, "test", "data", "conformance", "local_laser")


class ConformanceMirrorTest(unittest.TestCase):
    def test_mirror_equals_the_golden_grid(self):
        golden = lockstep_player.load_golden(CASE)
        info = golden["info"]
        mirror = CostmapSubscriber("/costmap_node/costmap/costmap_raw")
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        cache = os.path.join(REPO, "build", "numba_cache")
        if os.path.isdir(cache):
            env.setdefault("NUMBA_CACHE_DIR", cache)
        log_dir = os.path.join(rospkg.get_log_dir(), "conformance_mirror")
        os.makedirs(log_dir, exist_ok=True)
        try:
            result = lockstep_player.play_case(CASE, ["rosrun", PKG, "node"], env=env,
                                               log_path=os.path.join(log_dir, "node.log"),
                                               log=lambda text: print("[conformance_mirror] %s" % text, flush=True))
        except lockstep_player.PlayError as error:
            self.fail(str(error))
        # the node is gone; what it sent last may still be on its way
        deadline = time.monotonic() + 20.0
        while (mirror.get_stamp_ns() or 0) < info["stamp_ns"] and time.monotonic() < deadline:
            time.sleep(0.05)
        print("[conformance_mirror] %d ticks played; mirror: %d full grids, %d updates, %d dropped, stamp %s"
              % (result.stats["ticks"], mirror.full_grids, mirror.updates, mirror.dropped, mirror.get_stamp_ns()),
              flush=True)
        self.assertEqual(mirror.get_stamp_ns(), info["stamp_ns"])
        costmap = mirror.get_costmap()
        self.assertEqual((costmap.size_x, costmap.size_y), (info["width"], info["height"]))
        self.assertEqual(costmap.resolution, info["resolution"])
        self.assertEqual([costmap.origin_x, costmap.origin_y], [float(v) for v in info["origin"][:2]])
        self.assertEqual(mirror.get_frame_id(), info["frame"])
        grid = translate_costs(costmap.costmap)
        want = golden["grid"]
        differ = np.argwhere(grid != want)
        self.assertEqual(len(differ), 0, "%d cells differ (row, col): %s" % (len(differ), differ[:10].tolist()))
        # both paths ran: the window moves (a full grid each time), and updates come between moves
        self.assertGreaterEqual(mirror.full_grids, 2)
        self.assertGreaterEqual(mirror.updates, 1)
        self.assertEqual(mirror.dropped, 0)
        mirror.shutdown()


if __name__ == "__main__":
    rospy.init_node("conformance_mirror_test")
    rostest.rosrun(PKG, "conformance_mirror", ConformanceMirrorTest, sys.argv)
