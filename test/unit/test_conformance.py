"""Offline conformance: each recorded C++ costmap_2d case, replayed through the
ReplayHost (no ROS master), must give the golden grid in every cell, and publish
what the C++ node published: every full grid and every update window of the
lockstep (golden_updates.npz), message by message."""

import functools
import json
import os
import zlib

import numpy as np
import pytest

from costmap_2d_py.tools import replay

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "conformance")
CASES = ["static_only", "local_laser", "voxel_cloud", "pre_hydro", "range_sonar_ring"]


NS = "/costmap_node/costmap/"


@functools.lru_cache(maxsize=None)
def _replayed(case):
    """The replay of a case (deterministic: run once), with everything it
    published on costmap and costmap_updates, in order."""
    folder = os.path.join(DATA, case)
    params = replay.load_params_yaml(os.path.join(folder, "params.yaml"))
    events = replay.read_bag_events(os.path.join(folder, "input.bag"))
    run = replay.BagReplay(params, events)
    stream = []

    def on_grid(msg):
        stream.append({"kind": "grid", "stamp_ns": int(round(msg.header.stamp * 1e9)),
                       "frame": msg.header.frame_id, "resolution": float(msg.info.resolution),
                       "window": (int(msg.info.width), int(msg.info.height)),
                       "origin": (msg.info.origin.position.x, msg.info.origin.position.y),
                       "data": np.array(msg.data, dtype=np.int8).reshape(-1)})

    def on_update(msg):
        stream.append({"kind": "update", "stamp_ns": int(round(msg.header.stamp * 1e9)),
                       "frame": msg.header.frame_id,
                       "window": (int(msg.x), int(msg.y), int(msg.width), int(msg.height)),
                       "data": np.array(msg.data, dtype=np.int8).reshape(-1)})

    run.host.subscribe(NS + "costmap", "nav_msgs/OccupancyGrid", on_grid)
    run.host.subscribe(NS + "costmap_updates", "map_msgs/OccupancyGridUpdate", on_update)
    costmap_ros = run.run()
    return run, costmap_ros, folder, stream


def _run_case(case):
    run, costmap_ros, folder, _ = _replayed(case)
    return run, costmap_ros, folder


def golden_stream(folder):
    """golden_updates.npz (every costmap and costmap_updates message the C++
    node published, as the shared run_scenario.py recorded them) as a list in
    stamp order, a full grid before an update of the same stamp. Layout:
    grid_* and update_* arrays, one row a message (stamp_ns, shape (h, w) or
    xywh, origin, resolution, the crc32 of its int8 data); the payloads of the
    messages listed in *_data_index follow each other in *_data (here every
    message's)."""
    messages = []
    with np.load(os.path.join(folder, "golden_updates.npz")) as npz:
        for kind in ("grid", "update"):
            if kind == "grid":
                sizes = [int(h) * int(w) for h, w in npz["grid_shape"]]
            else:
                sizes = [int(w) * int(h) for _, _, w, h in npz["update_xywh"]]
            payload, kept, offset = npz[kind + "_data"], {}, 0
            for i in npz[kind + "_data_index"].tolist():
                kept[i] = payload[offset:offset + sizes[i]]
                offset += sizes[i]
            assert offset == payload.size
            for i, size in enumerate(sizes):
                message = {"kind": kind, "stamp_ns": int(npz[kind + "_stamp_ns"][i]), "data": kept.get(i),
                           "crc32": int(npz[kind + "_crc32"][i])}
                if message["data"] is not None:
                    assert zlib.crc32(message["data"].tobytes()) == message["crc32"]  # the file is what was recorded
                if kind == "grid":
                    height, width = (int(v) for v in npz["grid_shape"][i])
                    message.update(window=(width, height), origin=tuple(float(v) for v in npz["grid_origin"][i]),
                                   resolution=float(npz["grid_resolution"][i]))
                else:
                    message["window"] = tuple(int(v) for v in npz["update_xywh"][i])
                messages.append(message)
    messages.sort(key=lambda m: (m["stamp_ns"], m["kind"] != "grid"))
    return messages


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


@pytest.mark.parametrize("case", CASES)
def test_replay_publishes_the_golden_stream(case):
    """From the jump to T0 - 3 cycles on (before it, the live pre-roll's stamps
    follow the wall clock), the same messages in the same order: full grid or
    update, stamp, window (x, y, width, height; a full grid's size, origin and
    resolution) and every value."""
    run, _, folder, stream = _replayed(case)
    with open(os.path.join(folder, "meta.json")) as handle:
        t0_ns = int(round(json.load(handle)["t0"] * 1e9))
    start_ns = t0_ns - 3 * run.cycle_ns
    everything = golden_stream(folder)
    assert all(m["data"] is not None for m in everything)  # the cases keep every payload
    golden = [m for m in everything if m["stamp_ns"] >= start_ns]
    mine = [m for m in stream if m["stamp_ns"] >= start_ns]
    assert golden, "no golden message in the lockstep"
    with open(os.path.join(folder, "golden_info.json")) as handle:
        frame = json.load(handle)["frame"]
    for index, (want, got) in enumerate(zip(golden, mine)):
        where = "%s message %d of the lockstep (golden stamp %.3f s)" % (case, index, want["stamp_ns"] / 1e9)
        assert got["kind"] == want["kind"], where
        assert got["stamp_ns"] == want["stamp_ns"], where
        assert got["frame"] == frame, where
        assert got["window"] == want["window"], where
        if want["kind"] == "grid":
            assert got["origin"] == pytest.approx(want["origin"], abs=1e-9), where
            assert got["resolution"] == pytest.approx(want["resolution"], abs=1e-12), where
        assert zlib.crc32(got["data"].tobytes()) == want["crc32"], where
        if want["data"] is not None:
            differ = np.nonzero(got["data"] != want["data"])[0]
            assert differ.size == 0, "%s: %d values differ, the first at %s" % (where, differ.size,
                                                                              differ[:5].tolist())
    assert len(mine) == len(golden)
