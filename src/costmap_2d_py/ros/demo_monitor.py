"""The demo's monitor node: /rosout_agg, the costmaps' grids, updates and footprints as arrays, a logger-level service call, the master's node list.

sim/demo.py keeps the books; this is how it listens to the graph.
"""

import rosgraph
import rosnode
import rospy
from geometry_msgs.msg import PolygonStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid
from roscpp.srv import SetLoggerLevel
from rosgraph_msgs.msg import Log
from rospy.numpy_msg import numpy_msg
from std_msgs.msg import Float32

from .conversions import occupancy_grid_to_array, occupancy_grid_update_to_array, polygon_to_array

LEVEL_NAMES = {Log.DEBUG: "DEBUG", Log.INFO: "INFO", Log.WARN: "WARN", Log.ERROR: "ERROR", Log.FATAL: "FATAL"}


def master_online():
    """True when the master of ROS_MASTER_URI answers."""
    return rosgraph.is_master_online()


class DemoMonitor:
    """A node (signals left to the caller) whose subscriptions hand arrays to callbacks."""

    def __init__(self, name):
        rospy.init_node(name, disable_signals=True)
        self.name = rospy.get_name()
        self._subscribers = []

    def watch_logs(self, on_log):
        """on_log(node, level name, text, stamp seconds) for every /rosout_agg line."""
        def callback(msg):
            on_log(msg.name, LEVEL_NAMES.get(msg.level, str(msg.level)), msg.msg, msg.header.stamp.to_sec())

        self._subscribers.append(rospy.Subscriber("/rosout_agg", Log, callback, queue_size=1000))

    def watch_costmap(self, base, on_grid, on_update, on_footprint):
        """A costmap's topics under `base` (ending in /): on_grid(int8 (h, w),
        resolution, (origin x, y), frame); on_update(x, y, int8 (h, w));
        on_footprint((N, 2) metres, stamp seconds)."""
        def grid(msg):
            origin = msg.info.origin.position
            on_grid(occupancy_grid_to_array(msg), msg.info.resolution, (origin.x, origin.y), msg.header.frame_id)

        def update(msg):
            on_update(*occupancy_grid_update_to_array(msg))

        def footprint(msg):
            on_footprint(polygon_to_array(msg), msg.header.stamp.to_sec())

        self._subscribers += [
            rospy.Subscriber(base + "costmap", numpy_msg(OccupancyGrid), grid, queue_size=2),
            rospy.Subscriber(base + "costmap_updates", numpy_msg(OccupancyGridUpdate), update, queue_size=50),
            rospy.Subscriber(base + "footprint", PolygonStamped, footprint, queue_size=50),
        ]

    def watch_map_size(self, topic, on_map):
        """on_map(width, height, resolution) for each OccupancyGrid on `topic`."""
        def callback(msg):
            on_map(msg.info.width, msg.info.height, msg.info.resolution)

        self._subscribers.append(rospy.Subscriber(topic, numpy_msg(OccupancyGrid), callback, queue_size=1))

    def watch_float(self, topic, on_value):
        """on_value(float) for each std_msgs/Float32 on `topic`."""
        self._subscribers.append(rospy.Subscriber(topic, Float32, lambda msg: on_value(float(msg.data)),
                                                  queue_size=100))

    def count_messages(self, topic, on_message):
        """on_message() for each message on `topic`, of any type, not decoded."""
        self._subscribers.append(rospy.Subscriber(topic, rospy.AnyMsg, lambda _raw: on_message(), queue_size=5))

    @staticmethod
    def set_logger_level(node, logger, level, timeout_s):
        """rospy/roscpp's <node>/set_logger_level; None, or what went wrong."""
        try:
            rospy.wait_for_service(node + "/set_logger_level", timeout=timeout_s)
            rospy.ServiceProxy(node + "/set_logger_level", SetLoggerLevel)(logger=logger, level=level)
        except (rospy.ROSException, rospy.ServiceException) as exc:
            return str(exc)
        return None

    @staticmethod
    def node_names():
        """The names of the nodes the master knows (a set), None when it cannot be asked."""
        try:
            return set(rosnode.get_node_names())
        except rosnode.ROSNodeIOException:
            return None

    @staticmethod
    def ros_time_s():
        return rospy.get_time()

    @staticmethod
    def shutdown(reason):
        rospy.signal_shutdown(reason)
