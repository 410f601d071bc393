"""Offline conformance: each recorded C++ costmap_2d case, replayed through the
ReplayHost (no ROS master), must give the golden grid in every cell (and,
where the case keeps golden_updates.npz, the golden published stream)."""

import json
import os
import zlib

import numpy as np
import pytest

from costmap_2d_py.sensor_data import stamp_to_nsec
from costmap_2d_py.tools import replay

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "conformance")
CASES = ["static_only", "local_laser", "voxel_cloud", "pre_hydro", "range_sonar_ring"]
# cases whose golden files include the published stream (golden_updates.npz)
STREAM_CASES = ["range_sonar_ring"]
T0_NS = 1000 * 10 ** 9  # every case's bag starts here; the stream is compared from it on
NS = "/costmap_node/costmap"


def _run_case(case, preroll_cycles=3, on_message=None):
    folder = os.path.join(DATA, case)
    params = replay.load_params_yaml(os.path.join(folder, "params.yaml"))
    events = replay.read_bag_events(os.path.join(folder, "input.bag"))
    run = replay.BagReplay(params, events, preroll_cycles=preroll_cycles)
    if on_message is not None:
        # a subscriber on each output, as the recorder of the golden run had
        run.host.subscribe(NS + "/costmap", "nav_msgs/OccupancyGrid", lambda m: on_message("full", m))
        run.host.subscribe(NS + "/costmap_updates", "map_msgs/OccupancyGridUpdate", lambda m: on_message("update", m))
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


def _stream_key(kind, stamp_ns, geometry, data):
    return (stamp_ns, kind, tuple(geometry), zlib.crc32(np.ascontiguousarray(data, dtype=np.int8).tobytes()))


@pytest.mark.parametrize("case", STREAM_CASES)
def test_replay_matches_golden_stream(case):
    """Every costmap / costmap_updates message stamped from T0 on: the same stamps, the same
    windows (x, y, width, height; full grids: shape and origin) and the same data (crc32).

    The live player jumps onto the tick grid at T0 - 3 cycles after its pre-roll, so the
    node's first publish after the jump falls on that tick (its last one lies far back in
    the pre-roll) and sets the phase of every later one. A replay whose first update cycle
    is that tick (one pre-roll cycle) has the same phase."""
    ours = []

    def record(kind, msg):
        stamp = stamp_to_nsec(msg.header.stamp)
        if stamp < T0_NS:
            return
        if kind == "full":
            geometry = (msg.info.height, msg.info.width, round(msg.info.origin.position.x, 9),
                        round(msg.info.origin.position.y, 9))
        else:
            geometry = (msg.x, msg.y, msg.width, msg.height)
        ours.append(_stream_key(kind, stamp, geometry, msg.data))

    _run_case(case, preroll_cycles=1, on_message=record)
    with np.load(os.path.join(DATA, case, "golden_updates.npz")) as golden:
        want = [(int(st), "update", tuple(int(v) for v in xywh), int(crc))
                for st, xywh, crc in zip(golden["update_stamp_ns"], golden["update_xywh"], golden["update_crc32"])
                if st >= T0_NS]
        want += [(int(st), "full", (int(shape[0]), int(shape[1]), round(float(org[0]), 9), round(float(org[1]), 9)),
                  int(crc))
                 for st, shape, org, crc in zip(golden["grid_stamp_ns"], golden["grid_shape"], golden["grid_origin"],
                                                golden["grid_crc32"]) if st >= T0_NS]
    want.sort()
    ours.sort()
    print("%s: %d messages from T0 on, golden %d" % (case, len(ours), len(want)))
    assert len(want) > 0
    differing = [(a, b) for a, b in zip(ours, want) if a != b]
    assert not differing, "%s: %d of %d messages differ, first %s" % (case, len(differing), len(want), differing[:3])
    assert len(ours) == len(want)
