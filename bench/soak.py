#!/usr/bin/env python3
"""Soak run (issue 7): the node for minutes on end under a 40 Hz laser and a 15 Hz 50 000-point cloud; rates, CPU and memory.

    make soak                       # 10 minutes (SOAK_SECONDS=600)
    make soak SOAK_SECONDS=180      # shorter
    /usr/bin/python3 bench/soak.py --seconds 600 [--json OUT.json]

Not a test: it prints figures. Run bare (as `make bench`'s loop over
bench/*.py does) it only says how to run it, since it takes minutes.

Everything runs on loopback: a private roscore on a free port, one
`costmap_2d_py node` process with two costmaps as move_base has them, and
this process as the robot:

* global_costmap: frame map, not rolling, static layer on the demo floor
  plan (400 x 300 cells at 0.05 m), obstacle layer on the laser, inflation;
  update 5 Hz, publish 2 Hz;
* local_costmap: frame odom, rolling 6 m x 6 m at 0.05 m, obstacle layer on
  the laser, voxel layer on the depth cloud, inflation; update 10 Hz,
  publish 10 Hz;
* the robot drives a closed loop through the floor plan at 0.5 m/s (pure
  pursuit, costmap_2d_py.sim.world), tf at 50 Hz; a 720-beam laser at 40 Hz and a
  250 x 200 depth camera (50 000 points, organised, NaN where there is no
  return) at 15 Hz, ray cast in the simulated world.

After a warm-up (kernels compiled or loaded, maps received) it measures over
the run: each costmap's update rate (its footprint is published once per
completed cycle) overall and its worst 10 s window, the full grid + update
messages published, "missed its desired rate" warnings and every other
warning / error line of the node, the node's CPU time (utime + stime) per
update cycle and as a share of one core, and its resident memory (VmRSS) at
the start, at the end and at its highest, against a stated bound on growth.
"""

import argparse
import collections
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "src"))
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(REPO, "build", "numba_cache"))

from costmap_2d_py.sim.ports import free_port  # noqa: E402

NODE_NAME = "costmap_node"
COSTMAPS = {
    "global_costmap": {"update_frequency": 5.0, "publish_frequency": 2.0},
    "local_costmap": {"update_frequency": 10.0, "publish_frequency": 10.0},
}
WINDOW_S = 10.0
SAMPLE_S = 5.0
# VmRSS may grow this much from the end of the warm-up to the end of the run.
RSS_GROWTH_BOUND_MB = 30.0

WAYPOINTS = [[-8.0, 0.0], [0.0, 0.0], [0.0, 2.5], [1.5, 5.0], [4.5, 5.0], [6.0, 3.5], [6.0, 0.0],
             [6.0, -2.5], [4.0, -4.5], [0.0, -4.5], [-2.0, -4.5], [-5.0, -4.3], [-8.0, -3.0]]
OBSTACLES = [
    {"type": "box", "x": -4.0, "y": 0.65, "size_x": 0.4, "size_y": 0.4, "height": 0.5},
    {"type": "cylinder", "x": -1.0, "y": -0.7, "radius": 0.2, "height": 1.0},
    {"type": "box", "x": -2.5, "y": -6.0, "size_x": 0.8, "size_y": 0.5, "height": 0.8},
    {"type": "box", "x": -5.6, "y": -0.6, "size_x": 0.6, "size_y": 0.3, "height": 0.12},
]
LASER_POSE = (0.15, 0.0, 0.25)
CAMERA_POSE = (0.1, 0.0, 0.45, 0.35)  # x, y, z, pitch (down)
FOOTPRINT = [[0.25, 0.2], [-0.25, 0.2], [-0.25, -0.2], [0.25, -0.2]]


def progress(text):
    sys.stderr.write("[soak] %s\n" % text)
    sys.stderr.flush()



def node_params():
    common = {"robot_base_frame": "base_link", "transform_tolerance": 0.5, "footprint": FOOTPRINT,
              "footprint_padding": 0.01}
    laser = {"data_type": "LaserScan", "topic": "/scan", "marking": True, "clearing": True,
             "expected_update_rate": 0.3, "obstacle_range": 5.0, "raytrace_range": 6.0,
             "min_obstacle_height": 0.0, "max_obstacle_height": 2.0}
    cloud = {"data_type": "PointCloud2", "topic": "/camera/depth/points", "marking": True, "clearing": True,
             "expected_update_rate": 0.5, "obstacle_range": 3.0, "raytrace_range": 3.5,
             "min_obstacle_height": 0.05, "max_obstacle_height": 2.0}
    global_costmap = dict(common, global_frame="map", rolling_window=False, track_unknown_space=True,
                          plugins=[{"name": "static_layer", "type": "costmap_2d::StaticLayer"},
                                   {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
                                   {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}],
                          static_layer={"map_topic": "/map"},
                          obstacle_layer={"observation_sources": "laser", "laser": laser},
                          inflation_layer={"inflation_radius": 0.55, "cost_scaling_factor": 5.0},
                          **COSTMAPS["global_costmap"])
    local_costmap = dict(common, global_frame="odom", rolling_window=True, width=6, height=6, resolution=0.05,
                         plugins=[{"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
                                  {"name": "voxel_layer", "type": "costmap_2d::VoxelLayer"},
                                  {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}],
                         obstacle_layer={"observation_sources": "laser", "laser": laser},
                         voxel_layer={"observation_sources": "cloud", "cloud": cloud, "z_voxels": 10,
                                      "z_resolution": 0.2, "origin_z": 0.0},
                         inflation_layer={"inflation_radius": 0.55, "cost_scaling_factor": 5.0},
                         **COSTMAPS["local_costmap"])
    return {"global_costmap": global_costmap, "local_costmap": local_costmap}


# --------------------------------------------------------------------------
# /proc


def proc_cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    ticks = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / ticks  # utime, stime


def proc_rss_mb(pid, key="VmRSS"):
    with open("/proc/%d/status" % pid) as handle:
        for line in handle:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


# --------------------------------------------------------------------------
# The robot


class Robot(threading.Thread):
    """Drives the loop and publishes tf, the laser, the depth cloud and the map, on the wall clock."""

    def __init__(self, laser_hz, cloud_hz, cloud_width, cloud_height):
        super().__init__(daemon=True, name="soak_robot")
        import numpy as np
        import rospy
        import tf2_ros
        from rospy.numpy_msg import numpy_msg
        from nav_msgs.msg import OccupancyGrid
        from sensor_msgs.msg import LaserScan, PointCloud2, PointField

        from costmap_2d_py.sim import world as sim
        from costmap_2d_py.sim.demo_map import demo_floor_grid

        self.np, self.rospy, self.sim = np, rospy, sim
        self.LaserScan, self.PointCloud2, self.PointField = LaserScan, PointCloud2, PointField
        grid = demo_floor_grid()
        self.world = sim.SimWorld.from_map(grid, wall_height=2.0)
        self.world.add_obstacles(OBSTACLES)
        self.laser = sim.LaserModel(beams=720, fov=math.radians(270.0), range_max=8.0)
        self.camera = sim.DepthCameraModel(width=cloud_width, height=cloud_height, max_depth=4.0)
        self.driver = sim.PurePursuit(WAYPOINTS, speed=0.5, lookahead=0.6)
        self.pose = self.driver.start_pose()
        self.rng = np.random.default_rng(1)  # the laser's
        self.cloud_rng = np.random.default_rng(2)
        self.laser_period = 1.0 / laser_hz
        self.cloud_period = 1.0 / cloud_hz
        self.tf_period = 0.02
        self.stop = threading.Event()
        self.lock = threading.Lock()
        self.last_move = time.monotonic()
        self.sent = collections.Counter()
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.scan_pub = rospy.Publisher("/scan", LaserScan, queue_size=5)
        self.cloud_pub = rospy.Publisher("/camera/depth/points", PointCloud2, queue_size=2)
        self.map_pub = rospy.Publisher("/map", numpy_msg(OccupancyGrid), queue_size=1, latch=True)
        self._publish_static(grid)

    def _transform(self, parent, child, stamp, xyz, rotation):
        from geometry_msgs.msg import TransformStamped

        from costmap_2d_py.host import matrix_to_quaternion

        ts = TransformStamped()
        ts.header.stamp, ts.header.frame_id, ts.child_frame_id = stamp, parent, child
        ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = xyz
        q = matrix_to_quaternion(rotation)
        ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z, ts.transform.rotation.w = q
        return ts

    def _publish_static(self, grid):
        from nav_msgs.msg import OccupancyGrid
        from rospy.numpy_msg import numpy_msg

        np, sim, rospy = self.np, self.sim, self.rospy
        now = rospy.Time.now()
        cam_x, cam_y, cam_z, pitch = CAMERA_POSE
        self.static_tf.sendTransform([
            self._transform("map", "odom", now, (0.0, 0.0, 0.0), np.eye(3)),
            self._transform("base_link", "laser", now, LASER_POSE, np.eye(3)),
            self._transform("base_link", "camera_link", now, (cam_x, cam_y, cam_z), sim.rotation_rpy(0, pitch, 0)),
            self._transform("camera_link", "camera_depth_optical_frame", now, (0.0, 0.0, 0.0),
                            sim.rotation_rpy(*sim.OPTICAL_IN_CAMERA_RPY)),
        ])
        msg = numpy_msg(OccupancyGrid)()
        msg.header.frame_id, msg.header.stamp = "map", now
        height, width = grid.data.shape
        msg.info.width, msg.info.height, msg.info.resolution = width, height, grid.resolution
        msg.info.origin.position.x, msg.info.origin.position.y = grid.origin_x, grid.origin_y
        msg.info.origin.orientation.w = 1.0
        msg.data = np.ascontiguousarray(grid.data, dtype=np.int8).reshape(-1)
        self.map_pub.publish(msg)

    def _base_pose(self, pose=None):
        np, sim = self.np, self.sim
        x, y, yaw = self.pose if pose is None else pose
        return np.array([x, y, 0.0]), sim.rotation_rpy(0.0, 0.0, yaw)

    def _scan(self, stamp):
        np = self.np
        position, rotation = self._base_pose()
        laser_position = position + rotation @ np.array(LASER_POSE)
        ranges = self.laser.scan(self.world, laser_position, rotation, self.rng)
        msg = self.LaserScan()
        msg.header.stamp, msg.header.frame_id = stamp, "laser"
        msg.angle_min, msg.angle_max = self.laser.angle_min, self.laser.angle_max
        msg.angle_increment = self.laser.angle_increment
        msg.time_increment, msg.scan_time = 0.0, self.laser_period
        msg.range_min, msg.range_max = self.laser.range_min, self.laser.range_max
        msg.ranges = ranges.tolist()
        self.scan_pub.publish(msg)

    def _cloud(self, stamp, pose):
        np, sim = self.np, self.sim
        position, rotation = self._base_pose(pose)
        cam_x, cam_y, cam_z, pitch = CAMERA_POSE
        cam_rotation = rotation @ sim.rotation_rpy(0.0, pitch, 0.0)
        optical_rotation = cam_rotation @ sim.rotation_rpy(*sim.OPTICAL_IN_CAMERA_RPY)
        optical_position = position + rotation @ np.array([cam_x, cam_y, cam_z])
        points = self.camera.points(self.world, optical_position, optical_rotation, self.cloud_rng)
        msg = self.PointCloud2()
        msg.header.stamp, msg.header.frame_id = stamp, "camera_depth_optical_frame"
        msg.height, msg.width = points.shape[0], points.shape[1]
        msg.fields = [self.PointField(name=n, offset=4 * k, datatype=self.PointField.FLOAT32, count=1)
                      for k, n in enumerate("xyz")]
        msg.is_bigendian, msg.point_step = False, 12
        msg.row_step = 12 * points.shape[1]
        msg.is_dense = False
        msg.data = np.ascontiguousarray(points, dtype="<f4").tobytes()
        self.cloud_pub.publish(msg)

    def _loop(self, period, body):
        """Call body(stamp) every `period` s on the wall clock; a late tick does not try to catch up."""
        rospy = self.rospy
        next_at = time.monotonic()
        while not self.stop.is_set() and not rospy.is_shutdown():
            body()
            next_at += period
            now = time.monotonic()
            if next_at < now - period:
                next_at = now
            self.stop.wait(max(0.0, next_at - now))

    def _move(self):
        now = time.monotonic()
        with self.lock:
            v, w = self.driver.command(*self.pose)
            self.pose = self.sim.integrate_unicycle(*self.pose, v, w, now - self.last_move)
            self.last_move = now
            stamp = self.rospy.Time.now()
            position, rotation = self._base_pose()
        self.tf.sendTransform(self._transform("odom", "base_link", stamp, tuple(position), rotation))
        self.sent["tf"] += 1

    def _laser_tick(self):
        with self.lock:
            stamp = self.rospy.Time.now() - self.rospy.Duration(0.005)
            self._scan(stamp)
        self.sent["laser"] += 1

    def _cloud_tick(self):
        with self.lock:
            stamp = self.rospy.Time.now() - self.rospy.Duration(0.005)
            pose = self.pose
        self._cloud(stamp, pose)
        self.sent["cloud"] += 1

    def run(self):
        # tf, the laser and the camera each on a thread of their own
        self.last_move = time.monotonic()
        threads = [threading.Thread(target=self._loop, args=(period, body), daemon=True)
                   for period, body in ((self.tf_period, self._move), (self.laser_period, self._laser_tick),
                                        (self.cloud_period, self._cloud_tick))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()


# --------------------------------------------------------------------------
# What the node does


class Observer:
    """Counts each costmap's cycles (footprints), grid messages and the node's /rosout lines."""

    def __init__(self):
        import rospy
        from geometry_msgs.msg import PolygonStamped
        from map_msgs.msg import OccupancyGridUpdate
        from nav_msgs.msg import OccupancyGrid
        from rosgraph_msgs.msg import Log
        from rospy.numpy_msg import numpy_msg

        self.lock = threading.Lock()
        self.cycles = {name: [] for name in COSTMAPS}
        self.grids = collections.Counter()
        self.last_full = {}
        self.lines = []
        self.Log = Log
        self.subs = []
        for name in COSTMAPS:
            ns = "/%s/%s" % (NODE_NAME, name)
            self.subs.append(rospy.Subscriber(ns + "/footprint", PolygonStamped,
                                              lambda msg, n=name: self._cycle(n), queue_size=50))
            self.subs.append(rospy.Subscriber(ns + "/costmap", numpy_msg(OccupancyGrid),
                                              lambda msg, n=name: self._grid(n, "full", msg), queue_size=5))
            self.subs.append(rospy.Subscriber(ns + "/costmap_updates", numpy_msg(OccupancyGridUpdate),
                                              lambda msg, n=name: self._grid(n, "update"), queue_size=20))
        self.subs.append(rospy.Subscriber("/rosout", Log, self._log, queue_size=1000))

    def _cycle(self, name):
        with self.lock:
            self.cycles[name].append(time.monotonic())

    def _grid(self, name, kind, msg=None):
        with self.lock:
            self.grids[(name, kind)] += 1
            if kind == "full":
                self.last_full[name] = msg

    def _log(self, msg):
        if msg.name != "/" + NODE_NAME or msg.level < self.Log.WARN:
            return
        with self.lock:
            self.lines.append((time.monotonic(), msg.level, msg.msg))

    def cycles_between(self, name, start, end):
        with self.lock:
            return [t for t in self.cycles[name] if start <= t < end]

    def snapshot(self):
        with self.lock:
            return dict(self.grids), list(self.lines)


def start_processes(log_dir):
    port = free_port()
    env = dict(os.environ)
    env.update({"ROS_MASTER_URI": "http://127.0.0.1:%d" % port, "ROS_HOSTNAME": "127.0.0.1",
                "ROS_HOME": env.get("ROS_HOME", os.path.join(REPO, "build", "ros_home")),
                "PYTHONDONTWRITEBYTECODE": "1"})
    os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_HOME")})
    roscore = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=open(os.path.join(log_dir, "roscore.log"),
                                                                                  "wb"), stderr=subprocess.STDOUT)
    import rosgraph

    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        if rosgraph.is_master_online():
            break
        time.sleep(0.2)
    else:
        roscore.send_signal(signal.SIGINT)
        raise RuntimeError("roscore did not come up on port %d" % port)
    return roscore, env


def stop(proc, timeout=15.0):
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _count_lethal(msg):
    if msg is None:
        return None
    import numpy as np

    return int(np.count_nonzero(np.asarray(msg.data) == 100))


def windows(times, start, end, period=WINDOW_S):
    """Cycles per second in each whole `period` window of [start, end)."""
    rates = []
    t = start
    while t + period <= end:
        rates.append(sum(1 for x in times if t <= x < t + period) / period)
        t += period
    return rates


def run(args):
    log_dir = tempfile.mkdtemp(prefix="soak_")
    roscore, env = start_processes(log_dir)
    node = robot = None
    try:
        import rospy

        rospy.init_node("soak_robot", disable_signals=True)
        for name, params in node_params().items():
            rospy.set_param("/%s/%s" % (NODE_NAME, name), params)
        observer = Observer()
        robot = Robot(args.laser_hz, args.cloud_hz, args.cloud_width, args.cloud_height)
        robot.start()
        node_log = os.path.join(log_dir, "node.log")
        node = subprocess.Popen([sys.executable, os.path.join(REPO, "scripts", "node"), "__name:=" + NODE_NAME,
                                 "--costmaps", ",".join(COSTMAPS)], env=env, stdout=open(node_log, "wb"),
                                stderr=subprocess.STDOUT)
        progress("node pid %d, logs in %s" % (node.pid, log_dir))
        deadline = time.monotonic() + 180.0
        while time.monotonic() < deadline and node.poll() is None:
            if all(observer.cycles_between(n, 0, float("inf")) for n in COSTMAPS):
                break
            time.sleep(0.5)
        if node.poll() is not None or not all(observer.cycles_between(n, 0, float("inf")) for n in COSTMAPS):
            raise RuntimeError("the node did not start cycling both costmaps (see %s)" % node_log)
        progress("both costmaps cycling; warm-up %.0f s" % args.warmup)
        time.sleep(args.warmup)

        start = time.monotonic()
        cpu0 = proc_cpu_seconds(node.pid)
        rss0 = proc_rss_mb(node.pid)
        grids0, lines0 = observer.snapshot()
        sent0 = dict(robot.sent)
        samples = [(0.0, rss0)]
        end_at = start + args.seconds
        next_report = start + 60.0
        while time.monotonic() < end_at:
            if node.poll() is not None:
                raise RuntimeError("the node died after %.0f s (see %s)" % (time.monotonic() - start, node_log))
            time.sleep(min(SAMPLE_S, max(0.0, end_at - time.monotonic())))
            samples.append((time.monotonic() - start, proc_rss_mb(node.pid)))
            if time.monotonic() >= next_report:
                progress("%4.0f s: RSS %.1f MB, local %.1f Hz, global %.1f Hz" % (
                    time.monotonic() - start, samples[-1][1],
                    len(observer.cycles_between("local_costmap", time.monotonic() - 60, time.monotonic())) / 60,
                    len(observer.cycles_between("global_costmap", time.monotonic() - 60, time.monotonic())) / 60))
                next_report += 60.0
        end = time.monotonic()
        cpu1 = proc_cpu_seconds(node.pid)
        rss1 = proc_rss_mb(node.pid)
        hwm = proc_rss_mb(node.pid, "VmHWM")
        grids1, lines1 = observer.snapshot()
        sent1 = dict(robot.sent)
        alive = node.poll() is None
    finally:
        if robot is not None:
            robot.stop.set()
        stop(node)
        stop(roscore)

    duration = end - start
    report = {"seconds": round(duration, 1), "node_alive_at_end": alive, "costmaps": {}}
    total_cycles = 0
    for name, config in COSTMAPS.items():
        times = observer.cycles_between(name, start, end)
        total_cycles += len(times)
        rates = windows(times, start, end)
        report["costmaps"][name] = {
            "update_frequency": config["update_frequency"],
            "update_rate_hz": round(len(times) / duration, 2),
            "worst_10s_window_hz": round(min(rates), 2) if rates else None,
            "full_grids": grids1.get((name, "full"), 0) - grids0.get((name, "full"), 0),
            "lethal_cells_in_last_full_grid": _count_lethal(observer.last_full.get(name)),
            "updates": grids1.get((name, "update"), 0) - grids0.get((name, "update"), 0),
        }
    new_lines = lines1[len(lines0):]
    missed = [text for _, _, text in new_lines if "missed its desired rate" in text]
    others = collections.Counter(text[:90] for _, _, text in new_lines if "missed its desired rate" not in text)
    cpu = cpu1 - cpu0
    rss_values = [rss for _, rss in samples] + [rss1]
    half = [rss for t, rss in samples if t >= duration / 2] + [rss1]
    report.update({
        "missed_rate_warnings": len(missed),
        "missed_rate_warnings_by_rate": dict(collections.Counter(
            "5 Hz" if "5.0000Hz" in t else "10 Hz" if "10.0000Hz" in t else "?" for t in missed)),
        "other_warnings_and_errors": dict(others),
        "node_cpu_s": round(cpu, 1),
        "node_cpu_share_of_one_core": round(cpu / duration, 3),
        "node_cpu_ms_per_cycle": round(1000.0 * cpu / max(total_cycles, 1), 2),
        "cycles": total_cycles,
        "rss_start_mb": round(rss0, 1),
        "rss_end_mb": round(rss1, 1),
        "rss_max_mb": round(max(rss_values), 1),
        "rss_second_half_growth_mb": round(half[-1] - half[0], 1) if half else None,
        "vm_hwm_mb": round(hwm, 1),
        "rss_growth_bound_mb": RSS_GROWTH_BOUND_MB,
        "rss_within_bound": (rss1 - rss0) <= RSS_GROWTH_BOUND_MB,
        "sensor_rates_hz": {k: round((sent1.get(k, 0) - sent0.get(k, 0)) / duration, 2)
                            for k in ("laser", "cloud", "tf")},
        "cloud_points": args.cloud_width * args.cloud_height,
        "logs": log_dir,
    })
    return report


def print_report(report):
    print("soak: %.0f s, node alive at the end: %s" % (report["seconds"], report["node_alive_at_end"]))
    print("  sensors sent: laser %.1f Hz, cloud %.1f Hz (%d points), tf %.1f Hz" % (
        report["sensor_rates_hz"]["laser"], report["sensor_rates_hz"]["cloud"], report["cloud_points"],
        report["sensor_rates_hz"]["tf"]))
    for name, figures in report["costmaps"].items():
        print("  %-15s update rate %.2f Hz of %.1f Hz (worst 10 s window %s Hz); published %d full grids, "
              "%d updates; %s lethal cells in the last full grid"
              % (name, figures["update_rate_hz"], figures["update_frequency"], figures["worst_10s_window_hz"],
                 figures["full_grids"], figures["updates"], figures["lethal_cells_in_last_full_grid"]))
    print("  missed-rate warnings: %d %s" % (report["missed_rate_warnings"], report["missed_rate_warnings_by_rate"]))
    print("  other warnings / errors: %s" % (report["other_warnings_and_errors"] or "none"))
    print("  node CPU: %.1f s = %.1f%% of one core; %.2f ms per update cycle (%d cycles, both costmaps)" % (
        report["node_cpu_s"], 100 * report["node_cpu_share_of_one_core"], report["node_cpu_ms_per_cycle"],
        report["cycles"]))
    print("  node RSS: %.1f MB at the start, %.1f MB at the end, %.1f MB at most (second half %+.1f MB; "
          "VmHWM %.1f MB); growth bound %.0f MB: %s" % (
              report["rss_start_mb"], report["rss_end_mb"], report["rss_max_mb"],
              report["rss_second_half_growth_mb"], report["vm_hwm_mb"], report["rss_growth_bound_mb"],
              "within" if report["rss_within_bound"] else "EXCEEDED"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=None,
                        help="length of the measured run (default: $SOAK_SECONDS; 600 via make soak)")
    parser.add_argument("--warmup", type=float, default=20.0, help="seconds before measuring (default 20)")
    parser.add_argument("--laser-hz", type=float, default=40.0)
    parser.add_argument("--cloud-hz", type=float, default=15.0)
    parser.add_argument("--cloud-width", type=int, default=250)
    parser.add_argument("--cloud-height", type=int, default=200)
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args(argv)
    if args.seconds is None:
        env = os.environ.get("SOAK_SECONDS")
        if env is None:
            print("soak: not run (it takes minutes): make soak [SOAK_SECONDS=600], or bench/soak.py --seconds N")
            return 0
        args.seconds = float(env)
    report = run(args)
    print_report(report)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(report, handle, indent=2)
    ok = report["node_alive_at_end"] and report["rss_within_bound"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
