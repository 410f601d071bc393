"""The lockstep player's wire: recorded bytes out on their own types, /clock, the node's outputs decoded into arrays, the master's view of the node, parameters.

sim/lockstep_player.py schedules and settles; LockstepWire is everything
it says to or hears from ROS. Stamps are int nanoseconds.
"""

import io
import os
import socket
import threading
import warnings
import xmlrpc.client
from urllib.parse import urlparse

import genpy
import numpy as np
import rosgraph
import rospy
from roslib.message import get_message_class
from rosgraph_msgs.msg import Clock
from rospy.numpy_msg import numpy_msg
from tf2_msgs.msg import TFMessage

from .conversions import time_from_ns

NS_PER_S = 10 ** 9
OCCUPANCY_GRID = "nav_msgs/OccupancyGrid"
OCCUPANCY_GRID_UPDATE = "map_msgs/OccupancyGridUpdate"
# the voxel grid message of this package; costmap_2d's has the same fields and md5
VOXEL_GRID_TYPES = ("costmap_2d_py/VoxelGrid", "costmap_2d/VoxelGrid")
_PROBE = "/lockstep_player_probe"


def init_node(name):
    rospy.init_node(name, disable_signals=True)


def shutdown(reason):
    rospy.signal_shutdown(reason)


def own_arguments(argv):
    """The command line without ROS's remappings and special arguments (rospy.myargv)."""
    return rospy.myargv(argv)


def stamp_ns(stamp):
    return int(stamp.secs) * NS_PER_S + int(stamp.nsecs)


def node_pid_from_master(node_name):
    """The pid of a running node through its XML-RPC getPid, if it runs on
    this machine (its API host is a loopback or local address); else None."""
    try:
        uri = rosgraph.Master(_PROBE).lookupNode(node_name)
        host = urlparse(uri).hostname or ""
        local = {"localhost", socket.gethostname(), socket.getfqdn()}
        if not (host.startswith("127.") or host == "::1" or host in local):
            return None
        code, _msg, pid = xmlrpc.client.ServerProxy(uri).getPid(_PROBE)
        return int(pid) if code == 1 and os.path.isdir("/proc/%d" % int(pid)) else None
    except Exception:  # no such node, unreachable: the player falls back to fixed settles
        return None


class CaseParameters:
    """`with CaseParameters(tree):` the tree's top-level keys set on the
    parameter server and /use_sim_time true; afterwards the keys deleted and
    /use_sim_time as it was."""

    def __init__(self, tree, set_tree=True):
        self.tree = tree
        self.set_tree = set_tree
        self.keys = ["/" + key.strip("/") for key in tree] if set_tree else []

    def __enter__(self):
        self._had_sim_time = rospy.has_param("/use_sim_time")
        self._old_sim_time = rospy.get_param("/use_sim_time", None)
        for key in self.keys:
            if rospy.has_param(key):
                rospy.delete_param(key)
        rospy.set_param("/use_sim_time", True)
        if self.set_tree:
            for key, value in self.tree.items():
                rospy.set_param("/" + key.strip("/"), value)
        return self

    def __exit__(self, *exc):
        for key in self.keys:
            if rospy.has_param(key):
                rospy.delete_param(key)
        if self._had_sim_time:
            rospy.set_param("/use_sim_time", self._old_sim_time)
        elif rospy.has_param("/use_sim_time"):
            rospy.delete_param("/use_sim_time")
        return False


def raw_message_class(type_name, md5sum, definition):
    """A genpy message class that sends bytes as they are (a recorded message)."""

    class RawMessage(genpy.Message):
        __slots__ = ["_buff"]
        _type = type_name
        _md5sum = md5sum
        _full_text = definition
        _has_header = False  # rospy must not rewrite header.seq inside the bytes

        def __init__(self, buff=b""):
            self._buff = buff

        def serialize(self, buff):
            buff.write(self._buff)

        def deserialize(self, data):
            self._buff = data
            return self

    RawMessage.__name__ = "Raw_" + type_name.replace("/", "_")
    return RawMessage


def message_class(type_name, md5sum=None):
    """The installed class of `type_name` (numpy_msg for the grids), or of a
    type with the same fields (the voxel grid of costmap_2d or of this
    package); None when none is installed with that md5sum."""
    candidates = [type_name]
    if type_name in VOXEL_GRID_TYPES:
        candidates += [t for t in VOXEL_GRID_TYPES if t != type_name]
    for candidate in candidates:
        try:
            cls = get_message_class(candidate)
        except Exception:
            cls = None
        if cls is not None and (md5sum is None or md5sum == "*" or cls._md5sum == md5sum):
            if candidate in (OCCUPANCY_GRID, OCCUPANCY_GRID_UPDATE) or candidate in VOXEL_GRID_TYPES:
                return numpy_msg(cls)
            return cls
    return None


def _grid_arrays(msg):
    info = msg.info
    grid = np.asarray(msg.data, dtype=np.int8).reshape(int(info.height), int(info.width)).copy()
    return grid, {"resolution": float(info.resolution),
                  "origin": [info.origin.position.x, info.origin.position.y, info.origin.position.z],
                  "width": int(info.width), "height": int(info.height), "frame": msg.header.frame_id,
                  "stamp_ns": stamp_ns(msg.header.stamp)}


def _voxel_arrays(msg):
    return {
        "stamp_ns": stamp_ns(msg.header.stamp), "frame": msg.header.frame_id,
        "data": np.asarray(msg.data, dtype=np.uint32).reshape(int(msg.size_y), int(msg.size_x)).copy(),
        "origin": np.array([msg.origin.x, msg.origin.y, msg.origin.z], dtype=np.float32),
        "resolutions": np.array([msg.resolutions.x, msg.resolutions.y, msg.resolutions.z]),
        "size": np.array([msg.size_x, msg.size_y, msg.size_z], dtype=np.int64),
    }


class LockstepWire:
    """The player's publishers and subscribers on the master this process is
    connected to (init_node must have run). `node_name` is the node played to."""

    def __init__(self, node_name):
        self.node_name = node_name
        self._pubs = {}
        self._classes = {}
        self._subs = {}
        self._clock_pub = None

    # -- out ---------------------------------------------------------------------
    def open(self, events):
        """/clock and a publisher for every topic of `events` (BagEvents),
        latched when its recording was."""
        with warnings.catch_warnings():
            # queue_size=None: publish() writes to the sockets before it returns, so
            # a tick's inputs are on the wire before its /clock (rospy warns about it)
            warnings.simplefilter("ignore")
            self._clock_pub = rospy.Publisher("/clock", Clock, queue_size=None)
            latched = {}
            for event in events:
                latched.setdefault(event.topic, event.latched)
                if event.topic not in self._pubs:
                    cls = raw_message_class(event.datatype, event.md5sum, event.definition)
                    self._classes[event.topic] = cls
                    self._pubs[event.topic] = rospy.Publisher(event.topic, cls, queue_size=None,
                                                              latch=latched[event.topic])

    def publishes(self, topic):
        return topic in self._pubs

    def publish(self, event):
        """A recorded message, its bytes as they were."""
        self._pubs[event.topic].publish(self._classes[event.topic](event.data))

    def set_clock(self, t_ns):
        self._clock_pub.publish(Clock(clock=time_from_ns(t_ns)))

    @staticmethod
    def first_transforms(events, t0_ns):
        """The first /tf transform of every child frame among `events`
        (BagEvents in time order), up to a second after t0_ns."""
        first = {}
        for event in events:
            if first and event.t_ns > t0_ns + NS_PER_S:
                break  # every frame of the tree has shown up by then
            if event.topic == "/tf":
                msg = TFMessage()
                msg.deserialize(event.data)
                for ts in msg.transforms:
                    first.setdefault(ts.child_frame_id, ts)
        return list(first.values())

    def publish_restamped(self, transforms, t_ns):
        """`transforms` (from first_transforms) again on /tf, stamped t_ns."""
        if not transforms or "/tf" not in self._pubs:
            return
        for ts in transforms:
            ts.header.stamp = time_from_ns(t_ns)
        buff = io.BytesIO()
        TFMessage(transforms=transforms).serialize(buff)
        self._pubs["/tf"].publish(self._classes["/tf"](buff.getvalue()))

    # -- in ----------------------------------------------------------------------
    def _decode(self, topic, raw, outputs):
        header = getattr(raw, "_connection_header", None) or {}
        type_name, md5sum = header.get("type", ""), header.get("md5sum", "")
        outputs.note_header(topic, type_name, md5sum)
        cls = message_class(type_name, md5sum)
        if cls is None:
            outputs.note_error("%s: no message class for %s (md5 %s)" % (topic, type_name, md5sum))
            return None
        msg = cls()
        msg.deserialize(raw._buff)
        return msg

    def subscribe(self, topic, kind, outputs):
        """Decode `topic` into `outputs` (see sim.lockstep_player.Outputs):
        kind "footprint" (add_footprint(stamp_ns, frame, points float32 (N, 3))),
        "grid" (add_grid()), "update" (add_update(stamp_ns)) or "voxel"
        (add_voxel(topic, arrays)). Once per topic."""
        if topic in self._subs:
            return

        def callback(raw):
            msg = self._decode(topic, raw, outputs)
            if msg is None:
                return
            if kind == "footprint":
                points = np.array([(p.x, p.y, p.z) for p in msg.polygon.points], dtype=np.float32).reshape(-1, 3)
                outputs.add_footprint(stamp_ns(msg.header.stamp), msg.header.frame_id, points)
            elif kind == "grid":
                outputs.add_grid()
            elif kind == "update":
                outputs.add_update(stamp_ns(msg.header.stamp))
            else:
                outputs.add_voxel(topic, _voxel_arrays(msg))

        self._subs[topic] = rospy.Subscriber(topic, rospy.AnyMsg, callback, queue_size=None, buff_size=1 << 24)

    def subscribed(self):
        """The topics we subscribe to, sorted."""
        return sorted(self._subs)

    def subscriber_connected(self, topic):
        return self._subs[topic].get_num_connections() >= 1

    def fresh_grid(self, topic, timeout_s):
        """Replace our subscriber of `topic` with a new one, which the node
        answers with the full grid: (grid int8 (h, w), info dict, (type,
        md5sum) of the connection). None when nothing came within timeout_s;
        ValueError when the grid cannot be decoded."""
        if topic in self._subs:
            self._subs.pop(topic).unregister()
        box = {}
        got = threading.Event()

        def on_fresh_grid(raw):
            if got.is_set():
                return
            header = getattr(raw, "_connection_header", None) or {}
            box["header"] = (header.get("type", ""), header.get("md5sum", ""))
            cls = message_class(box["header"][0], box["header"][1])
            if cls is not None:
                msg = cls()
                msg.deserialize(raw._buff)
                box["msg"] = msg
            got.set()

        self._subs[topic] = rospy.Subscriber(topic, rospy.AnyMsg, on_fresh_grid, queue_size=None,
                                             buff_size=1 << 26)
        if not got.wait(timeout_s):
            return None
        if "msg" not in box:
            raise ValueError("%s: cannot decode the grid (type %s, md5 %s)" % (topic, box["header"][0],
                                                                               box["header"][1]))
        grid, info = _grid_arrays(box["msg"])
        return grid, info, box["header"]

    # -- the node, as the master and our connections see it -------------------------
    def node_state(self):
        """(topics the node subscribes to, {topic it publishes: type})."""
        master = rosgraph.Master(_PROBE)
        publishers, subscribers, _ = master.getSystemState()
        subscribed = set(t for t, nodes in subscribers if self.node_name in nodes)
        published = set(t for t, nodes in publishers if self.node_name in nodes)
        types = dict(master.getTopicTypes())
        return subscribed, {t: types.get(t, "") for t in published}

    def _node_connections(self, topic):
        pub = self._clock_pub if topic == "/clock" else self._pubs.get(topic)
        impl = getattr(pub, "impl", None)
        return [c for c in list(getattr(impl, "connections", None) or [])
                if getattr(c, "endpoint_id", None) == self.node_name]

    def connected_to_node(self, topic):
        """Whether our publisher of `topic` (or /clock) has a connection to the node."""
        return bool(self._node_connections(topic))

    def connection_ports(self, topics):
        """(node-side port, our port) of every connection from our publishers
        of `topics` to the node."""
        pairs = []
        for topic in topics:
            for conn in self._node_connections(topic):
                sock = getattr(conn, "socket", None)
                try:
                    pairs.append((sock.getpeername()[1], sock.getsockname()[1]))
                except (AttributeError, OSError):
                    pass
        return pairs

    def close(self):
        for handle in list(self._subs.values()) + list(self._pubs.values()):
            try:
                handle.unregister()
            except Exception:
                pass
        self._subs, self._pubs = {}, {}
        if self._clock_pub is not None:
            self._clock_pub.unregister()
            self._clock_pub = None
