"""Reading bags: recorded messages kept serialized (the lockstep player), decoded into the installed classes (the replay), a grid topic's last state (render).

Times are int nanoseconds of bag time.
"""

import numpy as np
import rosbag
import roslib.message
from rospy.numpy_msg import numpy_msg

from .conversions import occupancy_grid_to_array, occupancy_grid_update_to_array

NS_PER_S = 10 ** 9
# message types whose big arrays are decoded as numpy views (rospy.numpy_msg)
NUMPY_TYPES = ("nav_msgs/OccupancyGrid", "sensor_msgs/PointCloud2", "map_msgs/OccupancyGridUpdate")


def _text(value):
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def _latched(header):
    """Whether a connection header says the recorded publisher latched."""
    return _text((header or {}).get("latching", "0")) == "1"


def read_raw_records(path):
    """Every message of a bag, kept serialized, as (t_ns, topic, datatype,
    md5sum, data bytes, message definition text, latched) tuples sorted by
    bag time (stable: equal stamps keep their record order)."""
    events = []
    with rosbag.Bag(path) as bag:
        for item in bag.read_messages(raw=True, return_connection_header=True):
            datatype, data, md5sum = item.message[0], item.message[1], item.message[2]
            header = {_text(k): _text(v) for k, v in (item.connection_header or {}).items()}
            definition = header.get("message_definition") or getattr(item.message[4], "_full_text", "")
            events.append((item.timestamp.to_nsec(), item.topic, datatype, md5sum, bytes(data), definition,
                           _latched(header)))
    events.sort(key=lambda e: e[0])
    return events


def read_bag_events(bag_path):
    """Every message of a bag as (t_ns, topic, msg, latched), in record order.

    Messages are deserialized into the installed message classes (not the
    classes rosbag generates from the connection headers), so tf2 and the
    layers see the same types as from a live topic; big arrays (grids, clouds)
    come as numpy arrays through rospy.numpy_msg.
    """
    classes = {}
    events = []
    with rosbag.Bag(bag_path) as bag:
        for topic, raw, t, header in bag.read_messages(raw=True, return_connection_header=True):
            datatype, data, md5sum = raw[0], raw[1], raw[2]
            cls = classes.get(datatype)
            if cls is None:
                cls = roslib.message.get_message_class(datatype)
                if cls is None or cls._md5sum != md5sum:
                    cls = raw[4]  # the class rosbag generated for this connection
                elif datatype in NUMPY_TYPES:
                    cls = numpy_msg(cls)
                classes[datatype] = cls
            msg = cls()
            msg.deserialize(data)
            events.append((t.secs * NS_PER_S + t.nsecs, topic, msg, _latched(header)))
    return events


def last_grid(path, topic):
    """The last full OccupancyGrid on `topic` of a bag, with the
    OccupancyGridUpdates on `topic`_updates after it applied: (int8 (h, w)
    row 0 the origin row, {"resolution", "origin": [x, y, 0]})."""
    data = info = None
    with rosbag.Bag(path) as bag:
        for name, msg, _ in bag.read_messages(topics=[topic, topic + "_updates"]):
            if name == topic:
                data = np.array(occupancy_grid_to_array(msg))
                info = {"resolution": float(msg.info.resolution),
                        "origin": [msg.info.origin.position.x, msg.info.origin.position.y, 0.0]}
            elif data is not None:
                x, y, patch = occupancy_grid_update_to_array(msg)
                data[y:y + patch.shape[0], x:x + patch.shape[1]] = patch
    if data is None:
        raise ValueError("no nav_msgs/OccupancyGrid on %s in %s" % (topic, path))
    return data, info
