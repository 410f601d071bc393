"""The host: the one small interface through which layers meet the world.

A layer never imports rospy or tf2_ros. It asks its host for parameters,
subscriptions, publishers, transforms, the clock and logging. The ROS shell
(`costmap_2d_py.ros.ros_host`) implements this with rospy and tf2_ros; the
`InMemoryHost` here implements it for unit tests and offline tools, where
parameters are a dict, messages are pushed in by hand and time is stepped
by hand.

Names follow ROS graph-resource rules: a name starting with "/" is global,
"~" is private to the node, anything else is relative to the host's
namespace. Every host carries a namespace; `child(name)` gives a host for a
sub-namespace (a layer gets `<costmap>/<layer name>`).
"""

import copy
import math
import threading

import numpy as np

_MISSING = object()


# --------------------------------------------------------------------------
# Names


def join_name(namespace, name):
    """Resolve `name` against `namespace` (both ROS names); returns a global name."""
    if name.startswith("/"):
        resolved = name
    else:
        resolved = namespace.rstrip("/") + "/" + name
    parts = [p for p in resolved.split("/") if p]
    return "/" + "/".join(parts)


def parent_namespace(name):
    """'/a/b/c' -> '/a/b'; '/a' -> '/'."""
    parts = [p for p in name.split("/") if p]
    return "/" + "/".join(parts[:-1])


# --------------------------------------------------------------------------
# Parameters


class ParamStore:
    """A parameter server in memory, with the ROS master's semantics.

    Values live in one nested dict; getting a namespace returns a dict of
    everything below it, setting a dict replaces the subtree, as on the
    real parameter server.
    """

    def __init__(self, initial=None):
        self._root = {}
        self._lock = threading.RLock()
        if initial:
            self.set("/", initial)

    @staticmethod
    def _parts(name):
        return [p for p in name.split("/") if p]

    def has(self, name):
        with self._lock:
            node = self._root
            for part in self._parts(name):
                if not isinstance(node, dict) or part not in node:
                    return False
                node = node[part]
            return True

    def get(self, name, default=_MISSING):
        with self._lock:
            node = self._root
            for part in self._parts(name):
                if not isinstance(node, dict) or part not in node:
                    if default is _MISSING:
                        raise KeyError(name)
                    return default
                node = node[part]
            return copy.deepcopy(node)

    def set(self, name, value):
        with self._lock:
            parts = self._parts(name)
            if not parts:
                if not isinstance(value, dict):
                    raise ValueError("only a dict can be set at the root namespace")
                for key, val in value.items():
                    self.set("/" + key, val)
                return
            node = self._root
            for part in parts[:-1]:
                nxt = node.get(part)
                if not isinstance(nxt, dict):
                    nxt = {}
                    node[part] = nxt
                node = nxt
            node[parts[-1]] = copy.deepcopy(value)

    def delete(self, name):
        with self._lock:
            parts = self._parts(name)
            node = self._root
            for part in parts[:-1]:
                if not isinstance(node, dict) or part not in node:
                    raise KeyError(name)
                node = node[part]
            if not isinstance(node, dict) or parts[-1] not in node:
                raise KeyError(name)
            del node[parts[-1]]

    def search(self, namespace, key):
        """The ROS master's searchParam: look for `key` in `namespace`, then
        in each parent namespace up to the root; returns the full name of the
        first hit or None. Only the first segment of `key` is searched for,
        the rest is appended (as the master does)."""
        key = key.lstrip("/")
        if not key:
            return None
        first, _, rest = key.partition("/")
        ns = join_name("/", namespace)
        while True:
            candidate = join_name(ns, first)
            if self.has(candidate):
                return join_name(candidate, rest) if rest else candidate
            if ns == "/":
                return None
            ns = parent_namespace(ns)

    def names(self):
        """Every leaf parameter's full name."""
        out = []

        def walk(prefix, node):
            for key, val in node.items():
                full = prefix + "/" + key
                if isinstance(val, dict) and val:
                    walk(full, val)
                else:
                    out.append(full)

        with self._lock:
            walk("", self._root)
        return sorted(out)


# --------------------------------------------------------------------------
# Threads


class WakingEvent(threading.Event):
    """A threading.Event that also calls the wakers added to it when it is
    set. A host's wait_until_ns given one as `stop` can end at its set()
    instead of looking at it every few tens of milliseconds: each look is
    a wake of an idle thread (ros/lean_clock.py)."""

    def __init__(self):
        super().__init__()
        self._wakers_lock = threading.Lock()
        self._wakers = []

    def add_waker(self, waker):
        """Call waker() at set() (at once when already set); returns the
        function that takes it off again."""
        with self._wakers_lock:
            if not self.is_set():
                self._wakers.append(waker)
                return lambda: self._remove_waker(waker)
        waker()
        return lambda: None

    def _remove_waker(self, waker):
        with self._wakers_lock:
            if waker in self._wakers:
                self._wakers.remove(waker)

    def set(self):
        super().set()
        with self._wakers_lock:
            wakers, self._wakers = self._wakers, []
        for waker in wakers:
            waker()


# --------------------------------------------------------------------------
# Time stamps


class Stamp(tuple):
    """An exact time stamp (secs, nsecs), duck-compatible with genpy's Time.

    Hosts take stamps either as float seconds or as anything with `secs` and
    `nsecs`; the second form keeps nanoseconds exact where a float of
    wall-clock seconds (~1.7e9) cannot (its step there is ~0.2 us).
    """

    __slots__ = ()

    def __new__(cls, secs, nsecs):
        return tuple.__new__(cls, (int(secs), int(nsecs)))

    @classmethod
    def from_nsec(cls, nsec):
        secs, nsecs = divmod(int(nsec), 1000000000)
        return cls(secs, nsecs)

    @property
    def secs(self):
        return self[0]

    @property
    def nsecs(self):
        return self[1]

    def to_nsec(self):
        return self[0] * 1000000000 + self[1]

    def to_sec(self):
        return float(self[0]) + 1e-9 * float(self[1])

    def __float__(self):
        return self.to_sec()


# --------------------------------------------------------------------------
# Transforms


class TransformException(Exception):
    """Base of the transform errors a host may raise (mirrors tf2's)."""


class LookupException(TransformException):
    pass


class ConnectivityException(TransformException):
    pass


class ExtrapolationException(TransformException):
    pass


class TimeoutException(TransformException):
    pass


class Transform:
    """A rigid transform: p_target = rotation @ p_source + translation.

    rotation: (3, 3) float64; translation: (3,) float64; stamp in seconds.
    quaternion: the (x, y, z, w) the transform was built from
    (`from_quaternion`, e.g. a tf2 TransformStamped's rotation), or None.
    Consumers that must repeat tf2's own arithmetic (tf2_sensor_msgs
    transforms clouds from the quaternion, in float32) use
    `get_quaternion()`, which derives one from the matrix when it is None.
    """

    __slots__ = ("_rotation", "translation", "stamp", "target_frame", "source_frame", "quaternion")

    def __init__(self, rotation, translation, stamp=0.0, target_frame="", source_frame="", quaternion=None):
        if rotation is None and quaternion is None:
            raise ValueError("a Transform needs a rotation matrix or a quaternion")
        # from a quaternion alone the matrix is built on first use: the robot
        # pose of every cycle needs only the quaternion's yaw
        self._rotation = None if rotation is None else np.asarray(rotation, dtype=np.float64).reshape(3, 3)
        self.translation = np.asarray(translation, dtype=np.float64).reshape(3)
        self.stamp = float(stamp)
        self.target_frame = target_frame
        self.source_frame = source_frame
        self.quaternion = None if quaternion is None else tuple(map(float, quaternion))

    @property
    def rotation(self):
        """(3, 3) float64, as tf2's Matrix3x3(Quaternion) when built from a quaternion."""
        rotation = self._rotation
        if rotation is None:
            rotation = self._rotation = quaternion_to_matrix(self.quaternion)
        return rotation

    @rotation.setter
    def rotation(self, value):
        self._rotation = np.asarray(value, dtype=np.float64).reshape(3, 3)

    @classmethod
    def from_quaternion(cls, translation, quaternion_xyzw, stamp=0.0, target_frame="", source_frame=""):
        return cls(None, translation, stamp, target_frame, source_frame, quaternion=quaternion_xyzw)

    def yaw_as_tf2_pose(self):
        """The yaw of the pose this transform gives the identity pose (tf2's
        doTransform of a PoseStamped): the yaw of the quaternion that
        Matrix3x3::getRotation rebuilds from the rotation matrix. In plain
        floats from the quaternion when there is one (the same arithmetic,
        without numpy)."""
        if self._rotation is None:
            return tf2_pose_yaw(self.quaternion)
        return quaternion_to_yaw(*matrix_to_quaternion(self._rotation))

    def get_quaternion(self):
        """(x, y, z, w): the quaternion given, else one derived from `rotation`."""
        if self.quaternion is not None:
            return self.quaternion
        return matrix_to_quaternion(self.rotation)

    @classmethod
    def identity(cls, stamp=0.0, frame=""):
        return cls(np.eye(3), np.zeros(3), stamp, frame, frame)

    def apply(self, points):
        """Transform an (N, 3) array of points; returns a new float64 array."""
        pts = np.asarray(points, dtype=np.float64)
        return pts @ self.rotation.T + self.translation

    def yaw(self):
        return math.atan2(self.rotation[1, 0], self.rotation[0, 0])


def quaternion_to_matrix_rows(q):
    """(x, y, z, w) -> the rows of tf2's Matrix3x3(Quaternion), as three tuples of floats."""
    x, y, z, w = map(float, q)
    d = x * x + y * y + z * z + w * w
    s = 2.0 / d if d != 0.0 else 0.0
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    return (
        (1.0 - (yy + zz), xy - wz, xz + wy),
        (xy + wz, 1.0 - (xx + zz), yz - wx),
        (xz - wy, yz + wx, 1.0 - (xx + yy)),
    )


def quaternion_to_matrix(q):
    """(x, y, z, w) -> 3x3 rotation matrix, as tf2's Matrix3x3(Quaternion)."""
    return np.array(quaternion_to_matrix_rows(q))


def tf2_pose_yaw(q):
    """The yaw of the identity pose pushed through a transform of rotation
    q = (x, y, z, w), floats: the yaw of the quaternion Matrix3x3::getRotation
    rebuilds from q's matrix, as tf2's doTransform of a PoseStamped gives it."""
    return quaternion_to_yaw(*matrix_to_quaternion(quaternion_to_matrix_rows(q)))


def quaternion_to_yaw(x, y, z, w):
    """tf2::getYaw of a quaternion (radians), including its gimbal-lock branches."""
    sqx, sqy, sqz, sqw = x * x, y * y, z * z, w * w
    sarg = -2.0 * (x * z - w * y) / (sqx + sqy + sqz + sqw)
    if sarg <= -0.99999:
        return -2.0 * math.atan2(y, x)
    if sarg >= 0.99999:
        return 2.0 * math.atan2(y, x)
    return math.atan2(2.0 * (x * y + w * z), sqw + sqx - sqy - sqz)


def matrix_to_quaternion(m):
    """3x3 rotation matrix -> (x, y, z, w), as tf2's Matrix3x3::getRotation
    (largest-diagonal branch selection, so it is exact for the identity)."""
    if not (isinstance(m, tuple) and len(m) == 3):
        # rows of Python floats: the same doubles as numpy's, without a numpy scalar per element
        m = np.asarray(m, dtype=np.float64).reshape(3, 3).tolist()
    trace = m[0][0] + m[1][1] + m[2][2]
    q = [0.0, 0.0, 0.0, 0.0]
    if trace > 0.0:
        s = math.sqrt(trace + 1.0)
        q[3] = s * 0.5
        s = 0.5 / s
        q[0] = (m[2][1] - m[1][2]) * s
        q[1] = (m[0][2] - m[2][0]) * s
        q[2] = (m[1][0] - m[0][1]) * s
    else:
        if m[0][0] < m[1][1]:
            i = 2 if m[1][1] < m[2][2] else 1
        else:
            i = 2 if m[0][0] < m[2][2] else 0
        j = (i + 1) % 3
        k = (i + 2) % 3
        s = math.sqrt(m[i][i] - m[j][j] - m[k][k] + 1.0)
        q[i] = s * 0.5
        s = 0.5 / s
        q[3] = (m[k][j] - m[j][k]) * s
        q[j] = (m[j][i] + m[i][j]) * s
        q[k] = (m[k][i] + m[i][k]) * s
    return tuple(map(float, q))


def yaw_to_quaternion(yaw):
    """Yaw (rad) -> (x, y, z, w)."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


class StaticTransforms:
    """A tiny transform source for unit tests: fixed transforms between
    frames, chained through a tree, valid at any time."""

    def __init__(self):
        self._parent = {}  # child -> (parent, Transform parent<-child)

    def set(self, parent, child, translation, yaw=0.0, quaternion=None):
        q = quaternion if quaternion is not None else yaw_to_quaternion(yaw)
        self._parent[child] = (parent, Transform.from_quaternion(translation, q, 0.0, parent, child))

    def _to_root(self, frame):
        rot, trans = np.eye(3), np.zeros(3)
        chain = [frame]
        while frame in self._parent:
            parent, tf = self._parent[frame]
            rot, trans = tf.rotation @ rot, tf.rotation @ trans + tf.translation
            frame = parent
            chain.append(frame)
        return frame, rot, trans

    def lookup_transform(self, target_frame, source_frame, stamp):
        target_frame = target_frame.lstrip("/")
        source_frame = source_frame.lstrip("/")
        if not target_frame or not source_frame:
            raise LookupException("Invalid argument: a frame id is empty")
        known = set(self._parent) | {p for p, _ in self._parent.values()}
        for frame in (target_frame, source_frame):
            if frame not in known:
                raise LookupException('"%s" passed to lookupTransform argument does not exist.' % frame)
        root_s, rot_s, trans_s = self._to_root(source_frame)
        root_t, rot_t, trans_t = self._to_root(target_frame)
        if root_s != root_t:
            raise ConnectivityException(
                "Could not find a connection between '%s' and '%s' because they are not part of the same tree."
                % (target_frame, source_frame)
            )
        # target<-source = (root<-target)^-1 (root<-source)
        rot = rot_t.T @ rot_s
        trans = rot_t.T @ (trans_s - trans_t)
        return Transform(rot, trans, stamp, target_frame, source_frame)


# --------------------------------------------------------------------------
# Logging with throttling


class ThrottledLogger:
    """Remembers when each throttled message was last emitted."""

    def __init__(self, clock):
        self._clock = clock
        self._last = {}
        self._lock = threading.Lock()

    @staticmethod
    def _due(last, now, period):
        # never emitted, a period gone by, or the clock went back
        return last is None or not 0.0 <= now - last < period

    def is_due(self, key, period):
        """Whether should_emit(key, period) would say True now (nothing recorded)."""
        now = self._clock()
        with self._lock:
            return self._due(self._last.get(key), now, period)

    def should_emit(self, key, period):
        now = self._clock()
        with self._lock:
            if not self._due(self._last.get(key), now, period):
                return False
            self._last[key] = now
            return True


# --------------------------------------------------------------------------
# The interface


class Host:
    """What a layer may ask of the world. Subclasses implement the
    underscored primitives; the public methods are shared."""

    def __init__(self, namespace="/"):
        self.namespace = join_name("/", namespace)

    # names and namespaces
    def resolve(self, name):
        return join_name(self.namespace, name)

    def child(self, name):
        raise NotImplementedError

    # parameters
    def get_param(self, name, default=_MISSING):
        raise NotImplementedError

    def has_param(self, name):
        raise NotImplementedError

    def set_param(self, name, value):
        raise NotImplementedError

    def delete_param(self, name):
        raise NotImplementedError

    def search_param(self, key):
        raise NotImplementedError

    def param(self, name, default):
        """Get a parameter, or `default` when it is not set (nh.param)."""
        return self.get_param(name, default)

    # topics: callback(msg) gets the message object (attribute access only)
    def subscribe(self, topic, type_name, callback, queue_size=50):
        raise NotImplementedError

    def advertise(self, topic, type_name, latch=False, queue_size=1):
        raise NotImplementedError

    # services: handler(request) gets the request (attribute access only) and
    # returns a dict of the response's fields; the handle has shutdown()
    def advertise_service(self, name, type_name, handler):
        raise NotImplementedError

    # transforms: `stamp` is float seconds (0 = the latest) or anything with
    # secs and nsecs (a header stamp, a Stamp), which stays exact
    def lookup_transform(self, target_frame, source_frame, stamp, timeout=0.0):
        raise NotImplementedError

    def can_transform(self, target_frame, source_frame, stamp, timeout=0.0):
        try:
            self.lookup_transform(target_frame, source_frame, stamp, timeout)
            return True
        except TransformException:
            return False

    def transform_generation(self):
        """A number that changes whenever a transform is added to or removed
        from what lookup_transform answers from, or None when the host
        cannot tell (then every check must be made again). Equal numbers at
        two moments mean a transform that could not be looked up at the
        first cannot be at the second either."""
        return None

    def lookup_pose_2d(self, target_frame, source_frame, stamp):
        """(x, y, yaw, stamp) of source_frame's origin in target_frame, as
        tf2's doTransform of the identity pose gives it (the yaw of the
        quaternion Matrix3x3::getRotation rebuilds; see
        Transform.yaw_as_tf2_pose) and the transform's stamp (seconds).
        Raises what lookup_transform raises."""
        transform = self.lookup_transform(target_frame, source_frame, stamp)
        x, y, _ = transform.translation.tolist()
        return x, y, transform.yaw_as_tf2_pose(), transform.stamp

    # clock, seconds (sim or wall as the host decides)
    def now(self):
        raise NotImplementedError

    # logging
    def log(self, level, text):
        raise NotImplementedError

    def debug(self, text):
        self.log("debug", text)

    def info(self, text):
        self.log("info", text)

    def warn(self, text):
        self.log("warn", text)

    def error(self, text):
        self.log("error", text)

    def fatal(self, text):
        self.log("fatal", text)

    def log_throttle(self, period, level, text, key=None):
        """Log at most once per `period` seconds for `key` (default: the text).
        `text` may be a function returning the line (with a key): it is then
        built only when the line is emitted (a per-message note that is
        mostly throttled away costs no formatting)."""
        if callable(text) and key is None:
            raise ValueError("log_throttle: a text built on demand needs a key")
        if self._throttle().should_emit(key if key is not None else (level, text), period):
            self.log(level, text() if callable(text) else text)

    def throttle_due(self, period, key):
        """Whether a log_throttle with `key` and `period` would emit a line
        now (nothing is recorded): a note whose facts cost something to
        gather can skip gathering them while it would be throttled away."""
        return self._throttle().is_due(key, period)

    def warn_throttle(self, period, text, key=None):
        self.log_throttle(period, "warn", text, key)

    def error_throttle(self, period, text, key=None):
        self.log_throttle(period, "error", text, key)

    def _throttle(self):
        raise NotImplementedError


class _Subscription:
    def __init__(self, bus, topic, callback):
        self._bus, self.topic, self.callback = bus, topic, callback

    def unregister(self):
        self._bus.remove(self.topic, self)


class _Publication:
    def __init__(self, bus, topic, type_name, latch):
        self._bus, self.topic, self.type_name, self.latch = bus, topic, type_name, latch
        self.messages = []

    def publish(self, msg):
        self.messages.append(msg)
        self._bus.deliver(self.topic, msg, from_publisher=True)

    def get_num_connections(self):
        return len(self._bus.subscribers.get(self.topic, []))

    def unregister(self):
        pass


class _Bus:
    """Topics in memory: synchronous delivery, in subscription order."""

    def __init__(self):
        self.subscribers = {}
        self.publications = {}
        self.latched = {}
        self.lock = threading.RLock()

    def add(self, topic, sub):
        with self.lock:
            self.subscribers.setdefault(topic, []).append(sub)
            latched = self.latched.get(topic)
        if latched is not None:
            sub.callback(latched)

    def remove(self, topic, sub):
        with self.lock:
            subs = self.subscribers.get(topic, [])
            if sub in subs:
                subs.remove(sub)

    def deliver(self, topic, msg, from_publisher=False, latch=False):
        with self.lock:
            subs = list(self.subscribers.get(topic, []))
            pub = self.publications.get(topic)
            if latch or (from_publisher and pub is not None and pub.latch):
                self.latched[topic] = msg
        for sub in subs:
            sub.callback(msg)
        return len(subs)


class _Service:
    def __init__(self, registry, name, type_name, handler):
        self._registry = registry
        self.name = name
        self.type_name = type_name
        self.handler = handler

    def shutdown(self):
        if self._registry.get(self.name) is self:
            del self._registry[self.name]


class InMemoryHost(Host):
    """A host with no ROS at all: parameters in a ParamStore, topics on an
    in-memory bus (messages delivered synchronously when `publish` is
    called), transforms from a pluggable source, and a hand-stepped clock.

    Several hosts made with `child` share the store, bus, clock, transform
    source and log.
    """

    def __init__(self, namespace="/", params=None, transforms=None, now=0.0, _shared=None):
        super().__init__(namespace)
        if _shared is None:
            _shared = {
                "params": params if isinstance(params, ParamStore) else ParamStore(params),
                "bus": _Bus(),
                "transforms": transforms if transforms is not None else StaticTransforms(),
                "clock": [float(now)],
                "log": [],
                "throttle": None,
            }
            _shared["throttle"] = ThrottledLogger(lambda: _shared["clock"][0])
        self._shared = _shared

    # namespaces
    def child(self, name):
        return InMemoryHost(join_name(self.namespace, name), _shared=self._shared)

    @property
    def params(self):
        return self._shared["params"]

    @property
    def transforms(self):
        return self._shared["transforms"]

    @transforms.setter
    def transforms(self, source):
        self._shared["transforms"] = source

    @property
    def logs(self):
        """Every (level, text) logged so far by this host and its children."""
        return self._shared["log"]

    # parameters
    def get_param(self, name, default=_MISSING):
        return self.params.get(self.resolve(name), default)

    def has_param(self, name):
        return self.params.has(self.resolve(name))

    def set_param(self, name, value):
        self.params.set(self.resolve(name), value)

    def delete_param(self, name):
        self.params.delete(self.resolve(name))

    def search_param(self, key):
        return self.params.search(self.namespace, key)

    # topics
    def subscribe(self, topic, type_name, callback, queue_size=50):
        full = self.resolve(topic)
        sub = _Subscription(self._shared["bus"], full, callback)
        self._shared["bus"].add(full, sub)
        return sub

    def advertise(self, topic, type_name, latch=False, queue_size=1):
        full = self.resolve(topic)
        pub = _Publication(self._shared["bus"], full, type_name, latch)
        self._shared["bus"].publications[full] = pub
        return pub

    def publish(self, topic, msg, latch=False):
        """Deliver `msg` to every subscriber of `topic` now; returns how many got
        it. A latched message is also handed to later subscribers."""
        return self._shared["bus"].deliver(self.resolve(topic), msg, latch=latch)

    def publication(self, topic):
        return self._shared["bus"].publications.get(self.resolve(topic))

    # services
    def advertise_service(self, name, type_name, handler):
        full = self.resolve(name)
        services = self._shared.setdefault("services", {})
        handle = _Service(services, full, type_name, handler)
        services[full] = handle
        return handle

    def call_service(self, name, request):
        """Call the service `name` (resolved here) as a client would: the
        handler's response dict. KeyError when nothing offers it."""
        return self._shared.setdefault("services", {})[self.resolve(name)].handler(request)

    def service_names(self):
        return sorted(self._shared.setdefault("services", {}))

    # transforms
    def lookup_transform(self, target_frame, source_frame, stamp, timeout=0.0):
        return self.transforms.lookup_transform(target_frame, source_frame, stamp)

    # clock
    def now(self):
        return self._shared["clock"][0]

    def set_time(self, seconds):
        self._shared["clock"][0] = float(seconds)

    def advance(self, seconds):
        self._shared["clock"][0] += float(seconds)

    # logging
    def log(self, level, text):
        self._shared["log"].append((level, text))

    def _throttle(self):
        return self._shared["throttle"]

    def messages(self, level=None):
        return [t for lvl, t in self.logs if level is None or lvl == level]
