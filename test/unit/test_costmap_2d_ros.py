"""Unit tests of Costmap2DROS (and its reconfigure helpers) on an InMemoryHost: no ROS.

The footprint cases are costmap_2d's test/footprint_tests.cpp (same
parameters, same expectations); the rest pins the reference's
Costmap2DROS behaviour point by point: getRobotPose's tolerance and error
texts, the strict publish cycle, reconfigureCB's resize / padding /
footprint rules, the plugin names, the stop/pause life cycle.
"""

import math
import os
import threading
import time
from types import SimpleNamespace as NS

import numpy as np
import pytest

from costmap_2d_py import cost_values
from costmap_2d_py import footprint as footprint_module
from costmap_2d_py.host import (
    ConnectivityException,
    ExtrapolationException,
    InMemoryHost,
    LookupException,
    StaticTransforms,
    Transform,
    quaternion_to_matrix,
    yaw_to_quaternion,
)
from costmap_2d_py.layer import Layer
from costmap_2d_py.layers.inflation_layer import InflationLayer
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
from costmap_2d_py.layers.static_layer import StaticLayer
from costmap_2d_py.observation import Observation
from costmap_2d_py.ros import reconfigure
from costmap_2d_py.host import Host, matrix_to_quaternion, quaternion_to_yaw
from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS, duration_ns
from costmap_2d_py.ros.plugin_loader import ClassLoader, PluginError

import interleave
from costmap_test_helpers import ten_by_ten_map
from interleave import PausePoint, WatchedRLock

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
F32 = lambda v: float(np.float32(v))  # noqa: E731  a double stored in a C++ float


# --------------------------------------------------------------------------
# Helpers


class RecordingLayer(Layer):
    """A layer that records what Costmap2DROS does to it."""

    instances = []

    def __init__(self):
        super().__init__()
        self.calls = []
        self.footprint_changes = 0
        RecordingLayer.instances.append(self)

    def on_initialize(self):
        self.enabled = True
        self.current = True
        self.calls.append("initialize")

    def activate(self):
        self.calls.append("activate")

    def deactivate(self):
        self.calls.append("deactivate")

    def reset(self):
        self.calls.append("reset")

    def on_footprint_changed(self):
        self.footprint_changes += 1

    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        self.calls.append(("bounds", robot_x, robot_y, robot_yaw))
        return min(min_x, robot_x), min(min_y, robot_y), max(max_x, robot_x), max(max_y, robot_y)


class SlowLayer(RecordingLayer):
    """Each cycle takes 0.5 s of the host's (hand-stepped) clock."""

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        self.host.advance(0.5)


class LockingLayer(RecordingLayer):
    """Locks the master size, as a static layer does when its map arrives."""

    def on_initialize(self):
        super().on_initialize()
        self.layered_costmap.resize_map(20, 30, 0.1, -1.0, -2.0, size_locked=True)


class FakeLoader:
    """A plugin loader for tests: type string -> class."""

    def __init__(self, **classes):
        self.classes = dict(classes)

    def create_instance(self, lookup_name):
        return self.classes[lookup_name]()


def make_host(costmap_params, now=1000.0, transforms=None):
    host = InMemoryHost("/costmap_node", params={"costmap_node": {"costmap": costmap_params}}, now=now,
                        transforms=transforms)
    if transforms is None:
        host.transforms.set("map", "base_link", (1.0, 2.0, 0.0), yaw=0.3)
    return host


def make_costmap(costmap_params, name="costmap", loader=None, now=1000.0, transforms=None, **kwargs):
    host = make_host(costmap_params, now=now, transforms=transforms)
    if name != "costmap":
        host = InMemoryHost("/costmap_node", params=host.params, now=now, transforms=host.transforms)
    loader = loader if loader is not None else FakeLoader(recording=RecordingLayer)
    kwargs.setdefault("wait_for_transform", True)
    return Costmap2DROS(name, host, plugin_loader=loader, **kwargs), host


# --------------------------------------------------------------------------
# footprint_tests.cpp (params as footprint_tests.launch sets them)


def footprint_node():
    params = {
        "unpadded": {"string": {"footprint_padding": 0},
                     "footprint": "[[1, 1], [-1, 1], [-1, -1]]"},
        "padded": {"string": {"footprint_padding": 0.5},
                   "footprint": "[[1, 1], [-1, 1], [-1, -1]]"},
        "radius": {"sub": {"footprint_padding": 0}, "robot_radius": 10},
        "xmlrpc": {"footprint_padding": 0,
                   "footprint": [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]]},
        "xmlrpc_fail": {"footprint_padding": 0,
                        "footprint": [[0.1, 0.1], [-0.1, 0.1, 77.0], [-0.1, -0.1], [0.1, -0.1]]},
        "same_level": {"footprint_padding": 0, "footprint": "[[1, 2], [3, 4], [5, 6]]"},
        "empty": {"empty": 0},
    }
    host = InMemoryHost("/footprint_tests", params={"footprint_tests": params}, now=5.0)
    host.transforms.set("map", "base_link", (0.0, 0.0, 0.0))
    return host


def footprint_costmap(name):
    # No plugins: only the footprint handling is under test here (the
    # rostest footprint_tests.test runs the same cases with the reference's
    # pre-Hydro plugin set).
    host = footprint_node()
    host.set_param(name + "/plugins", [])
    return Costmap2DROS(name, host, plugin_loader=FakeLoader())


def test_unpadded_footprint_from_string_param():
    footprint = footprint_costmap("unpadded/string").get_robot_footprint()
    assert footprint.tolist() == [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]]


def test_padded_footprint_from_string_param():
    footprint = footprint_costmap("padded/string").get_robot_footprint()
    assert footprint.tolist() == [[1.5, 1.5], [-1.5, 1.5], [-1.5, -1.5]]


def test_radius_param():
    footprint = footprint_costmap("radius/sub").get_robot_footprint()
    assert footprint.shape == (16, 2)
    assert footprint[0].tolist() == [10.0, 0.0]
    assert footprint[4, 0] == pytest.approx(0.0, abs=1e-4)
    assert footprint[4, 1] == pytest.approx(10.0, abs=1e-4)


def test_footprint_from_xmlrpc_param():
    footprint = footprint_costmap("xmlrpc").get_robot_footprint()
    assert footprint.shape == (4, 2)
    np.testing.assert_allclose(footprint, [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]], atol=1e-4)
    # written back as a string and parsed again, as float: the reference's exact values
    assert footprint[0, 0] == F32(0.1)


def test_footprint_from_same_level_param():
    footprint = footprint_costmap("same_level").get_robot_footprint()
    assert footprint.tolist() == [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]


def test_footprint_from_xmlrpc_param_failure():
    with pytest.raises(ValueError):
        footprint_costmap("xmlrpc_fail")


def test_footprint_empty():
    footprint = footprint_costmap("empty").get_robot_footprint()
    # no footprint, no radius: Costmap2D.cfg's 0.46 m radius plus 0.01 padding
    assert footprint.shape == (16, 2)
    assert footprint[0, 0] == pytest.approx(0.47, abs=1e-4)
    assert footprint[0, 1] == pytest.approx(0.0, abs=1e-4)


def test_padding_is_applied_in_float_precision():
    # footprint_padding_ is a float member in the reference: 0.01 pads by 0.01f
    cm, _ = make_costmap({"plugins": [], "footprint": "[[0.5, 0.25], [-0.5, 0.25], [-0.5, -0.25]]",
                          "footprint_padding": 0.01})
    unpadded = cm.get_unpadded_robot_footprint()
    padded = cm.get_robot_footprint()
    assert unpadded[0].tolist() == [0.5, 0.25]
    assert padded[0].tolist() == [0.5 + F32(0.01), 0.25 + F32(0.01)]
    assert padded[0, 0] != 0.51
    np.testing.assert_array_equal(cm.get_layered_costmap().get_footprint(), padded)


def test_footprint_param_written_back_as_string():
    _, host = make_costmap({"plugins": [], "footprint": [[0.325, 0.325], [-0.325, 0.325], [0.46, 0.0]]})
    assert host.get_param("costmap/footprint") == "[[0.325,0.325],[-0.325,0.325],[0.46,0]]"


# --------------------------------------------------------------------------
# Construction: frames, plugins, topics


def test_defaults_and_plugin_names():
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "first", "type": "recording"},
                                         {"name": "second", "type": "recording"}]})
    assert cm.get_global_frame_id() == "map"
    assert cm.get_base_frame_id() == "base_link"
    layered = cm.get_layered_costmap()
    assert not layered.is_rolling()
    assert layered.get_costmap().get_default_value() == cost_values.FREE_SPACE
    first, second = layered.get_plugins()
    assert [first.name, second.name] == ["costmap/first", "costmap/second"]
    assert first.host.namespace == "/costmap_node/costmap/first"
    assert first.global_host.namespace == "/"
    assert ('info', 'costmap: Using plugin "first"') in host.logs
    # Costmap2D.cfg defaults: 10 m x 10 m at 0.05 m, origin (0, 0)
    grid = layered.get_costmap()
    assert (grid.size_x, grid.size_y, grid.resolution, grid.origin_x, grid.origin_y) == (200, 200, 0.05, 0.0, 0.0)
    assert cm.get_transform_tolerance() == 0.3
    assert cm.publish_cycle_ns == -1000000000  # publish_frequency 0: never


def test_track_unknown_and_rolling():
    cm, _ = make_costmap({"plugins": [], "rolling_window": True, "track_unknown_space": True,
                          "global_frame": "odom", "robot_base_frame": "base_footprint"},
                         transforms=_tree(("odom", "base_footprint", (0.0, 0.0, 0.0), 0.0)))
    layered = cm.get_layered_costmap()
    assert layered.is_rolling()
    assert layered.get_costmap().get_default_value() == cost_values.NO_INFORMATION
    assert layered.get_global_frame_id() == "odom"


def _tree(*edges):
    tree = StaticTransforms()
    for parent, child, xyz, yaw in edges:
        tree.set(parent, child, xyz, yaw=yaw)
    return tree


def test_unknown_plugin_type_lists_known_types():
    loader = ClassLoader(use_ros=False)
    with pytest.raises(PluginError) as info:
        make_costmap({"plugins": [{"name": "x", "type": "costmap_2d::NoSuchLayer"}]}, loader=loader)
    assert "costmap_2d::NoSuchLayer" in str(info.value)
    assert "costmap_2d::InflationLayer" in str(info.value)


def test_pre_hydro_parameters_are_migrated_before_the_plugins_load():
    loader = FakeLoader(**{"costmap_2d::StaticLayer": RecordingLayer, "costmap_2d::ObstacleLayer": RecordingLayer,
                           "costmap_2d::InflationLayer": RecordingLayer})
    cm, host = make_costmap({"static_map": True, "map_type": "costmap", "inflation_radius": 0.7,
                             "observation_sources": "scan", "scan": {"data_type": "LaserScan"},
                             "obstacle_range": 2.0}, loader=loader)
    assert host.get_param("costmap/plugins") == [
        {"name": "static_layer", "type": "costmap_2d::StaticLayer"},
        {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
        {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"},
    ]
    assert host.get_param("costmap/inflation_layer/inflation_radius") == 0.7
    assert not host.has_param("costmap/inflation_radius")
    assert host.get_param("costmap/obstacle_layer/scan") == {"data_type": "LaserScan"}
    assert host.get_param("costmap/obstacle_layer/obstacle_range") == 2.0
    assert [p.name for p in cm.get_layered_costmap().get_plugins()] == [
        "costmap/static_layer", "costmap/obstacle_layer", "costmap/inflation_layer"]
    assert ("warn", 'costmap: Parameter "plugins" not provided, loading pre-Hydro parameters') in host.logs


def test_wait_for_transform_warns_every_five_seconds_until_it_arrives():
    class LateTransforms(StaticTransforms):
        def __init__(self, host_ref):
            super().__init__()
            self.host_ref = host_ref
            self.calls = 0

        def lookup_transform(self, target, source, stamp):
            self.calls += 1
            host = self.host_ref[0]
            host.advance(1.0)  # each failed wait costs a second of the clock
            if self.calls < 14:
                raise LookupException('"map" passed to lookupTransform argument target_frame does not exist. ')
            return Transform.identity(host.now(), "map")

    ref = []
    transforms = LateTransforms(ref)
    host = make_host({"plugins": []}, now=100.0, transforms=transforms)
    ref.append(host)
    Costmap2DROS("costmap", host, plugin_loader=FakeLoader())
    warnings = [t for lvl, t in host.logs if lvl == "warn" and t.startswith("Timed out waiting")]
    # failures at t = 101 .. 113; a warning when more than 5 s passed since the
    # last one (or the start, t = 100): at 106 and 112
    assert len(warnings) == 2
    assert warnings[0] == ("Timed out waiting for transform from base_link to map to become available before "
                           "running costmap, tf error: \"map\" passed to lookupTransform argument target_frame "
                           "does not exist. ")


# --------------------------------------------------------------------------
# getRobotPose


class ScriptedTransforms:
    """Transforms whose latest stamp and failures a test sets."""

    def __init__(self, latest_stamp, error=None, xyz=(1.0, 2.0, 0.0), yaw=0.3):
        self.latest_stamp = latest_stamp
        self.error = error
        self.xyz = xyz
        self.yaw = yaw
        self.requests = []

    def lookup_transform(self, target, source, stamp):
        self.requests.append(stamp)
        if self.error is not None:
            raise self.error
        if stamp != 0.0 and stamp > self.latest_stamp:
            raise ExtrapolationException("Lookup would require extrapolation into the future.")
        when = self.latest_stamp if stamp == 0.0 else stamp
        return Transform.from_quaternion(self.xyz, yaw_to_quaternion(self.yaw), when, target, source)


def test_get_robot_pose_uses_now_when_possible_else_latest():
    transforms = ScriptedTransforms(latest_stamp=1000.0)
    cm, host = make_costmap({"plugins": []}, transforms=transforms)
    x, y, yaw, stamp = cm.get_robot_pose()
    assert (x, y, stamp) == (1.0, 2.0, 1000.0)
    assert yaw == pytest.approx(0.3, abs=1e-12)
    host.set_time(1000.25)  # no transform at now, the latest is 0.25 s old: within 0.3
    transforms.requests.clear()
    assert cm.get_robot_pose()[3] == 1000.0
    assert transforms.requests == [1000.25, 0.0]


def test_get_robot_pose_transform_timeout():
    transforms = ScriptedTransforms(latest_stamp=1000.0)
    cm, host = make_costmap({"plugins": [], "transform_tolerance": 0.5}, transforms=transforms)
    host.set_time(1000.5)
    assert cm.get_robot_pose() is not None  # exactly the tolerance: still fine (strict >)
    host.set_time(1000.75)
    assert cm.get_robot_pose() is None
    assert host.logs[-1] == ("warn", "Costmap2DROS transform timeout. Current time: 1000.7500, global_pose stamp: "
                                     "1000.0000, tolerance: 0.5000")
    assert cm.update_map() is False


@pytest.mark.parametrize("error, text", [
    (LookupException("no frame"), "No Transform available Error looking up robot pose: no frame\n"),
    (ConnectivityException("two trees"), "Connectivity Error looking up robot pose: two trees\n"),
    (ExtrapolationException("too old"), "Extrapolation Error looking up robot pose: too old\n"),
])
def test_get_robot_pose_error_texts_are_throttled(error, text):
    transforms = ScriptedTransforms(latest_stamp=1000.0)
    cm, host = make_costmap({"plugins": []}, transforms=transforms)
    transforms.error = error
    for _ in range(3):
        assert cm.get_robot_pose() is None
        host.advance(0.4)
    # 0.0, 0.4, 0.8: one line; at 1.2 s another
    assert [t for _, t in host.logs].count(text) == 1
    assert cm.get_robot_pose() is None
    assert ("error", text) in host.logs and [t for _, t in host.logs].count(text) == 2


class _OneTransformHost(Host):
    """A host whose every lookup gives one Transform: Host.lookup_pose_2d's own arithmetic."""

    def __init__(self, transform):
        super().__init__("/")
        self.transform = transform

    def lookup_transform(self, target_frame, source_frame, stamp, timeout=0.0):
        return self.transform


def pose_from_transform(transform):
    x, y, yaw, stamp = _OneTransformHost(transform).lookup_pose_2d("map", "base_link", 0.0)
    assert stamp == transform.stamp
    return x, y, yaw


def test_yaw_follows_tf2_get_rotation_and_get_yaw():
    # gimbal lock (pitch 90 deg): tf2::getYaw's special branch
    half = math.sqrt(0.5)
    assert quaternion_to_yaw(0.0, half, 0.0, half) == 2 * math.atan2(half, 0.0)
    # the pose of a transform: the quaternion is rebuilt from the matrix first
    q = (0.01, -0.02, math.sin(1.1), math.cos(1.1))
    transform = Transform.from_quaternion((3.0, 4.0, 5.0), q)
    x, y, yaw = pose_from_transform(transform)
    m = quaternion_to_matrix(q)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    assert trace < 0.0  # the non-trace branch of getRotation
    assert (x, y) == (3.0, 4.0)
    assert yaw == pytest.approx(2.2, abs=0.05)


# --------------------------------------------------------------------------
# The cycle: updateMap, footprint, publishing


def test_update_map_publishes_the_oriented_padded_footprint_stamped_now():
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}],
                             "footprint": "[[0.5, 0.25], [-0.5, 0.25], [-0.5, -0.25]]"})
    host.set_time(1000.2)
    assert cm.update_map() is True
    layer = RecordingLayer.instances[-1]
    bounds_call = [c for c in layer.calls if isinstance(c, tuple)][-1]
    assert bounds_call[1:3] == (1.0, 2.0)
    msg = host.publication("/costmap_node/costmap/footprint").messages[-1]
    assert msg.header.stamp == 1000.2 and msg.header.frame_id == "map"
    padded = cm.get_robot_footprint()
    yaw = bounds_call[3]
    expected = np.empty((3, 2), dtype=np.float32)
    expected[:, 0] = 1.0 + (padded[:, 0] * math.cos(yaw) - padded[:, 1] * math.sin(yaw))
    expected[:, 1] = 2.0 + (padded[:, 0] * math.sin(yaw) + padded[:, 1] * math.cos(yaw))
    assert [(p.x, p.y, p.z) for p in msg.polygon.points] == [(float(a), float(b), 0.0) for a, b in expected]
    np.testing.assert_array_equal(cm.get_oriented_footprint().astype(np.float32), expected)


def test_publish_cycle_is_strict():
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}],
                             "update_frequency": 5.0, "publish_frequency": 5.0})
    grids = []
    host.subscribe("costmap/costmap", "nav_msgs/OccupancyGrid", grids.append)
    published = []
    for k in range(6):
        host.set_time(1000.0 + 0.2 * k)
        cm.update_map()
        published.append(cm.publish_step())
    # last + 0.2 < now is false when the cycle is exactly 0.2 s later
    assert published == [True, False, True, False, True, False]
    assert cm.publish_cycle_ns == 200000000
    assert len(grids) >= 1 and grids[0].info.width == 200


def test_publish_frequency_zero_never_publishes():
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}]})
    host.subscribe("costmap/costmap", "nav_msgs/OccupancyGrid", lambda m: None)
    host.set_time(2000.0)
    cm.update_map()
    assert cm.publish_step() is False


def test_duration_ns_matches_ros_duration():
    assert duration_ns(1 / 3.0) == 333333333
    assert duration_ns(0.1) == 100000000
    assert duration_ns(-1.0) == -1000000000


# --------------------------------------------------------------------------
# reconfigureCB


def test_reconfigure_resizes_with_unsigned_truncation():
    cm, _ = make_costmap({"plugins": [], "width": 7, "height": 3, "resolution": 0.07, "origin_x": -1.5})
    grid = cm.get_costmap()
    # 7 / 0.07 = 99.99999999999999 -> 99 cells, as (unsigned int) does
    assert (grid.size_x, grid.size_y) == (99, int(3 / 0.07))
    assert grid.origin_x == -1.5
    cm.update_configuration({"width": 4, "resolution": 0.1})
    assert (cm.get_costmap().size_x, cm.get_costmap().resolution) == (40, 0.1)


def test_reconfigure_reads_parameters_as_roscpp():
    cm, host = make_costmap({"plugins": [], "width": 6.0, "height": 2.5, "resolution": 1,
                             "transform_tolerance": 20.0, "footprint": 7})
    grid = cm.get_costmap()
    # a double for an int field is rounded (2.5 -> 3), an int for a double widened,
    # out-of-range values clamped, a wrong type keeps the default
    assert (grid.size_x, grid.size_y, grid.resolution) == (6, 3, 1.0)
    assert cm.get_transform_tolerance() == 10.0
    assert host.get_param("costmap/width") == 6 and isinstance(host.get_param("costmap/width"), int)
    assert host.get_param("costmap/height") == 3
    assert host.get_param("costmap/resolution") == 1.0


def test_size_locked_costmap_is_not_resized():
    cm, _ = make_costmap({"plugins": [{"name": "lock", "type": "locking"}], "width": 3},
                         loader=FakeLoader(locking=LockingLayer))
    grid = cm.get_costmap()
    assert (grid.size_x, grid.size_y, grid.resolution, grid.origin_x) == (20, 30, 0.1, -1.0)
    cm.update_configuration({"width": 5})
    assert cm.get_costmap().size_x == 20


def test_reconfigure_footprint_rules():
    cm, host = make_costmap({"plugins": [], "footprint": "[[1, 1], [-1, 1], [-1, -1]]",
                             "footprint_padding": 0.0})
    assert cm.get_robot_footprint().tolist() == [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]]
    # a footprint from the topic survives a reconfigure of another field
    host.publish("costmap/footprint", NS(points=[NS(x=2.0, y=0.0, z=0.0), NS(x=0.0, y=2.0, z=0.0),
                                                 NS(x=-2.0, y=0.0, z=0.0)]))
    assert cm.get_robot_footprint().tolist() == [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]
    cm.update_configuration({"update_frequency": 2.0})
    assert cm.get_robot_footprint().tolist() == [[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]]
    # a new padding re-pads the current footprint
    cm.update_configuration({"footprint_padding": 0.5})
    assert cm.get_robot_footprint().tolist() == [[2.5, 0.0], [0.0, 2.5], [-2.5, 0.0]]
    # a new footprint string replaces it
    cm.update_configuration({"footprint": "[[3, 3], [-3, 3], [-3, -3]]"})
    assert cm.get_unpadded_robot_footprint().tolist() == [[3.0, 3.0], [-3.0, 3.0], [-3.0, -3.0]]
    # a bad one is refused with the reference's error
    cm.update_configuration({"footprint": "[[1, 2]"})
    assert ("error", "Invalid footprint string from dynamic reconfigure") in host.logs
    assert cm.get_unpadded_robot_footprint().tolist() == [[3.0, 3.0], [-3.0, 3.0], [-3.0, -3.0]]
    # "[]" means: the robot_radius circle
    cm.update_configuration({"footprint": "[]", "robot_radius": 0.2})
    assert cm.get_unpadded_robot_footprint().shape == (16, 2)
    assert cm.get_unpadded_robot_footprint()[0].tolist() == [0.2, 0.0]


def test_stamped_polygon_on_the_footprint_topic_is_ignored():
    cm, host = make_costmap({"plugins": [], "footprint": "[[1, 1], [-1, 1], [-1, -1]]",
                             "footprint_padding": 0.0})
    cm.update_map()  # publishes our own PolygonStamped on the same name
    assert cm.get_unpadded_robot_footprint().tolist() == [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]]
    assert not [t for lvl, t in host.logs if lvl == "error"]


def test_costmap_2d_fields_match_the_cfg_file():
    """COSTMAP_2D_FIELDS (used without ROS) is cfg/Costmap2D.cfg."""
    recorded = []

    class Generator:
        def add(self, name, kind, level, description, default=None, min=None, max=None, edit_method=""):
            recorded.append((name, kind, default, min, max))

        def generate(self, *args):
            return 0

    import sys
    import types

    stub = types.ModuleType("dynamic_reconfigure.parameter_generator_catkin")
    stub.ParameterGenerator = Generator
    for kind in ("double_t", "int_t", "str_t", "bool_t"):
        setattr(stub, kind, kind[:-2])
    saved = {k: sys.modules.get(k) for k in ("dynamic_reconfigure", "dynamic_reconfigure.parameter_generator_catkin")}
    sys.modules["dynamic_reconfigure"] = types.ModuleType("dynamic_reconfigure")
    sys.modules["dynamic_reconfigure.parameter_generator_catkin"] = stub
    try:
        source = open(os.path.join(REPO, "cfg", "Costmap2D.cfg")).read()
        with pytest.raises(SystemExit):
            exec(compile(source, "Costmap2D.cfg", "exec"), {"__name__": "cfg"})
    finally:
        for key, value in saved.items():
            if value is None:
                sys.modules.pop(key, None)
            else:
                sys.modules[key] = value
    limits = {"int": (reconfigure.INT_MIN, reconfigure.INT_MAX), "double": (-reconfigure.INF, reconfigure.INF),
              "str": ("", "")}
    expected = []
    for name, kind, default, low, high in recorded:
        low = limits[kind][0] if low is None else low
        high = limits[kind][1] if high is None else high
        expected.append((name, kind, default, low, high))
    assert [f[:2] for f in reconfigure.COSTMAP_2D_FIELDS] == [e[:2] for e in expected]
    for field, exp in zip(reconfigure.COSTMAP_2D_FIELDS, expected):
        assert field[2] == exp[2] and field[3] == exp[3] and field[4] == exp[4], (field, exp)


def test_coerce_value_follows_roscpp():
    assert reconfigure.coerce_value("int", 2.5, 10) == 3
    assert reconfigure.coerce_value("int", 2.49, 10) == 2
    assert reconfigure.coerce_value("int", -2.2, 10) == -3  # fmod(-2.2, 1) < 0.5: floor
    assert reconfigure.coerce_value("int", True, 10) == 10
    assert reconfigure.coerce_value("double", 3, 0.5) == 3.0
    assert reconfigure.coerce_value("double", "3", 0.5) == 0.5
    assert reconfigure.coerce_value("bool", 1, True) is True
    assert reconfigure.coerce_value("bool", False, True) is False
    assert reconfigure.coerce_value("str", ["a"], "[]") == "[]"


def test_layer_config_names():
    from costmap_2d_py.layers.inflation_layer import InflationLayer
    from costmap_2d_py.layers.static_layer import StaticLayer

    assert reconfigure.layer_config_name(InflationLayer()) == "InflationPlugin"
    assert reconfigure.layer_config_name(StaticLayer()) == "GenericPlugin"
    assert reconfigure.layer_config_name(RecordingLayer()) is None  # nothing to reconfigure


# --------------------------------------------------------------------------
# Life cycle and the loop thread


def test_stop_start_pause_resume_and_reset():
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}]})
    layer = RecordingLayer.instances[-1]
    cm.stop()
    assert cm.is_stopped() and layer.calls[-1] == "deactivate"
    assert cm.update_map() is False
    cm.start()
    assert not cm.is_stopped() and layer.calls[-1] == "activate"
    assert cm.update_map() is True
    cm.pause()
    assert cm.update_map() is False
    cm.resume()
    assert cm.update_map() is True
    grid = cm.get_costmap()
    grid.costmap[:] = 77
    cm.reset_layers()
    assert layer.calls[-1] == "reset"
    assert int(grid.costmap.max()) == cost_values.FREE_SPACE


def test_is_current_follows_the_layers():
    RecordingLayer.instances = []
    cm, _ = make_costmap({"plugins": [{"name": "a", "type": "recording"}, {"name": "b", "type": "recording"}]})
    assert cm.is_current()
    RecordingLayer.instances[-1].current = False
    assert not cm.is_current()


def _wait_for(predicate, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    return False


def test_update_loop_thread_follows_the_host_clock():
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}], "update_frequency": 5.0},
                            update_loop=True)
    try:
        footprints = host.publication("/costmap_node/costmap/footprint").messages
        assert _wait_for(lambda: len(footprints) >= 1)
        time.sleep(0.1)
        assert len(footprints) == 1  # the clock stands still: no second cycle
        host.advance(0.2)
        assert _wait_for(lambda: len(footprints) >= 2)
        assert footprints[-1].header.stamp == pytest.approx(1000.2)
    finally:
        cm.shutdown()
    assert cm._update_thread is None


def test_missed_rate_warning():
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "slow", "type": "slow"}], "update_frequency": 5.0},
                            loader=FakeLoader(slow=SlowLayer), update_loop=True)
    try:
        text = "Map update loop missed its desired rate of 5.0000Hz... the loop actually took 0.5000 seconds"
        assert _wait_for(lambda: ("warn", text) in list(host.logs))
    finally:
        cm.shutdown()


def test_zero_update_frequency_runs_no_loop_and_start_returns():
    """As the reference: update_frequency 0 constructs no loop thread, and
    stop() then start() returns at once instead of waiting for a cycle."""
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}], "update_frequency": 0.0},
                            update_loop=True)
    try:
        assert cm._update_thread is None
        cm.stop()
        done = threading.Event()
        worker = threading.Thread(target=lambda: (cm.start(), done.set()), daemon=True)
        worker.start()
        assert done.wait(2.0), "start() blocked with no update loop to wait for"
        assert host.publication("/costmap_node/costmap/footprint").messages == []
    finally:
        cm.shutdown()


# --------------------------------------------------------------------------
# Races (issue 13.2): each test holds one thread at the critical point and
# lets the conflicting one run; see interleave.py. The locks and their order
# are in costmap_2d_ros.py's module docstring.


def _update_threads(costmap):
    return [t for t in threading.enumerate() if t.name == "%s_map_update" % costmap.name and t.is_alive()]


def test_reconfigure_waiting_on_shutdown_does_not_restart_the_update_loop(monkeypatch):
    """A reconfigure that waits for the configuration lock while shutdown()
    stops the loop must not start the loop again once it gets the lock."""
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "recording"}], "update_frequency": 5.0},
                            update_loop=True)
    assert cm._update_thread is not None
    lock = cm._configuration_lock = WatchedRLock()
    stop_loop = cm._stop_update_loop
    waiting = []

    def stop_with_a_reconfigure_waiting():
        # shutdown() holds the configuration lock here; a reconfigure request arrives
        if not waiting and threading.current_thread() is threading.main_thread():
            request = interleave.start(lambda: cm.update_configuration({"transform_tolerance": 0.5}),
                                       "reconfigure request")
            waiting.append(request)
            assert lock.wait_blocked_or_done(request), "the reconfigure did not wait for shutdown's lock"
        stop_loop()

    monkeypatch.setattr(cm, "_stop_update_loop", stop_with_a_reconfigure_waiting)
    try:
        cm.shutdown()
        waiting[0].finish()
        assert cm._update_thread is None and _update_threads(cm) == [], \
            "the reconfigure restarted the update loop after shutdown"
    finally:
        stop_loop()


def _polygon_message(points):
    return NS(points=[NS(x=float(x), y=float(y), z=0.0) for x, y in points])


def test_footprint_message_during_a_padding_reconfigure_is_kept(monkeypatch):
    """A footprint from the topic that lands while a padding reconfigure
    re-pads the current footprint must not be lost to the old one."""
    RecordingLayer.instances = []
    cm, _ = make_costmap({"plugins": [{"name": "rec", "type": "recording"}], "footprint_padding": 0.0,
                          "footprint": "[[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]"})
    cm._configuration_lock = lock = WatchedRLock()
    new = np.array([[0.5, 0.25], [-0.5, 0.25], [-0.5, -0.25], [0.5, -0.25]])
    padding = F32(0.1)
    pause = PausePoint()
    real_pad = footprint_module.pad_footprint

    def pad(points, amount):
        # the reconfigure has read the footprint it re-pads: hold it here
        if threading.current_thread().name == "padding reconfigure" and amount == padding:
            pause.reached()
        return real_pad(points, amount)

    monkeypatch.setattr(footprint_module, "pad_footprint", pad)
    request = interleave.start(lambda: cm.update_configuration({"footprint_padding": 0.1}), "padding reconfigure")
    pause.wait_arrived(request)
    message = interleave.start(lambda: cm.set_unpadded_robot_footprint_polygon(_polygon_message(new)),
                               "footprint message")
    lock.wait_blocked_or_done(message)
    pause.release()
    request.finish()
    message.finish()

    expected = np.sign(new) * (np.abs(new) + padding)  # every coordinate moved `padding` off the axes
    np.testing.assert_array_equal(cm.get_unpadded_robot_footprint(), new)
    np.testing.assert_array_equal(cm.get_robot_footprint(), expected)
    np.testing.assert_array_equal(cm.get_layered_costmap().get_footprint(), expected)


class FootprintRecordingLayer(RecordingLayer):
    """Keeps the footprint the cost pass of the last cycle saw."""

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        self.cycle_footprint = self.get_footprint().copy()


def test_published_footprint_is_the_one_the_cycle_used(monkeypatch):
    """A footprint message that arrives during an update cycle applies from
    the next cycle on; the cycle publishes the footprint its layers used."""
    RecordingLayer.instances = []
    cm, host = make_costmap({"plugins": [{"name": "rec", "type": "fp"}], "footprint_padding": 0.0,
                             "footprint": "[[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]"},
                            loader=FakeLoader(fp=FootprintRecordingLayer))
    layer = RecordingLayer.instances[-1]
    before = cm.get_robot_footprint()
    master = cm.get_costmap()
    master._access = mutex = WatchedRLock()
    pause = PausePoint()
    real_reset = master.reset_map

    def reset_between_the_passes(*window):
        if threading.current_thread().name == "update cycle":
            pause.reached()
        return real_reset(*window)

    monkeypatch.setattr(master, "reset_map", reset_between_the_passes)
    cycle = interleave.start(cm.update_map, "update cycle")
    pause.wait_arrived(cycle)
    message = interleave.start(
        lambda: cm.set_unpadded_robot_footprint_polygon(_polygon_message([[0.5, 0.25], [-0.5, 0.25], [-0.5, -0.25]])),
        "footprint message")
    mutex.wait_blocked_or_done(message)
    pause.release()
    assert cycle.finish() is True
    message.finish()

    np.testing.assert_array_equal(layer.cycle_footprint, before)
    x, y, yaw, _ = cm.get_robot_pose()
    published = host.publication("/costmap_node/costmap/footprint").messages[-1]
    points = np.array([(p.x, p.y) for p in published.polygon.points], dtype=np.float32)
    np.testing.assert_array_equal(points, footprint_module.transform_footprint_polygon(x, y, yaw, layer.cycle_footprint))


class SnapshotLayer(RecordingLayer):
    """Last in the plugin list: keeps the master grid as each cycle leaves it."""

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        self.snapshot = master_grid.costmap.copy()


def _pause_between_the_passes(monkeypatch, master, thread_name):
    """Hold the thread called `thread_name` where LayeredCostmap.update_map
    has run every bounds pass and not yet reset the window for the cost pass."""
    pause = PausePoint()
    real_reset = master.reset_map

    def reset_map(*window):
        if threading.current_thread().name == thread_name:
            pause.reached()
        return real_reset(*window)

    monkeypatch.setattr(master, "reset_map", reset_map)
    return pause


def test_reset_layers_lands_between_two_update_cycles(monkeypatch):
    """reset_layers() resets the master grid and every layer with no update
    cycle in between: a cycle that starts meanwhile waits, and merges what
    its own bounds pass marked."""
    RecordingLayer.instances = []
    cm, _ = make_costmap({"plugins": [{"name": "obstacles", "type": "obstacle"}, {"name": "probe", "type": "probe"}]},
                         loader=FakeLoader(obstacle=ObstacleLayer, probe=SnapshotLayer))
    obstacles, probe = cm.get_layered_costmap().get_plugins()
    # a point 2 m right of and 2 m above the robot (at (1, 2)): cell (60, 80) of the 0.05 m grid
    obstacles.add_static_observation(Observation((1.0, 2.0, 0.5), [[3.01, 4.01, 0.5]], 10.0, 10.0), True, False)
    master = cm.get_costmap()
    master._access = mutex = WatchedRLock()
    # reset_layers is held once the master grid is reset, before the layers are
    reset_pause = PausePoint()
    real_reset = master.reset_map

    def reset_map(*window):
        real_reset(*window)
        if threading.current_thread().name == "reset_layers":
            reset_pause.reached()

    monkeypatch.setattr(master, "reset_map", reset_map)
    reset = interleave.start(cm.reset_layers, "reset_layers")
    reset_pause.wait_arrived(reset)
    # a cycle starts: it runs its bounds pass (then is held before the cost
    # pass), or it waits for the mutex reset_layers holds
    cycle_pause = PausePoint()
    probe.update_bounds = lambda *args: (cycle_pause.reached(), RecordingLayer.update_bounds(probe, *args))[1]
    cycle = interleave.start(cm.update_map, "update cycle")
    interleave.wait_for_one(held_in_the_cycle=lambda: cycle_pause.arrived,
                            waiting_for_the_mutex=lambda: mutex.is_waiting(cycle))
    reset_pause.release()
    reset.finish()
    cycle_pause.release()
    assert cycle.finish() is True

    assert probe.snapshot[80, 60] == cost_values.LETHAL_OBSTACLE, \
        "the obstacle layer was reset between the bounds and the cost pass"
    assert int(np.count_nonzero(probe.snapshot == cost_values.LETHAL_OBSTACLE)) == 1
    assert obstacles.costmap[80, 60] == cost_values.LETHAL_OBSTACLE


class _LayerServers:
    """Stands in for RosHost.reconfigure_server: the costmap's own cfg is
    served as on an offline host; a layer's callback is kept, to be called
    as the dynamic_reconfigure server's thread calls it."""

    def __init__(self):
        self.callbacks = {}

    def install(self, monkeypatch):
        servers = self

        def reconfigure_server(host, cfg_name, callback):
            if cfg_name == "Costmap2D":
                return reconfigure.ParamReconfigure(reconfigure.COSTMAP_2D_FIELDS, host, callback)
            servers.callbacks[host.namespace.rsplit("/", 1)[-1]] = callback
            return NS(shutdown=lambda: None)

        monkeypatch.setattr(InMemoryHost, "reconfigure_server", reconfigure_server, raising=False)


_OBSTACLE_POINT = Observation((1.0, 2.0, 0.5), [[3.01, 4.01, 0.5]], 10.0, 10.0)


def _layered_costmap_for(kind):
    """(costmap params, loader) of a costmap whose layer `kind` is reconfigured."""
    # the obstacle layer's point and the footprint give every cycle a window
    plugins = {"obstacle": ["obstacles"], "inflation": ["obstacles", "inflation"],
               "static": ["static", "obstacles"]}[kind]
    types = {"obstacles": "obstacle", "inflation": "inflation", "static": "static"}
    params = {"plugins": [{"name": name, "type": types[name]} for name in plugins]}
    return params, FakeLoader(obstacle=ObstacleLayer, inflation=InflationLayer, static=StaticLayer)


def _costmap_with_layer_servers(kind, servers):
    params, loader = _layered_costmap_for(kind)
    host = make_host(params)
    host.publish("/map", ten_by_ten_map(), latch=True)
    cm = Costmap2DROS("costmap", host, plugin_loader=loader)
    for plugin in cm.get_layered_costmap().get_plugins():
        if isinstance(plugin, ObstacleLayer):
            plugin.add_static_observation(_OBSTACLE_POINT, True, False)
    return cm, dict(servers.callbacks)


@pytest.mark.parametrize("kind, layer_name, change", [
    ("obstacle", "obstacles", {"enabled": False}),
    ("inflation", "inflation", {"inflation_radius": 1.0, "cost_scaling_factor": 1.0}),
    ("static", "static", {"enabled": False}),
])
def test_layer_reconfigure_lands_between_two_update_cycles(monkeypatch, kind, layer_name, change):
    """A layer's dynamic_reconfigure request that arrives during an update
    cycle takes effect from the next cycle: the cycle in progress gives the
    grid of the configuration it began with (an undisturbed costmap's)."""
    servers = _LayerServers()
    servers.install(monkeypatch)
    reference, reference_callbacks = _costmap_with_layer_servers(kind, servers)
    cm, callbacks = _costmap_with_layer_servers(kind, servers)
    assert reference.update_map() and cm.update_map()  # a first cycle, undisturbed

    master = cm.get_costmap()
    master._access = mutex = WatchedRLock()
    pause = _pause_between_the_passes(monkeypatch, master, "update cycle")
    cycle = interleave.start(cm.update_map, "update cycle")
    pause.wait_arrived(cycle)
    request = interleave.start(lambda: callbacks[layer_name](dict(change)), "%s reconfigure" % layer_name)
    mutex.wait_blocked_or_done(request)
    pause.release()
    assert cycle.finish() is True
    request.finish()

    assert reference.update_map()
    np.testing.assert_array_equal(master.costmap.astype(int), reference.get_costmap().costmap.astype(int),
                                  err_msg="the %s reconfigure landed inside the update cycle" % layer_name)
    # and the next cycle has the new configuration, as if it had come between the two
    reference_callbacks[layer_name](dict(change))
    assert reference.update_map() and cm.update_map()
    np.testing.assert_array_equal(master.costmap.astype(int), reference.get_costmap().costmap.astype(int))


@pytest.mark.parametrize("call", ["pause", "stop"])
def test_pause_or_stop_during_a_cycle_takes_effect_after_it(monkeypatch, call):
    """pause() / stop() that come during an update cycle land after it: the
    cycle in flight cannot mark the costmap initialized again, so a later
    resume() / start() waits for a cycle of its own, and stop() does not
    deactivate a layer in the middle of a cycle."""
    RecordingLayer.instances = []
    cm, _ = make_costmap({"plugins": [{"name": "rec", "type": "recording"}]})
    layer = RecordingLayer.instances[-1]
    master = cm.get_costmap()
    master._access = mutex = WatchedRLock()
    pause = _pause_between_the_passes(monkeypatch, master, "update cycle")
    cycle = interleave.start(cm.update_map, "update cycle")
    pause.wait_arrived(cycle)
    request = interleave.start(getattr(cm, call), call)
    mutex.wait_blocked_or_done(request)
    calls_in_the_cycle = list(layer.calls)
    pause.release()
    assert cycle.finish() is True
    request.finish()

    assert "deactivate" not in calls_in_the_cycle
    assert cm.initialized is False, "the cycle in flight marked the %sd costmap initialized" % call
    assert cm.update_map() is False


def test_pose_yaw_from_the_quaternion_is_bit_identical_to_the_matrix_round_trip():
    # the float path (no numpy) must give exactly what the (3, 3) matrix gives
    rng = np.random.default_rng(7)
    quaternions = list(rng.normal(size=(300, 4))) + [(0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 0.0),
                                                      (1e-9, 0.0, math.sin(0.5), math.cos(0.5))]
    for q in quaternions:
        lazy = Transform.from_quaternion((1.0, 2.0, 0.0), tuple(q))
        eager = Transform(quaternion_to_matrix(q), (1.0, 2.0, 0.0))
        expected = quaternion_to_yaw(*matrix_to_quaternion(quaternion_to_matrix(q)))
        assert lazy.yaw_as_tf2_pose() == expected
        assert eager.yaw_as_tf2_pose() == expected
        assert pose_from_transform(lazy) == (1.0, 2.0, expected)
        # the matrix, built on first use, is tf2's Matrix3x3(Quaternion)
        assert np.array_equal(lazy.rotation, quaternion_to_matrix(q))
