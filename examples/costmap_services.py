#!/usr/bin/python3
"""Ask a running costmap for costs, and clear it, through its services.

    /usr/bin/python3 examples/costmap_services.py [NAMESPACE]

NAMESPACE is the costmap's (default /costmap_node/costmap, the node's
default; /move_base/local_costmap in the move_base layout). Prints the
cost of the cell under (0.45, 0.35) and the footprint's cost there at
yaw 0.5, then clears the obstacles in a 1 m square around the robot.
"""

import math
import sys

import rospy
from geometry_msgs.msg import PoseStamped

from costmap_2d_py.srv import ClearCostmapAroundRobot, GetCosts


def pose(x, y, yaw=0.0, frame="map"):
    msg = PoseStamped()
    msg.header.frame_id = frame  # another frame than the costmap's is transformed with tf
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


def main():
    namespace = sys.argv[1] if len(sys.argv) > 1 else "/costmap_node/costmap"
    rospy.init_node("costmap_services_example", anonymous=True)
    rospy.wait_for_service(namespace + "/get_cost", 30.0)
    get_cost = rospy.ServiceProxy(namespace + "/get_cost", GetCosts)
    clear_around_robot = rospy.ServiceProxy(namespace + "/clear_around_robot", ClearCostmapAroundRobot)

    cell = get_cost(use_footprint=False, poses=[pose(0.45, 0.35)])
    print("cost at (0.45, 0.35): %d (success %s)" % (cell.costs[0], cell.success))
    footprint = get_cost(use_footprint=True, poses=[pose(0.45, 0.35, 0.5)])
    print("footprint cost at (0.45, 0.35, 0.5): %d" % footprint.costs[0])
    cleared = clear_around_robot(reset_distance=1.0, plugins=[])  # every clearable layer
    print("clear_around_robot 1.0: success %s" % cleared.success)


if __name__ == "__main__":
    main()
