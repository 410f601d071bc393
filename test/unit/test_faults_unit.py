"""Fault injection at the unit tier: every kind of bad input, through an InMemoryHost, against every layer it reaches.

A Costmap2DROS named "costmap" runs on an InMemoryHost (no ROS, no threads:
the test steps update_map) with the four layers of the fault rostest: a
static layer on /map (+ /map_updates), an obstacle layer and a voxel layer
with one source of each data type (LaserScan, PointCloud, PointCloud2), and
an inflation layer. Good data is fed until the master grid is steady; then
one bad message is sent (three times, inside every throttle period) among
good data, and each test asserts all of:

* the node keeps cycling (update_map returns True on every cycle);
* every cell of the master grid is what it was before the bad message;
* the log holds exactly one warning / error line for it, naming the
  source (topic or source name), the field and the value at fault —
  or, for input that is valid by REP 117 / the message definition (NaN
  and inf readings, empty or big clouds, big-endian data), no line at all.

The rostest faults.test repeats the same faults over real topics and tf.
"""

import math
import re
from types import SimpleNamespace as NS

import numpy as np
import pytest

from costmap_2d_py.host import ExtrapolationException, InMemoryHost, StaticTransforms, Transform
from costmap_2d_py.layers.inflation_layer import InflationLayer
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
from costmap_2d_py.layers.static_layer import StaticLayer
from costmap_2d_py.layers.voxel_layer import VoxelLayer
from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS

NODE = "/costmap_node"
PRIVATE = NODE + "/costmap"
T0 = 100.0
CYCLE = 0.1
MAP_CELLS = 200  # 10 m at 0.05 m
MAX_MAP_CELLS = 1000000
BEAMS = 91
ROBOT = (5.0, 5.0, 0.3)
FOOTPRINT = [[0.2, 0.15], [-0.2, 0.15], [-0.2, -0.15], [0.2, -0.15]]
BAD_LEVELS = ("warn", "error", "fatal")


class Loader:
    """The four layers under their C++ type names, as plugins.xml declares them."""

    classes = {
        "costmap_2d::StaticLayer": StaticLayer,
        "costmap_2d::ObstacleLayer": ObstacleLayer,
        "costmap_2d::VoxelLayer": VoxelLayer,
        "costmap_2d::InflationLayer": InflationLayer,
    }

    def create_instance(self, lookup_name):
        return self.classes[lookup_name]()


def _source(data_type, topic):
    return {"data_type": data_type, "topic": topic, "marking": True, "clearing": True,
            "expected_update_rate": 0.0, "observation_persistence": 0.0}


# The sources of each sensor layer: source name -> (data type, topic).
SOURCES = {
    "obstacle_layer": {"scan": ("LaserScan", "/scan"), "legacy": ("PointCloud", "/legacy_cloud"),
                       "cloud": ("PointCloud2", "/cloud")},
    "voxel_layer": {"vscan": ("LaserScan", "/vscan"), "vlegacy": ("PointCloud", "/vlegacy_cloud"),
                    "vcloud": ("PointCloud2", "/vcloud")},
}


def costmap_params(expected_update_rate=None):
    layers = {}
    for layer, sources in SOURCES.items():
        layers[layer] = {"observation_sources": " ".join(sources)}
        layers[layer].update({name: _source(dt, topic) for name, (dt, topic) in sources.items()})
    if expected_update_rate is not None:
        layers["obstacle_layer"]["scan"]["expected_update_rate"] = expected_update_rate
    layers["voxel_layer"].update({"z_voxels": 10, "z_resolution": 0.2, "origin_z": 0.0, "mark_threshold": 0,
                                  "unknown_threshold": 15})
    return dict(
        global_frame="map", robot_base_frame="base_link", update_frequency=10.0, publish_frequency=10.0,
        transform_tolerance=0.3, rolling_window=False, track_unknown_space=True,
        width=10, height=10, resolution=0.05, footprint=FOOTPRINT, footprint_padding=0.0,
        plugins=[{"name": "static_layer", "type": "costmap_2d::StaticLayer"},
                 {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
                 {"name": "voxel_layer", "type": "costmap_2d::VoxelLayer"},
                 {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}],
        static_layer={"map_topic": "/map", "subscribe_to_updates": True, "max_map_cells": MAX_MAP_CELLS},
        inflation_layer={"inflation_radius": 0.3, "cost_scaling_factor": 10.0},
        **layers)


# --------------------------------------------------------------------------
# Messages (duck-typed, as the layers see them)


def header(frame, stamp):
    return NS(frame_id=frame, stamp=stamp, seq=0)


def occupancy_grid(width=MAP_CELLS, height=MAP_CELLS, resolution=0.05, data=None, origin=(0.0, 0.0)):
    if data is None:
        grid = np.zeros((height, width), dtype=np.int8)
        grid[20, 20:180] = 100  # a wall at y = 1 m
        grid[30:120, 170] = 100  # and one at x = 8.5 m
        grid[150:160, 40:50] = -1  # an unknown patch
        data = grid.reshape(-1)
    info = NS(width=width, height=height, resolution=resolution, map_load_time=0.0,
              origin=NS(position=NS(x=origin[0], y=origin[1], z=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0)))
    return NS(header=header("map", 0.0), info=info, data=data)


def grid_update(x, y, width, height, data=None):
    if data is None:
        data = np.zeros(width * height, dtype=np.int8)
    return NS(header=header("map", 0.0), x=x, y=y, width=width, height=height, data=data)


def laser_scan(stamp, ranges=None, frame="laser", **fields):
    """A 91-beam scan over [-pi/2, pi/2] seeing a circle of radius 1.5 m."""
    increment = math.pi / (BEAMS - 1)
    msg = dict(header=header(frame, stamp), angle_min=-math.pi / 2, angle_max=math.pi / 2,
               angle_increment=increment, time_increment=0.0, scan_time=0.1, range_min=0.1, range_max=4.0,
               ranges=[1.5] * BEAMS if ranges is None else list(ranges), intensities=[])
    msg.update(fields)
    return NS(**msg)


def cloud_points():
    """The good cloud, camera frame: a 0.8 m wide post 1.2 m ahead, 0.1 .. 1.0 m up (relative to the camera at 0.5 m)."""
    ys, zs = np.meshgrid(np.linspace(-0.4, 0.4, 17), np.linspace(-0.4, 0.5, 10))
    return np.stack([np.full(ys.size, 1.2), ys.ravel(), zs.ravel()], axis=1).astype(np.float32)


def field(name, offset, datatype=7):
    return NS(name=name, offset=offset, datatype=datatype, count=1)


def point_cloud2(stamp, points, frame="camera", fields=None, big_endian=False, point_step=16, data=None):
    points = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    n = points.shape[0]
    raw = np.zeros((n, point_step // 4), dtype=">f4" if big_endian else "<f4")
    raw[:, :3] = points
    return NS(header=header(frame, stamp), height=1, width=n,
              fields=fields if fields is not None else [field("x", 0), field("y", 4), field("z", 8)],
              is_bigendian=big_endian, point_step=point_step, row_step=point_step * n, is_dense=False,
              data=raw.tobytes() if data is None else data)


def legacy_points():
    return [(0.9, 0.9, 0.0), (0.95, 0.9, 0.0), (0.9, -0.9, 0.0)]


def point_cloud(stamp, points=None, channels=(), frame="laser"):
    points = legacy_points() if points is None else points
    return NS(header=header(frame, stamp), points=[NS(x=x, y=y, z=z) for x, y, z in points],
              channels=[NS(name=name, values=list(values)) for name, values in channels])


def polygon(points):
    return NS(points=[NS(x=x, y=y, z=0.0) for x, y in points])


# --------------------------------------------------------------------------
# The rig


class LaggingTransforms:
    """Static transforms, except that odom -> base_link is known only up to
    `latest` (None: always): later stamps raise ExtrapolationException and
    time 0 gives the latest one, as a tf buffer that stopped hearing it."""

    def __init__(self, static):
        self.static = static
        self.latest = None

    def lookup_transform(self, target_frame, source_frame, stamp):
        stamp = float(stamp)
        moving = bool({"base_link", "laser", "camera"} & {target_frame, source_frame})
        if self.latest is None or not moving or target_frame == source_frame:
            return self.static.lookup_transform(target_frame, source_frame, stamp)
        if stamp == 0.0:
            stamp = self.latest
        if stamp > self.latest:
            raise ExtrapolationException("Lookup would require extrapolation into the future. Requested time %.3f "
                                         "but the latest data is at time %.3f" % (stamp, self.latest))
        tf = self.static.lookup_transform(target_frame, source_frame, stamp)
        return Transform(tf.rotation, tf.translation, stamp, target_frame, source_frame)


class Rig:
    """A steady costmap fed good data; `bad(...)` sends a bad message among it."""

    def __init__(self, expected_update_rate=None):
        self.static = StaticTransforms()
        self.static.set("map", "odom", (0.0, 0.0, 0.0))
        self.set_robot(*ROBOT)
        self.static.set("base_link", "laser", (0.1, 0.0, 0.2))
        self.static.set("base_link", "camera", (0.1, 0.0, 0.5))
        self.static.set("orphan_root", "orphan", (0.0, 0.0, 0.0))  # a tree of its own
        self.transforms = LaggingTransforms(self.static)
        self.host = InMemoryHost(NODE, params={NODE.strip("/"): {"costmap": costmap_params(expected_update_rate)}},
                                 now=T0,
                                 transforms=self.transforms)
        self.costmap = Costmap2DROS("costmap", self.host, plugin_loader=Loader(), update_loop=False)
        self.host.publish("/map", occupancy_grid(), latch=True)
        for _ in range(4):
            self.cycle()
        self.before = self.grid()
        self.mark = len(self.host.logs)
        assert self.bad_lines() == [], "the good data alone logs: %s" % self.bad_lines()

    def set_robot(self, x, y, yaw):
        self.static.set("odom", "base_link", (x, y, 0.0), yaw=yaw)

    def layer(self, name):
        return next(p for p in self.costmap.get_layered_costmap().get_plugins() if p.name == "costmap/" + name)

    def now(self):
        return self.host.now()

    def feed_good(self, skip=()):
        stamp = self.now()
        for sources in SOURCES.values():
            for data_type, topic in sources.values():
                if topic in skip:
                    continue
                if data_type == "LaserScan":
                    self.host.publish(topic, laser_scan(stamp))
                elif data_type == "PointCloud":
                    self.host.publish(topic, point_cloud(stamp))
                else:
                    self.host.publish(topic, point_cloud2(stamp, cloud_points()))

    def cycle(self, good=True, skip=()):
        if good:
            self.feed_good(skip)
        ran = self.costmap.update_map()
        self.host.advance(CYCLE)
        return ran

    def grid(self):
        return self.costmap.get_costmap().costmap.copy()

    def bad(self, topic, make, times=3):
        """Send make(stamp) on `topic` `times` times, one cycle apart, then two good cycles."""
        for _ in range(times):
            self.host.publish(topic, make(self.now()))
            assert self.cycle(), "the costmap stopped cycling"
        for _ in range(2):
            assert self.cycle(), "the costmap stopped cycling"

    def bad_lines(self):
        return [text for level, text in self.host.logs[self.mark:] if level in BAD_LEVELS]

    def assert_unchanged(self):
        after = self.grid()
        assert after.shape == self.before.shape
        changed = np.argwhere(after != self.before)
        assert changed.shape[0] == 0, "%d cells changed, e.g. (row, col) %s: %s -> %s" % (
            changed.shape[0], changed[:3].tolist(), self.before[tuple(changed[0])], after[tuple(changed[0])])

    def assert_one_line(self, *patterns):
        lines = self.bad_lines()
        assert len(lines) == 1, "expected one throttled line, got %d: %s" % (len(lines), lines)
        for pattern in patterns:
            assert re.search(pattern, lines[0]), "%r not in %r" % (pattern, lines[0])
        return lines[0]

    def assert_silent(self):
        assert self.bad_lines() == [], "unexpected lines: %s" % self.bad_lines()


@pytest.fixture
def rig():
    return Rig()


def test_the_rig_is_steady_and_sees_every_source(rig):
    grid = rig.grid()
    assert grid.shape == (MAP_CELLS, MAP_CELLS)
    # the static walls, the scan's circle, the legacy points and the post, all lethal
    for wx, wy in [(3.0, 1.0), (8.5, 3.0), (ROBOT[0] + 0.1 + 1.5 * math.cos(ROBOT[2]),
                                                     ROBOT[1] + 1.5 * math.sin(ROBOT[2]))]:
        mx, my = rig.costmap.get_costmap().world_to_map(wx, wy)
        assert grid[my, mx] == 254, (wx, wy)
    for name in ("obstacle_layer", "voxel_layer"):
        assert np.count_nonzero(rig.layer(name).costmap == 254) > 100
    rig.cycle()
    rig.assert_unchanged()
    rig.assert_silent()


# --------------------------------------------------------------------------
# LaserScan


LAYERS = ("obstacle_layer", "voxel_layer")


def source_of(layer, data_type):
    name, (_, topic) = next((n, s) for n, s in SOURCES[layer].items() if s[0] == data_type)
    return name, topic


def readings(**changes):
    ranges = [1.5] * BEAMS
    for index, value in changes.items():
        ranges[int(index[1:])] = value
    return ranges


# REP 117: NaN, +-inf and readings outside [range_min, range_max) are how a
# laser says "no return"; the reference drops those beams silently.
HARMLESS_READINGS = {
    "nan": readings(b3=math.nan, b40=math.nan),
    "plus_inf": readings(b3=math.inf, b50=math.inf),
    "minus_inf": readings(b3=-math.inf),
    "negative": readings(b3=-1.0, b7=-0.2),
    "zero": readings(b3=0.0, b8=0.0),
    "above_range": readings(b3=9.0, b60=4.0),
    "all_nan": [math.nan] * BEAMS,
    "all_inf": [math.inf] * BEAMS,
}


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("kind", sorted(HARMLESS_READINGS))
def test_scan_readings_outside_the_valid_range_are_skipped_silently(rig, layer, kind):
    _, topic = source_of(layer, "LaserScan")
    rig.bad(topic, lambda stamp: laser_scan(stamp, HARMLESS_READINGS[kind]))
    rig.assert_unchanged()
    rig.assert_silent()


BAD_SCANS = {
    # kind: (message fields, patterns the line must hold)
    "ranges_shorter": (dict(ranges=[1.5] * 45), (r"ranges", r"45")),
    "ranges_longer": (dict(ranges=[1.5] * 182), (r"ranges", r"182")),
    "angle_increment_zero": (dict(angle_increment=0.0), (r"angle_increment", r"0\.0", r"zero")),
    "angle_increment_wrong_sign": (dict(angle_increment=-math.pi / (BEAMS - 1)), (r"angle_increment", r"-0\.03",
                                                                                   r"sign")),
    "angle_min_nan": (dict(angle_min=math.nan), (r"angle_min", r"nan")),
    "ranges_not_numbers": (dict(ranges=["a"] * BEAMS), (r"ranges",)),
    "time_increment_huge": (dict(time_increment=1e38), (r"time_increment", r"e\+37")),
}


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("kind", sorted(BAD_SCANS))
def test_malformed_scans_are_dropped_with_one_line(rig, layer, kind):
    source, topic = source_of(layer, "LaserScan")
    fields, patterns = BAD_SCANS[kind]
    rig.bad(topic, lambda stamp: laser_scan(stamp, **fields))
    rig.assert_unchanged()
    rig.assert_one_line(r"\b%s\b" % layer, r"source %s\b" % source, *patterns)


def test_a_scan_with_one_beam_more_or_less_than_the_angles_say_is_used(rig):
    # drivers that count angle_max one beam off are common: such scans are kept
    for count in (BEAMS - 1, BEAMS + 1):
        rig.bad("/scan", lambda stamp: laser_scan(stamp, [1.5] * count))
    rig.assert_unchanged()
    rig.assert_silent()


def test_a_scan_with_a_wrong_sign_is_fine_when_the_angles_agree(rig):
    # an upside-down laser: angle_min > angle_max and a negative increment
    increment = math.pi / (BEAMS - 1)
    rig.bad("/scan", lambda stamp: laser_scan(stamp, angle_min=math.pi / 2, angle_max=-math.pi / 2,
                                              angle_increment=-increment))
    rig.assert_unchanged()
    rig.assert_silent()


# --------------------------------------------------------------------------
# PointCloud2


def _nan_points():
    good = cloud_points()
    bad = np.array([[np.nan, 0.0, 0.0], [1.2, np.nan, 0.0], [1.2, 0.0, np.nan], [np.inf, 0.0, 0.0],
                    [-np.inf, 0.3, 0.1], [1.2, np.inf, 0.2], [np.nan] * 3], dtype=np.float32)
    return np.concatenate([good, bad])


def _many_points(count=1000000):
    # a million points on the good post, each inside a cell the post already marks
    good = cloud_points()
    return np.ascontiguousarray(np.tile(good, (count // good.shape[0] + 1, 1))[:count])


HARMLESS_CLOUDS = {
    "nan_points": lambda stamp: point_cloud2(stamp, _nan_points()),
    "zero_points": lambda stamp: point_cloud2(stamp, np.zeros((0, 3))),
    "big_endian": lambda stamp: point_cloud2(stamp, cloud_points(), big_endian=True),
    "million_points": lambda stamp: point_cloud2(stamp, _many_points()),
}


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("kind", sorted(HARMLESS_CLOUDS))
def test_valid_but_unusual_clouds_change_nothing(rig, layer, kind):
    _, topic = source_of(layer, "PointCloud2")
    rig.bad(topic, HARMLESS_CLOUDS[kind], times=1 if kind == "million_points" else 3)
    rig.assert_unchanged()
    rig.assert_silent()


BAD_CLOUDS = {
    "missing_z": (dict(fields=[field("x", 0), field("y", 4)]), (r"fields", r"\[x,y\]", r"\bz\b")),
    "x_is_float64": (dict(fields=[field("x", 0, 8), field("y", 4), field("z", 8)]),
                     (r"fields\[x\]\.datatype", r"= 8\b")),
    "y_is_int8": (dict(fields=[field("x", 0), field("y", 4, 1), field("z", 8)]),
                  (r"fields\[y\]\.datatype", r"= 1\b")),
    "data_short": (dict(data=b"\x00" * 100), (r"\bdata\b", r"100 bytes", r"row_step")),
    "field_past_point_step": (dict(fields=[field("x", 0), field("y", 4), field("z", 14)]),
                              (r"point_step", r"16")),
    "data_not_bytes": (dict(data=object()), (r"\bdata\b", r"object")),
}


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("kind", sorted(BAD_CLOUDS))
def test_malformed_clouds_are_dropped_with_one_line(rig, layer, kind):
    source, topic = source_of(layer, "PointCloud2")
    fields, patterns = BAD_CLOUDS[kind]
    rig.bad(topic, lambda stamp: point_cloud2(stamp, cloud_points(), **fields))
    rig.assert_unchanged()
    rig.assert_one_line(r"\b%s\b" % layer, r"source %s\b" % source, *patterns)


# --------------------------------------------------------------------------
# PointCloud (legacy)


@pytest.mark.parametrize("layer", LAYERS)
def test_legacy_cloud_with_channels_is_used_as_its_points(rig, layer):
    _, topic = source_of(layer, "PointCloud")
    n = len(legacy_points())
    rig.bad(topic, lambda stamp: point_cloud(stamp, channels=[("intensity", [1.0] * n), ("rgb", [0.5] * n)]))
    rig.assert_unchanged()
    rig.assert_silent()


BAD_LEGACY = {
    "channel_too_short": (dict(channels=[("intensity", [1.0])]), (r"channels\[0\]", r"intensity", r"1 value",
                                                                  r"3 points")),
    "point_without_z": (None, (r"points", r"3 entries")),
}


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("kind", sorted(BAD_LEGACY))
def test_malformed_legacy_clouds_are_dropped_with_one_line(rig, layer, kind):
    source, topic = source_of(layer, "PointCloud")
    fields, patterns = BAD_LEGACY[kind]
    if fields is None:
        def make(stamp):
            msg = point_cloud(stamp)
            msg.points[1] = NS(x=1.0, y=2.0)
            return msg
    else:
        def make(stamp):
            return point_cloud(stamp, **fields)
    rig.bad(topic, make)
    rig.assert_unchanged()
    rig.assert_one_line(r"\b%s\b" % layer, r"source %s\b" % source, *patterns)


# --------------------------------------------------------------------------
# Frames and transforms


@pytest.mark.parametrize("layer", LAYERS)
@pytest.mark.parametrize("frame", ["no_such_frame", "orphan"])
def test_a_message_that_can_never_be_transformed_is_dropped_after_the_tf_cache_time(rig, layer, frame):
    source, topic = source_of(layer, "LaserScan")
    rig.bad(topic, lambda stamp: laser_scan(stamp, frame=frame))
    rig.assert_silent()  # still waiting, as behind tf2's MessageFilter
    for _ in range(int(10.5 / CYCLE)):
        assert rig.cycle()
    rig.assert_unchanged()
    rig.assert_one_line(r"\b%s\b" % layer, r"source %s\b" % source, r"header\.stamp", r"\b%s\b" % frame,
                        r"no transform")


@pytest.mark.parametrize("layer", LAYERS)
def test_an_empty_frame_id_is_dropped(rig, layer):
    source, topic = source_of(layer, "PointCloud2")
    rig.bad(topic, lambda stamp: point_cloud2(stamp, cloud_points(), frame=""))
    rig.assert_unchanged()
    rig.assert_one_line(r"\b%s\b" % layer, r"source %s\b" % source, r"header\.frame_id", r"empty")


def test_a_robot_transform_older_than_the_tolerance_skips_the_update(rig):
    rig.transforms.latest = rig.now() - 1.0
    ran = [rig.cycle() for _ in range(3)]
    assert ran == [False] * 3
    rig.assert_unchanged()
    rig.assert_one_line(r"transform timeout", r"tolerance: 0\.3000")
    rig.transforms.latest = None
    assert rig.cycle()
    rig.assert_unchanged()


def test_a_robot_far_outside_the_map_marks_and_clears_nothing(rig):
    rig.set_robot(50.0, 50.0, 0.0)
    for _ in range(3):
        assert rig.cycle()
    rig.assert_unchanged()
    lines = rig.bad_lines()
    # one line from each sensor layer, each once (throttled)
    assert len(lines) == 2, lines
    assert re.search(r"origin for the sensor at \(50\.10, 50\.00\) is out of map bounds", lines[0])
    assert re.search(r"origin for the sensor at \(50\.10, 50\.00, 0\.\d\d\) is out of map bounds", lines[1])


# --------------------------------------------------------------------------
# OccupancyGrid and its updates


BAD_MAPS = {
    "data_too_short": (dict(data=np.zeros(100, dtype=np.int8)), (r"len\(data\)", r"\b100\b", r"40000")),
    "data_too_long": (dict(data=np.zeros(40001, dtype=np.int8)), (r"len\(data\)", r"40001")),
    "resolution_zero": (dict(resolution=0.0), (r"info\.resolution", r"\b0\.0\b")),
    "resolution_negative": (dict(resolution=-0.05), (r"info\.resolution", r"-0\.05")),
    "resolution_nan": (dict(resolution=math.nan), (r"info\.resolution", r"nan")),
    "huge": (dict(width=100000, height=100000, data=np.zeros(10, dtype=np.int8)),
             (r"info\.width\*info\.height", r"10000000000", r"max_map_cells")),
    "just_above_the_limit": (dict(width=1001, height=1000, data=np.zeros(1001000, dtype=np.int8)),
                             (r"info\.width\*info\.height", r"1001000", r"%d" % MAX_MAP_CELLS)),
    "values_out_of_int8": (dict(data=np.full(40000, 300, dtype=np.int32)), (r"\bdata\b", r"300")),
}


@pytest.mark.parametrize("kind", sorted(BAD_MAPS))
def test_malformed_maps_are_refused_and_the_map_kept(rig, kind):
    fields, patterns = BAD_MAPS[kind]
    rig.bad("/map", lambda stamp: occupancy_grid(**fields))
    rig.assert_unchanged()
    rig.assert_one_line(r"static_layer", r"/map\b", r"keeping the map", *patterns)


BAD_UPDATES = {
    "past_the_right_edge": (dict(x=190, y=0, width=20, height=5), (r"x\+width", r"190\+20=210", r"200")),
    "past_the_top": (dict(x=0, y=199, width=5, height=2), (r"y\+height", r"199\+2=201")),
    "data_length": (dict(x=0, y=0, width=10, height=10, data=np.zeros(99, dtype=np.int8)),
                    (r"len\(data\)", r"\b99\b", r"\b100\b")),
    "negative_x": (dict(x=-5, y=0, width=5, height=5), (r"\bx\b", r"-5")),
}


@pytest.mark.parametrize("kind", sorted(BAD_UPDATES))
def test_map_updates_outside_the_map_are_refused(rig, kind):
    fields, patterns = BAD_UPDATES[kind]
    rig.bad("/map_updates", lambda stamp: grid_update(**fields))
    rig.assert_unchanged()
    rig.assert_one_line(r"static_layer", r"/map_updates\b", *patterns)


def test_a_good_update_after_bad_ones_still_applies(rig):
    rig.bad("/map_updates", lambda stamp: grid_update(190, 0, 20, 5))
    rig.host.publish("/map_updates", grid_update(60, 60, 2, 2, np.full(4, 100, dtype=np.int8)))
    rig.cycle()
    assert rig.grid()[60, 60] == 254 and rig.before[60, 60] != 254


# --------------------------------------------------------------------------
# Footprints


BAD_FOOTPRINTS = {
    "no_points": [],
    "one_point": [(0.0, 0.0)],
    "two_points": [(0.2, 0.0), (-0.2, 0.0)],
    "nan_point": [(math.nan, 0.1), (0.2, -0.1), (-0.2, -0.1)],
    "inf_point": [(math.inf, 0.1), (0.2, -0.1), (-0.2, -0.1)],
}


@pytest.mark.parametrize("kind", sorted(BAD_FOOTPRINTS))
def test_bad_footprint_messages_are_refused_and_the_footprint_kept(rig, kind):
    footprint_before = rig.costmap.get_robot_footprint()
    rig.bad(PRIVATE + "/footprint", lambda stamp: polygon(BAD_FOOTPRINTS[kind]))
    np.testing.assert_array_equal(rig.costmap.get_robot_footprint(), footprint_before)
    rig.assert_unchanged()
    rig.assert_one_line(r"footprint", r"%s/footprint" % PRIVATE,
                        r"%d points" % len(BAD_FOOTPRINTS[kind]) if len(BAD_FOOTPRINTS[kind]) < 3 else r"finite")


def test_a_good_footprint_message_still_applies(rig):
    rig.host.publish(PRIVATE + "/footprint", polygon([(0.3, 0.2), (-0.3, 0.2), (-0.3, -0.2), (0.3, -0.2)]))
    assert rig.costmap.get_robot_footprint().shape == (4, 2)
    assert rig.costmap.get_robot_footprint()[0, 0] == pytest.approx(0.3)
    rig.assert_silent()


BAD_FOOTPRINT_STRINGS = {
    "unterminated": "[[0.2, 0.1], [0.2, -0.1], [-0.2, 0.0]",
    "letters": "[[a, b], [c, d], [e, f]]",
    "two_points": "[[0.2, 0.1], [-0.2, 0.1]]",
    "triple": "[[0.2, 0.1, 3], [0.2, -0.1], [-0.2, 0.0]]",
    "nan": "[[nan, 0.1], [0.2, -0.1], [-0.2, 0.0]]",
}


BAD_FOOTPRINT_REASONS = {
    "unterminated": r"Error parsing footprint parameter: 'Unterminated vector string\.'",
    "letters": r"Error parsing footprint parameter",
    "two_points": r"at least three points",
    "triple": r"must be pairs of numbers.*3 numbers",
    "nan": r"Error parsing footprint parameter",
}


@pytest.mark.parametrize("kind", sorted(BAD_FOOTPRINT_STRINGS))
def test_broken_footprint_strings_through_reconfigure_keep_the_footprint(rig, kind):
    footprint_before = rig.costmap.get_robot_footprint()
    text = BAD_FOOTPRINT_STRINGS[kind]
    rig.costmap.update_configuration({"footprint": text})
    for _ in range(3):
        assert rig.cycle()
    np.testing.assert_array_equal(rig.costmap.get_robot_footprint(), footprint_before)
    rig.assert_unchanged()
    # the reference's lines, once: the parser's (what is wrong, and for an
    # unparsable string the string itself), then its verdict
    lines = rig.bad_lines()
    assert lines[-1] == "Invalid footprint string from dynamic reconfigure", lines
    assert 2 <= len(lines) <= 3, lines
    assert re.search(BAD_FOOTPRINT_REASONS[kind], " ".join(lines[:-1])), lines
    if kind in ("unterminated", "letters", "nan"):
        assert "Footprint string was '%s'." % text in lines[1]


def test_an_unknown_plugin_type_fails_start_up_naming_it_and_the_known_types():
    from costmap_2d_py.ros.plugin_loader import ClassLoader, PluginError

    params = costmap_params()
    params["plugins"] = params["plugins"] + [{"name": "mystery", "type": "costmap_2d::NoSuchLayer"}]
    host = InMemoryHost(NODE, params={NODE.strip("/"): {"costmap": params}}, now=T0, transforms=_static_tree())
    with pytest.raises(PluginError) as caught:
        Costmap2DROS("costmap", host, plugin_loader=ClassLoader(), update_loop=False)
    text = str(caught.value)
    assert "costmap_2d::NoSuchLayer" in text
    for known in ("costmap_2d::StaticLayer", "costmap_2d::ObstacleLayer", "costmap_2d::InflationLayer"):
        assert known in text


def _static_tree():
    tfs = StaticTransforms()
    tfs.set("map", "base_link", (5.0, 5.0, 0.0))
    return tfs


NON_FINITE_RECONFIGURE = [("robot_radius", math.nan), ("footprint_padding", math.nan),
                          ("footprint_padding", math.inf), ("resolution", math.nan), ("origin_x", math.inf),
                          ("origin_y", -math.inf), ("transform_tolerance", math.nan), ("update_frequency", math.nan)]


@pytest.mark.parametrize("name, value", NON_FINITE_RECONFIGURE)
def test_non_finite_reconfigure_values_are_refused(rig, name, value):
    footprint_before = rig.costmap.get_robot_footprint()
    tolerance_before = rig.costmap.get_transform_tolerance()
    config = rig.costmap.update_configuration({name: value})
    assert math.isfinite(config[name])
    for _ in range(3):
        assert rig.cycle()
    np.testing.assert_array_equal(rig.costmap.get_robot_footprint(), footprint_before)
    assert rig.costmap.get_transform_tolerance() == tolerance_before
    rig.assert_unchanged()
    rig.assert_one_line(r"\b%s = %s\b" % (name, re.escape(repr(value))), r"not a finite number", r"keeping")


# --------------------------------------------------------------------------
# Recovery: is_current


def test_a_stale_sensor_makes_the_costmap_not_current_until_it_resumes_with_one_line_a_second():
    rig = Rig(expected_update_rate=0.5)
    assert rig.costmap.is_current()
    states = []
    for _ in range(20):  # 2 s without /scan, 10 cycles a second
        assert rig.cycle(skip=("/scan",))
        states.append(rig.costmap.is_current())
    assert states[:5] == [True] * 5 and not any(states[6:]), states
    lines = rig.bad_lines()
    assert 1 <= len(lines) <= 2, lines  # throttled to one a second (the reference logs every cycle)
    assert all(re.search(r"The /scan observation buffer has not been updated for \d\.\d\d seconds, and it should "
                         r"be updated every 0\.50 seconds", line) for line in lines)
    assert rig.cycle()
    assert rig.costmap.is_current()
    rig.assert_unchanged()


def test_the_costmap_is_not_current_while_the_robot_pose_is_missing():
    rig = Rig()
    assert rig.costmap.is_current()
    rig.transforms.latest = rig.now() - 1.0
    assert not rig.cycle()
    assert not rig.costmap.is_current()
    rig.transforms.latest = None
    assert rig.cycle()
    assert rig.costmap.is_current()
    rig.assert_unchanged()


def test_publishing_goes_on_when_time_jumps_back():
    rig = Rig()
    rig.costmap.publisher.costmap_pub.get_num_connections = lambda: 1
    published = rig.costmap.publisher.costmap_update_pub.messages
    assert rig.cycle() and rig.costmap.publish_step()
    count = len(published) + len(rig.costmap.publisher.costmap_pub.messages)
    rig.host.set_time(T0 - 30.0)  # a bag played again from its start
    assert rig.cycle()
    assert rig.costmap.publish_step(), "no publication for 30 s after the jump"
    assert len(published) + len(rig.costmap.publisher.costmap_pub.messages) == count + 1
    rig.host.advance(0.05)
    assert not rig.costmap.publish_step()  # and then at the publish rate again (10 Hz: 0.05 s is not past)
    rig.host.advance(0.1)
    assert rig.costmap.publish_step()


def test_a_subscriber_before_the_costmap_has_a_size_gets_no_empty_grid():
    from costmap_2d_py.costmap_2d import Costmap2D
    from costmap_2d_py.ros.publisher import Costmap2DPublisher

    host = InMemoryHost("/node")
    publisher = Costmap2DPublisher(host, Costmap2D(), "map")
    sent = []
    assert publisher.on_new_subscription(sent.append) is None
    assert sent == []
