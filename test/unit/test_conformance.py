"""Offline conformance: each recorded C++ costmap_2d case, replayed through the
ReplayHost (no ROS master), must give the golden grid in every cell."""

import json
import os

import numpy as np
import pytest

from costmap_2d_py.tools import replay

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "conformance")
CASES = ["static_only", "local_laser", "voxel_cloud", "pre_hydro"]


def _run_case(case):
    folder = os.path.join(DATA, case)
    params = replay.load_params_yaml(os.path.join(folder, "params.yaml"))
    events = replay.read_bag_events(os.path.join(folder, "input.bag"))
    run = replay.BagReplay(params, events)
    costmap_ros = run.run()
    return run, costmap_ros, folder


@pytest.mark.parametrize("case", CASES)
def test_replay_matches_golden_grid(case):
    run, costmap_ros, folder = _run_case(case)
    layered = costmap_ros.get_layered_costmap()
    costmap = layered.get_costmap()
    golden = np.load(os.path.join(folder, "golden_costmap.npy"))
    with open(os.path.join(folder, "golden_info.json")) as handle:
        golden_info = json.load(handle)

    info = replay.grid_info(costmap, layered.get_global_frame_id(), run.final_stamp_ns)
    assert (info["width"], info["height"]) == (golden_info["width"], golden_info["height"])
    assert info["frame"] == golden_info["frame"]
    assert info["resolution"] == pytest.approx(golden_info["resolution"], abs=1e-12)
    assert info["origin"][0] == pytest.approx(golden_info["origin"][0], abs=1e-9)
    assert info["origin"][1] == pytest.approx(golden_info["origin"][1], abs=1e-9)
    assert info["stamp_ns"] == golden_info["stamp_ns"]

    data = replay.occupancy_grid_data(costmap)
    assert data.dtype == np.int8 and data.shape == golden.shape
    equal = int(np.count_nonzero(data == golden))
    print("%s: %d / %d cells equal" % (case, equal, golden.size))
    if equal != golden.size:
        rows, cols = np.nonzero(data != golden)
        sample = [(int(r), int(c), int(data[r, c]), int(golden[r, c])) for r, c in zip(rows[:10], cols[:10])]
        pytest.fail("%s: %d cells differ (row, col, ours, golden): %s" % (case, golden.size - equal, sample))


@pytest.mark.parametrize("case", CASES)
def test_replay_footprint_matches_golden(case):
    run, costmap_ros, folder = _run_case(case)
    with open(os.path.join(folder, "golden_footprint.json")) as handle:
        golden = json.load(handle)["last"]
    pose = costmap_ros.get_robot_pose()
    oriented = costmap_ros.get_oriented_footprint()
    points = np.asarray(oriented, dtype=np.float64)[:, :2].astype(np.float32)
    expected = np.asarray(golden["points"], dtype=np.float32)[:, :2]
    assert pose is not None
    assert points.shape == expected.shape
    np.testing.assert_array_equal(points, expected)


def test_replay_voxel_grid_matches_golden():
    """The voxel_cloud case's last published VoxelGrid: every column's bits,
    the origin and the resolutions."""
    run, costmap_ros, folder = _run_case("voxel_cloud")
    golden = np.load(os.path.join(folder, "voxel_grid.npz"))
    layers = [p for p in costmap_ros.get_layered_costmap().get_plugins() if hasattr(p, "voxel_grid_message")]
    assert len(layers) == 1
    msg = layers[0].voxel_grid_message()
    size = (msg["size_x"], msg["size_y"], msg["size_z"])
    assert size == tuple(int(v) for v in golden["size"])
    data = np.asarray(msg["data"], dtype=np.uint32).reshape(msg["size_y"], msg["size_x"])
    equal = int(np.count_nonzero(data == golden["data"]))
    print("voxel_cloud voxel grid: %d / %d columns equal" % (equal, data.size))
    np.testing.assert_array_equal(data, golden["data"])
    origin = msg["origin"]
    np.testing.assert_allclose([origin["x"], origin["y"], origin["z"]], golden["origin"], atol=1e-6)
    res = msg["resolutions"]
    np.testing.assert_allclose([res["x"], res["y"], res["z"]], golden["resolutions"], atol=1e-7)
