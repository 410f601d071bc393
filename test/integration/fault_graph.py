"""Shared pieces of the fault, recovery and thread-safety rostests: a mirror of the published grid, the /rosout record, the test world's messages.

* `GridMirror` subscribes to <ns>/costmap and <ns>/costmap_updates and
  rebuilds the grid the way a subscriber (rviz, move_base's clients) does:
  each full grid replaces it, each update writes its window. Every message
  is checked for self-consistency as it arrives (data length = width *
  height, an update's window inside the last full grid, values in the
  translation table's image {-1, 0..100}); violations are kept in
  `problems`, arrival times in `full_times` / `update_times`.
* `RosoutLog` keeps every /rosout line of one node, with its arrival time.
* `World`: the static map, the scan, the clouds and the footprint that the
  node under test is fed as good data, and the tf tree around it.
"""

import math
import threading
import time

import numpy as np
import rospy
from geometry_msgs.msg import Point32, Polygon, TransformStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Log
from rospy.numpy_msg import numpy_msg
from sensor_msgs.msg import ChannelFloat32, LaserScan, PointCloud, PointCloud2, PointField
from std_msgs.msg import Header

LEVEL_NAMES = {Log.DEBUG: "debug", Log.INFO: "info", Log.WARN: "warn", Log.ERROR: "error", Log.FATAL: "fatal"}


def occupancy_ok(data):
    """True when every value is in the translation table's image {-1, 0..100}."""
    values = np.asarray(data)
    return bool(((values >= -1) & (values <= 100)).all())


class GridMirror:
    """The grid a subscriber of <ns>/costmap + <ns>/costmap_updates holds."""

    def __init__(self, namespace):
        self.lock = threading.Lock()
        self.grid = None  # (height, width) int8
        self.info = None
        self.full_times = []
        self.update_times = []
        self.problems = []
        self.n_full = 0
        self.n_updates = 0
        self.changes = 0  # updates / full grids that changed a cell of the mirror
        self.last_change = 0.0
        self.geometries = []  # (stamp ns, width, height, resolution, origin x, origin y) of each full grid
        self.pending = []  # (arrival, update) not yet judged
        self._subs = [
            rospy.Subscriber(namespace + "/costmap", numpy_msg(OccupancyGrid), self._on_full, queue_size=50),
            rospy.Subscriber(namespace + "/costmap_updates", numpy_msg(OccupancyGridUpdate), self._on_update,
                             queue_size=200),
        ]

    def _problem(self, text):
        if len(self.problems) < 200:
            self.problems.append(text)

    def _on_full(self, msg):
        now = time.monotonic()
        width, height = int(msg.info.width), int(msg.info.height)
        data = np.asarray(msg.data, dtype=np.int8)
        with self.lock:
            self.n_full += 1
            self.full_times.append(now)
            if data.size != width * height:
                self._problem("full grid #%d: len(data) %d != %d x %d" % (self.n_full, data.size, width, height))
                return
            if not occupancy_ok(data):
                self._problem("full grid #%d: values outside {-1, 0..100}: %s"
                              % (self.n_full, sorted(set(data.tolist()) - set(range(-1, 101)))[:5]))
            new = data.reshape(height, width).copy()
            if self.grid is None or self.grid.shape != new.shape or not np.array_equal(self.grid, new):
                self.changes += 1
                self.last_change = now
            self.grid = new
            self.info = msg.info
            self.geometries.append((msg.header.stamp.to_nsec(), width, height, float(msg.info.resolution),
                                    float(msg.info.origin.position.x), float(msg.info.origin.position.y)))
            self._check_pending(now)

    def _grid_for(self, stamp_ns):
        """(width, height) of the newest full grid stamped no later than stamp_ns, or None."""
        for stamp, width, height, _, _, _ in reversed(self.geometries):
            if stamp <= stamp_ns:
                return width, height
        if self.geometries and stamp_ns < self.geometries[-1][0] - 1000000000:
            return self.geometries[-1][1:3]  # the clock went back (a bag restart): the newest grid
        return None

    def _fits(self, update):
        stamp_ns, x, y, width, height = update
        grid = self._grid_for(stamp_ns)
        if grid is None:
            return None
        grid_w, grid_h = grid
        return x >= 0 and y >= 0 and x + width <= grid_w and y + height <= grid_h

    def _check_pending(self, now):
        # Full grids and updates come on two connections, so an update may
        # overtake the full grid published before it: judge each update by
        # the grid of the same or an earlier stamp, waiting up to 2 s for it.
        still = []
        for arrived, update in self.pending:
            fits = self._fits(update)
            if fits is None and now - arrived < 2.0:
                still.append((arrived, update))
            elif not fits:
                grid = self._grid_for(update[0])
                self._problem("update stamped %d ns: window x=%d y=%d %dx%d outside the last full grid (%s)"
                              % (update + (grid,)))
        self.pending = still

    def _on_update(self, msg):
        now = time.monotonic()
        x, y, width, height = int(msg.x), int(msg.y), int(msg.width), int(msg.height)
        data = np.asarray(msg.data, dtype=np.int8)
        with self.lock:
            self.n_updates += 1
            self.update_times.append(now)
            if data.size != width * height:
                self._problem("update #%d: len(data) %d != %d x %d" % (self.n_updates, data.size, width, height))
                return
            if not occupancy_ok(data):
                self._problem("update #%d: values outside {-1, 0..100}" % self.n_updates)
            update = (msg.header.stamp.to_nsec(), x, y, width, height)
            fits = self._fits(update)
            if not fits:
                self.pending.append((now, update))
                self._check_pending(now)
                return
            grid_h, grid_w = self.grid.shape
            if x + width > grid_w or y + height > grid_h:
                return  # for a newer grid not received yet: nothing to apply it to
            window = data.reshape(height, width)
            if not np.array_equal(self.grid[y:y + height, x:x + width], window):
                self.changes += 1
                self.last_change = now
                self.grid[y:y + height, x:x + width] = window

    def finish(self):
        """Judge the updates still waiting for their grid; returns `problems`."""
        with self.lock:
            self._check_pending(time.monotonic() + 10.0)
            return list(self.problems)

    def snapshot(self):
        with self.lock:
            return None if self.grid is None else self.grid.copy()

    def counts(self):
        with self.lock:
            return self.n_full, self.n_updates

    def messages_between(self, start, end):
        """How many grids + updates arrived in [start, end] (monotonic seconds)."""
        with self.lock:
            return sum(1 for t in self.full_times + self.update_times if start <= t <= end)

    def wait_steady(self, quiet_s=1.0, timeout=60.0):
        """Wait until a grid is held and nothing changed for quiet_s seconds
        while messages kept arriving; returns the grid (or None)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                ready = self.grid is not None and time.monotonic() - self.last_change > quiet_s
                recent = any(t > time.monotonic() - 0.5 for t in self.full_times[-1:] + self.update_times[-1:])
            if ready and recent:
                return self.snapshot()
            time.sleep(0.05)
        return None


class RosoutLog:
    """Every /rosout line of `node_name`: (monotonic arrival time, level name, text)."""

    def __init__(self, node_name):
        self.node_name = node_name
        self.lock = threading.Lock()
        self.lines = []
        self._sub = rospy.Subscriber("/rosout", Log, self._on_log, queue_size=2000)

    def _on_log(self, msg):
        if msg.name != self.node_name:
            return
        with self.lock:
            self.lines.append((time.monotonic(), LEVEL_NAMES.get(msg.level, str(msg.level)), msg.msg))

    def between(self, start, end, levels=("warn", "error", "fatal")):
        with self.lock:
            return [(t, level, text) for t, level, text in self.lines if start <= t <= end and level in levels]

    def all(self, levels=("warn", "error", "fatal")):
        with self.lock:
            return [(t, level, text) for t, level, text in self.lines if level in levels]


def wait_for(predicate, timeout, period=0.02):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        value = predicate()
        if value:
            return value
        time.sleep(period)
    return predicate()


# --------------------------------------------------------------------------
# The world the node under test sees


BEAMS = 91
MAP_CELLS = 200
RESOLUTION = 0.05
ROBOT = (5.0, 5.0, 0.3)
LASER_IN_BASE = (0.1, 0.0, 0.2)
CAMERA_IN_BASE = (0.1, 0.0, 0.5)


def stamp_of(seconds):
    return rospy.Time.from_sec(seconds) if not isinstance(seconds, rospy.Time) else seconds


def header(frame, stamp):
    return Header(frame_id=frame, stamp=stamp_of(stamp))


def map_values():
    grid = np.zeros((MAP_CELLS, MAP_CELLS), dtype=np.int8)
    grid[20, 20:180] = 100  # a wall at y = 1 m
    grid[30:120, 170] = 100  # one at x = 8.5 m
    grid[150:160, 40:50] = -1  # an unknown patch
    return grid


NumpyOccupancyGrid = numpy_msg(OccupancyGrid)
NumpyOccupancyGridUpdate = numpy_msg(OccupancyGridUpdate)


def occupancy_grid(width=MAP_CELLS, height=MAP_CELLS, resolution=RESOLUTION, data=None, frame="map"):
    """A numpy_msg OccupancyGrid (publish it on a numpy_msg(OccupancyGrid) publisher)."""
    msg = NumpyOccupancyGrid()
    msg.header = header(frame, rospy.Time(0))
    msg.info.width, msg.info.height, msg.info.resolution = width, height, resolution
    msg.info.origin.orientation.w = 1.0
    values = map_values().reshape(-1) if data is None else data
    msg.data = np.ascontiguousarray(values, dtype=np.int8).reshape(-1)
    return msg


def grid_update(x, y, width, height, data=None):
    msg = NumpyOccupancyGridUpdate()
    msg.header = header("map", rospy.Time(0))
    msg.x, msg.y, msg.width, msg.height = x, y, width, height
    values = np.zeros(width * height, dtype=np.int8) if data is None else data
    msg.data = np.ascontiguousarray(values, dtype=np.int8).reshape(-1)
    return msg


def laser_scan(stamp, ranges=None, frame="laser", **fields):
    """A 91-beam scan over [-pi/2, pi/2] seeing a circle of radius 1.5 m around the laser."""
    msg = LaserScan()
    msg.header = header(frame, stamp)
    msg.angle_min, msg.angle_max = -math.pi / 2, math.pi / 2
    msg.angle_increment = math.pi / (BEAMS - 1)
    msg.time_increment, msg.scan_time = 0.0, 0.1
    msg.range_min, msg.range_max = 0.1, 4.0
    msg.ranges = [1.5] * BEAMS if ranges is None else list(ranges)
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def cloud_points():
    """The good cloud in the camera frame: a 0.8 m wide post 1.2 m ahead."""
    ys, zs = np.meshgrid(np.linspace(-0.4, 0.4, 17), np.linspace(-0.4, 0.5, 10))
    return np.stack([np.full(ys.size, 1.2), ys.ravel(), zs.ravel()], axis=1).astype(np.float32)


def point_field(name, offset, datatype=PointField.FLOAT32):
    return PointField(name=name, offset=offset, datatype=datatype, count=1)


def point_cloud2(stamp, points, frame="camera", fields=None, big_endian=False, point_step=16, data=None):
    points = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    n = points.shape[0]
    raw = np.zeros((n, point_step // 4), dtype=">f4" if big_endian else "<f4")
    raw[:, :3] = points
    msg = PointCloud2()
    msg.header = header(frame, stamp)
    msg.height, msg.width = 1, n
    msg.fields = fields if fields is not None else [point_field("x", 0), point_field("y", 4), point_field("z", 8)]
    msg.is_bigendian = big_endian
    msg.point_step, msg.row_step = point_step, point_step * n
    msg.is_dense = False
    msg.data = raw.tobytes() if data is None else data
    return msg


LEGACY_POINTS = [(0.9, 0.9, 0.0), (0.95, 0.9, 0.0), (0.9, -0.9, 0.0)]


def point_cloud(stamp, points=None, channels=(), frame="laser"):
    msg = PointCloud()
    msg.header = header(frame, stamp)
    msg.points = [Point32(x=x, y=y, z=z) for x, y, z in (LEGACY_POINTS if points is None else points)]
    msg.channels = [ChannelFloat32(name=name, values=list(values)) for name, values in channels]
    return msg


def polygon(points):
    return Polygon(points=[Point32(x=x, y=y, z=0.0) for x, y in points])


def transform(parent, child, stamp, xyz, yaw=0.0):
    ts = TransformStamped()
    ts.header = header(parent, stamp)
    ts.child_frame_id = child
    ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = xyz
    ts.transform.rotation.z, ts.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return ts
