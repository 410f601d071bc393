"""ObstacleLayer: the reference's obstacle_tests.cpp, plus parameters, sensor callbacks, the
transform wait, raytrace clipping, footprint clearing, combination methods and rolling."""

import collections
import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from costmap_2d_py.cost_values import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.host import ExtrapolationException, StaticTransforms
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
from costmap_2d_py.observation import Observation

from costmap_test_helpers import (
    nav2_raytrace_cells,
    MAX_Z,
    TEN_BY_TEN,
    TestNode,
    add_obstacle_layer,
    add_observation,
    add_static_layer,
    count_values,
    print_map,
)

NODE = "obstacle_tests"
LAYER_NS = "/%s/obstacles" % NODE


# -- the reference's obstacle_tests.cpp -----------------------------------------------------
def test_raytracing():
    # testRaytracing: one point at the sensor's own cell, on top of TenByTen's 20 lethal cells
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, False)
    add_static_layer(layers, node)
    olayer = add_obstacle_layer(layers, node)
    add_observation(olayer, 0.0, 0.0, MAX_Z / 2, 0, 0, MAX_Z / 2)
    layers.update_map(0, 0, 0)
    assert count_values(layers.get_costmap(), LETHAL_OBSTACLE) == 21


def test_raytracing2():
    # testRaytracing2: a ray along the diagonal clears the obstacle layer, not the static map
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, False)
    add_static_layer(layers, node)
    olayer = add_obstacle_layer(layers, node)
    layers.update_map(0, 0, 0)
    obs_before = count_values(layers.get_costmap(), LETHAL_OBSTACLE)
    assert obs_before == 20

    add_observation(olayer, 9.5, 9.5, MAX_Z / 2, 0.5, 0.5, MAX_Z / 2)
    layers.update_map(0, 0, 0)
    obs_after = count_values(layers.get_costmap(), LETHAL_OBSTACLE)
    assert obs_after == obs_before + 1

    for i in range(olayer.get_size_in_cells_y()):
        olayer.set_cost(i, i, LETHAL_OBSTACLE)
    layers.update_map(0, 0, 0)
    with_static = count_values(layers.get_costmap(), LETHAL_OBSTACLE)
    assert with_static == obs_after
    assert count_values(layers.get_costmap(), FREE_SPACE) == 79


def test_wave_interference():
    # testWaveInterference: three points on the diagonal seen from (0, 0)
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, True)
    layers.resize_map(10, 10, 1, 0, 0)
    olayer = add_obstacle_layer(layers, node)
    add_observation(olayer, 3.0, 3.0, MAX_Z)
    add_observation(olayer, 5.0, 5.0, MAX_Z)
    add_observation(olayer, 7.0, 7.0, MAX_Z)
    layers.update_map(0, 0, 0)
    costmap = layers.get_costmap()
    assert count_values(costmap, NO_INFORMATION) == 92
    assert count_values(costmap, LETHAL_OBSTACLE) == 3
    assert count_values(costmap, FREE_SPACE) == 5


def test_z_threshold():
    # testZThreshold: a point above max_obstacle_height (2.0) is not marked
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, True)
    layers.resize_map(10, 10, 1, 0, 0)
    olayer = add_obstacle_layer(layers, node)
    add_observation(olayer, 0.0, 5.0, 0.4)
    add_observation(olayer, 1.0, 5.0, 2.2)
    layers.update_map(0, 0, 0)
    assert count_values(layers.get_costmap(), LETHAL_OBSTACLE) == 1


def test_dynamic_obstacles():
    # testDynamicObstacles: the same point three times is one new obstacle
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, False)
    add_static_layer(layers, node)
    olayer = add_obstacle_layer(layers, node)
    add_observation(olayer, 0.0, 0.0)
    add_observation(olayer, 0.0, 0.0)
    add_observation(olayer, 0.0, 0.0)
    layers.update_map(0, 0, 0)
    costmap = layers.get_costmap()
    assert count_values(costmap, LETHAL_OBSTACLE) == 21
    assert count_values(costmap, LETHAL_OBSTACLE) == 21


def test_multiple_additions():
    # testMultipleAdditions: a point on a static obstacle adds nothing
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, False)
    add_static_layer(layers, node)
    olayer = add_obstacle_layer(layers, node)
    add_observation(olayer, 9.5, 0.0)
    layers.update_map(0, 0, 0)
    assert count_values(layers.get_costmap(), LETHAL_OBSTACLE) == 20


def test_static_map_is_ten_by_ten():
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, False)
    add_static_layer(layers, node)
    add_obstacle_layer(layers, node)
    layers.update_map(0, 0, 0)
    assert np.array_equal(layers.get_costmap().costmap, TEN_BY_TEN)
    assert print_map(layers.get_costmap()).splitlines()[1] == "   0   0   0   0   0   0   0 254 254 254"


# -- helpers for the message-path tests ------------------------------------------------------
class ClockedTransforms:
    """Fixed transforms known only up to `latest` seconds, like a tf buffer that
    has heard nothing newer (later stamps raise ExtrapolationException)."""

    def __init__(self, static, latest):
        self.static = static
        self.latest = latest

    def lookup_transform(self, target_frame, source_frame, stamp):
        stamp = float(stamp)  # stamps come as float seconds or exact Time-likes
        if stamp > self.latest:
            raise ExtrapolationException("Lookup would require extrapolation into the future (%.3f > %.3f)"
                                         % (stamp, self.latest))
        return self.static.lookup_transform(target_frame, source_frame, stamp)


def robot_transforms(x=1.0, y=2.0, yaw=0.3):
    tfs = StaticTransforms()
    tfs.set("odom", "base_link", (x, y, 0.0), yaw=yaw)
    tfs.set("base_link", "base_laser", (0.2, 0.0, 0.15))
    tfs.set("base_link", "camera", (0.1, 0.0, 0.5))
    return tfs


def make_sensor_layer(sources, params=None, transforms=None, now=10.0, track_unknown=True, rolling=False,
                      size=(200, 200), resolution=0.05, origin=(-5.0, -5.0)):
    """An ObstacleLayer "obstacles" in an "odom" costmap, sources = {name: params}."""
    node = TestNode(NODE)
    node.root.transforms = transforms if transforms is not None else robot_transforms()
    node.root.set_time(now)
    node.set_param(LAYER_NS + "/observation_sources", " ".join(sources))
    for name, source_params in sources.items():
        for key, value in source_params.items():
            node.set_param("%s/%s/%s" % (LAYER_NS, name, key), value)
    for key, value in (params or {}).items():
        node.set_param(LAYER_NS + "/" + key, value)
    layers = LayeredCostmap("odom", rolling, track_unknown)
    layers.resize_map(size[0], size[1], resolution, origin[0], origin[1])
    olayer = add_obstacle_layer(layers, node)
    return node, layers, olayer


def make_scan(ranges, stamp=10.0, frame="base_laser", angle_min=-0.1, angle_increment=0.1, range_max=6.0,
              range_min=0.05, time_increment=0.0):
    n = len(ranges)
    return NS(header=NS(frame_id=frame, stamp=stamp, seq=0), angle_min=angle_min,
              angle_max=angle_min + (n - 1) * angle_increment, angle_increment=angle_increment,
              time_increment=time_increment, scan_time=0.1, range_min=range_min, range_max=range_max,
              ranges=list(ranges), intensities=[])


def make_cloud2(points, stamp=10.0, frame="camera", fields=("x", "y", "z")):
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    return NS(header=NS(frame_id=frame, stamp=stamp, seq=0), height=1, width=pts.shape[0],
              fields=[NS(name=name, offset=4 * k, datatype=7, count=1) for k, name in enumerate(fields)],
              is_bigendian=False, point_step=12, row_step=12 * pts.shape[0], is_dense=True,
              data=pts.tobytes())


LASER = {"data_type": "LaserScan", "topic": "/scan", "marking": True, "clearing": True}


def world_cell(costmap, wx, wy):
    cell = costmap.world_to_map(wx, wy)
    assert cell is not None
    return cell


def lethal_cells(costmap):
    ys, xs = np.nonzero(costmap.costmap == LETHAL_OBSTACLE)
    return sorted(zip(xs.tolist(), ys.tolist()))


# -- parameters ------------------------------------------------------------------------------
def test_parameters_defaults_and_searched_ranges():
    node, layers, olayer = make_sensor_layer(
        {"front": dict(LASER, sensor_frame="base_laser", observation_persistence=0.5, expected_update_rate=0.4,
                       min_obstacle_height=0.1, max_obstacle_height=1.5),
         "cloud": {"topic": "points"}},
        params={"obstacle_range": 1.75})
    node.set_param("/%s/raytrace_range" % NODE, 4.5)  # too late for this layer: read at start-up
    front, cloud = olayer.observation_buffers
    assert (front.topic_name, front.sensor_frame, front.global_frame) == ("/scan", "base_laser", "odom")
    assert (front.observation_keep_time, front.expected_update_rate) == (0.5, 0.4)
    assert (front.min_obstacle_height, front.max_obstacle_height) == (0.1, 1.5)
    # obstacle_range found one namespace up (the layer's); raytrace_range falls back to 3.0
    assert (front.obstacle_range, front.raytrace_range) == (1.75, 3.0)
    assert front.tf_tolerance == 0.2
    # "cloud": every default (PointCloud, marking only, 0 / 2 m heights)
    assert (cloud.topic_name, cloud.sensor_frame) == ("points", "")
    assert (cloud.min_obstacle_height, cloud.max_obstacle_height) == (0.0, 2.0)
    assert olayer.marking_buffers == [front, cloud] and olayer.clearing_buffers == [front]
    assert [(e["topic"], e["type"]) for e in olayer.observation_subscribers] == [
        ("/scan", "sensor_msgs/LaserScan"), ("points", "sensor_msgs/PointCloud")]
    assert "    Subscribed to Topics: front cloud" in node.root.messages("info")
    assert (olayer.enabled, olayer.footprint_clearing_enabled, olayer.max_obstacle_height,
            olayer.combination_method) == (True, True, 2.0, 1)
    assert olayer.default_value == NO_INFORMATION and olayer.current

    node2 = TestNode(NODE)
    node2.set_param("/%s/raytrace_range" % NODE, 4.5)
    node2.set_param(LAYER_NS + "/observation_sources", "s")
    node2.set_param(LAYER_NS + "/track_unknown_space", False)
    node2.set_param(LAYER_NS + "/max_obstacle_height", 75.0)  # the cfg clamps it to 50
    node2.set_param(LAYER_NS + "/combination_method", 0)
    layers2 = LayeredCostmap("odom", False, True)
    layers2.resize_map(10, 10, 1.0, 0.0, 0.0)
    olayer2 = add_obstacle_layer(layers2, node2)
    (s,) = olayer2.observation_buffers
    assert (s.obstacle_range, s.raytrace_range) == (2.5, 4.5)
    assert olayer2.default_value == FREE_SPACE and olayer2.costmap.max() == FREE_SPACE
    assert (olayer2.max_obstacle_height, olayer2.combination_method) == (50.0, 0)


def test_unknown_data_type_is_fatal():
    node = TestNode(NODE)
    node.set_param(LAYER_NS + "/observation_sources", "bad")
    node.set_param(LAYER_NS + "/bad/data_type", "Image")
    layers = LayeredCostmap("odom", False, True)
    layers.resize_map(10, 10, 1.0, 0.0, 0.0)
    with pytest.raises(RuntimeError, match="Only topics that use point clouds or laser scans are currently supported"):
        add_obstacle_layer(layers, node)
    assert node.root.messages("fatal") == [
        "Only topics that use point clouds or laser scans are currently supported"]


def test_reconfigure():
    node, layers, olayer = make_sensor_layer({})
    olayer.reconfigure({"enabled": False, "footprint_clearing_enabled": False, "max_obstacle_height": 0.5,
                        "combination_method": 99})
    assert (olayer.enabled, olayer.footprint_clearing_enabled, olayer.max_obstacle_height,
            olayer.combination_method) == (False, False, 0.5, 99)
    olayer.reconfigure({"enabled": True})
    assert olayer.enabled and olayer.max_obstacle_height == 0.5


# -- messages end to end ----------------------------------------------------------------------
def _expected_hit(tfs, frame, x, y, z=0.0):
    tf = tfs.lookup_transform("odom", frame, 0.0)
    return tf.apply([[x, y, z]])[0], tf.translation


def test_laser_scan_marks_and_clears_in_the_global_frame():
    tfs = robot_transforms()
    node, layers, olayer = make_sensor_layer({"laser": LASER}, transforms=tfs)
    scan = make_scan([1.0, 1.5, 2.0])
    assert node.root.publish("/scan", scan) == 1
    layers.update_map(1.0, 2.0, 0.3)
    costmap = layers.get_costmap()

    expected = []
    for i, r in enumerate((1.0, 1.5, 2.0)):
        angle = float(np.float32(-0.1)) + i * float(np.float32(0.1))
        hit, origin = _expected_hit(tfs, "base_laser", r * math.cos(angle), r * math.sin(angle))
        expected.append(world_cell(costmap, hit[0], hit[1]))
    assert lethal_cells(costmap) == sorted(expected)
    # the rays are free up to their last cell, from the sensor's own cell on
    origin_cell = world_cell(costmap, origin[0], origin[1])
    assert costmap.get_cost(*origin_cell) == FREE_SPACE
    ray = costmap.raytrace_line(origin_cell[0], origin_cell[1], expected[2][0], expected[2][1])
    assert [costmap.get_cost(int(x), int(y)) for x, y in ray[:-1]] == [FREE_SPACE] * (len(ray) - 1)
    # everything else is still unknown
    assert count_values(costmap, FREE_SPACE) + 3 + count_values(costmap, NO_INFORMATION) == 200 * 200
    assert count_values(costmap, FREE_SPACE) > 3 * 15
    (obs,) = olayer.observation_buffers[0].get_observations()
    assert obs.origin.tolist() == origin.tolist() and obs.stamp_nsec == 10000000000


def test_laser_scan_with_a_sensor_frame_takes_its_origin():
    tfs = robot_transforms()
    node, layers, olayer = make_sensor_layer({"laser": dict(LASER, sensor_frame="base_link")}, transforms=tfs)
    node.root.publish("/scan", make_scan([1.0]))
    (obs,) = olayer.observation_buffers[0].get_observations()
    assert obs.origin.tolist() == [1.0, 2.0, 0.0]


def test_inf_is_valid_clears_without_marking():
    source = dict(LASER, inf_is_valid=True)
    node, layers, olayer = make_sensor_layer({"laser": source}, size=(300, 300))
    node.root.publish("/scan", make_scan([float("inf")] * 3, range_max=4.0))
    layers.update_map(1.0, 2.0, 0.3)
    costmap = layers.get_costmap()
    (obs,) = olayer.observation_buffers[0].get_observations()
    assert obs.cloud.shape == (3, 3)
    # 3.9999 m away: beyond obstacle_range (2.5) -> no mark; cleared up to raytrace_range
    # (3.0 m = 60 cells along the dominant axis)
    assert count_values(costmap, LETHAL_OBSTACLE) == 0
    x0, y0 = world_cell(costmap, obs.origin[0], obs.origin[1])
    expected = set()
    for px, py, _ in obs.cloud.astype(np.float64):
        x1, y1 = world_cell(costmap, px, py)
        expected |= {(int(x), int(y)) for x, y in costmap.raytrace_line(x0, y0, x1, y1, 60)}
    assert sorted(expected) == sorted(zip(*np.nonzero(costmap.costmap.T == FREE_SPACE)))
    assert 3 * 45 < len(expected) < 3 * 61

    node, layers, olayer = make_sensor_layer({"laser": LASER})
    node.root.publish("/scan", make_scan([float("inf")] * 3, range_max=4.0))
    layers.update_map(1.0, 2.0, 0.3)
    # without inf_is_valid the readings are dropped: an empty observation, no ray at all
    assert olayer.observation_buffers[0].get_observations()[0].cloud.shape == (0, 3)
    assert count_values(layers.get_costmap(), FREE_SPACE) == 0


def test_point_cloud2_and_point_cloud_sources():
    tfs = robot_transforms()
    node, layers, olayer = make_sensor_layer(
        {"depth": {"data_type": "PointCloud2", "topic": "/depth", "min_obstacle_height": 0.1},
         "legacy": {"data_type": "PointCloud", "topic": "/legacy"}}, transforms=tfs)
    # camera at z 0.5: (1, 0, -0.45) is at 0.05 in odom (below min 0.1 -> dropped), (1, 0.5, 0) at 0.5
    node.root.publish("/depth", make_cloud2([[1.0, 0.0, -0.45], [1.0, 0.5, 0.0]]))
    legacy = NS(header=NS(frame_id="camera", stamp=10.0), points=[NS(x=0.5, y=-0.5, z=0.0)], channels=[])
    node.root.publish("/legacy", legacy)
    depth_buffer, legacy_buffer = olayer.observation_buffers
    assert depth_buffer.get_observations()[0].cloud.shape == (1, 3)
    assert legacy_buffer.get_observations()[0].cloud.shape == (1, 3)
    layers.update_map(1.0, 2.0, 0.3)
    costmap = layers.get_costmap()
    hit1, _ = _expected_hit(tfs, "camera", 1.0, 0.5)
    hit2, _ = _expected_hit(tfs, "camera", 0.5, -0.5)
    assert lethal_cells(costmap) == sorted([world_cell(costmap, *hit1[:2]), world_cell(costmap, *hit2[:2])])
    # marking-only sources: nothing is cleared
    assert count_values(costmap, FREE_SPACE) == 0


def test_malformed_messages_are_dropped_with_one_throttled_line():
    node, layers, olayer = make_sensor_layer(
        {"laser": LASER, "depth": {"data_type": "PointCloud2", "topic": "/depth"}})
    node.root.publish("/scan", make_scan([1.0, 2.0], angle_increment=0.0))
    node.root.publish("/scan", make_scan([1.0, 2.0], angle_increment=0.0))
    node.root.publish("/scan", make_scan([1.0, 2.0], time_increment=float("nan")))
    node.root.publish("/depth", make_cloud2([[1.0, 0.0, 0.0]], fields=("x", "y", "intensity")))
    bad = make_cloud2([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    bad.data = bad.data[:20]
    node.root.publish("/depth", bad)
    warnings = node.root.messages("warn")
    assert all(buffer.get_observations() == [] for buffer in olayer.observation_buffers)
    assert len(warnings) == 4, warnings
    assert "source laser" in warnings[0] and "angle_increment = 0.0" in warnings[0]
    assert "source laser" in warnings[1] and "time_increment = nan" in warnings[1]
    assert "source depth" in warnings[2] and "fields = [x,y,intensity]" in warnings[2]
    assert "source depth" in warnings[3] and "data = 20 bytes" in warnings[3]
    # the layer still works
    node.root.publish("/scan", make_scan([1.0, 2.0]))
    layers.update_map(1.0, 2.0, 0.3)
    assert count_values(layers.get_costmap(), LETHAL_OBSTACLE) == 2


def test_empty_frame_id_is_dropped():
    node, layers, olayer = make_sensor_layer({"laser": LASER})
    node.root.publish("/scan", make_scan([1.0], frame=""))
    assert olayer.observation_buffers[0].get_observations() == []
    assert "header.frame_id = '': is empty" in node.root.messages("warn")[0]


# -- the transform wait (tf2_ros::MessageFilter) ------------------------------------------------
def test_scan_waits_for_the_transform_at_stamp_plus_tolerance():
    tfs = ClockedTransforms(robot_transforms(), latest=10.02)
    node, layers, olayer = make_sensor_layer({"laser": LASER}, transforms=tfs, now=10.0)
    buffer = olayer.observation_buffers[0]
    node.root.publish("/scan", make_scan([1.0, 1.5], stamp=10.0))
    # the transform at 10.0 exists, the one at 10.05 not yet
    assert buffer.get_observations() == []

    tfs.latest = 10.06
    node.root.set_time(10.1)
    node.root.publish("/scan", make_scan([1.0, 1.5], stamp=10.1))  # waits too; the first one passes
    (first,) = buffer.get_observations()
    assert first.stamp == 10.0 and buffer.last_updated == 10.1

    tfs.latest = 10.2
    node.root.set_time(10.2)
    layers.update_map(1.0, 2.0, 0.3)  # the bounds pass retries the waiting scan
    (second,) = buffer.get_observations()
    assert second.stamp == 10.1 and buffer.last_updated == 10.2
    assert count_values(layers.get_costmap(), LETHAL_OBSTACLE) == 2


def test_point_cloud_needs_no_tolerance_but_every_target_frame():
    tfs = ClockedTransforms(robot_transforms(), latest=10.0)
    node, layers, olayer = make_sensor_layer(
        {"depth": {"data_type": "PointCloud2", "topic": "/depth", "sensor_frame": "base_link"}}, transforms=tfs)
    node.root.publish("/depth", make_cloud2([[1.0, 0.0, 0.0]], stamp=10.0))
    assert len(olayer.observation_buffers[0].get_observations()) == 1


@pytest.mark.parametrize("generation", [None, 3])
def test_a_message_whose_transform_never_comes_is_dropped(generation):
    # with a host that counts its transforms (3: none comes) as without one
    tfs = ClockedTransforms(robot_transforms(), latest=5.0)
    node, layers, olayer = make_sensor_layer({"laser": LASER}, transforms=tfs, now=10.0)
    olayer.host.transform_generation = lambda: generation
    node.root.publish("/scan", make_scan([1.0], stamp=10.0))
    node.root.set_time(19.0)
    layers.update_map(1.0, 2.0, 0.3)
    assert node.root.messages("warn") == []
    node.root.set_time(20.5)
    layers.update_map(1.0, 2.0, 0.3)
    (text,) = node.root.messages("warn")
    assert "source laser" in text and "header.stamp = 10.000" in text and "base_laser" in text
    assert olayer.observation_subscribers[0]["gate"].queue == collections.deque()
    tfs.latest = 100.0
    layers.update_map(1.0, 2.0, 0.3)
    assert olayer.observation_buffers[0].get_observations() == []


def test_the_wait_queue_holds_fifty_messages():
    tfs = ClockedTransforms(robot_transforms(), latest=0.0)
    node, layers, olayer = make_sensor_layer({"laser": LASER}, transforms=tfs, now=10.0)
    for k in range(52):
        node.root.publish("/scan", make_scan([1.0, 1.5], stamp=10.0 + 0.01 * k))
    gate = olayer.observation_subscribers[0]["gate"]
    assert len(gate.queue) == 50 and gate.queue[0][2] == pytest.approx(10.02)
    assert "wait queue of 50 messages is full" in node.root.messages("warn")[0]


class CountingClockedTransforms(ClockedTransforms):
    def __init__(self, static, latest):
        super().__init__(static, latest)
        self.lookups = 0

    def lookup_transform(self, target_frame, source_frame, stamp):
        self.lookups += 1
        return super().lookup_transform(target_frame, source_frame, stamp)


def test_waiting_messages_are_tried_again_once_a_transform_came():
    # a host that counts its transforms: a message that failed at one count
    # is not asked about again until the count moves
    tfs = CountingClockedTransforms(robot_transforms(), latest=10.02)
    node, layers, olayer = make_sensor_layer({"laser": LASER}, transforms=tfs, now=10.0)
    generation = [7]
    olayer.host.transform_generation = lambda: generation[0]
    buffer = olayer.observation_buffers[0]
    node.root.publish("/scan", make_scan([1.0, 1.5], stamp=10.0))  # 10.05 is not there yet
    asked = tfs.lookups
    assert asked > 0 and buffer.get_observations() == []
    tfs.latest = 10.06  # (the count did not move: for such a host, nothing came)
    layers.update_map(1.0, 2.0, 0.3)
    assert tfs.lookups == asked and buffer.get_observations() == []
    generation[0] += 1  # a transform came
    layers.update_map(1.0, 2.0, 0.3)
    (observation,) = buffer.get_observations()
    assert observation.stamp == 10.0 and tfs.lookups > asked
    assert count_values(layers.get_costmap(), LETHAL_OBSTACLE) == 2


def test_a_new_message_tried_at_another_count_has_the_others_tried_again():
    tfs = CountingClockedTransforms(robot_transforms(), latest=10.02)
    node, layers, olayer = make_sensor_layer({"laser": LASER}, transforms=tfs, now=10.0)
    counts = iter([1, 1, 2])  # the first flush's count, then a transform lands before the second scan is tried
    olayer.host.transform_generation = lambda: next(counts, 2)
    gate = olayer.observation_subscribers[0]["gate"]
    node.root.publish("/scan", make_scan([1.0], stamp=10.0))
    node.root.publish("/scan", make_scan([1.0], stamp=10.01))
    assert len(gate.queue) == 2 and gate._tried_generation is None
    asked = tfs.lookups
    layers.update_map(1.0, 2.0, 0.3)
    assert tfs.lookups > asked  # both tried again, the count notwithstanding


def test_deactivate_stops_and_activate_restarts_the_subscriptions():
    node, layers, olayer = make_sensor_layer({"laser": LASER})
    olayer.deactivate()
    assert node.root.publish("/scan", make_scan([1.0])) == 0
    node.root.set_time(12.0)
    olayer.activate()
    assert olayer.observation_buffers[0].last_updated == 12.0
    assert node.root.publish("/scan", make_scan([1.0, 1.5])) == 1
    layers.update_map(1.0, 2.0, 0.3)
    assert count_values(olayer, LETHAL_OBSTACLE) == 2
    olayer.reset()
    assert count_values(olayer, NO_INFORMATION) == 200 * 200 and olayer.current
    assert node.root.publish("/scan", make_scan([1.0])) == 1


# -- staleness ------------------------------------------------------------------------------------
def test_a_stale_marking_buffer_skips_clearing():
    node, layers, olayer = make_sensor_layer(
        {"laser": dict(LASER, expected_update_rate=0.5)}, now=10.0, size=(10, 10), resolution=1.0, origin=(0, 0))
    # a static clearing-only observation through cells (1, 1) .. (8, 8)
    olayer.add_static_observation(Observation((1.5, 1.5, 0.0), [[8.5, 8.5, 0.0]], 100.0, 100.0), False, True)
    olayer.set_cost(4, 4, LETHAL_OBSTACLE)
    node.root.set_time(11.0)
    layers.update_map(0.0, 0.0, 0.0)
    assert not olayer.current and not layers.is_current()
    assert olayer.get_cost(4, 4) == LETHAL_OBSTACLE  # clearing was not even asked for
    assert node.root.messages("warn") == [
        "The /scan observation buffer has not been updated for 1.00 seconds, and it should be updated every "
        "0.50 seconds."]
    node.root.publish("/scan", make_scan([1.0], stamp=11.0))
    layers.update_map(0.0, 0.0, 0.0)
    assert olayer.current and olayer.get_cost(4, 4) == FREE_SPACE


# -- raytracing -----------------------------------------------------------------------------------
def make_grid_layer(track_unknown=True):
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, track_unknown)
    layers.resize_map(10, 10, 1.0, 0.0, 0.0)
    olayer = add_obstacle_layer(layers, node)
    olayer.costmap[:] = LETHAL_OBSTACLE
    return node, layers, olayer


def free_cells(layer):
    ys, xs = np.nonzero(layer.costmap == FREE_SPACE)
    return sorted(zip(xs.tolist(), ys.tolist()))


def ray_cells(x0, y0, x1, y1, max_length=4294967295):
    grid = Costmap2D(10, 10, 1.0, 0.0, 0.0)
    return sorted({(int(x), int(y)) for x, y in grid.raytrace_line(x0, y0, x1, y1, max_length)})


INIT = (1e30, 1e30, -1e30, -1e30)


@pytest.mark.parametrize("point, end_cell, end_point", [
    # off the high x edge: pulled to 1 mm short of x = 10
    ((25.5, 5.5), (9, 5), (10.0 - 0.001, 5.5 + 0.0 * ((10.0 - 5.5) / 20.0))),
    # off the low x edge
    ((-20.0, 5.5), (0, 5), (0.0, 5.5 + 0.0 * ((0.0 - 5.5) / -25.5))),
    # off the low y edge
    ((5.5, -4.5), (5, 0), (5.5 + 0.0 * ((0.0 - 5.5) / -10.0), 0.0)),
    # off the high x edge, then still off the high y edge: both clips, in that order
    ((25.5, 45.5), (7, 9), (5.5 + 20.0 * ((10.0 - 5.5) / 40.0), 10.0 - 0.001)),
    # off the low x edge and the low y edge
    ((-4.5, -14.5), (2, 0), (5.5 + (-10.0) * ((0.0 - 5.5) / -20.0), 0.0)),
])
def test_raytrace_clips_rays_at_the_map_edges(point, end_cell, end_point):
    node, layers, olayer = make_grid_layer()
    obs = Observation((5.5, 5.5, 0.0), [[point[0], point[1], 0.0]], 100.0, 100.0)
    bounds = olayer.raytrace_freespace(obs, *INIT)
    assert free_cells(olayer) == ray_cells(5, 5, *end_cell)
    assert bounds == (min(5.5, end_point[0]), min(5.5, end_point[1]), max(5.5, end_point[0]), max(5.5, end_point[1]))


def test_raytrace_range_cuts_the_ray_and_the_bounds():
    node, layers, olayer = make_grid_layer()
    obs = Observation((0.5, 5.5, 0.0), [[9.5, 5.5, 0.0]], 100.0, 2.0)
    bounds = olayer.raytrace_freespace(obs, *INIT)
    # cellDistance(2.0) = 2 steps: cells 0, 1, 2 of row 5; the bounds reach 2 m along the ray
    assert free_cells(olayer) == [(0, 5), (1, 5), (2, 5)]
    assert bounds == (0.5, 5.5, 2.5, 5.5)
    # raytrace_range not a whole number of cells: ceil
    node, layers, olayer = make_grid_layer()
    obs = Observation((0.5, 5.5, 0.0), [[9.5, 5.5, 0.0]], 100.0, 2.2)
    olayer.raytrace_freespace(obs, *INIT)
    assert free_cells(olayer) == [(0, 5), (1, 5), (2, 5), (3, 5)]


def test_raytrace_from_an_origin_off_the_map_does_nothing_but_warn():
    node, layers, olayer = make_grid_layer()
    obs = Observation((-0.5, 5.5, 0.0), [[5.5, 5.5, 0.0]], 100.0, 100.0)
    assert olayer.raytrace_freespace(obs, *INIT) == INIT
    assert free_cells(olayer) == []
    assert node.root.messages("warn") == [
        "The origin for the sensor at (-0.50, 5.50) is out of map bounds. So, the costmap cannot raytrace for it."]
    olayer.raytrace_freespace(obs, *INIT)
    assert len(node.root.messages("warn")) == 1  # throttled (1 s)


def test_raytrace_with_an_empty_cloud_touches_the_origin():
    node, layers, olayer = make_grid_layer()
    assert olayer.raytrace_freespace(Observation((2.5, 3.5, 0.0)), *INIT) == (2.5, 3.5, 2.5, 3.5)
    assert free_cells(olayer) == []


def test_update_raytrace_bounds():
    olayer = ObstacleLayer()
    assert olayer.update_raytrace_bounds(0.0, 0.0, 3.0, 4.0, 2.5, *INIT) == (1.5, 2.0, 1.5, 2.0)
    assert olayer.update_raytrace_bounds(1.0, 1.0, 3.0, 1.0, 5.0, *INIT) == (3.0, 1.0, 3.0, 1.0)
    # a ray of length 0 touches its origin (range / 0 = inf, min(1, inf) = 1)
    assert olayer.update_raytrace_bounds(1.0, 1.0, 1.0, 1.0, 5.0, *INIT) == (1.0, 1.0, 1.0, 1.0)


def test_a_point_at_the_sensor_origin_is_traced_and_marked():
    node, layers, olayer = make_grid_layer()
    obs = Observation((4.5, 4.5, 0.0), [[4.5, 4.5, 0.0]], 100.0, 100.0)
    assert olayer.raytrace_freespace(obs, *INIT) == (4.5, 4.5, 4.5, 4.5)
    assert free_cells(olayer) == [(4, 4)]


# -- marking --------------------------------------------------------------------------------------
def test_marking_obstacle_range_is_3d_and_strict():
    node, layers, olayer = make_grid_layer()
    olayer.costmap[:] = FREE_SPACE
    cloud = [[3.5, 0.5, 0.0], [3.0, 0.5, 0.0], [0.5, 2.5, 1.9], [0.5, 3.5, 2.5]]
    bounds = olayer.mark_observations([Observation((0.5, 0.5, 0.0), cloud, 2.5, 3.0)], *INIT)
    # (3.0, 0.5) is exactly 2.5 away: sq_dist >= sq_range -> skipped; (0.5, 2.5, 1.9) is
    # sqrt(4 + 3.61) > 2.5 away; (0.5, 3.5, 2.5) is above max_obstacle_height
    assert lethal_cells(olayer) == []
    cloud = [[2.0, 0.5, 0.0], [0.5, 2.0, 1.0], [0.5, 0.5, 2.0], [-1.0, 0.5, 0.0]]
    bounds = olayer.mark_observations([Observation((0.5, 0.5, 0.0), cloud, 2.5, 3.0)], *INIT)
    # z == max_obstacle_height (2.0) is kept; (-1, 0.5) is off the map
    assert lethal_cells(olayer) == [(0, 0), (0, 2), (2, 0)]
    assert bounds == (0.5, 0.5, 2.0, 2.0)


def test_marking_uses_max_obstacle_height_from_reconfigure():
    node, layers, olayer = make_grid_layer()
    olayer.costmap[:] = FREE_SPACE
    olayer.reconfigure({"max_obstacle_height": 0.5})
    olayer.mark_observations([Observation((0.5, 0.5, 0.0), [[1.5, 0.5, 0.6], [2.5, 0.5, 0.5]], 9.0, 9.0)], *INIT)
    assert lethal_cells(olayer) == [(2, 0)]


# -- footprint, combination, rolling ----------------------------------------------------------------
def test_footprint_clearing():
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, True)
    layers.resize_map(10, 10, 1.0, 0.0, 0.0)
    olayer = add_obstacle_layer(layers, node)
    layers.set_footprint([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    add_observation(olayer, 5.5, 5.5, 0.5, 5.5, 5.5, 0.5)  # an obstacle under the robot
    add_observation(olayer, 8.5, 5.5, 0.5, 5.5, 5.5, 0.5)  # and one beside it
    layers.update_map(5.5, 5.5, 0.0)
    costmap = layers.get_costmap()
    assert lethal_cells(costmap) == [(8, 5)]
    # the footprint's cells (4..6 x 4..6) are free; the bounds held the footprint
    for x in range(4, 7):
        for y in range(4, 7):
            assert costmap.get_cost(x, y) == FREE_SPACE
    assert layers.get_bounds() == (4.5, 4.5, 8.5, 6.5)
    assert olayer.transformed_footprint.tolist() == [[6.5, 6.5], [4.5, 6.5], [4.5, 4.5], [6.5, 4.5]]

    olayer.reconfigure({"footprint_clearing_enabled": False})
    layers.update_map(5.5, 5.5, 0.0)
    assert lethal_cells(layers.get_costmap()) == [(5, 5), (8, 5)]


@pytest.mark.parametrize("method, lethal, free", [(0, 20, 9), (1, 21, 8), (99, 20, 9)])
def test_combination_methods(method, lethal, free):
    node = TestNode(NODE)
    node.set_param(LAYER_NS + "/combination_method", method)
    node.set_param(LAYER_NS + "/track_unknown_space", True)
    layers = LayeredCostmap("frame", False, True)
    add_static_layer(layers, node)
    olayer = add_obstacle_layer(layers, node)
    # the ray (0, 0) .. (9, 9) crosses TenByTen's lethal cell (7, 7)
    add_observation(olayer, 9.5, 9.5, MAX_Z / 2, 0.5, 0.5, MAX_Z / 2)
    layers.update_map(0, 0, 0)
    costmap = layers.get_costmap()
    assert count_values(costmap, LETHAL_OBSTACLE) == lethal
    # Overwrite: the layer's known cells replace the master's, (7, 7) included
    assert costmap.get_cost(7, 7) == (FREE_SPACE if method == 0 else LETHAL_OBSTACLE)
    assert costmap.get_cost(9, 9) == (FREE_SPACE if method == 99 else LETHAL_OBSTACLE)
    assert int(np.count_nonzero(olayer.costmap == FREE_SPACE)) == 9
    assert int(np.count_nonzero(np.diag(costmap.costmap) == FREE_SPACE)) == free


def test_rolling_window_moves_the_layer_grid_with_the_robot():
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", True, True)
    layers.resize_map(10, 10, 1.0, 0.0, 0.0)
    olayer = add_obstacle_layer(layers, node)
    olayer.set_cost(5, 5, LETHAL_OBSTACLE)
    layers.update_map(4.75, 4.75, 0.0)  # origin stays at 4.75 - 4.75 = 0
    assert (olayer.origin_x, olayer.origin_y) == (0.0, 0.0)
    layers.update_map(8.0, 8.0, 0.0)  # new origin 3.25 -> moved by 3 whole cells
    assert (olayer.origin_x, olayer.origin_y) == (3.0, 3.0) == (layers.get_costmap().origin_x,
                                                                layers.get_costmap().origin_y)
    assert lethal_cells(olayer) == [(2, 2)]
    assert olayer.get_cost(9, 9) == NO_INFORMATION


def test_disabled_layer_only_rolls():
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", True, True)
    layers.resize_map(10, 10, 1.0, 0.0, 0.0)
    olayer = add_obstacle_layer(layers, node)
    add_observation(olayer, 5.0, 5.0)
    olayer.reconfigure({"enabled": False})
    assert olayer.update_bounds(8.0, 8.0, 0.0, *INIT) == INIT
    assert olayer.origin_x == 3.0 and lethal_cells(olayer) == []


def test_clear_static_observations():
    node, layers, olayer = make_grid_layer()
    add_observation(olayer, 5.0, 5.0)
    assert len(olayer.get_marking_observations()[1]) == 1
    olayer.clear_static_observations(True, False)
    assert olayer.get_marking_observations() == (True, [])
    assert len(olayer.get_clearing_observations()[1]) == 1
    olayer.clear_static_observations(False, True)
    assert olayer.get_clearing_observations() == (True, [])


def test_extra_bounds_are_used_once():
    node, layers, olayer = make_grid_layer()
    olayer.add_extra_bounds(1.0, 2.0, 3.0, 4.0)
    assert olayer.update_bounds(0.0, 0.0, 0.0, *INIT) == (1.0, 2.0, 3.0, 4.0)
    assert olayer.update_bounds(0.0, 0.0, 0.0, *INIT) == INIT


# -- differential: the kernels against a line-by-line Python transliteration -------------------------
def _reference_raytrace(layer, obs, bounds):
    """raytraceFreespace + updateRaytraceBounds, statement by statement, in Python."""
    min_x, min_y, max_x, max_y = bounds
    ox, oy = float(obs.origin[0]), float(obs.origin[1])
    cell = layer.world_to_map(ox, oy)
    if cell is None:
        return bounds
    origin_x, origin_y = layer.origin_x, layer.origin_y
    map_end_x = origin_x + layer.size_x * layer.resolution
    map_end_y = origin_y + layer.size_y * layer.resolution
    min_x, min_y, max_x, max_y = layer.touch(ox, oy, min_x, min_y, max_x, max_y)
    for px, py, _ in obs.cloud:
        wx, wy = float(px), float(py)
        a, b = wx - ox, wy - oy
        if wx < origin_x:
            t = (origin_x - ox) / a
            wx, wy = origin_x, oy + b * t
        if wy < origin_y:
            t = (origin_y - oy) / b
            wx, wy = ox + a * t, origin_y
        if wx > map_end_x:
            t = (map_end_x - ox) / a
            wx, wy = map_end_x - .001, oy + b * t
        if wy > map_end_y:
            t = (map_end_y - oy) / b
            wx, wy = ox + a * t, map_end_y - .001
        end = layer.world_to_map(wx, wy)
        if end is None:
            continue
        layer.mark_line(cell[0], cell[1], end[0], end[1], FREE_SPACE, layer.cell_distance(obs.raytrace_range))
        min_x, min_y, max_x, max_y = layer.update_raytrace_bounds(ox, oy, wx, wy, obs.raytrace_range,
                                                                  min_x, min_y, max_x, max_y)
    return min_x, min_y, max_x, max_y


def _reference_mark(layer, obs, bounds):
    min_x, min_y, max_x, max_y = bounds
    sq_range = obs.obstacle_range * obs.obstacle_range
    for px, py, pz in obs.cloud:
        px, py, pz = float(px), float(py), float(pz)
        if pz > layer.max_obstacle_height:
            continue
        o = obs.origin
        if (px - o[0]) * (px - o[0]) + (py - o[1]) * (py - o[1]) + (pz - o[2]) * (pz - o[2]) >= sq_range:
            continue
        cell = layer.world_to_map(px, py)
        if cell is None:
            continue
        layer.set_cost(cell[0], cell[1], LETHAL_OBSTACLE)
        min_x, min_y, max_x, max_y = layer.touch(px, py, min_x, min_y, max_x, max_y)
    return min_x, min_y, max_x, max_y


def test_kernels_match_the_reference_loops_on_random_observations():
    rng = np.random.default_rng(2024)
    node = TestNode(NODE)
    layers = LayeredCostmap("frame", False, True)
    layers.resize_map(37, 23, 0.1, -1.3, 0.7)
    olayer = add_obstacle_layer(layers, node)
    oracle = Costmap2D(37, 23, 0.1, -1.3, 0.7, NO_INFORMATION)
    # the transliteration needs the layer's helpers on the oracle grid
    oracle.touch = olayer.touch
    oracle.update_raytrace_bounds = olayer.update_raytrace_bounds
    oracle.max_obstacle_height = olayer.max_obstacle_height
    for trial in range(40):
        grid = rng.choice([FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION], size=(23, 37)).astype(np.uint8)
        olayer.costmap[:] = grid
        oracle.costmap[:] = grid
        origin = (rng.uniform(-1.5, 2.6), rng.uniform(0.5, 3.2), rng.uniform(0.0, 1.0))
        n = 60
        cloud = np.column_stack([rng.uniform(-8, 8, n), rng.uniform(-6, 9, n), rng.uniform(-0.5, 2.5, n)])
        cloud[:5, 0] = [-1.3, 2.4, origin[0], np.nan, 1e30]  # on the edges, at the origin, NaN, far away
        cloud[:5, 1] = [0.7, 3.0, origin[1], 1.0, 2.0]
        obs = Observation(origin, cloud.astype(np.float32), rng.uniform(0.5, 6.0), rng.choice([0.3, 2.0, 100.0]))
        start = tuple(rng.uniform(-2, 2, 2)) + tuple(rng.uniform(-2, 2, 2) + 3)
        got = olayer.mark_observations([obs], *olayer.raytrace_freespace(obs, *start))
        want = _reference_mark(oracle, obs, _reference_raytrace(oracle, obs, start))
        assert got == want, trial
        assert np.array_equal(olayer.costmap, oracle.costmap), trial


def test_no_return_readings_are_kept_and_named_once_a_minute():
    """NaN / inf / out-of-range readings give no point (REP 117, as the
    reference) and one info line per minute per source names them."""
    node, layers, olayer = make_sensor_layer({"laser": LASER})
    scan = [1.0, float("nan"), float("inf"), float("-inf"), 0.01, 6.0, 2.0]
    node.root.publish("/scan", make_scan(scan, range_max=6.0, range_min=0.05))
    node.root.publish("/scan", make_scan(scan, stamp=10.0, range_max=6.0, range_min=0.05))
    (obs,) = olayer.observation_buffers[0].get_observations()
    assert obs.cloud.shape == (2, 3)  # the 1.0 and 2.0 m readings
    notes = [text for level, text in node.root.logs if level == "info" and "give no point" in text]
    assert notes == [
        "%s: source laser: 5 of 7 LaserScan ranges give no point (NaN 1, +inf 1, -inf 1, below range_min 1, "
        "at or above range_max 1); they neither mark nor clear" % olayer.name
    ]


def test_no_return_readings_are_counted_only_when_the_line_is_due(monkeypatch):
    """The count (a pass over the ranges) is made only when the once-a-minute
    line could be written; a scan with nothing to say leaves the minute open."""
    from costmap_2d_py.layers import obstacle_layer

    counted = []
    real_count = obstacle_layer._kernels.count_no_return
    monkeypatch.setattr(obstacle_layer._kernels, "count_no_return",
                        lambda *args: counted.append(1) or real_count(*args))
    node, layers, olayer = make_sensor_layer({"laser": LASER})

    def notes():
        return [text for level, text in node.root.logs if level == "info" and "give no point" in text]

    node.root.publish("/scan", make_scan([1.0, 2.0], stamp=10.0))  # every reading gives a point
    assert len(counted) == 1 and notes() == []
    node.root.publish("/scan", make_scan([1.0, float("nan")], stamp=10.0))  # the minute is still open
    assert len(counted) == 2 and len(notes()) == 1
    for k in range(5):  # within the minute: no count at all
        node.root.set_time(10.0 + 10 * k)
        node.root.publish("/scan", make_scan([1.0, float("nan")], stamp=10.0 + 10 * k))
    assert len(counted) == 2 and len(notes()) == 1
    node.root.set_time(70.5)
    node.root.publish("/scan", make_scan([1.0, float("nan")], stamp=70.5))
    assert len(counted) == 3 and len(notes()) == 2
    assert all(len(buffer.get_observations()) == 1 for buffer in olayer.observation_buffers)


# -- Nav2's obstacle_min_range / raytrace_min_range ------------------------------------------------
def test_obstacle_min_range_keeps_near_points_from_marking():
    node, layers, olayer = make_grid_layer()
    olayer.costmap[:] = FREE_SPACE
    # distances from (0.5, 0.5, 0): 0.9, 1.0 (exactly: sq_dist 1.0 is not < 1.0), 1.5 and, in 3D, 1.04
    cloud = [[1.4, 0.5, 0.0], [1.5, 0.5, 0.0], [0.5, 2.0, 0.0], [0.5, 0.8, 1.0]]
    bounds = olayer.mark_observations(
        [Observation((0.5, 0.5, 0.0), cloud, 2.5, 3.0, obstacle_min_range=1.0)], *INIT)
    assert lethal_cells(olayer) == [(0, 0), (0, 2), (1, 0)]
    assert bounds == (0.5, 0.5, 1.5, 2.0)
    # the same points with no min range: (1.4, 0.5) marks too
    olayer.costmap[:] = FREE_SPACE
    olayer.mark_observations([Observation((0.5, 0.5, 0.0), cloud, 2.5, 3.0)], *INIT)
    assert lethal_cells(olayer) == [(0, 0), (0, 2), (1, 0)]
    assert olayer.costmap[0, 1] == LETHAL_OBSTACLE


@pytest.mark.parametrize("end, raytrace_range, raytrace_min_range", [
    ((9.5, 5.5), 100.0, 3.0),   # along a row: cells 3.. of the ray
    ((9.5, 8.5), 100.0, 2.0),   # a diagonal: the moved start truncates
    ((9.5, 5.5), 5.0, 3.0),     # max range measured on the whole ray
    ((2.5, 5.5), 100.0, 3.0),   # a ray shorter than the min range clears nothing
])
def test_raytrace_min_range_starts_the_trace_along_the_ray(end, raytrace_range, raytrace_min_range):
    node, layers, olayer = make_grid_layer()
    obs = Observation((0.5, 5.5, 0.0), [[end[0], end[1], 0.0]], 100.0, raytrace_range,
                      raytrace_min_range=raytrace_min_range)
    bounds = olayer.raytrace_freespace(obs, *INIT)
    expected = sorted(set(nav2_raytrace_cells(0, 5, int(end[0]), int(end[1]), math.ceil(raytrace_range),
                                              math.ceil(raytrace_min_range))))
    assert free_cells(olayer) == expected
    full = math.hypot(end[0] - 0.5, end[1] - 5.5)
    if full < raytrace_min_range:
        assert expected == [] and bounds == (0.5, 5.5, 0.5, 5.5)  # only the origin is touched
    else:
        scale = min(1.0, raytrace_range / full)
        ex, ey = 0.5 + (end[0] - 0.5) * scale, 5.5 + (end[1] - 5.5) * scale
        assert bounds == (min(0.5, ex), min(5.5, ey), max(0.5, ex), max(5.5, ey))


def test_min_ranges_from_the_source_parameters_on_a_crafted_scan():
    # the laser sits at (1.2, 2, 0.15) in odom, looking along +x (yaw 0):
    # beams at -0.1, 0, 0.1 rad, ranges 0.3, 1.0 and 2.0 m
    tfs = robot_transforms(yaw=0.0)
    source = dict(LASER, obstacle_min_range=0.5, raytrace_min_range=0.4)
    node, layers, olayer = make_sensor_layer({"front": source}, transforms=tfs, size=(100, 100),
                                             resolution=0.05, origin=(-1.0, -0.5))
    buffer = olayer.observation_buffers[0]
    assert (buffer.obstacle_min_range, buffer.raytrace_min_range) == (0.5, 0.4)
    node.root.publish("/scan", make_scan([0.3, 1.0, 2.0]))
    layers.update_map(1.0, 2.0, 0.0)
    costmap = layers.get_costmap()
    # the 0.3 m point does not mark; the two farther ones do
    marked = {world_cell(costmap, 1.2 + 1.0, 2.0), world_cell(costmap, 1.2 + 2.0 * math.cos(0.1),
                                                                    2.0 + 2.0 * math.sin(0.1))}
    assert set(lethal_cells(olayer)) == marked
    # clearing starts 0.4 m (8 cells) along each ray: the 0.3 m ray (6 cells) clears
    # nothing, the 0-rad one starts 8 cells out, the 0.1-rad one at (int(8 cos 0.1),
    # int(8 sin 0.1)) = (7, 0) cells out; nothing nearer the laser is cleared
    laser_cell = world_cell(costmap, 1.2, 2.0)
    free = np.argwhere(olayer.costmap == FREE_SPACE)
    assert free.shape[0] > 0
    assert int(np.min(free[:, 1] - laser_cell[0])) == 7
    assert olayer.get_cost(laser_cell[0] + 6, laser_cell[1]) == NO_INFORMATION
    assert olayer.get_cost(laser_cell[0] + 7, laser_cell[1]) == FREE_SPACE
    assert olayer.get_cost(laser_cell[0] + 8, laser_cell[1]) == FREE_SPACE


def test_zero_min_ranges_give_the_old_cells_exactly():
    rng = np.random.default_rng(7)
    cloud = np.column_stack([rng.uniform(-2.0, 12.0, 300), rng.uniform(-2.0, 12.0, 300), rng.uniform(0, 1, 300)])
    results = []
    for kwargs in ({}, {"obstacle_min_range": 0.0, "raytrace_min_range": 0.0}):
        node, layers, olayer = make_grid_layer()
        obs = Observation((4.5, 5.2, 0.3), cloud, 4.0, 6.0, **kwargs)
        bounds = olayer.mark_observations([obs], *olayer.raytrace_freespace(obs, *INIT))
        results.append((olayer.costmap.copy(), bounds))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    assert results[0][1] == results[1][1]


def test_a_throttled_line_given_as_a_function_is_built_only_when_emitted():
    from costmap_2d_py.host import InMemoryHost

    host = InMemoryHost("/node", now=100.0)
    built = []

    def text():
        built.append(host.now())
        return "note %d" % len(built)

    for t in (100.0, 100.5, 130.0, 161.0):
        host.set_time(t)
        host.log_throttle(60.0, "info", text, key="note")
    assert built == [100.0, 161.0]
    assert [line for level, line in host.logs if level == "info"] == ["note 1", "note 2"]
    with pytest.raises(ValueError):
        host.log_throttle(60.0, "info", text)
