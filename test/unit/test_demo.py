"""Tests of ros/demo.py's bookkeeping (no master): cycle-time attribution, grids + updates, arguments."""

from types import SimpleNamespace

import numpy as np
import pytest

from costmap_2d_py.ros import demo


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
    info = SimpleNamespace(width=4, height=3, resolution=0.05,
                           origin=SimpleNamespace(position=SimpleNamespace(x=1.0, y=2.0)))
    watch.on_update(SimpleNamespace(x=0, y=0, width=1, height=1, data=np.array([7], dtype=np.int8)))
    assert watch.grid is None and watch.update_count == 1  # nothing to apply it to yet
    watch.on_grid(SimpleNamespace(info=info, header=SimpleNamespace(frame_id="odom"),
                                  data=np.zeros(12, dtype=np.int8)))
    watch.on_update(SimpleNamespace(x=1, y=1, width=2, height=2, data=np.array([1, 2, 3, 4], dtype=np.int8)))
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
