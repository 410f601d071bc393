"""Reading bags: recorded messages kept serialized (the lockstep player), decoded into the installed classes (the replay), a grid topic's last state (render).

Times are int nanoseconds of bag time.
"""

import numpy as np
import rosbag
import roslib.message
from rospy.numpy_msg import numpy_msg

from ..host import yaw_to_quaternion
from .conversions import occupancy_grid_to_array, occupancy_grid_update_to_array, time_from_ns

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


def write_drive_bag(path, recording, t0_ns, scan_rate):
    """A sim.fleet_bags.DriveRecording as a bag laid out like the conformance
    cases: `/map` and `/tf_static` latched at t0_ns (their connection headers
    say latching=1), odom -> base on `/tf`, the scans on `/scan`."""
    from tf2_msgs.msg import TFMessage

    from .rig_io import grid_message, scan_message, transform_stamped

    frames = recording.frames

    def latched(topic, msg):
        return {"topic": topic, "type": msg._type, "md5sum": msg._md5sum, "message_definition": msg._full_text,
                "callerid": "/fleet_bags", "latching": "1"}

    with rosbag.Bag(path, "w") as bag:
        stamp = time_from_ns(t0_ns)
        grid = grid_message(recording.grid, stamp)
        bag.write("/map", grid, stamp, connection_header=latched("/map", grid))
        static = TFMessage([transform_stamped(parent, child, t0_ns, xyz, q)
                            for parent, child, xyz, q in recording.static])
        bag.write("/tf_static", static, stamp, connection_header=latched("/tf_static", static))
        scans = list(recording.scans)
        next_scan = 0
        for t_ns, x, y, yaw in recording.odom:
            t_ns = int(t_ns)
            quaternion = yaw_to_quaternion(yaw)
            msg = TFMessage([transform_stamped(frames["odom_frame"], frames["base_frame"], t_ns, (x, y, 0.0),
                                               quaternion)])
            bag.write("/tf", msg, time_from_ns(t_ns))
            while next_scan < len(scans) and scans[next_scan][0] <= t_ns:
                scan_ns, ranges = scans[next_scan]
                bag.write("/scan", scan_message(frames["laser_frame"], scan_ns, recording.laser, 1.0 / scan_rate,
                                                ranges), time_from_ns(scan_ns))
                next_scan += 1
