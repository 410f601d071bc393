"""Helpers of the Nav2-layer rostests (denoise, keepout, speed): a grid listener, map / mask / info publishers.

Imported by denoise_layer_test_node.py, keepout_filter_test_node.py and
speed_filter_test_node.py (rostest puts this directory on sys.path).
"""

import threading
import time

import numpy as np
import rospy
from costmap_2d_py.msg import CostmapFilterInfo
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

NS = "/costmap_node/costmap"


def occupancy_grid(values, resolution, origin=(0.0, 0.0), frame="map"):
    """(height, width) int8 values -> nav_msgs/OccupancyGrid."""
    values = np.asarray(values, dtype=np.int8)
    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.header.stamp = rospy.Time.now()
    msg.info.resolution = resolution
    msg.info.height, msg.info.width = values.shape
    msg.info.origin.position.x, msg.info.origin.position.y = origin
    msg.info.origin.orientation.w = 1.0
    msg.data = values.reshape(-1).tolist()
    return msg


def filter_info(filter_type, mask_topic, base=0.0, multiplier=1.0):
    msg = CostmapFilterInfo()
    msg.header.stamp = rospy.Time.now()
    msg.type = filter_type
    msg.filter_mask_topic = mask_topic
    msg.base = base
    msg.multiplier = multiplier
    return msg


def latched(topic, msg_class, msg):
    pub = rospy.Publisher(topic, msg_class, queue_size=1, latch=True)
    pub.publish(msg)
    return pub


class GridListener:
    """The node's published grid: full grids and updates folded together."""

    def __init__(self, ns=NS):
        self.lock = threading.Lock()
        self.grid = None
        self.info = None
        self.subs = [rospy.Subscriber(ns + "/costmap", OccupancyGrid, self.on_grid, queue_size=10),
                     rospy.Subscriber(ns + "/costmap_updates", OccupancyGridUpdate, self.on_update, queue_size=50)]

    def on_grid(self, msg):
        with self.lock:
            self.info = msg.info
            self.grid = np.array(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)

    def on_update(self, msg):
        with self.lock:
            if self.grid is None:
                return
            window = np.array(msg.data, dtype=np.int8).reshape(msg.height, msg.width)
            self.grid[msg.y:msg.y + msg.height, msg.x:msg.x + msg.width] = window

    def snapshot(self):
        with self.lock:
            return None if self.grid is None else self.grid.copy()

    def wait_for(self, expected, timeout=60.0, poke=None, poke_period=1.0):
        """Wait until the grid equals `expected`; call poke() every poke_period
        seconds meanwhile (e.g. republish a map). Returns (ok, last grid)."""
        deadline = time.monotonic() + timeout
        next_poke = time.monotonic()
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if poke is not None and time.monotonic() >= next_poke:
                poke()
                next_poke = time.monotonic() + poke_period
            got = self.snapshot()
            if got is not None and got.shape == expected.shape and (got == expected).all():
                return True, got
            time.sleep(0.05)
        return False, self.snapshot()


def describe_difference(got, expected):
    if got is None or got.shape != expected.shape:
        return "no %s grid (got %s)" % (expected.shape, None if got is None else got.shape)
    diff = np.argwhere(got != expected)
    return "%d cells differ, (row, col) got/expected: %s" % (
        len(diff), [(tuple(int(v) for v in rc), int(got[tuple(rc)]), int(expected[tuple(rc)])) for rc in diff[:10]])
