"""Tests of the VoxelLayer (layers/voxel_layer.py) against voxel_layer.cpp's rules.

The reference has no unit test of its own for the voxel layer; these pin
down its behaviour: parameters and the 16 - z_voxels adjustment, marking
against mark_threshold and the height / range / grid checks, clearing
columns by raytrace (unknown_threshold, NO_INFORMATION vs FREE_SPACE, the
z and map-edge clipping of each ray), the rolling window (compared with a
cell-by-cell model of VoxelLayer::updateOrigin), and the published
voxel_grid message.
"""

import math
import threading

import numpy as np
import pytest

from costmap_2d_py.cost_values import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.layers.voxel_layer import VoxelLayer
from costmap_2d_py.observation import Observation
from costmap_2d_py.voxel_grid import FREE, MARKED, UNKNOWN, VoxelGrid

import interleave
from interleave import PausePoint, WatchedRLock

LAYER_NS = "/node/costmap/voxel"
BIG = (1e30, 1e30, -1e30, -1e30)


def make_layer(params=None, size=(40, 10), resolution=0.1, origin=(0.0, 0.0), rolling=False,
               track_unknown=False, footprint=None):
    host = InMemoryHost(now=100.0)
    for key, value in (params or {}).items():
        host.set_param(LAYER_NS + "/" + key, value)
    layered = LayeredCostmap("map", rolling, track_unknown)
    layered.resize_map(size[0], size[1], resolution, origin[0], origin[1])
    if footprint is not None:
        layered.set_footprint(footprint)
    layer = VoxelLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/voxel", host.child(LAYER_NS), host.child("/node"))
    return host, layered, layer


def observation(origin, points, obstacle_range=10.0, raytrace_range=10.0):
    return Observation(origin, np.asarray(points, dtype=np.float32).reshape(-1, 3), obstacle_range, raytrace_range)


def run_bounds(layer, marking=(), clearing=(), bounds=BIG, pose=(0.0, 0.0, 0.0)):
    layer.clear_static_observations(True, True)
    for obs in marking:
        layer.add_static_observation(obs, True, False)
    for obs in clearing:
        layer.add_static_observation(obs, False, True)
    return layer.update_bounds(*pose, *bounds)


def f32(value):
    return float(np.float32(value))


# -- parameters ----------------------------------------------------------------


def test_defaults_and_the_unknown_threshold_adjustment():
    host, _, layer = make_layer()
    assert (layer.size_z, layer.origin_z, layer.z_resolution) == (10, 0.0, 0.2)
    assert layer.unknown_threshold == 15 + 16 - 10
    assert layer.mark_threshold == 0
    assert layer.max_obstacle_height == 2.0
    assert layer.combination_method == 1
    assert layer.enabled and layer.footprint_clearing_enabled
    assert not layer.publish_voxel
    assert host.publication(LAYER_NS + "/voxel_grid") is None
    assert host.publication(LAYER_NS + "/clearing_endpoints").type_name == "sensor_msgs/PointCloud"
    vg = layer.voxel_grid
    assert (vg.size_x(), vg.size_y(), vg.size_z()) == (40, 10, 10)


def test_parameters_are_read_and_clamped_like_the_reconfigure_server():
    _, _, layer = make_layer({"z_voxels": 12, "unknown_threshold": 3, "mark_threshold": 2, "origin_z": 0.4,
                              "z_resolution": 0.05, "max_obstacle_height": 1, "combination_method": 0,
                              "enabled": False, "footprint_clearing_enabled": False})
    assert (layer.size_z, layer.unknown_threshold, layer.mark_threshold) == (12, 7, 2)
    assert (layer.origin_z, layer.z_resolution, layer.max_obstacle_height) == (0.4, 0.05, 1.0)
    assert layer.combination_method == 0
    assert not layer.enabled and not layer.footprint_clearing_enabled
    assert layer.voxel_grid.size_z() == 12

    _, _, layer = make_layer({"z_voxels": 20, "origin_z": -1.0, "mark_threshold": -2, "combination_method": 99,
                              "unknown_threshold": 17.6, "max_obstacle_height": 80.0})
    assert layer.size_z == 16 and layer.voxel_grid.size_z() == 16
    assert layer.origin_z == 0.0
    assert layer.mark_threshold == 0
    assert layer.combination_method == 2
    assert layer.unknown_threshold == 16  # 18 clamped to 16, + (16 - 16)
    assert layer.max_obstacle_height == 50.0


def test_reconfigure_resizes_the_voxel_grid_and_empties_the_layer():
    _, _, layer = make_layer()
    run_bounds(layer, marking=[observation((0.05, 0.55, 0.5), [(1.05, 0.55, 0.5)])])
    assert layer.get_cost(10, 5) == LETHAL_OBSTACLE
    layer.reconfigure({"z_voxels": 4, "unknown_threshold": 2, "publish_voxel_map": True})
    assert layer.size_z == 4 and layer.voxel_grid.size_z() == 4
    assert layer.unknown_threshold == 2 + 12
    assert not layer.publish_voxel
    assert layer.get_cost(10, 5) == FREE_SPACE
    assert np.all(layer.voxel_grid.get_data() == 0xFFFF)
    layer.reconfigure({"z_voxels": 8})  # unknown_threshold kept from the last config
    assert layer.unknown_threshold == 2 + 8


# -- marking ---------------------------------------------------------------------


def test_marking_sets_lethal_only_above_mark_threshold():
    _, _, layer = make_layer({"mark_threshold": 1})
    sensor = (0.05, 0.55, 0.5)
    bounds = run_bounds(layer, marking=[observation(sensor, [(1.05, 0.55, 0.5)])])
    assert layer.voxel_grid.get_voxel(10, 5, 2) == MARKED
    assert layer.get_cost(10, 5) == FREE_SPACE
    assert bounds == BIG  # nothing marked in the 2D grid, nothing touched

    bounds = run_bounds(layer, marking=[observation(sensor, [(1.05, 0.55, 1.1)])])
    assert layer.voxel_grid.get_voxel(10, 5, 5) == MARKED
    assert layer.get_cost(10, 5) == LETHAL_OBSTACLE
    assert bounds == (f32(1.05), f32(0.55), f32(1.05), f32(0.55))
    assert int((layer.costmap == LETHAL_OBSTACLE).sum()) == 1


def test_marking_skips_high_far_and_off_grid_points():
    _, _, layer = make_layer({"max_obstacle_height": 1.0, "origin_z": 0.4})
    sensor = (0.0, 0.5, 0.5)
    points = [
        (0.15, 0.15, 1.0),    # at the height limit: marked
        (0.25, 0.15, 1.01),   # above it: skipped
        (0.35, 0.15, 0.1),    # below origin_z: marked in voxel 0
        (2.0, 0.5, 0.5),      # exactly obstacle_range (2.0) away: skipped
        (1.95, 0.5, 0.5),     # nearer: marked
        (-0.05, 0.15, 0.5),   # left of the map: skipped
        (0.45, 1.05, 0.5),    # above the map's last row: skipped
    ]
    run_bounds(layer, marking=[observation(sensor, points, obstacle_range=2.0)])
    lethal = sorted(zip(*np.nonzero(layer.costmap == LETHAL_OBSTACLE)))
    assert lethal == [(1, 1), (1, 3), (5, 19)]
    # (1.0 - 0.4) / 0.2 is 2.9999999999999996 in doubles: voxel 2, as in C++
    assert layer.voxel_grid.get_voxel(1, 1, 2) == MARKED
    assert layer.voxel_grid.get_voxel(3, 1, 0) == MARKED
    assert layer.voxel_grid.get_voxel(19, 5, int((f32(0.5) - 0.4) / 0.2)) == MARKED
    statuses = layer.voxel_grid.voxel_statuses()
    assert int((statuses == MARKED).sum()) == 3


def test_marking_respects_the_top_of_the_voxel_grid():
    # z_voxels 5 x 0.2 m: the grid ends at 1.0 m, below max_obstacle_height
    _, _, layer = make_layer({"z_voxels": 5})
    sensor = (0.05, 0.05, 0.5)
    run_bounds(layer, marking=[observation(sensor, [(0.15, 0.15, 0.95), (0.25, 0.15, 1.05)])])
    assert layer.get_cost(1, 1) == LETHAL_OBSTACLE
    assert layer.get_cost(2, 1) == FREE_SPACE


# -- clearing ----------------------------------------------------------------------


def test_clearing_a_column_through_raytrace():
    _, _, layer = make_layer(track_unknown=True)
    sensor = (0.05, 0.55, 0.5)
    run_bounds(layer, marking=[observation(sensor, [(2.05, 0.55, 0.5)])])
    assert layer.get_cost(20, 5) == LETHAL_OBSTACLE
    assert layer.get_cost(19, 5) == NO_INFORMATION

    bounds = run_bounds(layer, clearing=[observation(sensor, [(3.05, 0.55, 0.5)], raytrace_range=3.0)])
    # the ray stops 2 cells (0.2 m) short of its point: at x = 2.85, cell 28
    row = layer.costmap[5]
    assert row[:29].tolist() == [FREE_SPACE] * 29
    assert row[29:].tolist() == [NO_INFORMATION] * 11
    assert layer.voxel_grid.get_voxel(20, 5, 2) == FREE
    assert np.all(np.delete(layer.costmap, 5, axis=0) == NO_INFORMATION)

    # updateRaytraceBounds touches the ray's end only (not the sensor origin)
    px, py = f32(3.05), f32(0.55)
    distance = math.sqrt((px - 0.05) ** 2 + (py - 0.55) ** 2 + (f32(0.5) - 0.5) ** 2)
    scale = (distance - 0.2) / distance
    end_x = scale * (px - 0.05) + 0.05
    end_y = scale * (py - 0.55) + 0.55
    assert bounds == (end_x, end_y, end_x, end_y)


def test_a_column_with_another_marked_voxel_stays_lethal():
    _, _, layer = make_layer(track_unknown=True)
    sensor = (0.05, 0.55, 0.5)
    run_bounds(layer, marking=[observation(sensor, [(2.05, 0.55, 0.5), (2.05, 0.55, 1.5)])])
    run_bounds(layer, clearing=[observation(sensor, [(3.05, 0.55, 0.5)])])
    assert layer.voxel_grid.get_voxel(20, 5, 2) == FREE
    assert layer.voxel_grid.get_voxel(20, 5, 7) == MARKED
    assert layer.get_cost(20, 5) == LETHAL_OBSTACLE
    assert layer.get_cost(19, 5) == FREE_SPACE

    _, _, layer = make_layer({"mark_threshold": 1}, track_unknown=True)
    run_bounds(layer, marking=[observation(sensor, [(2.05, 0.55, 0.5), (2.05, 0.55, 1.5), (2.05, 0.55, 1.7)])])
    assert layer.get_cost(20, 5) == LETHAL_OBSTACLE
    run_bounds(layer, clearing=[observation(sensor, [(3.05, 0.55, 0.5)])])
    assert layer.get_cost(20, 5) == LETHAL_OBSTACLE  # 2 marked left > 1
    run_bounds(layer, clearing=[observation((0.05, 0.55, 1.5), [(3.05, 0.55, 1.5)])])
    assert layer.get_cost(20, 5) == FREE_SPACE  # 1 marked left <= 1


@pytest.mark.parametrize(
    "unknown_threshold, track_unknown, expected",
    [
        (15, True, FREE_SPACE),       # 15 unknown bits left <= 15 + 6
        (9, True, FREE_SPACE),        # <= 9 + 6
        (8, True, NO_INFORMATION),    # > 8 + 6
        (0, True, NO_INFORMATION),
        (8, False, NO_INFORMATION),   # written even when unknown space is not tracked
    ],
)
def test_unknown_threshold_decides_free_or_unknown(unknown_threshold, track_unknown, expected):
    _, _, layer = make_layer({"unknown_threshold": unknown_threshold}, track_unknown=track_unknown)
    run_bounds(layer, clearing=[observation((0.05, 0.55, 0.5), [(1.05, 0.55, 0.5)])])
    row = layer.costmap[5]
    assert row[:9].tolist() == [expected] * 9  # cells 0..8: the ray ends at 0.85 m
    untouched = NO_INFORMATION if track_unknown else FREE_SPACE
    assert row[9:].tolist() == [untouched] * 31


def test_unknown_threshold_counts_voxels_seen_by_several_rays():
    # z_voxels 16, unknown_threshold 14: a column needs two known voxels to be free
    _, _, layer = make_layer({"z_voxels": 16, "unknown_threshold": 14}, track_unknown=True)
    run_bounds(layer, clearing=[observation((0.05, 0.55, 0.5), [(1.05, 0.55, 0.5)])])
    assert layer.get_cost(5, 5) == NO_INFORMATION
    run_bounds(layer, clearing=[observation((0.05, 0.55, 0.9), [(1.05, 0.55, 0.9)])])
    assert layer.costmap[5, :9].tolist() == [FREE_SPACE] * 9


def test_sensor_origin_outside_the_grid_warns_and_clears_nothing():
    host, _, layer = make_layer(track_unknown=True)
    for origin in [(0.05, 0.55, -0.1), (0.05, 0.55, 2.0), (-0.05, 0.55, 0.5), (4.05, 0.55, 0.5)]:
        bounds = run_bounds(layer, clearing=[observation(origin, [(1.05, 0.55, 0.5)])])
        assert bounds == BIG
        host.advance(1.5)
    assert np.all(layer.costmap == NO_INFORMATION)
    warnings = host.messages("warn")
    assert warnings[0] == ("The origin for the sensor at (0.05, 0.55, -0.10) is out of map bounds. "
                           "So, the costmap cannot raytrace for it.")
    assert warnings[1] == ("The origin for the sensor at (0.05, 0.55, 2.00) is out of map bounds. "
                           "So, the costmap cannot raytrace for it.")
    assert len(warnings) == 4


def test_an_empty_clearing_cloud_does_nothing():
    host, _, layer = make_layer(track_unknown=True)
    bounds = run_bounds(layer, clearing=[observation((-5.0, 0.5, 0.5), np.zeros((0, 3)))])
    assert bounds == BIG
    assert host.messages("warn") == []


def clipped_end(sensor, point, layer):
    """voxel_layer.cpp's per-point clipping, in plain Python doubles."""
    ox, oy, oz = sensor
    wpx, wpy, wpz = (f32(v) for v in point)
    distance = math.sqrt((wpx - ox) ** 2 + (wpy - oy) ** 2 + (wpz - oz) ** 2)
    scaling = max(min(1.0, (distance - 2 * layer.resolution) / distance), 0.0)
    wpx, wpy, wpz = (scaling * (w - o) + o for w, o in ((wpx, ox), (wpy, oy), (wpz, oz)))
    a, b, c = wpx - ox, wpy - oy, wpz - oz
    t = 1.0
    if wpz > layer.max_obstacle_height:
        t = max(0.0, min(t, (layer.max_obstacle_height - 0.01 - oz) / c))
    elif wpz < layer.origin_z:
        t = min(t, (layer.origin_z - oz) / c)
    end_x = layer.origin_x + layer.get_size_in_meters_x()
    end_y = layer.origin_y + layer.get_size_in_meters_y()
    if wpx < layer.origin_x:
        t = min(t, (layer.origin_x - ox) / a)
    if wpy < layer.origin_y:
        t = min(t, (layer.origin_y - oy) / b)
    if wpx > end_x:
        t = min(t, (end_x - ox) / a)
    if wpy > end_y:
        t = min(t, (end_y - oy) / b)
    return ox + a * t, oy + b * t, oz + c * t


def listen_to_endpoints(host):
    received = []
    host.subscribe(LAYER_NS + "/clearing_endpoints", "sensor_msgs/PointCloud", received.append)
    return received


def test_rays_are_clipped_to_the_height_limits_and_the_map():
    host, _, layer = make_layer({"max_obstacle_height": 1.0}, track_unknown=True)
    received = listen_to_endpoints(host)
    sensor = (1.05, 0.55, 0.3)
    points = [
        (3.05, 0.55, 3.0),    # above max_obstacle_height: ends at z = 0.99
        (2.05, 0.55, -1.0),   # below the floor: ends at z = origin_z
        (9.0, 0.75, 0.3),     # beyond the map's end: x = origin + (size - 0.5) * resolution
        (1.05, 5.0, 0.3),     # beyond the top edge
    ]
    run_bounds(layer, clearing=[observation(sensor, points)])
    assert len(received) == 1
    message = received[0]
    assert message["header"]["frame_id"] == "map"
    expected = [clipped_end(sensor, p, layer) for p in points]
    inside = [e for e in expected if layer.world_to_map_3d_float(*e) is not None]
    assert message["points"].dtype == np.float32
    assert message["points"].tolist() == np.asarray(inside, dtype=np.float32).tolist()
    assert abs(expected[0][2] - 0.99) < 1e-12
    assert abs(expected[2][0] - 3.95) < 1e-12
    assert abs(expected[3][1] - 0.95) < 1e-12
    assert len(inside) == 4
    # from cell (10, 5): the ray to the far x end (39.5, 6.23) steps to row 6
    # half way; the one to the top edge runs up column 10 to row 9; the two
    # clipped in z end in row 5 at x 15 and 12
    free = {(x, 5) for x in range(10, 25)} | {(x, 6) for x in range(25, 40)} | {(10, y) for y in range(6, 10)}
    rows, cols = np.nonzero(layer.costmap == FREE_SPACE)
    assert set(zip(cols.tolist(), rows.tolist())) == free


def test_clipping_matches_the_reference_formula_on_random_rays():
    host, _, layer = make_layer({"max_obstacle_height": 1.2, "origin_z": 0.1}, track_unknown=True)
    received = listen_to_endpoints(host)
    rng = np.random.default_rng(5)
    sensor = (1.234, 0.456, 0.6)
    points = np.column_stack([rng.uniform(-2.0, 6.0, 400), rng.uniform(-1.0, 2.0, 400),
                              rng.uniform(-0.5, 2.5, 400)])
    run_bounds(layer, clearing=[observation(sensor, points, raytrace_range=100.0)])
    expected = [clipped_end(sensor, p, layer) for p in points]
    inside = [e for e in expected if layer.world_to_map_3d_float(*e) is not None]
    assert 300 < len(inside) <= 400
    assert received[0]["points"].tolist() == np.asarray(inside, dtype=np.float32).tolist()


def test_raytrace_range_limits_the_cleared_cells():
    _, _, layer = make_layer(track_unknown=True)
    bounds = run_bounds(layer, clearing=[observation((0.05, 0.55, 0.5), [(3.05, 0.55, 0.5)], raytrace_range=1.0)])
    # cellDistance(1.0) = 10 cells along the dominant axis, then the last cell
    assert layer.costmap[5, :11].tolist() == [FREE_SPACE] * 11
    assert layer.costmap[5, 11:].tolist() == [NO_INFORMATION] * 29
    # the bounds grow to the ray end cut to 1 m
    assert bounds[0] == pytest.approx(1.05) and bounds[2] == pytest.approx(1.05)


def test_clearing_runs_before_marking_in_one_pass():
    _, _, layer = make_layer(track_unknown=True)
    sensor = (0.05, 0.55, 0.5)
    obs = observation(sensor, [(2.05, 0.55, 0.5)])
    bounds = run_bounds(layer, marking=[obs], clearing=[obs])
    assert layer.get_cost(20, 5) == LETHAL_OBSTACLE
    assert layer.get_cost(17, 5) == FREE_SPACE
    assert bounds[2] == f32(2.05)


# -- rolling window --------------------------------------------------------------


def slow_update_origin(costs, voxels, origin, resolution, new_origin, default_cost):
    """VoxelLayer::updateOrigin cell by cell (copyMapRegion loops)."""
    size_y, size_x = costs.shape
    cell_ox = int((new_origin[0] - origin[0]) / resolution)
    cell_oy = int((new_origin[1] - origin[1]) / resolution)
    new_grid = (origin[0] + cell_ox * resolution, origin[1] + cell_oy * resolution)
    lower_left_x = min(max(cell_ox, 0), size_x)
    lower_left_y = min(max(cell_oy, 0), size_y)
    upper_right_x = min(max(cell_ox + size_x, 0), size_x)
    upper_right_y = min(max(cell_oy + size_y, 0), size_y)
    cell_size_x = upper_right_x - lower_left_x
    cell_size_y = upper_right_y - lower_left_y
    local = {}
    for j in range(cell_size_y):
        for i in range(cell_size_x):
            local[i, j] = (costs[lower_left_y + j, lower_left_x + i], voxels[lower_left_y + j, lower_left_x + i])
    new_costs = np.full_like(costs, default_cost)
    new_voxels = np.full_like(voxels, 0xFFFF)
    start_x = lower_left_x - cell_ox
    start_y = lower_left_y - cell_oy
    for (i, j), (cost, column) in local.items():
        new_costs[start_y + j, start_x + i] = cost
        new_voxels[start_y + j, start_x + i] = column
    return new_costs, new_voxels, new_grid


@pytest.mark.parametrize("track_unknown", [False, True])
def test_rolling_window_shifts_the_voxel_grid_like_the_reference(track_unknown):
    _, _, layer = make_layer(size=(13, 9), resolution=0.25, origin=(-1.0, 2.0), rolling=True,
                             track_unknown=track_unknown)
    rng = np.random.default_rng(7)
    shifts = [(0.3, 0.0), (-0.26, 0.74), (1.0, -1.3), (-0.1, -0.1), (0.0, 0.0), (2.6, 0.6),
              (-3.3, 0.0), (0.0, 2.3), (5.0, 5.0), (-0.9, 0.45)]
    for dx, dy in shifts:
        layer.costmap[:] = rng.integers(0, 256, size=layer.costmap.shape, dtype=np.uint8)
        layer.voxel_grid.get_data()[:] = rng.integers(0, 2**32, size=13 * 9, dtype=np.uint64).astype(np.uint32)
        costs = layer.costmap.copy()
        voxels = layer.voxel_grid.get_data().reshape(9, 13).copy()
        origin = (layer.origin_x, layer.origin_y)
        new_origin = (origin[0] + dx, origin[1] + dy)
        want_costs, want_voxels, want_origin = slow_update_origin(
            costs, voxels, origin, 0.25, new_origin, layer.default_value)
        layer.update_origin(*new_origin)
        assert (layer.origin_x, layer.origin_y) == want_origin
        assert np.array_equal(layer.costmap, want_costs)
        assert np.array_equal(layer.voxel_grid.get_data().reshape(9, 13), want_voxels)


def test_rolling_update_bounds_centres_the_grid_on_the_robot():
    _, _, layer = make_layer(size=(20, 20), resolution=0.1, origin=(0.0, 0.0), rolling=True)
    sensor = (1.05, 1.05, 0.5)
    run_bounds(layer, marking=[observation(sensor, [(1.25, 1.05, 0.5)])], pose=(1.0, 1.0, 0.0))
    # size in metres is (20 - 0.5) * 0.1 = 1.95: origin 1.0 - 0.975 -> 0.025 -> 0 cells
    assert (layer.origin_x, layer.origin_y) == (0.0, 0.0)
    assert layer.get_cost(12, 10) == LETHAL_OBSTACLE
    run_bounds(layer, pose=(1.5, 1.0, 0.0))
    # (0.525 - 0) / 0.1 -> 5 cells: the column moves from x 12 to x 7
    assert layer.origin_x == pytest.approx(0.5)
    assert layer.get_cost(7, 10) == LETHAL_OBSTACLE
    assert layer.voxel_grid.get_voxel(7, 10, 2) == MARKED
    assert layer.voxel_grid.get_voxel(12, 10, 2) == UNKNOWN
    assert int((layer.costmap == LETHAL_OBSTACLE).sum()) == 1


# -- the published voxel grid --------------------------------------------------------


def test_published_voxel_grid_message():
    host, _, layer = make_layer({"publish_voxel_map": True, "origin_z": 0.3, "z_resolution": 0.1,
                                 "z_voxels": 7}, origin=(-2.0, 1.5))
    publication = host.publication(LAYER_NS + "/voxel_grid")
    assert publication.type_name == "costmap_2d_py/VoxelGrid"
    received = []
    host.subscribe(LAYER_NS + "/voxel_grid", "costmap_2d_py/VoxelGrid", received.append)
    host.set_time(123.5)
    run_bounds(layer, marking=[observation((-1.95, 1.55, 0.5), [(-1.75, 1.75, 0.55)])])
    assert len(received) == 1
    message = received[0]
    assert message["header"] == {"frame_id": "map", "stamp": 123.5}
    assert (message["size_x"], message["size_y"], message["size_z"]) == (40, 10, 7)
    assert message["origin"] == {"x": -2.0, "y": 1.5, "z": 0.3}
    assert message["resolutions"] == {"x": 0.1, "y": 0.1, "z": 0.1}
    data = message["data"]
    assert data.dtype == np.uint32 and data.shape == (400,)
    expected = np.full(400, 0xFFFF, dtype=np.uint32)
    # (-1.75, 1.75, 0.55) -> cell (2, 2), voxel int((0.55 - 0.3) / 0.1) = 2
    expected[2 * 40 + 2] |= (1 << 18) | (1 << 2)
    assert np.array_equal(data, expected)
    # the message holds a copy
    layer.voxel_grid.reset()
    assert data[82] != 0xFFFF

    layer.reconfigure({"enabled": False})
    run_bounds(layer)
    assert len(received) == 1  # a disabled layer publishes nothing


# -- reset, footprint, clear_non_lethal -------------------------------------------------


def test_reset_forgets_costs_and_voxels():
    _, _, layer = make_layer(track_unknown=True)
    run_bounds(layer, marking=[observation((0.05, 0.55, 0.5), [(1.05, 0.55, 0.5)])])
    assert layer.get_cost(10, 5) == LETHAL_OBSTACLE
    layer.reset()
    assert np.all(layer.costmap == NO_INFORMATION)
    assert np.all(layer.voxel_grid.get_data() == 0xFFFF)
    assert layer.is_current()


def test_footprint_bounds_and_cost_pass():
    footprint = [(-0.15, -0.15), (-0.15, 0.15), (0.15, 0.15), (0.15, -0.15)]
    _, layered, layer = make_layer(footprint=footprint)
    obs = observation((0.05, 0.05, 0.5), [(1.05, 0.55, 0.5), (1.1, 0.45, 0.5)])
    bounds = run_bounds(layer, marking=[obs], pose=(1.0, 0.5, 0.0))
    assert bounds == pytest.approx((0.85, 0.35, 1.15, 0.65))
    master = layered.get_costmap()
    layer.update_costs(master, 0, 0, 40, 10)
    # the footprint polygon is cleared in the 2D grid before the merge
    assert layer.get_cost(10, 5) == FREE_SPACE
    assert layer.voxel_grid.get_voxel(10, 5, 2) == MARKED


def test_clear_non_lethal_window():
    _, _, layer = make_layer(track_unknown=True)
    layer.costmap[:] = 100
    layer.costmap[5, 10] = LETHAL_OBSTACLE
    layer.costmap[6, 11] = NO_INFORMATION
    layer.voxel_grid.mark_voxel(12, 5, 3)
    layer.clear_non_lethal(1.05, 0.55, 0.4, 0.4, False)
    window = layer.costmap[3:8, 8:13]
    assert window[2, 2] == LETHAL_OBSTACLE
    assert window[3, 3] == NO_INFORMATION
    assert int((window == FREE_SPACE).sum()) == 23
    assert layer.get_cost(7, 5) == 100 and layer.get_cost(13, 5) == 100
    assert layer.voxel_grid.get_data()[5 * 40 + 12] == 0
    layer.clear_non_lethal(1.05, 0.55, 0.4, 0.4, True)
    assert layer.get_cost(11, 6) == FREE_SPACE


# -- Nav2's obstacle_min_range / raytrace_min_range ------------------------------------------------
def test_obstacle_min_range_keeps_near_points_from_marking():
    _, _, layer = make_layer(track_unknown=True)
    sensor = (0.05, 0.55, 0.5)
    near_far = np.asarray([(0.35, 0.55, 0.5), (1.05, 0.55, 0.5)], dtype=np.float32)
    bounds = run_bounds(layer, marking=[Observation(sensor, near_far, 10.0, 10.0, obstacle_min_range=0.5)])
    assert layer.get_cost(3, 5) == NO_INFORMATION
    assert layer.get_cost(10, 5) == LETHAL_OBSTACLE
    assert layer.voxel_grid.get_voxel(3, 5, 2) != MARKED
    assert bounds == (f32(1.05), f32(0.55), f32(1.05), f32(0.55))


def test_raytrace_min_range_starts_each_line_along_it():
    _, _, layer = make_layer(track_unknown=True)
    sensor = (0.05, 0.55, 0.5)
    obs = Observation(sensor, np.asarray([(3.05, 0.55, 0.5)], dtype=np.float32), 10.0, 10.0,
                      raytrace_min_range=1.0)
    bounds = run_bounds(layer, clearing=[obs])
    # the line runs from voxel x 0.5 to 28.5 (2 cells short of the point); 10 cells
    # (cellDistance(1.0)) along it the walk starts, at int(0.5 + 28 / 28 * 10) = 10
    row = layer.costmap[5]
    assert row[:10].tolist() == [NO_INFORMATION] * 10
    assert row[10:29].tolist() == [FREE_SPACE] * 19
    assert row[29:].tolist() == [NO_INFORMATION] * 11
    # a 2.8 m ray is longer than the min range: the bounds still grow to its end
    px, py = f32(3.05), f32(0.55)
    distance = math.sqrt((px - 0.05) ** 2 + (py - 0.55) ** 2 + (f32(0.5) - 0.5) ** 2)
    scale = (distance - 0.2) / distance
    assert bounds == (scale * (px - 0.05) + 0.05, scale * (py - 0.55) + 0.55) * 2


def test_a_ray_shorter_than_raytrace_min_range_clears_nothing_and_keeps_the_bounds():
    _, _, layer = make_layer(track_unknown=True)
    obs = Observation((0.05, 0.55, 0.5), np.asarray([(0.65, 0.55, 0.5)], dtype=np.float32), 10.0, 10.0,
                      raytrace_min_range=1.0)
    bounds = run_bounds(layer, clearing=[obs])
    assert np.all(layer.costmap == NO_INFORMATION)
    assert bounds == BIG


# -- races (issue 13.2; see test/unit/interleave.py) ------------------------------


def test_clear_non_lethal_during_a_resize_waits_for_the_voxel_grid(monkeypatch):
    """A resize changes the 2D grid and the voxel grid under the layer's
    mutex: clear_non_lethal from another thread (a clearing service) runs
    before or after both, never between them."""
    _, layered, layer = make_layer(size=(40, 10), resolution=0.1, track_unknown=True)
    layer._access = mutex = WatchedRLock()  # the layer's mutex (get_mutex())
    pause = PausePoint()
    real_resize = layer.voxel_grid.resize

    def resize_voxels(*size):
        # the 2D grid already has its new size here
        if threading.current_thread().name == "resize":
            pause.reached()
        return real_resize(*size)

    monkeypatch.setattr(layer.voxel_grid, "resize", resize_voxels)
    resize = interleave.start(lambda: layered.resize_map(60, 20, 0.1, 0.0, 0.0), "resize")
    pause.wait_arrived(resize)
    clear = interleave.start(lambda: layer.clear_non_lethal(3.0, 1.0, 2.0, 1.0, True), "clear_non_lethal")
    mutex.wait_blocked_or_done(clear)
    pause.release()
    resize.finish()
    clear.finish()

    assert (layer.voxel_grid.size_x(), layer.voxel_grid.size_y()) == (60, 20)
    # the 2 m x 1 m window centred on (3, 1): cells x 20..40, y 5..15 at 0.1 m
    window = (slice(5, 16), slice(20, 41))
    expected = np.full((20, 60), NO_INFORMATION, dtype=np.uint8)
    expected[window] = FREE_SPACE
    np.testing.assert_array_equal(layer.costmap, expected)
    columns = layer.voxel_grid.get_data().reshape(20, 60)
    unknown_column = VoxelGrid(1, 1, layer.size_z).get_data()[0]
    expected_columns = np.full((20, 60), unknown_column, dtype=np.uint32)
    expected_columns[window] = 0
    np.testing.assert_array_equal(columns, expected_columns)
