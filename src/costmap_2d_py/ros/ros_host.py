"""RosHost: the host interface (costmap_2d_py.host.Host) on rospy and tf2_ros.

This is how the live node meets the world: parameters on the real parameter
server, topics through rospy, transforms from one tf2_ros Buffer +
TransformListener shared by every host made from the same root (every
costmap of a process), the ROS clock (simulated time works, it is rospy's),
and rospy's logging.

Names resolve against the host's namespace like a roscpp NodeHandle's: "/x"
is global, anything else is relative to the namespace. A RosHost made with
no namespace sits in the node's private namespace (rospy.get_name()).

Two choices worth knowing:

* Big messages are (de)serialised with rospy.numpy_msg (NUMPY_TYPES): their
  primitive arrays are numpy arrays, read-only when they come in. genpy's
  default int8[] path takes seconds on a 16 M-cell grid.
* Sensor messages (sensor_data.WIRE_DECODERS: LaserScan, PointCloud2,
  PointCloud, Range) are subscribed as raw bytes (rospy.AnyMsg) and decoded by
  sensor_data from the bytes into light messages whose arrays are numpy
  views: no genpy object, no Python float per reading. Only connections
  whose header names the subscribed type and its md5sum are decoded. As
  below, another subscriber of such a topic in the same process gets
  AnyMsg objects.
* Transforms: the tf2_ros Buffer is fed by WireTransformListener, which
  does tf2_ros.TransformListener's job (authority = the publisher's
  callerid, the buffer cleared when time jumps back) from the bytes of each
  TFMessage: per transform one struct read into a reused TransformStamped
  and tf2's C set_transform, no genpy deserialization.
* A topic that this process both advertises and subscribes with *different*
  types (Costmap2DROS's "footprint": Polygon in, PolygonStamped out, as in
  costmap_2d) would make rospy's own subscriber connect to its own publisher,
  fail the md5 handshake and retry with errors forever. Such a subscription
  is made with rospy.AnyMsg and keeps only the messages whose connection
  header names the subscribed type (deserialising them itself); messages of
  the other type are dropped, as roscpp drops the mismatched connection. The
  switch happens whichever of the two is created first. rospy shares one
  subscription (and its message class) between all subscribers of a topic
  in a process: another subscriber of that topic *in the same process*
  receives AnyMsg objects too (other processes are not affected).
"""

import logging
import struct
import threading
import traceback

import genpy
import rosgraph
import rospy
import rospy.impl.simtime
import tf2_py
import tf2_ros
from geometry_msgs.msg import TransformStamped
from roslib.message import get_message_class, get_service_class
from rospy.numpy_msg import numpy_msg

from .. import host as host_mod
from ..host import Host, join_name
from ..sensor_data import WIRE_DECODERS, SensorDataError, stamp_to_sec
from . import conversions, deferred, direct_publish, lean_clock, lean_receive

_MISSING = host_mod._MISSING

# Message types whose numpy (de)serialisation is used in both directions.
NUMPY_TYPES = frozenset((
    "nav_msgs/OccupancyGrid",
    "map_msgs/OccupancyGridUpdate",
    "sensor_msgs/PointCloud2",
))

# the logger rospy.logdebug & co. write to
_ROSOUT_LOGGER = logging.getLogger("rosout")
_LOG_FUNCTIONS = {
    "debug": rospy.logdebug,
    "info": rospy.loginfo,
    "warn": rospy.logwarn,
    "warning": rospy.logwarn,
    "error": rospy.logerr,
    "fatal": rospy.logfatal,
}

_BAD_WIRE_LOG_PERIOD_S = 5.0
# wait_until_ns: how often a wait looks at its stop event under simulated
# time (a /clock message wakes it anyway), and the longest wall-time wait.
_STOP_CHECK_S = 0.05
_WAIT_SLICE_S = 0.5


def message_class(type_name, numpy=None):
    """The genpy class of "pkg/Type" (the numpy variant for NUMPY_TYPES, or
    when `numpy` says so); ValueError when the type is unknown."""
    cls = get_message_class(type_name)
    if cls is None:
        raise ValueError("unknown message type %r (is its package installed and built?)" % type_name)
    if numpy is None:
        numpy = type_name in NUMPY_TYPES
    return numpy_msg(cls) if numpy else cls


class _Shared:
    """What every host made from one root shares."""

    def __init__(self, tf_buffer, cache_time_s, close_unwanted=False):
        self.lock = threading.RLock()
        self.close_unwanted = close_unwanted
        self.tf_buffer = tf_buffer
        self.tf_listener = None
        # A buffer handed in is fed by its owner (their listener, or
        # set_transform in a test); only a buffer made here gets a listener.
        self.make_listener = tf_buffer is None
        self.cache_time_s = cache_time_s
        self.throttle = None
        self.advertised = {}  # resolved topic -> type name
        self.subscriptions = {}  # resolved topic -> [_RosSubscription]


class RosNow(float):
    """What RosHost.now() returns: float seconds (the host interface's
    time) that also carry the exact rospy.Time read, `ros_time`, so that a
    lookup at that stamp asks tf for exactly that time. Arithmetic on it
    gives plain floats. Each reading carries its own time: nothing is shared
    between the threads that read the clock."""

    __slots__ = ("ros_time",)

    def __new__(cls, seconds, ros_time=None):
        reading = float.__new__(cls, seconds)
        reading.ros_time = ros_time
        return reading


class _TfTime(float):
    """A time for tf2_py's core calls (can_transform_core,
    lookup_transform_core): they take any object with a to_sec() and call
    it; this one is a float whose to_sec is float's own (C, no Python
    frame), worth what rospy.Time(secs, nsecs).to_sec() gives."""

    __slots__ = ()
    to_sec = float.__float__


_NSEC_PER_SEC = 1000000000
_MAX_TIME_SECS = 0xFFFFFFFF  # ros::Time's range: tf2 cannot take a time outside it


def _stamp_parts(stamp):
    """(secs, nsecs) of a host stamp (float seconds, a RosNow, anything with
    secs and nsecs) as given to rospy.Time: a RosNow's exact time, a float
    to the nearest nanosecond (ValueError / OverflowError when it is not
    finite, as before)."""
    exact = getattr(stamp, "ros_time", None)  # a RosNow
    if exact is not None:
        stamp = exact
    if hasattr(stamp, "secs") and hasattr(stamp, "nsecs"):
        return int(stamp.secs), int(stamp.nsecs)
    return divmod(int(round(float(stamp) * 1e9)), _NSEC_PER_SEC)


def _to_rostime(stamp):
    """The rospy.Time of a host stamp: exact where the stamp is."""
    if isinstance(stamp, rospy.Time):
        return stamp
    exact = getattr(stamp, "ros_time", None)
    if exact is not None:
        return exact
    return rospy.Time(*_stamp_parts(stamp))


def _tf_time(stamp):
    """The _TfTime of a host stamp, or None when it is not finite or outside
    ros::Time's range (the caller goes through rospy.Time, which says what
    is wrong)."""
    try:
        secs, nsecs = _stamp_parts(stamp)
    except (ValueError, OverflowError):
        return None
    if not 0 <= nsecs < _NSEC_PER_SEC:
        secs, nsecs = secs + nsecs // _NSEC_PER_SEC, nsecs % _NSEC_PER_SEC  # genpy's canonical form
    if not 0 <= secs <= _MAX_TIME_SECS:
        return None
    # genpy's to_sec, operation for operation
    return _TfTime(float(secs) + float(nsecs) / 1e9)


_CORE_CALLS = ("lookup_transform_core", "can_transform_core")
_takes_tf_time = {}  # buffer class -> whether its core calls are tf2_py's own


def _core_time(buffer, stamp):
    """What to hand `buffer`'s lookup_transform_core / can_transform_core
    for `stamp`: a _TfTime when those are tf2_py's own C methods (a
    tf2_ros.Buffer, ours or the caller's), else the rospy.Time (a buffer of
    the caller's with its own methods gets what rospy would give it)."""
    cls = type(buffer)
    fast = _takes_tf_time.get(cls)
    if fast is None:
        fast = _takes_tf_time[cls] = all(
            getattr(cls, name, None) is getattr(tf2_py.BufferCore, name) for name in _CORE_CALLS)
    when = _tf_time(stamp) if fast else None
    return when if when is not None else _to_rostime(stamp)


_DELIVERIES = deferred.process_deliveries()


class _RosSubscription:
    """A subscription handle (unregister()); may swap its rospy.Subscriber
    for a type-filtering one when a clashing publisher appears.

    open() (a subscribe, or an advertise in another thread) and unregister()
    take the handle's own lock, never while holding _Shared.lock: an
    unregister() that comes while open() makes the new rospy.Subscriber
    unregisters that one, and an open() after unregister() makes none."""

    def __init__(self, shared, topic, type_name, callback, queue_size, host=None):
        self._shared = shared
        self._host = host
        self._decode = WIRE_DECODERS.get(type_name)
        self.topic = topic
        self.type_name = type_name
        self.callback = callback
        self.queue_size = queue_size
        self.msg_class = message_class(type_name)
        self.filtered = False
        self._sub = None
        self._closed = False
        self._lock = threading.Lock()

    def open(self, filtered):
        with self._lock:
            if self._closed:
                return
            old = self._sub
            self.filtered = filtered or self._decode is not None  # a raw subscription filters by type itself
            if self._decode is not None:
                sub = rospy.Subscriber(self.topic, rospy.AnyMsg, self._deliver_wire, queue_size=self.queue_size)
            elif filtered:
                sub = rospy.Subscriber(self.topic, rospy.AnyMsg, self._deliver_any, queue_size=self.queue_size)
            else:
                sub = rospy.Subscriber(self.topic, self.msg_class, self.callback, queue_size=self.queue_size)
            lean_receive.install(sub.impl)
            self._sub = sub
        if old is not None:
            old.unregister()

    def _deliver_wire(self, raw):
        if self._closed:
            return
        # while an update loop runs, the message waits for it (ros/deferred.py)
        if not _DELIVERIES.offer(self._deliver_deferred, raw, len(raw._buff), rospy.Time.now()):
            self._deliver_wire_now(raw)

    def _deliver_deferred(self, raw):
        # what rospy does with a callback's exception: log it, go on with the next message
        try:
            self._deliver_wire_now(raw)
        except Exception:
            rospy.logerr("bad callback: %s\n%s" % (self.callback, traceback.format_exc()))

    def _deliver_wire_now(self, raw):
        if self._closed:
            return
        header = getattr(raw, "_connection_header", None) or {}
        if header.get("type") != self.type_name or header.get("md5sum") not in (self.msg_class._md5sum, "*"):
            self._bad_wire("the connection carries %s (md5sum %s), not %s"
                           % (header.get("type"), header.get("md5sum"), self.type_name), "type")
            return
        try:
            msg = self._decode(raw._buff)
        except SensorDataError as error:
            self._bad_wire("%s = %s: %s" % (error.field, error.value, error.reason), error.field)
            return
        self.callback(msg)

    def _bad_wire(self, problem, key):
        if self._host is not None:
            self._host.warn_throttle(_BAD_WIRE_LOG_PERIOD_S, "dropping a message on %s: %s" % (self.topic, problem),
                                     key=("wire", self.topic, key))

    def _deliver_any(self, raw):
        if self._closed:
            return
        header = getattr(raw, "_connection_header", None) or {}
        if header.get("type") != self.type_name or header.get("md5sum") not in (self.msg_class._md5sum, "*"):
            # Our own publisher of the other type (or anybody else's): the
            # reference never sees these either, as roscpp refuses such a
            # connection at its handshake. rospy's AnyMsg subscriber cannot;
            # in the node's process the first message closes it (else our
            # own PolygonStamped footprint would cross a socket to us every
            # cycle to be dropped).
            if self._shared.close_unwanted:
                self._close_unwanted_connection(header)
            return
        msg = self.msg_class()
        if self.type_name in NUMPY_TYPES:
            import numpy

            msg.deserialize_numpy(raw._buff, numpy)
        else:
            msg.deserialize(raw._buff)
        self.callback(msg)

    def _close_unwanted_connection(self, header):
        """Close the connection that brought `header`, if no callback of this
        topic in the process wants its type (rospy delivers a topic's
        messages to every subscriber of it here). rospy does not reconnect a
        closed connection until the master next updates the topic's
        publishers, so a subscriber made later in the process would not get
        that publisher's messages: only the node's own process, where the
        costmaps' subscriptions are all made before anything is published,
        does this (RosHost(close_unwanted_connections=True))."""
        impl = getattr(self._sub, "impl", None)
        if impl is None:
            return
        carried = header.get("type")
        for callback, _ in list(impl.callbacks or ()):
            owner = getattr(callback, "__self__", None)
            if not isinstance(owner, _RosSubscription) or owner.type_name == carried:
                return
        for connection in list(impl.connections):
            if getattr(connection, "header", None) is header:
                connection.close()
                return

    def unregister(self):
        if self._decode is not None and _DELIVERIES.pending():
            # what came before the end is the layer's, as if processed on arrival
            _DELIVERIES.deliver_now(self._deliver_deferred)
        with self._lock:
            self._closed = True
            sub, self._sub = self._sub, None
        with self._shared.lock:
            subs = self._shared.subscriptions.get(self.topic, [])
            if self in subs:
                subs.remove(self)
        if sub is not None:
            sub.unregister()


_U32 = struct.Struct("<I")
_TF_HEADER = struct.Struct("<III")
_TF_POSE = struct.Struct("<7d")
_TF_MESSAGE_TYPE = "tf2_msgs/TFMessage"


def set_transforms_from_bytes(set_transform, buf, authority, scratch):
    """Feed every transform of a serialized tf2_msgs/TFMessage to
    `set_transform(transform_stamped, authority)` (a tf2 buffer's
    set_transform or set_transform_static, which copy it at once), reusing
    the TransformStamped `scratch`. Returns the number of transforms;
    struct.error / UnicodeDecodeError / IndexError on a malformed message."""
    header = scratch.header
    stamp = header.stamp
    translation = scratch.transform.translation
    rotation = scratch.transform.rotation
    (count,) = _U32.unpack_from(buf, 0)
    offset = 4
    for _ in range(count):
        header.seq, stamp.secs, stamp.nsecs = _TF_HEADER.unpack_from(buf, offset)
        (size,) = _U32.unpack_from(buf, offset + 12)
        offset += 16
        end = offset + size
        if end > len(buf):
            raise IndexError("frame_id runs past the end of the message")
        header.frame_id = buf[offset:end].decode("utf-8")
        (size,) = _U32.unpack_from(buf, end)
        offset = end + 4
        end = offset + size
        if end > len(buf):
            raise IndexError("child_frame_id runs past the end of the message")
        scratch.child_frame_id = buf[offset:end].decode("utf-8")
        (translation.x, translation.y, translation.z,
         rotation.x, rotation.y, rotation.z, rotation.w) = _TF_POSE.unpack_from(buf, end)
        offset = end + _TF_POSE.size
        set_transform(scratch, authority)
    return count


class CountingBuffer(tf2_ros.Buffer):
    """A tf2_ros.Buffer that counts the changes made to it: `generation`
    grows with every set_transform, set_transform_static and clear, once
    the change is in. The buffer a RosHost makes (a buffer handed in has no
    count): a check that failed at one generation fails again until the
    generation moves (Host.transform_generation)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._generation_lock = threading.Lock()
        self.generation = 0

    def _changed(self):
        # under a lock: /tf and /tf_static feed from two threads, and a count
        # that lost an increment could come back to a value already seen
        with self._generation_lock:
            self.generation += 1

    def set_transform(self, transform, authority):
        result = super().set_transform(transform, authority)
        self._changed()
        return result

    def set_transform_static(self, transform, authority):
        result = super().set_transform_static(transform, authority)
        self._changed()
        return result

    def clear(self):
        super().clear()
        self._changed()

    def feeder(self, static):
        """(set_transform, done) for a batch of transforms: tf2's own
        set_transform (or set_transform_static), uncounted, and done() to
        count the batch once, after its last transform is in."""
        setter = tf2_py.BufferCore.set_transform_static if static else tf2_py.BufferCore.set_transform
        return setter.__get__(self), self._changed


def _feeders(buffer):
    """{static: (set_transform, done or None)} for feeding `buffer` a TFMessage
    at a time: a CountingBuffer's uncounted setters and its count, once per
    message; any other buffer's own setters."""
    if isinstance(buffer, CountingBuffer):
        return {static: buffer.feeder(static) for static in (False, True)}
    return {False: (buffer.set_transform, None), True: (buffer.set_transform_static, None)}


class WireTransformListener:
    """tf2_ros.TransformListener from the bytes: /tf and /tf_static
    subscribed raw, each TFMessage fed to `buffer` by set_transforms_from_bytes."""

    def __init__(self, buffer, host=None):
        self.buffer = buffer
        self._feeders = _feeders(buffer)
        self._host = host
        self.last_update = rospy.Time.now()
        self.last_update_lock = threading.Lock()
        # one scratch message per topic: each topic's messages arrive on its own threads, one at a time per
        # connection, so a lock per topic keeps two publishers' connections from sharing it at once
        self._scratch = {False: (threading.Lock(), TransformStamped()), True: (threading.Lock(), TransformStamped())}
        self.tf_sub = rospy.Subscriber("/tf", rospy.AnyMsg, self._on_tf, queue_size=None)
        self.tf_static_sub = rospy.Subscriber("/tf_static", rospy.AnyMsg, self._on_tf_static, queue_size=None)
        # a burst of /tf comes as one RawBatch (lean_receive); /tf_static is latched: one by one
        lean_receive.install(self.tf_sub.impl, batch_callback=self._on_tf)
        lean_receive.install(self.tf_static_sub.impl)

    def unregister(self):
        self.tf_sub.unregister()
        self.tf_static_sub.unregister()

    def check_for_reset(self):
        """As tf2_ros: a jump back in time clears the buffer (with its warning)."""
        with self.last_update_lock:
            now = rospy.Time.now()
            if now < self.last_update:
                rospy.logwarn("Detected jump back in time of %fs. Clearing TF buffer." % (self.last_update - now).to_sec())
                self.buffer.clear()
            self.last_update = now

    def _on_tf(self, raw):
        self._feed(raw, False)

    def _on_tf_static(self, raw):
        self._feed(raw, True)

    def _feed(self, raw, static):
        header = getattr(raw, "_connection_header", None) or {}
        topic = "/tf_static" if static else "/tf"
        if header.get("type") != _TF_MESSAGE_TYPE:
            self._drop(topic, "the connection carries %s, not %s" % (header.get("type"), _TF_MESSAGE_TYPE))
            return
        self.check_for_reset()
        who = header.get("callerid", "default_authority")
        lock, scratch = self._scratch[static]
        set_transform, done = self._feeders[static]  # a CountingBuffer counts the messages once
        bodies = raw.bodies if type(raw) is lean_receive.RawBatch else (raw._buff,)
        with lock:
            try:
                for body in bodies:
                    try:
                        set_transforms_from_bytes(set_transform, body, who, scratch)
                    except (struct.error, IndexError, UnicodeDecodeError) as error:
                        self._drop(topic, "a malformed TFMessage from %s (%s); the transforms before it were kept"
                                   % (who, error))
            finally:
                if done is not None:
                    done()

    def _drop(self, topic, problem):
        if self._host is not None:
            self._host.warn_throttle(_BAD_WIRE_LOG_PERIOD_S, "dropping a message on %s: %s" % (topic, problem),
                                     key=("wire", topic))


class _PeerListener(rospy.SubscribeListener):
    def __init__(self, publication, on_subscribe):
        self._publication = publication
        self._on_subscribe = on_subscribe

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        publication = self._publication
        self._on_subscribe(lambda msg: peer_publish(publication.to_message(msg)))


def light_to_message(type_name, light):
    """A light message (attribute layout of the message, numpy arrays, float
    stamps: what the core and the publisher build) -> the genpy message."""
    if type_name == "geometry_msgs/PolygonStamped":
        points = conversions.light_polygon_points(light)
        return conversions.polygon_stamped(points, light.header.frame_id, light.header.stamp)
    return conversions.to_message(type_name, light)


class _RosPublication:
    """A publisher handle: publish(msg), get_num_connections(), unregister(),
    add_subscriber_callback(fn). `msg` may be the genpy message or a light
    one (see light_to_message)."""

    def __init__(self, topic, type_name, latch, queue_size, on_subscribe=None):
        self.topic = topic
        self.type_name = type_name
        self.latch = latch
        self.msg_class = message_class(type_name)
        self._packer = conversions.LIGHT_PACKERS.get(type_name)
        listener = _PeerListener(self, on_subscribe) if on_subscribe is not None else None
        self._pub = rospy.Publisher(topic, self.msg_class, latch=latch, queue_size=queue_size,
                                    subscriber_listener=listener)
        if queue_size is not None:
            # sent from the publishing thread when the socket takes it (no hand-off per message)
            direct_publish.install(self._pub.impl, queue_size)

    def to_message(self, msg):
        """A message of this publication's class from a genpy or light message."""
        if not isinstance(msg, genpy.Message):
            return light_to_message(self.type_name, msg)
        if not isinstance(msg, self.msg_class) and msg._type == self.type_name:
            # A plain genpy message for a numpy publisher: same slots, numpy serialisation.
            copy = self.msg_class()
            for slot in self.msg_class.__slots__:
                setattr(copy, slot, getattr(msg, slot))
            return copy
        return msg

    def publish(self, msg):
        packer = self._packer
        if packer is not None and not self.latch and not isinstance(msg, genpy.Message):
            # the footprint and the grid updates, every cycle: packed only when
            # somebody listens, and sent without rospy's steps around the bytes
            impl = self._pub.impl
            if impl is None:
                raise rospy.ROSException("publish() to an unregistered() handle")
            direct_publish.publish_packed(impl, lambda seq: packer(seq, msg, framed=True))
            return
        if not self.latch and self._pub.get_num_connections() == 0:
            return  # nobody listens (rospy would drop it too): build nothing
        if packer is not None and not isinstance(msg, genpy.Message):
            # a latched light message (the full grid): rospy keeps it for later
            # subscribers, so it goes through rospy, as bytes packed at once
            # and numbered impl.seq + 1 as rospy numbers a genpy one
            raw = rospy.AnyMsg()
            raw._buff = packer(self._pub.impl.seq + 1, msg)
            self._pub.publish(raw)
            return
        self._pub.publish(self.to_message(msg))

    def add_subscriber_callback(self, on_subscribe):
        """on_subscribe(peer_publish) runs when a subscriber connects;
        peer_publish(msg) sends to that subscriber alone (e.g.
        Costmap2DPublisher.on_new_subscription)."""
        self._pub.impl.add_subscriber_listener(_PeerListener(self, on_subscribe))

    def get_num_connections(self):
        return self._pub.get_num_connections()

    def unregister(self):
        self._pub.unregister()


class RosHost(Host):
    """The Host interface on the live ROS graph (requires rospy.init_node).

    namespace: absolute namespace (default: the node's private one).
    tf_buffer: a tf2_ros.Buffer that the caller keeps fed (their own
        TransformListener, or set_transform); default: one made on first
        use, with a TransformListener and a cache of `cache_time_s`. Either
        way every child shares it.
    close_unwanted_connections: a subscription that shares its name with a
        publication of another type closes such a connection on its first
        message, as roscpp refuses it (the node sets this; see
        _RosSubscription._close_unwanted_connection).
    """

    live = True

    def __init__(self, namespace=None, tf_buffer=None, cache_time_s=10.0, close_unwanted_connections=False,
                 _shared=None):
        super().__init__(rospy.get_name() if namespace is None else namespace)
        if _shared is None:
            _shared = _Shared(tf_buffer, cache_time_s, close_unwanted_connections)
            _shared.throttle = host_mod.ThrottledLogger(self.now)
            # rospy's own /clock subscription (simulated time) wakes once a tick too
            clock_sub = getattr(rospy.impl.simtime, "_clock_sub", None)
            if clock_sub is not None:
                lean_receive.install(clock_sub.impl)
                lean_clock.install(clock_sub)
        self._shared = _shared

    def child(self, name):
        return RosHost(join_name(self.namespace, name), _shared=self._shared)

    # -- parameters --------------------------------------------------------------
    def get_param(self, name, default=_MISSING):
        if default is _MISSING:
            return rospy.get_param(self.resolve(name))
        return rospy.get_param(self.resolve(name), default)

    def has_param(self, name):
        return rospy.has_param(self.resolve(name))

    def set_param(self, name, value):
        rospy.set_param(self.resolve(name), value)

    def delete_param(self, name):
        rospy.delete_param(self.resolve(name))

    def search_param(self, key):
        """The master's upward search starting at this host's namespace
        (roscpp's NodeHandle::searchParam); the full name found, or None."""
        master = rosgraph.Master(self.namespace, master_uri=rosgraph.get_master_uri())
        try:
            found = master.searchParam(key)
        except rosgraph.masterapi.Error:
            return None
        return found or None

    # -- topics ------------------------------------------------------------------
    def subscribe(self, topic, type_name, callback, queue_size=50):
        resolved = self.resolve(topic)
        sub = _RosSubscription(self._shared, resolved, type_name, callback, queue_size, self)
        with self._shared.lock:
            other = self._shared.advertised.get(resolved)
            self._shared.subscriptions.setdefault(resolved, []).append(sub)
        sub.open(filtered=other is not None and other != type_name)
        return sub

    def advertise(self, topic, type_name, latch=False, queue_size=1, on_subscribe=None):
        """on_subscribe(peer_publish), RosHost only: called when a subscriber
        connects; peer_publish(msg) sends to that subscriber alone."""
        resolved = self.resolve(topic)
        with self._shared.lock:
            self._shared.advertised[resolved] = type_name
            clashing = [s for s in self._shared.subscriptions.get(resolved, [])
                        if s.type_name != type_name and not s.filtered]
        for sub in clashing:
            sub.open(filtered=True)
        return _RosPublication(resolved, type_name, latch, queue_size, on_subscribe)

    # -- transforms ------------------------------------------------------------
    @property
    def tf_buffer(self):
        shared = self._shared
        with shared.lock:
            if shared.tf_buffer is None:
                shared.tf_buffer = CountingBuffer(rospy.Duration(shared.cache_time_s))
            if shared.tf_listener is None and shared.make_listener:
                shared.tf_listener = WireTransformListener(shared.tf_buffer, self)
        return shared.tf_buffer

    def transform_generation(self):
        """Host.transform_generation: the count of the buffer this host made
        (None for a buffer handed in, which its owner feeds unseen)."""
        buffer = self._shared.tf_buffer
        return buffer.generation if isinstance(buffer, CountingBuffer) else None

    def _buffer(self):
        # the buffer once made (every lookup of every cycle), else the property that makes it
        shared = self._shared
        buffer = shared.tf_buffer
        if buffer is None or (shared.tf_listener is None and shared.make_listener):
            return self.tf_buffer
        return buffer

    def _lookup(self, target_frame, source_frame, stamp, timeout=0.0):
        """tf2's TransformStamped, its exceptions as the host's."""
        buffer = self._buffer()
        try:
            if timeout and timeout > 0.0:
                return buffer.lookup_transform(target_frame, source_frame, _to_rostime(stamp),
                                               rospy.Duration.from_sec(timeout))
            return buffer.lookup_transform_core(target_frame, source_frame, _core_time(buffer, stamp))
        except tf2_ros.LookupException as exc:
            raise host_mod.LookupException(str(exc)) from None
        except tf2_ros.ConnectivityException as exc:
            raise host_mod.ConnectivityException(str(exc)) from None
        except tf2_ros.ExtrapolationException as exc:
            raise host_mod.ExtrapolationException(str(exc)) from None
        except tf2_ros.TimeoutException as exc:
            raise host_mod.TimeoutException(str(exc)) from None
        except tf2_ros.InvalidArgumentException as exc:
            # e.g. a frame id with a leading "/": tf2 has no frame of that name
            raise host_mod.LookupException(str(exc)) from None
        except tf2_ros.TransformException as exc:
            raise host_mod.TransformException(str(exc)) from None

    def lookup_transform(self, target_frame, source_frame, stamp, timeout=0.0):
        return conversions.transform_from_msg(self._lookup(target_frame, source_frame, stamp, timeout))

    def lookup_pose_2d(self, target_frame, source_frame, stamp):
        """Host.lookup_pose_2d from tf2's message fields, with no Transform
        (nor its arrays) in between: the robot pose of every cycle."""
        ts = self._lookup(target_frame, source_frame, stamp)
        t, q = ts.transform.translation, ts.transform.rotation
        yaw = host_mod.tf2_pose_yaw((float(q.x), float(q.y), float(q.z), float(q.w)))
        return float(t.x), float(t.y), yaw, stamp_to_sec(ts.header.stamp)

    def can_transform(self, target_frame, source_frame, stamp, timeout=0.0):
        try:
            if not timeout:
                # what tf2_ros's Buffer.can_transform does for a zero timeout, without its Duration objects
                buffer = self._buffer()
                return bool(buffer.can_transform_core(target_frame, source_frame, _core_time(buffer, stamp))[0])
            when = _to_rostime(stamp)
            return bool(self._buffer().can_transform(target_frame, source_frame, when,
                                                     rospy.Duration.from_sec(timeout)))
        except (tf2_ros.TransformException, rospy.ROSException):
            return False

    # -- clock -------------------------------------------------------------------
    def now(self):
        """ROS time in seconds (simulated under /use_sim_time), computed as
        ros::Time::toSec does; a RosNow, which keeps the exact time."""
        t = deferred.delivery_time()  # a sensor callback the update loop runs: when its message came
        if t is None:
            t = rospy.Time.now()
        return RosNow(stamp_to_sec(t), t)

    def now_ns(self):
        """ROS time in integer nanoseconds, exact (no float round trip)."""
        t = deferred.delivery_time()
        return (rospy.Time.now() if t is None else t).to_nsec()

    def deferred_deliveries(self):
        """A deferred.Drainer: while it is open, the sensor messages of the
        process's subscriptions wait for its drain() (see ros/deferred.py)."""
        return _DELIVERIES.drainer()

    def wait_until_ns(self, deadline_ns, since_ns, stop):
        """Block until ROS time reaches `deadline_ns`, goes back before
        `since_ns` (a bag played again), `stop` (a threading.Event) is set,
        or the node shuts down. Under simulated time this waits on rospy's
        time condition, which every /clock message wakes: no polling; with
        the lean clock (lean_clock.install, done with the first RosHost) only
        the /clock message that makes the wait due wakes it."""
        if rospy.rostime.is_wallclock():
            while not stop.is_set() and not rospy.is_shutdown():
                now = rospy.Time.now().to_nsec()
                if now >= deadline_ns or now < since_ns:
                    return
                stop.wait(min((deadline_ns - now) / 1e9, _WAIT_SLICE_S))
            return
        if lean_clock.installed():
            lean_clock.wait_until_ns(deadline_ns, since_ns, stop)
            return
        cond = rospy.rostime.get_rostime_cond()
        while not stop.is_set() and not rospy.is_shutdown():
            with cond:
                # read under the condition's lock: a /clock that lands after
                # the read cannot notify before the wait
                now = rospy.rostime.get_rostime().to_nsec()
                if now >= deadline_ns or now < since_ns:
                    return
                cond.wait(_STOP_CHECK_S)

    def sleep(self, seconds):
        """Sleep in ROS time; returns early (quietly) at shutdown or when
        simulated time jumps back."""
        try:
            rospy.sleep(seconds)
        except (rospy.ROSInterruptException, rospy.exceptions.ROSTimeMovedBackwardsException):
            pass

    def ok(self):
        return not rospy.is_shutdown()

    # -- logging -----------------------------------------------------------------
    def log(self, level, text):
        if level == "debug" and not _ROSOUT_LOGGER.isEnabledFor(logging.DEBUG):
            return  # what rospy.logdebug's logger would decide, without its call chain (every cycle logs one)
        _LOG_FUNCTIONS.get(level, rospy.loginfo)(text)

    def _throttle(self):
        return self._shared.throttle

    # -- services ------------------------------------------------------------------
    def advertise_service(self, name, type_name, handler):
        """A rospy.Service; handler(request) returns the response's fields as a dict."""
        service_class = get_service_class(type_name)
        if service_class is None:
            raise ValueError("unknown service type %r (is its package installed and built?)" % type_name)
        response_class = service_class._response_class
        return rospy.Service(self.resolve(name), service_class,
                             lambda request: response_class(**handler(request)))

    # -- dynamic_reconfigure -------------------------------------------------------
    def reconfigure_server(self, cfg_name, callback):
        """A dynamic_reconfigure server for cfg `cfg_name` at this host's namespace."""
        from .reconfigure import RosReconfigureServer

        return RosReconfigureServer(cfg_name, self.namespace, callback)


_default_host = None
_default_lock = threading.Lock()


def default_host():
    """One RosHost per process at the node's private namespace (one tf buffer)."""
    global _default_host
    with _default_lock:
        if _default_host is None:
            _default_host = RosHost()
        return _default_host
