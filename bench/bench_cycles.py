#!/usr/bin/env python3
"""Update-cycle benchmarks: whole Costmap2DROS cycles, in-process (no ROS master), CPU per cycle.

    /usr/bin/python3 bench/bench_cycles.py [--repeats 5] [--only global,local,cases] [--json OUT.json]

A cycle is Costmap2DROS.update_map() + publish_step(), timed with
time.process_time (all threads of the process). Every message the cycle
publishes goes to a subscriber that turns it into the ROS message the live
node would send (ros_host.light_to_message: numpy_msg for grids) and
serializes it, as rospy's publish() does in the publishing thread; so a
cycle's CPU includes what the C++ node spends on its publishers.

Rows:
- global costmap 4000 x 4000 (common.floor_plan; static + obstacle with a
  720-beam laser + inflation): the first update after the map arrived (a
  fresh Costmap2DROS per sample), the cycle after it (the inflation layer
  unions the previous bounds: a second full pass), and the ordinary cycle
  (a new scan each cycle); and a static + inflation costmap with no sensor,
  whose ordinary cycle has empty bounds and so republishes the whole
  16 M-cell window on costmap_updates, as the C++ node does (its 43 ms);
- a rolling local costmap 6 x 6 m at 0.025 m (VoxelLayer fed a 50 000-point
  PointCloud2 and a 720-beam LaserScan, then inflation), the robot moving
  2 cm and 0.01 rad a cycle; the cycle includes the two messages' callbacks;
- each conformance case (test/data/conformance) replayed by
  tools.replay.BagReplay: CPU of update_map + publish_step per bag tick
  (median and p95 over the ticks of every repetition, after a warm-up
  replay), next to the C++ node's schedstat CPU per tick; and the whole tick
  as the C++ figure counts it (the tick's incoming messages deserialized from
  their bytes and handed to the callbacks, then the cycle).
"""

import argparse
import io
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (sets sys.path and NUMBA_CACHE_DIR)

import numpy as np  # noqa: E402

from costmap_2d_py.host import InMemoryHost  # noqa: E402

NODE = "/bench_node"


# --------------------------------------------------------------------------
# Publishing as the live node would


class SerializingSink:
    """Subscribes to every topic a Costmap2DROS publishes on an in-memory host
    and serializes each message as rospy would; counts bytes."""

    def __init__(self):
        from costmap_2d_py.ros.ros_host import light_to_message

        self._convert = light_to_message
        self.bytes = 0
        self.messages = 0
        self._subs = []

    def attach(self, host, costmap_ros):
        pubs = [costmap_ros.publisher.costmap_pub, costmap_ros.publisher.costmap_update_pub, costmap_ros.footprint_pub]
        for plugin in costmap_ros.get_layered_costmap().get_plugins():
            if getattr(plugin, "voxel_pub", None) is not None:
                pubs.append(plugin.voxel_pub)
        for pub in pubs:
            self._subs.append(host.subscribe(pub.topic, pub.type_name,
                                             lambda msg, t=pub.type_name: self._serialize(t, msg)))
            # the in-memory publication keeps every message: not what a live one does
            pub.messages = _Discard()

    def _serialize(self, type_name, light):
        buff = io.BytesIO()
        self._convert(type_name, light).serialize(buff)
        self.bytes += buff.tell()
        self.messages += 1


class _Discard(list):
    def append(self, _):
        pass


# --------------------------------------------------------------------------
# Global 4000 x 4000


def global_params(with_obstacles, mode):
    plugins = [{"name": "static_layer", "type": "costmap_2d::StaticLayer"}]
    layers = {"static_layer": {"map_topic": "/map"}}
    if with_obstacles:
        plugins.append({"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"})
        layers["obstacle_layer"] = {
            "observation_sources": "laser",
            "laser": {"sensor_frame": "laser", "data_type": "LaserScan", "topic": "/scan", "marking": True,
                      "clearing": True, "obstacle_range": 2.5, "raytrace_range": 3.0},
        }
    plugins.append({"name": "inflation_layer", "type": "costmap_2d::InflationLayer"})
    layers["inflation_layer"] = {"inflation_radius": 0.55, "cost_scaling_factor": 10.0, "inflation_mode": mode}
    costmap = {"global_frame": "map", "robot_base_frame": "base_link", "update_frequency": 5.0,
               "publish_frequency": 10.0, "transform_tolerance": 0.5, "rolling_window": False,
               "robot_radius": 0.3, "plugins": plugins}
    costmap.update(layers)
    return {"bench_node": {"global_costmap": costmap}}


class GlobalCostmap:
    """A Costmap2DROS on an in-memory host with the floor plan on /map (latched)."""

    CYCLE_S = 0.2

    def __init__(self, occupancy, with_obstacles, mode, rng):
        from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS

        self.host = InMemoryHost(NODE, params=global_params(with_obstacles, mode), now=100.0)
        size = occupancy.shape[0]
        centre = size * 0.05 / 2
        self.robot = (centre + 0.3, centre + 0.4)
        self.host.transforms.set("map", "base_link", (self.robot[0], self.robot[1], 0.0), yaw=0.2)
        self.host.transforms.set("base_link", "laser", (0.2, 0.0, 0.15))
        self.host.publish("/map", common.light_occupancy_grid(occupancy, 0.05, 0.0, 0.0, "map", 99.0), latch=True)
        self.rng = rng
        self.with_obstacles = with_obstacles
        self.costmap_ros = Costmap2DROS("global_costmap", self.host, wait_for_transform=False)
        self.sink = SerializingSink()
        self.sink.attach(self.host, self.costmap_ros)

    def deliver_scan(self):
        if self.with_obstacles:
            ranges = self.rng.uniform(0.5, 5.0, 720).astype(np.float32)
            scan = common.light_laser_scan(ranges, "laser", self.host.now(), -math.pi, 2 * math.pi / 720)
            self.host.publish("/scan", scan)

    def cycle(self):
        self.costmap_ros.update_map()
        self.costmap_ros.publish_step()

    def advance(self):
        self.host.advance(self.CYCLE_S)
        self.deliver_scan()


def run_global(occupancy, repeats, rng):
    """dict label -> [cpu seconds] (and "... wall" -> [wall seconds], "... bytes"
    -> bytes published by that cycle). First-update and second-cycle samples
    come from a fresh costmap each, ordinary cycles from the same ones."""
    out = {}
    ordinary_cycles = 10
    for round_index in range(repeats + 1):
        timed = round_index > 0
        for label, with_obstacles, mode in (("reference", True, "reference"), ("dt", True, "distance_transform"),
                                            ("static", False, "reference")):
            g = GlobalCostmap(occupancy, with_obstacles, mode, rng)
            cycles = []
            n = 2 + (ordinary_cycles if label != "dt" else 2)
            for _ in range(n):
                g.advance()
                sent = g.sink.bytes
                with common.Timer() as timer:
                    g.cycle()
                cycles.append((timer.sample, g.sink.bytes - sent))
            if timed:
                for key, (sample, sent) in (("first", cycles[0]), ("second", cycles[1])):
                    out.setdefault("%s %s" % (label, key), []).append(sample.cpu)
                    out.setdefault("%s %s wall" % (label, key), []).append(sample.wall)
                    out["%s %s bytes" % (label, key)] = sent
                ordinary = [sample.cpu for sample, _ in cycles[2:]]
                out.setdefault(label + " ordinary", []).extend(ordinary)
                out.setdefault(label + " ordinary run medians", []).append(common.median(ordinary))
                out[label + " ordinary bytes"] = common.median([sent for _, sent in cycles[2:]])
            g = None
            common.progress("global %s round %d/%d%s" % (label, round_index + 1, repeats + 1,
                                                         "" if timed else " (warm-up)"))
    return out


# --------------------------------------------------------------------------
# Rolling local costmap


def local_params():
    costmap = {
        "global_frame": "odom", "robot_base_frame": "base_link", "update_frequency": 5.0,
        "publish_frequency": 10.0, "transform_tolerance": 0.5, "rolling_window": True,
        "width": 6.0, "height": 6.0, "resolution": 0.025,
        "footprint": "[[0.3,0.25],[-0.3,0.25],[-0.3,-0.25],[0.3,-0.25]]",
        "plugins": [{"name": "voxel_layer", "type": "costmap_2d::VoxelLayer"},
                    {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}],
        "voxel_layer": {
            "origin_z": 0.0, "z_resolution": 0.2, "z_voxels": 10, "mark_threshold": 0, "unknown_threshold": 15,
            "max_obstacle_height": 2.0, "observation_sources": "laser camera",
            "laser": {"sensor_frame": "laser", "data_type": "LaserScan", "topic": "/scan", "marking": True,
                      "clearing": True, "obstacle_range": 2.5, "raytrace_range": 3.0},
            "camera": {"sensor_frame": "camera", "data_type": "PointCloud2", "topic": "/camera/points",
                       "marking": True, "clearing": True, "min_obstacle_height": 0.05, "max_obstacle_height": 2.0,
                       "obstacle_range": 3.0, "raytrace_range": 3.5},
        },
        "inflation_layer": {"inflation_radius": 0.55, "cost_scaling_factor": 10.0},
    }
    return {"bench_node": {"local_costmap": costmap}}


def camera_cloud(rng, width=250, height=200):
    """50 000 points of a depth camera 0.9 m up, pitched 12 degrees down,
    looking at a floor with boxes: optical frame (z forward, x right, y down)."""
    fx = math.tan(math.radians(29.0))
    fy = math.tan(math.radians(22.5))
    u = np.linspace(-fx, fx, width)
    v = np.linspace(-fy, fy, height)
    uu, vv = np.meshgrid(u, v)
    pitch = math.radians(12.0)
    # ray direction in the base frame: forward = z_opt, left = -x_opt, up = -y_opt, then pitched down
    fwd = np.cos(pitch) - vv * np.sin(pitch)
    up = -vv * np.cos(pitch) - np.sin(pitch)
    floor_t = np.where(up < -1e-3, 0.9 / np.maximum(-up, 1e-3), 8.0)
    wall_t = rng.uniform(1.0, 4.5, size=(height, 1)) / np.maximum(fwd, 1e-3)
    t = np.minimum(floor_t, wall_t)
    t = np.minimum(t, 6.0)
    pts = np.stack([uu * t, vv * t, t], axis=-1).reshape(-1, 3).astype(np.float32)
    pts[rng.random(pts.shape[0]) < 0.05] = np.nan
    return pts


class LocalCostmap:
    CYCLE_S = 0.2

    def __init__(self, rng):
        from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS

        self.host = InMemoryHost(NODE, params=local_params(), now=100.0)
        self.x, self.y, self.yaw = 0.0, 0.0, 0.0
        self._set_pose()
        self.host.transforms.set("base_link", "laser", (0.2, 0.0, 0.15))
        pitch = math.radians(12.0)
        # optical <- base rotation, pitched down about the base y axis
        q_opt = np.array([-0.5, 0.5, -0.5, 0.5])
        q_pitch = np.array([0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2)])
        self.host.transforms.set("base_link", "camera", (0.1, 0.0, 0.9), quaternion=tuple(_qmul(q_pitch, q_opt)))
        self.rng = rng
        self.cloud_points = camera_cloud(rng)
        self.costmap_ros = Costmap2DROS("local_costmap", self.host, wait_for_transform=False)
        self.sink = SerializingSink()
        self.sink.attach(self.host, self.costmap_ros)

    def _set_pose(self):
        self.host.transforms.set("odom", "base_link", (self.x, self.y, 0.0), yaw=self.yaw)

    def step(self):
        """Move, advance the clock, deliver a scan and a cloud, run the cycle."""
        self.host.advance(self.CYCLE_S)
        self.x += 0.02 * math.cos(self.yaw)
        self.y += 0.02 * math.sin(self.yaw)
        self.yaw += 0.01
        self._set_pose()
        now = self.host.now()
        ranges = self.rng.uniform(0.3, 5.0, 720).astype(np.float32)
        scan = common.light_laser_scan(ranges, "laser", now, -math.pi, 2 * math.pi / 720)
        cloud = common.light_point_cloud2(self.cloud_points, "camera", now, width=250)
        with common.Timer() as ingest:
            self.host.publish("/scan", scan)
            self.host.publish("/camera/points", cloud)
        with common.Timer() as update:
            self.costmap_ros.update_map()
            self.costmap_ros.publish_step()
        return ingest.sample.cpu, update.sample.cpu


def _qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def run_local(repeats, rng, cycles=25):
    out = {"cycle": [], "ingest": [], "update": [], "run medians": []}
    for round_index in range(repeats + 1):
        local = LocalCostmap(rng)
        for _ in range(5):  # fill the voxel grid, compile
            local.step()
        run = []
        for _ in range(cycles):
            ingest, update = local.step()
            run.append(ingest + update)
            if round_index:
                out["ingest"].append(ingest)
                out["update"].append(update)
        if round_index:
            out["cycle"].extend(run)
            out["run medians"].append(common.median(run))
        out["grid"] = local.costmap_ros.get_costmap().size_x
        common.progress("local round %d/%d%s" % (round_index + 1, repeats + 1, "" if round_index else " (warm-up)"))
    return out


# --------------------------------------------------------------------------
# Conformance cases


def case_replay_class():
    """BagReplay with per-tick CPU accounting (a class made on first use: it
    needs the ROS Python modules)."""
    from costmap_2d_py.ros import costmap_2d_ros
    from costmap_2d_py.tools import replay

    class TimedCostmap2DROS(costmap_2d_ros.Costmap2DROS):
        sink = None

        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.sink = SerializingSink()
            self.sink.attach(self.node_host, self)
            self.tick_update_cpu = 0.0

        def update_map(self):
            with common.Timer() as timer:
                result = super().update_map()
            self.tick_update_cpu = timer.sample.cpu
            return result

        def publish_step(self):
            with common.Timer() as timer:
                result = super().publish_step()
            self.tick_update_cpu += timer.sample.cpu
            self.replay.end_tick(self.tick_update_cpu)
            return result

    class TimedReplay(replay.BagReplay):
        """Deliveries are timed and re-deserialize each message from its bytes
        (what rospy does on receipt); ticks are recorded from publish_step."""

        def __init__(self, params, events, raw):
            super().__init__(params, events)
            self._raw = raw
            self._deliver_cpu = 0.0
            self._tick_ns = None
            non_latched = [t for t, _, _, latched in events if not latched]
            self.t0_ns = min(non_latched) if non_latched else events[0][0]
            self.update_cpu = []
            self.tick_cpu = []

        def _deliver(self, topic, msg, latched=False):
            with common.Timer() as timer:
                raw = self._raw.get(id(msg))
                if raw is not None:
                    fresh = type(msg)()
                    fresh.deserialize(raw)
                    msg = fresh
                super()._deliver(topic, msg, latched)
            self._deliver_cpu += timer.sample.cpu

        def _set_clock_ns(self, t_ns):
            super()._set_clock_ns(t_ns)
            self._tick_ns = t_ns

        def end_tick(self, update_cpu):
            if self._tick_ns is not None and self._tick_ns >= self.t0_ns:
                self.update_cpu.append(update_cpu)
                self.tick_cpu.append(update_cpu + self._deliver_cpu)
            self._deliver_cpu = 0.0

    class Patched:
        """Makes BagReplay.run construct TimedCostmap2DROS objects bound to `replay_obj`."""

        def __init__(self, replay_obj):
            self.replay_obj = replay_obj

        def __enter__(self):
            replay_obj = self.replay_obj

            class Bound(TimedCostmap2DROS):
                replay = replay_obj

            self._saved = costmap_2d_ros.Costmap2DROS
            costmap_2d_ros.Costmap2DROS = Bound
            return self

        def __exit__(self, *exc):
            costmap_2d_ros.Costmap2DROS = self._saved
            return False

    return replay, TimedReplay, Patched


def load_case(case):
    from costmap_2d_py.tools import replay

    folder = os.path.join(common.CONFORMANCE_DATA, case)
    params = replay.load_params_yaml(os.path.join(folder, "params.yaml"))
    events = replay.read_bag_events(os.path.join(folder, "input.bag"))
    raw = {}
    for _, _, msg, _ in events:
        buff = io.BytesIO()
        msg.serialize(buff)
        raw[id(msg)] = buff.getvalue()
    return params, events, raw


def run_cases(repeats):
    _, TimedReplay, Patched = case_replay_class()
    loaded = {case: load_case(case) for case in common.CASES}
    out = {case: {"update": [], "tick": [], "update run medians": [], "tick run medians": []}
           for case in common.CASES}
    for round_index in range(repeats + 1):
        for case in common.CASES:
            params, events, raw = loaded[case]
            run = TimedReplay(params, events, raw)
            with Patched(run):
                run.run()
            if round_index:
                out[case]["update"].extend(run.update_cpu)
                out[case]["tick"].extend(run.tick_cpu)
                out[case]["update run medians"].append(common.median(run.update_cpu))
                out[case]["tick run medians"].append(common.median(run.tick_cpu))
                out[case]["ticks"] = len(run.update_cpu)
        common.progress("cases round %d/%d%s" % (round_index + 1, repeats + 1, "" if round_index else " (warm-up)"))
    return out


# --------------------------------------------------------------------------


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--size", type=int, default=4000)
    parser.add_argument("--only", default="global,local,cases")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    only = set(args.only.split(","))
    cpp = common.load_cpp_reference()
    rng = np.random.default_rng(5)
    rows = []
    ms = lambda values: [1e3 * v for v in values]  # noqa: E731

    if "cases" in only:
        cases = run_cases(args.repeats)
        for case in common.CASES:
            ref = cpp["cases"][case]["cpu_per_tick_ms"]
            for kind, label, note in (
                    ("update", "update_map + publish_step", ""),
                    ("tick", "whole tick (deliver + cycle)",
                     "the tick's messages deserialized and handed to the callbacks, then the cycle")):
                values = ms(cases[case][kind])
                r = common.row("case " + case, label, values, unit="ms", metric="cpu",
                               spread=(min(ms(cases[case][kind + " run medians"])),
                                       max(ms(cases[case][kind + " run medians"]))),
                               p95=common.percentile(values, 95), cpp=ref["median"], budget=("ratio", 1.0),
                               notes=("%d bag ticks x %d replays; min-max = of the replays' medians%s"
                                      % (cases[case]["ticks"], args.repeats, "; " + note if note else "")))
                r["cpp_p95"] = ref["p95"]
                r["cpp_note"] = "schedstat CPU per tick, whole node (timing.json)" if kind == "update" else ""
                rows.append(r)

    if "global" in only:
        occupancy = common.floor_plan(args.size, 0.05)
        glob = run_global(occupancy, args.repeats, rng)
        big = cpp["big_map"]
        size = "%d x %d" % (args.size, args.size)
        n_cells = args.size * args.size
        mb = lambda key: glob[key] / 1e6  # noqa: E731
        wall = lambda key: common.median(glob[key + " wall"])  # noqa: E731
        rows.append(common.row(
            "global " + size, "first full update, reference mode", glob["reference first"], metric="cpu",
            work=n_cells, work_unit="cells", cpp=big["first_full_update_s"][0], budget=("ratio", 1.0),
            notes="static + obstacle (720-beam laser) + inflation, fresh costmap; update_map + publish_step "
                  "(the full grid, %.1f MB); wall %.3f s" % (mb("reference first bytes"), wall("reference first")),
            cpp_note="first full update %.2f-%.2f s (ratio to the lower figure)" % tuple(big["first_full_update_s"])))
        rows.append(common.row(
            "global " + size, "first full update, distance_transform mode", glob["dt first"], metric="cpu",
            work=n_cells, work_unit="cells", cpp=big["first_full_update_s"][0],
            notes="wall %.3f s (the transform runs on both cores)" % wall("dt first")))
        rows.append(common.row(
            "global " + size, "second cycle (bounds union: full again), reference", glob["reference second"],
            metric="cpu", work=n_cells, work_unit="cells", cpp=big["map_change_cycles_s"][1],
            notes="publishes the whole window as an update (%.1f MB); wall %.3f s"
                  % (mb("reference second bytes"), wall("reference second")),
            cpp_note="after a map change: %.2f s then %.2f s" % tuple(big["map_change_cycles_s"])))
        rows.append(common.row(
            "global " + size, "ordinary cycle, one new laser scan", ms(glob["reference ordinary"]), unit="ms",
            metric="cpu", spread=(min(ms(glob["reference ordinary run medians"])),
                                  max(ms(glob["reference ordinary run medians"]))),
            p95=common.percentile(ms(glob["reference ordinary"]), 95),
            notes="10 cycles per costmap; window = the scan's bounds + inflation (%.0f kB published)"
                  % (glob["reference ordinary bytes"] / 1e3)))
        rows.append(common.row(
            "global " + size, "ordinary cycle, static + inflation, empty bounds", ms(glob["static ordinary"]),
            unit="ms", metric="cpu", spread=(min(ms(glob["static ordinary run medians"])),
                                             max(ms(glob["static ordinary run medians"]))),
            p95=common.percentile(ms(glob["static ordinary"]), 95), cpp=big["ordinary_cycle_ms"],
            budget=("ratio", 1.0),
            notes="republishes the whole %s window on costmap_updates (%.1f MB a cycle), as the C++ node"
            % (size, glob["static ordinary bytes"] / 1e6), cpp_note=big["ordinary_cycle_note"]))

    if "local" in only:
        local = run_local(args.repeats, rng)
        n = local["grid"]
        rows.append(common.row(
            "local 6 x 6 m", "rolling cycle, voxel (50 000-pt cloud + 720-beam laser) + inflation",
            ms(local["cycle"]), unit="ms", metric="cpu",
            spread=(min(ms(local["run medians"])), max(ms(local["run medians"]))),
            p95=common.percentile(ms(local["cycle"]), 95), work=n * n, work_unit="cells",
            notes="%d x %d cells at 0.025 m; of which callbacks (decode, transform, filter) %.2f ms, "
                  "update_map + publish_step %.2f ms (medians)"
            % (n, n, common.median(ms(local["ingest"])), common.median(ms(local["update"])))))

    common.emit(rows, ["--json", args.json] if args.json else [], title="cycles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
