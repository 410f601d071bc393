"""The lockstep player's pure parts: tick schedule, batches, case parameters,
/proc parsing, golden files and result files (no ROS master; the player's
ROS side runs in test/integration/conformance_live.test)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from costmap_2d_py.sim import lockstep_player as lp

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(REPO, "test", "data", "conformance")
CASES = ["static_only", "local_laser", "voxel_cloud", "pre_hydro"]
S = 10 ** 9
CYCLE = 200000000  # 1 / 5 Hz


def event(t_s, topic, latched=False):
    return lp.BagEvent(int(round(t_s * S)), topic, "std_msgs/Empty", "d41d8cd98f00b204e9800998ecf8427e", b"",
                       latched=latched)


def params_of(case):
    with open(os.path.join(DATA, case, "params.yaml")) as handle:
        return yaml.safe_load(handle)


def test_import_needs_no_rospy():
    code = "import sys; import costmap_2d_py.sim.lockstep_player; sys.exit('rospy' in sys.modules)"
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "src"))
    assert subprocess.run([sys.executable, "-c", code], env=env).returncode == 0


def test_tick_schedule_lead_and_end():
    ticks = lp.tick_schedule(1000 * S, 1010 * S + 500000000, CYCLE)
    assert ticks[:4] == [999400000000, 999600000000, 999800000000, 1000000000000]
    assert ticks[-1] == 1010600000000  # the first tick at or after the last message
    assert np.all(np.diff(ticks) == CYCLE)
    # a last message on a tick ends the schedule there
    assert lp.tick_schedule(1000 * S, 1003 * S, CYCLE)[-1] == 1003 * S
    with pytest.raises(ValueError):
        lp.tick_schedule(1000 * S, 999 * S, CYCLE)
    with pytest.raises(ValueError):
        lp.tick_schedule(1000 * S, 1001 * S, 0)


@pytest.mark.parametrize("case", CASES)
def test_tick_schedule_is_the_reference_cycles(case):
    """The ticks from T0 - 3 cycles are exactly the stamps of the footprints the
    C++ node published after its pre-roll (it cycles twice at the first one)."""
    with open(os.path.join(DATA, case, "meta.json")) as handle:
        meta = json.load(handle)
    with open(os.path.join(DATA, case, "golden_footprint.json")) as handle:
        golden = json.load(handle)
    cycle_ns = int(round(S / lp.update_frequency(params_of(case))))
    ticks = lp.tick_schedule(int(round(meta["t0"] * S)), int(round(meta["t_end"] * S)), cycle_ns)
    stamps = [s for s in golden["stamps_ns"] if s >= ticks[0]]
    assert sorted(set(stamps)) == ticks
    assert golden["last"]["stamp_ns"] == ticks[-1]


def test_split_latched_keeps_only_the_first_latched_message():
    events = [event(1000.0, "/map", True), event(1000.0, "/tf_static", True), event(1000.0, "/tf"),
              event(1001.0, "/map", True)]
    first, rest = lp.split_latched(events)
    assert first == events[:2]
    assert rest == events[2:]


def test_bag_start_skips_latched_stamps():
    events = [event(990.0, "/map", True), event(1000.0, "/tf"), event(1000.1, "/scan")]
    assert lp.bag_start_ns(events) == 1000 * S
    assert lp.bag_start_ns([event(990.0, "/map", True)]) == 990 * S


def test_tick_batches_tf_first_each_event_once():
    events = [event(1000.0, "/tf"), event(1000.0, "/scan"), event(1000.1, "/scan"), event(1000.15, "/tf"),
              event(1000.2, "/tf_static"), event(1000.45, "/scan")]
    ticks = [999800000000, 1000000000000, 1000200000000, 1000400000000]
    batches = lp.tick_batches(events, ticks)
    assert batches[0] == ([], [])
    assert batches[1] == ([events[0]], [events[1]])
    assert batches[2] == ([events[3], events[4]], [events[2]])
    assert batches[3] == ([], [])  # 1000.45 is after the last tick: not played


def test_update_frequency_and_voxel_topics_from_params():
    assert lp.update_frequency(params_of("local_laser")) == 5.0
    assert lp.update_frequency({}) == 5.0  # the reference's default
    with pytest.raises(ValueError):
        lp.update_frequency({"costmap_node": {"costmap": {"update_frequency": 0.0}}})
    assert lp.expected_voxel_topics(params_of("voxel_cloud")) == ["/costmap_node/costmap/voxel_layer/voxel_grid"]
    for case in ("static_only", "local_laser", "pre_hydro"):
        assert lp.expected_voxel_topics(params_of(case)) == []
    # the topic is the one the C++ node published the golden voxel grid on
    with np.load(os.path.join(DATA, "voxel_cloud", "voxel_grid.npz")) as npz:
        assert str(npz["topic"]) == "/costmap_node/costmap/voxel_layer/voxel_grid"
    off = {"costmap_node": {"costmap": {"plugins": [{"name": "v", "type": "costmap_2d::VoxelLayer"}],
                                        "v": {"publish_voxel_map": False}}}}
    assert lp.expected_voxel_topics(off) == []


PROC_NET_TCP = """\
  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout inode
   0: 0100007F:5C83 0100007F:A1B2 01 00000000:00000000 00:00000000 00000000     0        0 1 1
   1: 0100007F:A1B2 0100007F:5C83 01 00000000:0000012C 00:00000000 00000000     0        0 2 1
   2: 0100007F:2B67 00000000:0000 0A 00000000:00000000 00:00000000 00000000     0        0 3 1
"""


def test_parse_proc_net_tcp():
    queues = lp.parse_proc_net_tcp(PROC_NET_TCP)
    assert queues[(0x5C83, 0xA1B2)] == 0
    assert queues[(0xA1B2, 0x5C83)] == 300
    assert queues[(0x2B67, 0)] == 0
    assert len(queues) == 3


def test_tcp_receive_queues_reads_both_families(tmp_path):
    (tmp_path / "net").mkdir()
    (tmp_path / "net" / "tcp").write_text(PROC_NET_TCP)
    six = PROC_NET_TCP.splitlines()[0] + "\n   0: 00000000000000000000000001000000:1F90 " \
        "00000000000000000000000001000000:C350 01 00000000:00000010 00:00000000 00000000 0 0 4 1\n"
    (tmp_path / "net" / "tcp6").write_text(six)
    queues = lp.tcp_receive_queues(str(tmp_path))
    assert queues[(0xA1B2, 0x5C83)] == 300
    assert queues[(0x1F90, 0xC350)] == 16


def fake_proc(tmp_path, processes):
    """processes: {pid: (session, {tid: state})}; names with spaces and ')' as Linux allows."""
    for pid, (sid, threads) in processes.items():
        base = tmp_path / str(pid)
        (base / "task").mkdir(parents=True)
        (base / "stat").write_text("%d (py thon) x) S 1 %d %d 0 -1\n" % (pid, pid, sid))
        for tid, state in threads.items():
            (base / "task" / str(tid)).mkdir()
            (base / "task" / str(tid) / "stat").write_text("%d (py thon) x) %s 1 %d %d 0\n" % (tid, state, pid, sid))
    return str(tmp_path)


def test_session_pids_and_thread_states(tmp_path):
    proc = fake_proc(tmp_path, {100: (100, {100: "S", 101: "S"}), 102: (100, {102: "S"}),
                                200: (200, {200: "R"})})
    assert sorted(lp.session_pids(100, proc)) == [100, 102]
    assert lp.thread_states([100, 102], proc) == {(100, 100): "S", (100, 101): "S", (102, 102): "S"}
    assert lp.threads_idle([100, 102], proc)
    assert not lp.threads_idle([100, 200], proc)
    assert lp.threads_idle([999], proc)  # a process that is gone has no threads


def test_thread_in_disk_sleep_is_busy(tmp_path):
    proc = fake_proc(tmp_path, {100: (100, {100: "S", 101: "D"})})
    assert not lp.threads_idle([100], proc)


def test_load_golden_arrays():
    golden = lp.load_golden(os.path.join(DATA, "voxel_cloud"))
    assert golden["grid"].dtype == np.int8 and golden["grid"].shape == (100, 100)
    assert golden["info"]["width"] == 100 and golden["info"]["frame"] == "odom"
    assert len(golden["footprint"]["last"]["points"]) == 16
    assert golden["voxel"]["data"].dtype == np.uint32 and golden["voxel"]["data"].shape == (100, 100)
    assert lp.load_golden(os.path.join(DATA, "local_laser"))["voxel"] is None


def _result_from_golden(case):
    golden = lp.load_golden(os.path.join(DATA, case))
    result = lp.PlayResult()
    result.grid = golden["grid"].copy()
    result.info = {k: golden["info"][k] for k in ("resolution", "origin", "width", "height", "frame", "stamp_ns")}
    last = golden["footprint"]["last"]
    result.footprint = {"stamp_ns": last["stamp_ns"], "frame": last["frame"],
                        "points": np.asarray(last["points"], dtype=np.float32)}
    result.footprint_count = 1
    if golden["voxel"] is not None:
        voxel = golden["voxel"]
        result.voxels = {str(voxel["topic"]): {"data": voxel["data"], "origin": voxel["origin"].astype(np.float32),
                                               "resolutions": voxel["resolutions"], "size": voxel["size"],
                                               "stamp_ns": int(voxel["stamp_ns"]), "frame": "odom"}}
    return result, golden


def test_compare_with_golden_lines():
    result, golden = _result_from_golden("voxel_cloud")
    assert lp.compare_with_golden(result, golden) == [
        "grid: 10000 / 10000 cells equal", "info: equal", "last footprint: equal", "voxel grid: equal"]
    result.grid[0, :3] = 100
    result.info["origin"] = [0.0, 0.0, 0.0]
    result.footprint["points"][0, 0] += np.float32(1e-3)
    lines = lp.compare_with_golden(result, golden)
    changed = int(np.count_nonzero(golden["grid"][0, :3] != 100))
    assert lines[0] == "grid: %d / 10000 cells equal" % (10000 - changed)
    assert lines[1] == "info: different in origin"
    assert lines[2] == "last footprint: different"


def test_write_result_files(tmp_path):
    result, golden = _result_from_golden("voxel_cloud")
    result.stats = {"ticks": 57}
    lp.write_result(result, str(tmp_path))
    assert np.array_equal(np.load(str(tmp_path / "costmap.npy")), golden["grid"])
    with open(str(tmp_path / "info.json")) as handle:
        assert json.load(handle)["origin"] == golden["info"]["origin"]
    with open(str(tmp_path / "footprint.json")) as handle:
        points = json.load(handle)["last"]["points"]
    assert np.array_equal(np.asarray(points, dtype=np.float32),
                          np.asarray(golden["footprint"]["last"]["points"], dtype=np.float32))
    with np.load(str(tmp_path / "voxel_grid.npz")) as npz:
        assert np.array_equal(npz["data"], golden["voxel"]["data"])
    with open(str(tmp_path / "run.json")) as handle:
        assert json.load(handle)["stats"] == {"ticks": 57}
