#!/usr/bin/python3
"""The cost at a world point from a live Costmap2DROS inside a rospy node.

    rosparam load examples/get_cost_online.yaml /get_cost_online
    /usr/bin/python3 examples/get_cost_online.py [X Y]

Needs a ROS master, a nav_msgs/OccupancyGrid on /map and the transform
map -> base_link. The costmap is named "costmap": its parameters are under
~costmap (/get_cost_online/costmap), its topics are ~costmap/costmap,
~costmap/costmap_updates and ~costmap/footprint, and its update loop runs in
a thread at update_frequency. Prints the cost (0..255) of the cell holding
(X, Y) (default (2.45, 1.05), metres in global_frame).
"""
import sys

import rospy

from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS


def main():
    args = rospy.myargv()[1:]  # without the ROS remappings
    wx, wy = (float(args[0]), float(args[1])) if len(args) == 2 else (2.45, 1.05)
    rospy.init_node("get_cost_online")
    costmap_ros = Costmap2DROS("costmap")  # waits for the robot pose, loads the layers, starts the loop
    rate = rospy.Rate(10)
    while not costmap_ros.is_current() and not rospy.is_shutdown():  # every layer has its data (the map)
        rate.sleep()
    # resume() returns once an update cycle has completed; the second time, a
    # cycle that started after the map was in.
    for _ in range(2):
        costmap_ros.pause()
        costmap_ros.resume()
    costmap = costmap_ros.get_costmap()
    with costmap.get_mutex():  # the update thread writes the grid under this lock
        cell = costmap.world_to_map(wx, wy)
        cost = costmap.get_cost(*cell) if cell is not None else None
    costmap_ros.shutdown()
    if cell is None:
        print("(%g, %g) is outside the costmap" % (wx, wy))
        return 1
    print("cost at (%g, %g), cell (%d, %d): %d" % (wx, wy, cell[0], cell[1], cost))
    return 0


if __name__ == "__main__":
    sys.exit(main())
