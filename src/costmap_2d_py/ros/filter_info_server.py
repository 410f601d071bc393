"""The costmap filter info server (`rosrun costmap_2d_py costmap_filter_info_server`): Nav2's costmap_filter_info_server, in ROS 1.

    rosrun costmap_2d_py costmap_filter_info_server _type:=0 _mask_topic:=/keepout_mask

Publishes one costmap_2d_py/CostmapFilterInfo, latched, on
~filter_info_topic (default "costmap_filter_info", resolved in the node's
namespace), from its private parameters (Nav2's names and defaults): type
(0: keepout, 1: speed limit in percent, 2: speed limit in m/s), mask_topic
("filter_mask"), base (0.0), multiplier (1.0). The mask itself comes from a
map publisher (map_publisher or map_server remapped to the mask topic).
"""

import sys

import rospy


def main(argv=None):
    from costmap_2d_py.msg import CostmapFilterInfo

    rospy.init_node("costmap_filter_info_server", argv=list(sys.argv if argv is None else argv))
    msg = CostmapFilterInfo()
    msg.header.stamp = rospy.Time.now()
    msg.type = int(rospy.get_param("~type", 0))
    msg.filter_mask_topic = str(rospy.get_param("~mask_topic", "filter_mask"))
    msg.base = float(rospy.get_param("~base", 0.0))
    msg.multiplier = float(rospy.get_param("~multiplier", 1.0))
    topic = str(rospy.get_param("~filter_info_topic", "costmap_filter_info"))
    publisher = rospy.Publisher(topic, CostmapFilterInfo, queue_size=1, latch=True)
    publisher.publish(msg)
    rospy.loginfo("costmap_filter_info_server: type %d, mask %s, base %f, multiplier %f on %s"
                  % (msg.type, msg.filter_mask_topic, msg.base, msg.multiplier, publisher.resolved_name))
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
