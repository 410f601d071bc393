"""One OccupancyGrid from a live topic, as an array (render's live source)."""

import numpy as np
import rospy
from nav_msgs.msg import OccupancyGrid
from rospy.numpy_msg import numpy_msg

from .conversions import occupancy_grid_to_array


def wait_for_grid(topic, timeout_s, node_name="costmap_render"):
    """Start an anonymous node, wait up to timeout_s for the next grid on
    `topic`: (int8 (h, w) row 0 the origin row, {"resolution", "origin": [x, y, 0]})."""
    rospy.init_node(node_name, anonymous=True, disable_signals=True)
    msg = rospy.wait_for_message(topic, numpy_msg(OccupancyGrid), timeout=timeout_s)
    info = {"resolution": float(msg.info.resolution),
            "origin": [msg.info.origin.position.x, msg.info.origin.position.y, 0.0]}
    return np.array(occupancy_grid_to_array(msg)), info
