#!/usr/bin/env python3
"""How the cost of a cycle grows with the work: window size, cloud size, sources, costmaps (in-process).

    /usr/bin/python3 bench/bench_scale.py [--cycles 8] [--only window,cloud,sources,two] [--json OUT.json]

Each point is a Costmap2DROS on an InMemoryHost stepped cycle by cycle at
5 Hz (update_map + publish_step), the robot moving 2 cm and 0.01 rad a cycle;
its CPU per cycle (time.process_time: every thread) includes the cycle's
incoming messages, decoded from their serialized bytes as the live node does
(sensor_data.*_from_bytes), and their callbacks, and what it publishes
turned into ROS messages and serialized (bench_cycles.SerializingSink). Median over --cycles cycles
after two warm-up cycles. Not counted: rospy's socket reads and threads.

Series:
- window: a rolling obstacle + inflation costmap of 3, 6, 12, 24 m at
  0.05 m with one 720-beam laser (10 Hz: two scans a cycle);
- cloud: a rolling 5 x 5 m voxel + inflation costmap fed one PointCloud2 of
  10^3 .. 10^6 points a cycle (5 Hz), the points spread over 0.5-3 m in
  front of a camera 0.9 m up; the 10^6 row says whether 5 Hz holds on one
  core (CPU per cycle < 200 ms);
- sources: a 6 m rolling obstacle costmap with 1, 4 or 8 LaserScan sources
  at 30 Hz (6 scans per source a cycle);
- two costmaps: a 20 x 20 m global (static map + obstacle + inflation) and a
  6 m rolling local (obstacle + inflation) costmap on one host, one laser
  feeding both, against each alone.

The table rows go to `make bench` (run_all.py); the figures and a plot are
written to build/bench/scale.md and build/bench/scale.png (matplotlib).
"""

import argparse
import math
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

import numpy as np  # noqa: E402

from costmap_2d_py import sensor_data  # noqa: E402
from costmap_2d_py.host import InMemoryHost  # noqa: E402

NODE = "/bench_scale"
CYCLE_S = 0.2
BEAMS = 720
ONE_CORE_BUDGET_MS = 1000.0 * CYCLE_S


def _obstacle_layer(sources):
    layer = {"observation_sources": " ".join(sorted(sources))}
    layer.update(sources)
    return layer


def _laser_source(topic):
    return {"sensor_frame": "laser", "data_type": "LaserScan", "topic": topic, "marking": True, "clearing": True,
            "obstacle_range": 2.5, "raytrace_range": 3.0}


def _rolling(size_m, plugins, **layers):
    costmap = {"global_frame": "odom", "robot_base_frame": "base_link", "update_frequency": 5.0,
               "publish_frequency": 5.0, "transform_tolerance": 0.5, "rolling_window": True,
               "width": float(size_m), "height": float(size_m), "resolution": 0.05, "robot_radius": 0.25,
               "plugins": plugins, "inflation_layer": {"inflation_radius": 0.55, "cost_scaling_factor": 10.0}}
    costmap.update(layers)
    return costmap


OBSTACLE = {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"}
VOXEL = {"name": "voxel_layer", "type": "costmap_2d::VoxelLayer"}
STATIC = {"name": "static_layer", "type": "costmap_2d::StaticLayer"}
INFLATION = {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}


def cloud2_bytes(points, stamp, frame_id="camera"):
    """A serialized sensor_msgs/PointCloud2 (x, y, z float32, point_step 16) of (N, 3) points."""
    n = points.shape[0]
    record = np.zeros((n, 4), dtype="<f4")
    record[:, :3] = points
    frame = frame_id.encode()
    secs = int(math.floor(stamp))
    nsecs = int(round((stamp - secs) * 1e9))
    fields = b"".join(struct.pack("<I", 1) + name.encode() + struct.pack("<IBI", 4 * k, 7, 1)
                      for k, name in enumerate("xyz"))
    return (struct.pack("<III", 0, secs, nsecs) + struct.pack("<I", len(frame)) + frame + struct.pack("<II", 1, n)
            + struct.pack("<I", 3) + fields + struct.pack("<?II", False, 16, 16 * n) + struct.pack("<I", 16 * n)
            + record.tobytes() + b"\0")


def scan_bytes(ranges, stamp, frame_id="laser"):
    """A serialized sensor_msgs/LaserScan of a 360-degree scan."""
    frame = frame_id.encode()
    secs = int(math.floor(stamp))
    nsecs = int(round((stamp - secs) * 1e9))
    increment = 2 * math.pi / ranges.size
    return (struct.pack("<III", 0, secs, nsecs) + struct.pack("<I", len(frame)) + frame
            + struct.pack("<7f", -math.pi, -math.pi + increment * (ranges.size - 1), increment, 0.0, 0.1, 0.05, 6.0)
            + struct.pack("<I", ranges.size) + ranges.astype("<f4").tobytes() + struct.pack("<I", 0))


class Rig:
    """Costmaps on one InMemoryHost, a moving robot, and per-cycle messages from their bytes."""

    def __init__(self, costmaps, rng):
        from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS

        self.host = InMemoryHost(NODE, params={NODE.strip("/"): costmaps}, now=100.0)
        self.x = self.y = self.yaw = 0.0
        self.rng = rng
        self.host.transforms.set("map", "odom", (0.0, 0.0, 0.0))
        self._set_pose()
        self.host.transforms.set("base_link", "laser", (0.2, 0.0, 0.15))
        pitch = math.radians(12.0)
        q = (0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2))
        self.host.transforms.set("base_link", "camera", (0.1, 0.0, 0.9), quaternion=q)
        self.messages = []  # (topic, decoder, bytes factory) per cycle, in order
        self.costmaps = [Costmap2DROS(name, self.host, wait_for_transform=False) for name in sorted(costmaps)]
        # published grids, updates and footprints are turned into ROS messages and serialized, as live
        from bench_cycles import SerializingSink

        self.sink = SerializingSink()
        for costmap in self.costmaps:
            self.sink.attach(self.host, costmap)

    def _set_pose(self):
        self.host.transforms.set("odom", "base_link", (self.x, self.y, 0.0), yaw=self.yaw)

    def cycle(self):
        import time

        self.host.advance(CYCLE_S)
        self.x += 0.02 * math.cos(self.yaw)
        self.y += 0.02 * math.sin(self.yaw)
        self.yaw += 0.01
        self._set_pose()
        now = self.host.now()
        payloads = [(topic, decoder, make(now)) for topic, decoder, make in self.messages]
        start = time.process_time()
        for topic, decoder, raw in payloads:
            self.host.publish(topic, decoder(raw))
        for costmap in self.costmaps:
            costmap.update_map()
            costmap.publish_step()
        return 1000.0 * (time.process_time() - start)

    def measure(self, cycles):
        for _ in range(2):
            self.cycle()
        return [self.cycle() for _ in range(cycles)]


def _scans(rig, topic, per_cycle):
    def make_one(now):
        return scan_bytes(rig.rng.uniform(0.3, 5.0, BEAMS).astype(np.float32), now)
    for k in range(per_cycle):
        rig.messages.append((topic, sensor_data.laser_scan_from_bytes,
                             lambda now, k=k: make_one(now - CYCLE_S + (k + 1) * CYCLE_S / per_cycle)))


def window_series(cycles, rng):
    rows = []
    for size in (3, 6, 12, 24):
        costmap = _rolling(size, [OBSTACLE, INFLATION], obstacle_layer=_obstacle_layer({"laser": _laser_source("/scan")}))
        rig = Rig({"local_costmap": costmap}, rng)
        _scans(rig, "/scan", 2)
        values = rig.measure(cycles)
        cells = int(size / 0.05) ** 2
        rows.append(common.row("scale", "rolling window %d m (%d cells), 1 laser" % (size, cells), values, unit="ms",
                               metric="cpu", work=cells, work_unit="cells", p95=common.percentile(values, 95)))
        common.progress("window %d m: %.2f ms" % (size, common.median(values)))
    return rows


def _cloud_points(rng, n):
    # a camera's view: points 0.5-3 m ahead, across 60 degrees, 0-1.5 m up, in the camera frame (x forward)
    distance = rng.uniform(0.5, 3.0, n)
    bearing = rng.uniform(-0.5, 0.5, n)
    height = rng.uniform(-0.9, 0.6, n)
    return np.stack([distance * np.cos(bearing), distance * np.sin(bearing), height], axis=1).astype(np.float32)


def cloud_series(cycles, rng):
    rows = []
    for exponent in (3, 4, 5, 6):
        n = 10 ** exponent
        points = _cloud_points(rng, n)
        voxel = {"origin_z": 0.0, "z_resolution": 0.2, "z_voxels": 10, "mark_threshold": 0,
                 "unknown_threshold": 15, "max_obstacle_height": 2.0, "observation_sources": "camera",
                 "camera": {"sensor_frame": "camera", "data_type": "PointCloud2", "topic": "/camera/points",
                            "marking": True, "clearing": True, "min_obstacle_height": 0.05,
                            "max_obstacle_height": 2.0, "obstacle_range": 3.0, "raytrace_range": 3.5}}
        rig = Rig({"local_costmap": _rolling(5, [VOXEL, INFLATION], voxel_layer=voxel)}, rng)
        rig.messages.append(("/camera/points", sensor_data.point_cloud2_from_bytes,
                             lambda now, p=points: cloud2_bytes(p, now)))
        values = rig.measure(cycles if n < 10 ** 6 else max(3, cycles // 2))
        med = common.median(values)
        note = ""
        if n == 10 ** 6:
            note = "5 Hz on one core %s: %.0f ms CPU per 200 ms cycle" % (
                "holds" if med < ONE_CORE_BUDGET_MS else "does NOT hold", med)
        rows.append(common.row("scale", "PointCloud2 of 10^%d points into a 5 m voxel costmap" % exponent, values,
                               unit="ms", metric="cpu", work=n, work_unit="points", p95=common.percentile(values, 95),
                               budget=("max", ONE_CORE_BUDGET_MS) if n == 10 ** 6 else None, notes=note))
        common.progress("cloud 10^%d: %.2f ms" % (exponent, med))
    return rows


def sources_series(cycles, rng):
    rows = []
    for count in (1, 4, 8):
        sources = {"laser%d" % k: _laser_source("/scan%d" % k) for k in range(count)}
        rig = Rig({"local_costmap": _rolling(6, [OBSTACLE, INFLATION], obstacle_layer=_obstacle_layer(sources))}, rng)
        for k in range(count):
            _scans(rig, "/scan%d" % k, 6)
        values = rig.measure(cycles)
        rows.append(common.row("scale", "%d LaserScan source%s at 30 Hz, 6 m window" % (count, "" if count == 1 else "s"),
                               values, unit="ms", metric="cpu", work=6 * count, work_unit="scans",
                               p95=common.percentile(values, 95)))
        common.progress("sources %d: %.2f ms" % (count, common.median(values)))
    return rows


def _publish_static_map(rig, size_cells=400):
    """A 20 x 20 m map with a wall every 2 m, on /map."""
    occupancy = np.zeros((size_cells, size_cells), dtype=np.int8)
    occupancy[::40, :] = 100
    grid = common.light_occupancy_grid(occupancy, 0.05, -10.0, -10.0, "map", rig.host.now())
    rig.host.publish("/map", grid)


def two_costmaps_series(cycles, rng):
    laser = {"laser": _laser_source("/scan")}
    global_costmap = {"global_frame": "map", "robot_base_frame": "base_link", "update_frequency": 5.0,
                      "publish_frequency": 5.0, "transform_tolerance": 0.5, "rolling_window": False,
                      "robot_radius": 0.25, "plugins": [STATIC, OBSTACLE, INFLATION],
                      "static_layer": {"map_topic": "/map"}, "obstacle_layer": _obstacle_layer(laser),
                      "inflation_layer": {"inflation_radius": 0.55, "cost_scaling_factor": 10.0}}
    local_costmap = _rolling(6, [OBSTACLE, INFLATION], obstacle_layer=_obstacle_layer(laser))
    rows = []
    for label, costmaps in (("global alone", {"global_costmap": global_costmap}),
                            ("local alone", {"local_costmap": local_costmap}),
                            ("global + local in one process", {"global_costmap": global_costmap,
                                                               "local_costmap": local_costmap})):
        rig = Rig(costmaps, rng)
        if "global_costmap" in costmaps:
            _publish_static_map(rig)
        _scans(rig, "/scan", 2)
        values = rig.measure(cycles)
        rows.append(common.row("scale", "two costmaps: %s" % label, values, unit="ms", metric="cpu",
                               p95=common.percentile(values, 95)))
        common.progress("%s: %.2f ms" % (label, common.median(values)))
    return rows


def write_outputs(rows, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "scale.md"), "w") as handle:
        handle.write("\n".join(common.table_lines(rows)) + "\n")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        common.progress("matplotlib missing: no scale.png")
        return
    groups = (("rolling window", "window side (m)", lambda r: float(r["item"].split()[2])),
              ("PointCloud2", "points per cycle", lambda r: float(10 ** int(r["item"].split("^")[1].split()[0]))),
              ("LaserScan source", "sources at 30 Hz", lambda r: float(r["item"].split()[0])))
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    for axis, (key, xlabel, x_of) in zip(axes, groups):
        chosen = [r for r in rows if key in r["item"]]
        if not chosen:
            continue
        xs = [x_of(r) for r in chosen]
        axis.plot(xs, [r["median"] for r in chosen], "o-", label="median")
        axis.plot(xs, [r["p95"] for r in chosen], "x--", label="p95")
        if key == "PointCloud2":
            axis.set_xscale("log")
            axis.set_yscale("log")
            axis.axhline(ONE_CORE_BUDGET_MS, color="r", lw=0.8, label="200 ms (5 Hz, one core)")
        axis.set_xlabel(xlabel)
        axis.set_ylabel("CPU per cycle (ms)")
        axis.set_title(key)
        axis.legend(fontsize=7)
    two = [r for r in rows if r["item"].startswith("two costmaps")]
    if two:
        axes[3].bar(range(len(two)), [r["median"] for r in two])
        axes[3].set_xticks(range(len(two)))
        axes[3].set_xticklabels([r["item"].split(": ")[1].replace(" in one process", "") for r in two], fontsize=7)
        axes[3].set_ylabel("CPU per cycle (ms)")
        axes[3].set_title("two costmaps")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "scale.png"), dpi=90)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=8)
    parser.add_argument("--only", default="window,cloud,sources,two")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    only = set(args.only.split(","))
    rng = np.random.default_rng(3)
    rows = []
    for name, series in (("window", window_series), ("cloud", cloud_series), ("sources", sources_series),
                         ("two", two_costmaps_series)):
        if name in only:
            rows += series(args.cycles, rng)
    write_outputs(rows, os.path.join(common.REPO, "build", "bench"))
    common.emit(rows, ["--json", args.json] if args.json else [], "scale (in-process)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
