#!/usr/bin/python3
"""rostest node for demo_drive.test: the navigator drives the demo robot through its goals on the live costmaps.

The demo graph runs without its navigator; this node runs it as
doc/python_api.md says (`rosparam load config/demo/navigate.yaml /navigate`,
then `/usr/bin/python3 examples/navigate.py`, here with a report file) and
watches on its own, at 20 Hz, until the navigator exits:

* the robot's pose (tf map -> base_link): each goal of navigate.yaml is
  reached, within its goal_tolerance, in order;
* the footprint cost at the robot's pose (tf odom -> base_link) on this
  node's own CostmapSubscriber mirror of the local costmap, with the
  padded footprint of config/demo/costmap_common_params.yaml and a
  FootprintCollisionChecker: never LETHAL_OBSTACLE;
* the box that appears in the corridor (config/demo/sim_robot.yaml) is gone
  around: where the robot passes its x, it is clear of the box's y extent
  by half its width, and the navigator stopped for it at least once;
* the navigator exits with status 0 and its report agrees.
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest
import yaml

from costmap_2d_py.collision import FootprintCollisionChecker
from costmap_2d_py.footprint import pad_footprint
from costmap_2d_py.host import TransformException, quaternion_to_yaw
from costmap_2d_py.ros.costmap_subscriber import CostmapSubscriber

PKG = "costmap_2d_py"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))


def load(path):
    with open(os.path.join(REPO, path)) as handle:
        return yaml.safe_load(handle)


class DemoDriveTest(unittest.TestCase):
    def pose(self, host, frame):
        try:
            t = host.lookup_transform(frame, "base_link", 0.0)
        except TransformException:
            return None
        return float(t.translation[0]), float(t.translation[1]), quaternion_to_yaw(*t.get_quaternion())

    def test_drive_through_the_goals(self):
        config = load("config/demo/navigate.yaml")
        goals, tolerance = [tuple(g) for g in config["goals"]], float(config["goal_tolerance"])
        common = load("config/demo/costmap_common_params.yaml")
        footprint = pad_footprint(common["footprint"], common["footprint_padding"])
        box = load("config/demo/sim_robot.yaml")["appearing_obstacles"][0]

        local = CostmapSubscriber("/costmap_node/local_costmap/costmap_raw")
        host = local.host
        self.assertTrue(local.wait_for_costmap(180.0), "no local costmap_raw")

        subprocess.run(["rosparam", "load", "config/demo/navigate.yaml", "/navigate"], cwd=REPO, check=True,
                       timeout=60)
        report_file = os.path.join(tempfile.mkdtemp(prefix="demo_drive_"), "navigate.json")
        log_path = os.path.join(os.path.dirname(report_file), "navigate.log")
        with open(log_path, "w") as log:
            navigator = subprocess.Popen(["/usr/bin/python3", "examples/navigate.py", "_report_file:=" + report_file],
                                         cwd=REPO, stdout=log, stderr=subprocess.STDOUT)
        reached, worst, samples, track = 0, 0.0, 0, []
        checker = FootprintCollisionChecker()
        deadline = time.monotonic() + 780.0
        while navigator.poll() is None and time.monotonic() < deadline and not rospy.is_shutdown():
            here = self.pose(host, "map")
            in_local = self.pose(host, local.get_frame_id())
            if here is not None:
                track.append(here)
                if reached < len(goals) and math.hypot(goals[reached][0] - here[0],
                                                      goals[reached][1] - here[1]) <= tolerance + 0.05:
                    rospy.loginfo("demo_drive: goal %d reached at (%.2f, %.2f)" % (reached + 1, here[0], here[1]))
                    reached += 1
            if in_local is not None:
                checker.set_costmap(local.get_costmap())
                if checker.world_to_map(in_local[0], in_local[1]) is not None:
                    worst = max(worst, checker.footprint_cost_at_pose(*in_local, footprint))
                    samples += 1
            time.sleep(0.05)
        if navigator.poll() is None:
            navigator.kill()
        with open(log_path) as handle:
            output = handle.read()
        rospy.loginfo("demo_drive: navigator said:\n%s" % output[-3000:])
        self.assertEqual(navigator.returncode, 0, "navigator failed:\n%s" % output[-3000:])
        self.assertEqual(reached, len(goals), "goals reached in order: %d of %d" % (reached, len(goals)))
        self.assertGreater(samples, 100)
        self.assertLess(worst, 254.0, "the footprint met a lethal cell on the way")

        # the box: gone around, after stopping for it
        track = np.array(track)
        beside = track[np.abs(track[:, 0] - box["x"]) <= 0.5 * box["size_x"]]
        self.assertGreater(len(beside), 0, "the robot never passed the box")
        clear = np.abs(beside[:, 1] - box["y"]) - 0.5 * box["size_y"]
        self.assertGreater(float(clear.min()), 0.2, "the robot's centre came within its half width of the box")
        with open(report_file) as handle:
            report = json.load(handle)
        self.assertEqual((report["reached"], report["total"]), (len(goals), len(goals)))
        self.assertGreaterEqual(report["stops"], 1)
        self.assertLess(report["max_footprint_cost"], 254)
        self.assertIn("navigate: %d/%d goals reached" % (len(goals), len(goals)), output)
        rospy.loginfo("demo_drive: %d goals in %.1f s, %d stops, %d replans; highest footprint cost seen here %d, "
                      "by the navigator %d; nearest the box %.2f m" % (
                          len(goals), report["seconds"], report["stops"], report["replans"], worst,
                          report["max_footprint_cost"], float(clear.min())))
        local.shutdown()


if __name__ == "__main__":
    rospy.init_node("demo_drive_test")
    rostest.rosrun(PKG, "demo_drive", DemoDriveTest, sys.argv)
