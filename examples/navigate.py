#!/usr/bin/python3
"""Drive a robot through a list of goals on a live costmap node, with the Python client API.

    rosparam load config/demo/navigate.yaml /navigate
    /usr/bin/python3 examples/navigate.py

(`make demo` runs it as the node /navigate of launch/demo.launch.) It needs
a costmap node running a move_base robot's two costmaps (their raw costs on
~global_costmap/costmap_raw and ~local_costmap/costmap_raw, the local
footprint on ~local_costmap/footprint), tf from ~global_frame (map) to
~robot_base_frame (base_link), and a base that follows geometry_msgs/Twist
on cmd_vel.

For each goal of ~goals ([[x, y], ...], metres in ~global_frame):
1. plan: A* (examples/grid_planner.py) on a CostmapSubscriber's mirror of
   the global costmap, with the local costmap's costs laid over it (what
   the robot sees right now that the global costmap may not have yet);
   cells from ~wall_cost up are walls (-1, the default: the inflation cost
   at the footprint's circumscribed radius, from the global costmap's
   inflation_layer/cost_scaling_factor, so the robot may turn anywhere on
   the path);
2. follow the path with pure pursuit at ~control_rate, publishing cmd_vel;
   before each command the footprint is checked with a
   CostmapTopicCollisionChecker on the local costmap at the robot's pose
   and along the path ~check_distance metres ahead;
3. when a pose ahead is not collision free: stop, and plan again (at most
   once a second) until a free path is found.

A goal counts as reached within ~goal_tolerance metres; one that takes more
than ~goal_timeout seconds is given up. At the end it prints one line per
goal and a summary, writes them with the driven path to ~report_file (JSON)
when one is given, and exits (status 0 when every goal was reached).
"""

import json
import math
import os
import sys
import time

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import grid_planner  # noqa: E402  (beside this file)

from costmap_2d_py import cost_values  # noqa: E402
from costmap_2d_py.collision import CollisionCheckerException  # noqa: E402
from costmap_2d_py.host import TransformException, quaternion_to_yaw  # noqa: E402
from costmap_2d_py.ros.costmap_subscriber import CostmapSubscriber  # noqa: E402
from costmap_2d_py.ros.costmap_topic_collision_checker import CostmapTopicCollisionChecker  # noqa: E402
from costmap_2d_py.ros.footprint_subscriber import FootprintSubscriber  # noqa: E402

DEFAULTS = {
    "goals": [], "global_costmap": "/costmap_node/global_costmap", "local_costmap": "/costmap_node/local_costmap",
    "global_frame": "map", "robot_base_frame": "base_link", "speed": 0.45, "lookahead": 0.6,
    "goal_tolerance": 0.25, "check_distance": 1.0, "control_rate": 10.0, "goal_timeout": 180.0,
    "start_timeout": 120.0, "report_file": "", "wall_cost": -1,
}


class Navigator:
    def __init__(self, p):
        self.p = p
        self.global_sub = CostmapSubscriber(p["global_costmap"] + "/costmap_raw")
        self.local_sub = CostmapSubscriber(p["local_costmap"] + "/costmap_raw")
        self.host = self.global_sub.host  # rospy, one tf buffer for the subscribers and the poses
        self.footprints = FootprintSubscriber(p["local_costmap"] + "/footprint", p["robot_base_frame"],
                                              transform_tolerance=0.5)
        self.checker = CostmapTopicCollisionChecker(self.local_sub, self.footprints, "navigate")
        self.cmd_pub = rospy.Publisher("cmd_vel", Twist, queue_size=1)
        self.plan_pub = rospy.Publisher("~plan", Path, queue_size=1, latch=True)
        self.driven = []  # (t, x, y) in global_frame
        self.max_footprint_cost = 0
        self.replans = 0
        self.stops = 0

    # -- poses -----------------------------------------------------------------
    def pose_in(self, frame):
        """(x, y, yaw) of the robot in `frame` (the latest transform), or None."""
        try:
            t = self.host.lookup_transform(frame, self.p["robot_base_frame"], 0.0)
        except TransformException:
            return None
        return float(t.translation[0]), float(t.translation[1]), quaternion_to_yaw(*t.get_quaternion())

    def frame_pose(self, target, source):
        """(x, y, yaw) of frame `source` in frame `target`, or None."""
        try:
            t = self.host.lookup_transform(target, source, 0.0)
        except TransformException:
            return None
        return float(t.translation[0]), float(t.translation[1]), quaternion_to_yaw(*t.get_quaternion())

    # -- planning ----------------------------------------------------------------
    def plan(self, start, goal):
        grid = self.global_sub.get_costmap().copy()
        local_frame = self.local_sub.get_frame_id()
        local_in_global = self.frame_pose(self.p["global_frame"], local_frame)
        if local_in_global is not None:
            grid_planner.overlay_costs(grid, self.local_sub.get_costmap(), local_in_global)
        path = grid_planner.plan(grid, start[:2], goal, wall_cost=self.wall_cost)
        if path is not None:
            msg = Path()
            msg.header.frame_id = self.p["global_frame"]
            msg.header.stamp = rospy.Time.now()
            for x, y in path:
                pose = PoseStamped()
                pose.header = msg.header
                pose.pose.position.x, pose.pose.position.y = x, y
                pose.pose.orientation.w = 1.0
                msg.poses.append(pose)
            self.plan_pub.publish(msg)
        return path

    # -- checking ------------------------------------------------------------------
    def free_ahead(self, follower, global_to_local):
        """Whether the footprint is collision free along the path ahead, on the local costmap."""
        gx, gy, gyaw = global_to_local
        c, s = math.cos(gyaw), math.sin(gyaw)
        for x, y, yaw in follower.poses_ahead(self.p["check_distance"]):
            local = (gx + c * x - s * y, gy + s * x + c * y, yaw + gyaw)
            try:
                if self.checker.score_pose(local, fetch_costmap_and_footprint=False) >= cost_values.LETHAL_OBSTACLE:
                    return False
            except CollisionCheckerException:
                continue  # beyond the local window: not seen yet
        return True

    def stop(self):
        self.cmd_pub.publish(Twist())

    def wait_until_ready(self):
        deadline = time.monotonic() + self.p["start_timeout"]
        while not rospy.is_shutdown() and time.monotonic() < deadline:
            footprint = self.footprints.get_footprint_in_robot_frame()
            if (self.global_sub.is_costmap_received() and self.local_sub.is_costmap_received()
                    and footprint is not None and self.pose_in(self.p["global_frame"]) is not None):
                self.wall_cost = int(self.p["wall_cost"])
                if self.wall_cost < 0:
                    factor = rospy.get_param(self.p["global_costmap"] + "/inflation_layer/cost_scaling_factor", 10.0)
                    self.wall_cost = grid_planner.circumscribed_cost(footprint[0], factor)
                rospy.loginfo("navigate: cells from cost %d up are walls" % self.wall_cost)
                return True
            time.sleep(0.1)
        return False

    def drive_to(self, goal):
        """Drive to one goal; True once there."""
        p = self.p
        rate = rospy.Rate(p["control_rate"])
        started = time.monotonic()
        follower, last_plan = None, -math.inf
        while not rospy.is_shutdown() and time.monotonic() - started < p["goal_timeout"]:
            pose = self.pose_in(p["global_frame"])
            local_pose = self.pose_in(self.local_sub.get_frame_id())
            global_to_local = self.frame_pose(self.local_sub.get_frame_id(), p["global_frame"])
            if pose is None or local_pose is None or global_to_local is None:
                self.stop()
                rate.sleep()
                continue
            self.driven.append((time.monotonic(), pose[0], pose[1]))
            if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) <= p["goal_tolerance"]:
                self.stop()
                return True
            try:
                # fetch the newest local costmap and footprint once per cycle
                here = self.checker.score_pose(local_pose)
                self.max_footprint_cost = max(self.max_footprint_cost, int(here))
            except CollisionCheckerException as error:
                rospy.logwarn_throttle(2.0, "navigate: no footprint cost at the robot: %s" % error)
            if follower is None or not self.free_ahead(follower, global_to_local):
                if follower is not None:
                    self.stops += 1
                self.stop()
                if time.monotonic() - last_plan >= 1.0:
                    last_plan = time.monotonic()
                    path = self.plan(pose, goal)
                    if follower is not None:
                        self.replans += 1
                    if path is not None:
                        # on to the goal itself (the path ends on its cell's centre), and a tighter
                        # tolerance than the goal's, so that the follower never stops short of it
                        candidate = grid_planner.PathFollower(np.vstack([path, goal]), speed=p["speed"],
                                                              lookahead=p["lookahead"],
                                                              goal_tolerance=0.5 * p["goal_tolerance"])
                        follower = candidate if self.free_ahead(candidate, global_to_local) else None
                    if follower is None:
                        rospy.loginfo_throttle(2.0, "navigate: no free path to (%g, %g) yet" % tuple(goal))
                rate.sleep()
                continue
            v, w = follower.command(*pose)
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = v, w
            self.cmd_pub.publish(cmd)
            rate.sleep()
        self.stop()
        return False

    def run(self):
        goals = [tuple(float(v) for v in g) for g in self.p["goals"]]
        results = []
        if not self.wait_until_ready():
            rospy.logerr("navigate: no costmaps, footprint or robot pose after %g s" % self.p["start_timeout"])
            return results
        started = time.monotonic()
        for i, goal in enumerate(goals, 1):
            t0 = time.monotonic()
            reached = self.drive_to(goal)
            results.append({"goal": list(goal), "reached": reached, "seconds": round(time.monotonic() - t0, 2)})
            print("navigate: goal %d/%d (%g, %g) %s after %.1f s"
                  % (i, len(goals), goal[0], goal[1], "reached" if reached else "NOT reached", results[-1]["seconds"]),
                  flush=True)
            if not reached or rospy.is_shutdown():
                break
        self.stop()
        self.total_s = time.monotonic() - started
        return results


def main():
    rospy.init_node("navigate")
    p = dict(DEFAULTS)
    for key in DEFAULTS:
        p[key] = rospy.get_param("~" + key, DEFAULTS[key])
    for key in ("speed", "lookahead", "goal_tolerance", "check_distance", "control_rate", "goal_timeout",
                "start_timeout"):
        p[key] = float(p[key])
    if not p["goals"]:
        rospy.logfatal("navigate: ~goals is empty (a list of [x, y] in %s)" % p["global_frame"])
        return 2
    navigator = Navigator(p)
    results = navigator.run()
    reached = sum(1 for r in results if r["reached"])
    total = getattr(navigator, "total_s", 0.0)
    print("navigate: %d/%d goals reached in %.1f s; %d stops for something in the way, %d replans; "
          "highest footprint cost at the robot on the local costmap %d"
          % (reached, len(p["goals"]), total, navigator.stops, navigator.replans, navigator.max_footprint_cost),
          flush=True)
    if p["report_file"]:
        t_first = navigator.driven[0][0] if navigator.driven else 0.0
        report = {"goals": results, "reached": reached, "total": len(p["goals"]), "seconds": round(total, 2),
                  "stops": navigator.stops, "replans": navigator.replans,
                  "max_footprint_cost": navigator.max_footprint_cost,
                  "driven": [[round(t - t_first, 2), round(x, 3), round(y, 3)] for t, x, y in navigator.driven]}
        tmp = p["report_file"] + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f)
        os.replace(tmp, p["report_file"])
    return 0 if reached == len(p["goals"]) else 1


if __name__ == "__main__":
    sys.exit(main())
