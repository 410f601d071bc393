#!/usr/bin/python3
"""Footprint costs at poses on a remote costmap: CostmapSubscriber + FootprintSubscriber + CostmapTopicCollisionChecker.

    /usr/bin/python3 examples/costmap_client.py COSTMAP X Y THETA [X Y THETA ...]

COSTMAP is a costmap's namespace, e.g. /costmap_node/costmap: its exact
costs come from COSTMAP/costmap_raw and COSTMAP/costmap_raw_updates, the
robot's footprint from COSTMAP/footprint (taken into base_link with tf).
Prints, for each pose (metres and radians in the costmap's frame), the
footprint's cost there (0..255) and whether it is collision free.
"""
import sys

import rospy

from costmap_2d_py.ros.costmap_subscriber import CostmapSubscriber
from costmap_2d_py.ros.costmap_topic_collision_checker import CostmapTopicCollisionChecker
from costmap_2d_py.ros.footprint_subscriber import FootprintSubscriber


def main():
    args = rospy.myargv()[1:]  # without the ROS remappings
    if len(args) < 4 or (len(args) - 1) % 3:
        print(__doc__)
        return 2
    namespace, numbers = args[0], [float(v) for v in args[1:]]
    rospy.init_node("costmap_client", anonymous=True)
    costmap = CostmapSubscriber(namespace + "/costmap_raw")  # a mirror of the remote grid, kept up to date
    footprint = FootprintSubscriber(namespace + "/footprint", robot_base_frame="base_link")
    checker = CostmapTopicCollisionChecker(costmap, footprint, name="costmap_client")
    deadline = rospy.Time.now() + rospy.Duration(60.0)
    while (not costmap.is_costmap_received() or footprint.get_footprint_in_robot_frame() is None) \
            and not rospy.is_shutdown() and rospy.Time.now() < deadline:
        rospy.sleep(0.05)
    grid = costmap.get_costmap()  # a read-only Costmap2D snapshot
    print("%s: %d x %d cells of %g m in %s" % (namespace, grid.size_x, grid.size_y, grid.resolution,
                                              costmap.get_frame_id()))
    for i in range(0, len(numbers), 3):
        pose = tuple(numbers[i:i + 3])
        print("pose (%g, %g, %g): footprint cost %d, collision free: %s"
              % (pose + (checker.score_pose(pose), checker.is_collision_free(pose))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
