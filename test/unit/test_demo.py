"""Tests of sim/demo.py's bookkeeping (no master): cycle-time attribution, grids + updates, arguments."""

import numpy as np
import pytest

from costmap_2d_py.sim import demo


def test_attribute_cycles_to_the_footprint_just_before():
    stamps = {"global_costmap": [10.0, 10.5, 11.0], "local_costmap": [10.2, 10.4, 10.6, 10.8]}
    samples = [(10.0004, 0.003), (10.2003, 0.004), (10.5002, 0.005), (10.8001, 0.006), (9.0, 0.1), (12.0, 0.2)]
    cycles, unattributed = demo.attribute_cycles(samples, stamps)
    assert cycles == {"global_costmap": [0.003, 0.005], "local_costmap": [0.004, 0.006]}
    # 9.0: before every footprint; 12.0: a second after the last one
    assert unattributed == 2


def test_attribute_cycles_ties_and_window():
    stamps = {"a": [5.0], "b": [5.0002]}
    cycles, unattributed = demo.attribute_cycles([(5.0005, 0.001)], stamps)
    assert cycles == {"a": [], "b": []} and unattributed == 1
    cycles, unattributed = demo.attribute_cycles([(5.0005, 0.001), (5.01, 0.002)], {"a": [5.0]}, window=(5.005, 6))
    assert cycles == {"a": [0.002]} and unattributed == 0


def test_costmap_watch_applies_updates_to_the_last_full_grid():
    watch = demo.CostmapWatch("local_costmap")
    watch.on_update(0, 0, np.array([[7]], dtype=np.int8))
    assert watch.grid is None and watch.update_count == 1  # nothing to apply it to yet
    watch.on_grid(np.zeros((3, 4), dtype=np.int8), 0.05, (1.0, 2.0), "odom")
    watch.on_update(1, 1, np.array([[1, 2], [3, 4]], dtype=np.int8))
    assert watch.grid.tolist() == [[0, 0, 0, 0], [0, 1, 2, 0], [0, 3, 4, 0]]
    assert watch.info == {"resolution": 0.05, "origin": [1.0, 2.0, 0.0]}
    assert (watch.full_count, watch.update_count, watch.frame) == (1, 2, "odom")


def test_percentile_of_nothing_is_nan():
    assert np.isnan(demo.percentile([], 50))
    assert demo.percentile([1.0, 2.0, 3.0], 50) == 2.0


def test_arguments_from_the_environment(monkeypatch):
    monkeypatch.setenv("DEMO_SECONDS", "7.5")
    monkeypatch.setenv("RVIZ", "1")
    monkeypatch.delenv("DEMO_SIM_TIME", raising=False)
    args = demo.parse_args([])
    assert (args.seconds, args.rviz, args.sim_time) == (7.5, True, False)
    monkeypatch.setenv("RVIZ", "0")
    assert demo.parse_args(["--seconds", "3"]).seconds == 3.0 and not demo.parse_args([]).rviz
    with pytest.raises(SystemExit):
        demo.parse_args(["--seconds", "0"])


def test_cycle_log_pattern():
    assert demo.CYCLE_LOG.match("Map update time: 0.003141593").group(1) == "0.003141593"
    assert demo.CYCLE_LOG.match("Map update loop missed its desired rate") is None


def test_log_watch_counts_problems_and_cycle_times():
    logs = demo.LogWatch("/demo_monitor")
    logs.on_log("/costmap_node", "DEBUG", "Map update time: 0.004", 10.5)
    logs.on_log("/sim_robot", "DEBUG", "Map update time: 0.5", 10.6)  # not the costmap node
    logs.on_log("/costmap_node", "WARN", "Map update loop missed its desired rate of 5.0Hz", 11.0)
    logs.on_log("/costmap_node", "WARN", "Map update loop missed its desired rate of 4.0Hz", 11.2)
    logs.on_log("/demo_monitor", "ERROR", "our own line", 11.3)
    logs.on_log("/map_server", "INFO", "Sending map", 11.4)
    assert logs.cycle_samples == [(10.5, 0.004)]
    assert dict(logs.problems) == {("WARN", "/costmap_node", "Map update loop missed its desired rate of #Hz"): 2}
