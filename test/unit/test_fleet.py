"""tools/fleet.py: many bags on a local Dask cluster give, bag for bag, the single-bag replay's grid; bad bags and
dying workers are reported by name while the rest finish; the summary and compare numbers, recomputed here.

The bags are sim/fleet_bags.py's (3 s drives); the cluster has 2 worker processes on 127.0.0.1.
"""

import csv
import math
import os
import shutil

import numpy as np
import pytest

from costmap_2d_py.sim import fleet_bags
from costmap_2d_py.tools import fleet, replay

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PARAMS_A = os.path.join(REPO, "test", "data", "fleet", "params_a.yaml")
PARAMS_B = os.path.join(REPO, "test", "data", "fleet", "params_b.yaml")
DURATION_S = 3.0
UPDATE_HZ = 5.0


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    folder = str(tmp_path_factory.mktemp("fleet_bags"))
    good = fleet_bags.write_fleet_bags(folder, count=3, duration_s=DURATION_S)
    truncated = os.path.join(folder, "truncated.bag")
    with open(good[0], "rb") as src, open(truncated, "wb") as dst:
        dst.write(src.read(os.path.getsize(good[0]) // 3))
    garbage = os.path.join(folder, "garbage.bag")
    with open(garbage, "wb") as handle:
        handle.write(b"#ROSBAG V2.0\n" + bytes(range(256)) * 8)
    return {"good": good, "truncated": truncated, "garbage": garbage}


@pytest.fixture(scope="module")
def cluster():
    with fleet.Cluster(workers=2) as local:
        yield local


@pytest.fixture(scope="module")
def client(cluster):
    return cluster.client


@pytest.fixture(scope="module")
def single(bags):
    """Each good bag replayed in this process, one by one, with A and B: the
    OccupancyGrid data, the info and the robot's poses and outline costs per
    cycle (computed here, edge by edge with raytrace_line)."""
    out = {}
    for name, path in (("a", PARAMS_A), ("b", PARAMS_B)):
        params = replay.load_params_yaml(path)
        for bag in bags["good"]:
            run = replay.BagReplay(params, replay.read_bag_events(bag))
            cycles = []

            def on_cycle(tick_ns, costmap_ros, cycles=cycles):
                costmap = costmap_ros.get_layered_costmap().get_costmap()
                x, y, yaw, _ = costmap_ros.get_robot_pose()
                cycles.append((tick_ns, x, y, outline_cost(costmap, costmap_ros.get_oriented_footprint())))

            costmap_ros = run.run(on_cycle=on_cycle)
            layered = costmap_ros.get_layered_costmap()
            costmap = layered.get_costmap()
            out[name, bag] = {
                "data": replay.occupancy_grid_data(costmap),
                "info": replay.grid_info(costmap, layered.get_global_frame_id(), run.final_stamp_ns),
                "cycles": cycles, "ticks": run.ticks_done, "preroll": run.preroll_ticks,
            }
    return out


def outline_cost(costmap, footprint):
    """Nav2's footprintCost, written out: each edge's raytrace cells, the closing edge too; 254 off the grid."""
    cells = []
    for wx, wy in np.asarray(footprint)[:, :2]:
        inside = costmap.world_to_map(wx, wy)
        if inside is None:
            return 254
        cells.append(inside)
    worst = 0
    for k in range(len(cells)):
        (x0, y0), (x1, y1) = cells[k], cells[(k + 1) % len(cells)]
        for mx, my in costmap.raytrace_line(x0, y0, x1, y1):
            worst = max(worst, costmap.get_cost(int(mx), int(my)))
    return worst


def occupancy_class(data):
    """The class names of OccupancyGrid values: 0 free, 1..98 cost, 99 inscribed, 100 lethal, -1 unknown."""
    values = np.asarray(data).astype(np.int16)
    names = np.full(values.shape, "cost", dtype=object)
    names[values == 0] = "free"
    names[values == 99] = "inscribed"
    names[values == 100] = "lethal"
    names[values == -1] = "unknown"
    return names


def test_world_to_map_gives_what_outline_cost_expects():
    # outline_cost above relies on world_to_map returning None off the grid
    from costmap_2d_py.costmap_2d import Costmap2D

    grid = Costmap2D(10, 10, 0.1, 0.0, 0.0)
    assert grid.world_to_map(-0.05, 0.5) is None
    assert tuple(grid.world_to_map(0.55, 0.25)) == (5, 2)


def test_multi_bag_replay_equals_single_bag_replays_and_reports_bad_bags(bags, client, single):
    order = [bags["good"][0], bags["truncated"], bags["good"][1], bags["garbage"], bags["good"][2]]
    results = fleet.run_fleet(order, replay.load_params_yaml(PARAMS_A), client=client, progress=False)
    assert [r["bag"] for r in results] == order
    for result in results:
        if result["bag"] in (bags["truncated"], bags["garbage"]):
            assert not result["ok"]
            assert result["error"].startswith("ROSBag"), result["error"]
            continue
        assert result["ok"], result["error"]
        expected = single["a", result["bag"]]
        from costmap_2d_py.ros.publisher import translate_costs

        data = translate_costs(result["costs"])
        assert data.dtype == np.int8 and data.shape == expected["data"].shape
        assert np.array_equal(data, expected["data"])
        assert result["info"] == expected["info"]
        assert result["cycles"] == expected["ticks"]
        path = result["path"]
        assert path[:, 0].astype(np.int64).tolist() == [c[0] for c in expected["cycles"]]
        np.testing.assert_array_equal(path[:, 1:3], np.array([c[1:3] for c in expected["cycles"]]))
        assert path[:, 4].astype(int).tolist() == [c[3] for c in expected["cycles"]]

    rows = [fleet.summary_row(label, r) for label, r in zip(fleet.bag_labels(order), results)]
    bad = [(row["bag"], row["status"]) for row in rows if row["status"] != "ok"]
    assert bad == [("truncated", "error"), ("garbage", "error")]
    assert "Unindexed" in rows[1]["error"]
    # the workers that replayed keep their cached kernels lean, as the node does
    installed = client.run(_lean_cache_installed)
    assert any(installed.values()), installed


def _lean_cache_installed():
    import sys

    module = sys.modules.get("costmap_2d_py.kernels.lean_cache")
    return module is not None and module._installed


def test_summary_row_numbers(bags, client, single):
    bag = bags["good"][1]
    (result,) = fleet.run_fleet([bag], replay.load_params_yaml(PARAMS_A), client=client, progress=False)
    row = fleet.summary_row("drive_1", result)
    expected = single["a", bag]
    data = expected["data"]
    # bag time: /map, /tf_static and the first /tf at T0; the last /tf DURATION_S later
    assert row["duration_s"] == pytest.approx(DURATION_S, abs=1e-9)
    # the pre-roll (at least 3 cycles, the robot standing), then T0 + k / 5 Hz from k = -3 to the last message
    assert expected["preroll"] >= 3
    assert row["cycles"] == expected["preroll"] + 3 + int(math.ceil(DURATION_S * UPDATE_HZ)) + 1
    assert len(result["path"]) == row["cycles"] - expected["preroll"]
    assert result["path"][0, 0] == fleet_bags.T0_NS - 3 * 10 ** 9 / UPDATE_HZ
    assert (row["width"], row["height"], row["resolution"]) == (160, 160, 0.05)
    assert row["lethal"] == int(np.count_nonzero(data == 100))
    assert row["inscribed"] == int(np.count_nonzero(data == 99))
    assert row["unknown"] == int(np.count_nonzero(data == -1)) == 0
    # the room's walls alone are lethal: at least its outer ring of 3 cells
    assert row["lethal"] >= 4 * 3 * (160 - 3)
    costs = [c[3] for c in expected["cycles"]]
    assert row["max_footprint_cost"] == max(costs)
    worst = costs.index(max(costs))
    assert row["max_footprint_cost_at_s"] == pytest.approx(
        (expected["cycles"][worst][0] - fleet_bags.T0_NS) / 1e9, abs=1e-6)
    assert row["time_s"] > 0 and row["status"] == "ok" and row["error"] == ""


def test_a_task_whose_worker_dies_is_retried_then_reported(bags, client):
    order = list(bags["good"])
    results = fleet.run_tasks(client, [(b, replay.load_params_yaml(PARAMS_A), "costmap_node", "costmap")
                                       for b in order], progress=False, worker_retries=1,
                              exit_for_test={order[1]})
    assert [r["ok"] for r in results] == [True, False, True]
    assert results[1]["bag"] == order[1]
    assert results[1]["error"].startswith("its worker died 2 times (KilledWorker"), results[1]["error"]
    # the cluster still has its two workers (the nanny restarted the one that died)
    client.wait_for_workers(2, timeout=60)


def test_compare_counts_against_numpy(bags, client, single):
    pairs = fleet.run_compare(bags["good"], replay.load_params_yaml(PARAMS_A), replay.load_params_yaml(PARAMS_B),
                              client=client, progress=False)
    total_crossings = 0
    for bag, (result_a, result_b) in zip(bags["good"], pairs):
        row, changes, crossings = fleet.compare_row("x", result_a, result_b)
        a, b = single["a", bag], single["b", bag]
        names_a, names_b = occupancy_class(a["data"]), occupancy_class(b["data"])
        differ = names_a != names_b
        assert row["changed_cells"] == int(np.count_nonzero(differ)) > 0
        expected = {}
        for name_a, name_b in zip(names_a[differ], names_b[differ]):
            expected["%s->%s" % (name_a, name_b)] = expected.get("%s->%s" % (name_a, name_b), 0) + 1
        got = dict((t.rsplit(" ", 1)[0], int(t.rsplit(" ", 1)[1])) for t in row["transitions"].split("; "))
        assert got == expected
        order = {"free": 0, "cost": 1, "inscribed": 2, "lethal": 3}
        more = sum(n for k, n in expected.items() if "unknown" not in k
                   and order[k.split("->")[1]] > order[k.split("->")[0]])
        assert row["more_severe"] == more
        assert row["more_severe"] + row["less_severe"] + row["unknown_changed"] == row["changed_cells"]
        # B pads the footprint and inflates further: more severe everywhere near an obstacle
        assert row["more_severe"] > row["less_severe"]

        # crossings: cycle by cycle, inscribed (253) or lethal (254) in one and not the other
        want = []
        for (t, x, y, cost_a), (t_b, _, _, cost_b) in zip(a["cycles"], b["cycles"]):
            assert t == t_b
            if (cost_a == 254) != (cost_b == 254):
                want.append((t, cost_a, cost_b, "lethal"))
            elif (cost_a in (253, 254)) != (cost_b in (253, 254)):
                want.append((t, cost_a, cost_b, "inscribed"))
        assert [(c[0], c[3], c[4], c[5]) for c in crossings] == want
        assert row["crossings_inscribed"] == sum(1 for w in want if w[3] == "inscribed")
        assert row["crossings_lethal"] == sum(1 for w in want if w[3] == "lethal")
        total_crossings += len(want)
    # the wider robot meets inscribed cost by the boxes beside its path where the narrow one does not
    assert total_crossings > 0


def test_cost_classes_follow_cost_values():
    costs = np.array([0, 1, 128, 252, 253, 254, 255], dtype=np.uint8)
    names = [fleet.CLASS_NAMES[c] for c in fleet.cost_classes(costs)]
    assert names == ["free", "cost", "cost", "cost", "inscribed", "lethal", "unknown"]
    with pytest.raises(ValueError):
        fleet.cost_classes(np.zeros(3, dtype=np.int8))


def test_footprint_off_the_grid_is_lethal():
    from costmap_2d_py.costmap_2d import Costmap2D

    grid = Costmap2D(20, 20, 0.1, 0.0, 0.0)
    grid.set_cost(10, 5, 200)
    inside = np.array([[0.55, 0.25], [1.55, 0.25], [1.55, 0.85], [0.55, 0.85]])
    assert fleet.footprint_cost(grid, inside) == 0
    assert fleet.footprint_cost(grid, inside + [0.0, 0.3]) == 200  # the bottom edge runs through (10, 5)
    assert fleet.footprint_cost(grid, inside - [1.0, 0.0]) == 254


def test_tables_and_outputs(bags, client, tmp_path):
    results = fleet.run_fleet(bags["good"][:1] + [bags["garbage"]], replay.load_params_yaml(PARAMS_A),
                              client=client, progress=False)
    rows = [fleet.summary_row(label, r) for label, r in zip(("drive_0", "garbage"), results)]
    text = fleet.write_table(rows, fleet.SUMMARY_COLUMNS, str(tmp_path / "s.csv"), str(tmp_path / "s.md"))
    with open(tmp_path / "s.csv") as handle:
        back = list(csv.DictReader(handle))
    assert [r["bag"] for r in back] == ["drive_0", "garbage"]
    assert back[0]["lethal"] == str(rows[0]["lethal"]) and back[1]["status"] == "error"
    assert text.splitlines()[0] == "| " + " | ".join(fleet.SUMMARY_COLUMNS) + " |"
    assert len(text.splitlines()) == 4
    data = fleet.write_bag_outputs(str(tmp_path / "drive_0"), results[0])
    assert np.array_equal(np.load(tmp_path / "drive_0" / "costmap.npy"), data)
    with open(tmp_path / "drive_0" / "costmap.png", "rb") as handle:
        assert handle.read(8) == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / "drive_0" / "path.csv") as handle:
        assert len(handle.read().splitlines()) == 1 + results[0]["cycles"] - results[0]["preroll_cycles"]


def test_bag_labels_and_globs(tmp_path):
    assert fleet.bag_labels(["a/x.bag", "b/x.bag", "c/y.bag"]) == ["x", "x_2", "y"]
    for name in ("b.bag", "a.bag"):
        shutil.copy(os.devnull, str(tmp_path / name))
    assert fleet.expand_bags([str(tmp_path / "*.bag"), "z.bag"]) == [
        str(tmp_path / "a.bag"), str(tmp_path / "b.bag"), "z.bag"]
    with pytest.raises(ValueError):
        fleet.expand_bags([str(tmp_path / "*.nothing")])


def test_the_local_cluster_is_loopback_only_without_dashboard(cluster, client):
    import sys

    info = client.scheduler_info()
    assert info["address"].startswith("tcp://127.0.0.1:")
    assert len(info["workers"]) == 2
    for address, worker in info["workers"].items():
        assert address.startswith("tcp://127.0.0.1:") and worker["nthreads"] == 1
        assert worker["nanny"].startswith("tcp://127.0.0.1:")
    # the scheduler's HTTP server (health and metrics routes only) listens on loopback alone
    sockets = [s.getsockname()[0] for s in cluster.cluster.scheduler.http_server._sockets.values()]
    assert sockets and set(sockets) == {"127.0.0.1"}
    assert "distributed.dashboard.scheduler" not in sys.modules


def test_command_line_on_an_existing_scheduler(bags, client, tmp_path, capsys):
    out = tmp_path / "out"
    status = replay.main(["--params", PARAMS_A, "--bag", bags["good"][2], "--bag", bags["truncated"],
                          "--out", str(out), "--scheduler", client.scheduler.address, "--no-progress"])
    assert status == 1  # one bag failed
    printed = capsys.readouterr()
    assert printed.out.strip().endswith("1 failed -> %s" % out)
    assert "[ERROR] truncated: ROSBagUnindexedException" in printed.err
    with open(out / "summary.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["bag"], r["status"]) for r in rows] == [("drive_2", "ok"), ("truncated", "error")]
    # the grid the single replay gives for that bag
    assert np.array_equal(np.load(out / "drive_2" / "costmap.npy"),
                          replay.occupancy_grid_data(
                              replay.BagReplay(replay.load_params_yaml(PARAMS_A),
                                               replay.read_bag_events(bags["good"][2])).run()
                              .get_layered_costmap().get_costmap()))
    assert not (out / "truncated").exists()
