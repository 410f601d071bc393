#!/usr/bin/env python3
"""Node benchmarks: a real `rosrun costmap_2d_py node` with a real roscore: start-up time, memory, big-map CPU.

    /usr/bin/python3 bench/bench_node.py [--warm-runs 3] [--big-size 4000] [--json OUT.json]

Needs the devel space sourced (make bench does it). Everything runs on
loopback: a private roscore on a free port, this process as the probe node.

- The static_only case's parameters (test/data/conformance/static_only) are
  loaded under /costmap_node; the probe publishes its map (latched, from the
  case's bag) and its transforms (map -> odom -> base_link, static).
- Start-up: the time from spawning `rosrun costmap_2d_py node
  __name:=costmap_node` to the moment the probe holds (from costmap and
  costmap_updates) a grid equal in every cell to the case's golden costmap:
  once with NUMBA_CACHE_DIR pointed at a new, empty directory (cold: every
  kernel compiles), then --warm-runs times with the directory the cold run
  filled (warm). The node's CPU (utime + stime) and VmRSS / VmHWM
  (/proc/<pid>/status) are read at that moment.
- Big map: in the last warm node the probe then publishes a --big-size
  floor plan (common.floor_plan) on /map; the node resizes and re-inflates.
  Reported: the time until the probe holds a grid of that size with the
  inflated costs (every cell equal to the expected costs, computed here with
  the same layers offline), the node's CPU for it, VmHWM after it, and the
  node's CPU per update cycle over the next seconds (static maps republish
  the whole window every cycle, as the C++ node does).
"""

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

from costmap_2d_py.sim.ports import free_port  # noqa: E402

import numpy as np  # noqa: E402

CASE = "static_only"
NODE_NAME = "costmap_node"
COSTMAP_TOPIC = "/costmap_node/costmap/costmap"
UPDATES_TOPIC = "/costmap_node/costmap/costmap_updates"
STEADY_SECONDS = 6.0



class Processes:
    """The processes this benchmark starts, stopped by pid (SIGINT, then SIGKILL)."""

    def __init__(self):
        self.procs = []

    def start(self, args, env, log_path):
        log = open(log_path, "wb")
        proc = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)
        proc._bench_log = log
        self.procs.append(proc)
        return proc

    def stop(self, proc, timeout=10.0):
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        proc._bench_log.close()
        if proc in self.procs:
            self.procs.remove(proc)

    def stop_all(self):
        for proc in reversed(list(self.procs)):
            self.stop(proc)


class GridProbe:
    """Assembles the node's grid from costmap (full) and costmap_updates (windows)."""

    def __init__(self):
        import rospy
        from map_msgs.msg import OccupancyGridUpdate
        from nav_msgs.msg import OccupancyGrid
        from rospy.numpy_msg import numpy_msg

        self.lock = threading.Lock()
        self.changed = threading.Condition(self.lock)
        self.grid = None
        self.full_count = 0
        self.update_count = 0
        rospy.Subscriber(COSTMAP_TOPIC, numpy_msg(OccupancyGrid), self._full, queue_size=2)
        rospy.Subscriber(UPDATES_TOPIC, numpy_msg(OccupancyGridUpdate), self._update, queue_size=2)

    def reset(self):
        with self.lock:
            self.grid = None
            self.full_count = self.update_count = 0

    def _full(self, msg):
        data = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        with self.lock:
            self.grid = data.copy()
            self.full_count += 1
            self.changed.notify_all()

    def _update(self, msg):
        data = np.asarray(msg.data, dtype=np.int8).reshape(msg.height, msg.width)
        with self.lock:
            if self.grid is None:
                return
            gh, gw = self.grid.shape
            if msg.y + msg.height > gh or msg.x + msg.width > gw:
                return
            self.grid[msg.y:msg.y + msg.height, msg.x:msg.x + msg.width] = data
            self.update_count += 1
            self.changed.notify_all()

    def wait_for(self, expected, deadline, alive):
        """Block until the grid equals `expected` (int8 (h, w)); returns the
        perf_counter time it did, or None on timeout / when alive() is False."""
        with self.lock:
            while True:
                if self.grid is not None and self.grid.shape == expected.shape and np.array_equal(self.grid,
                                                                                                   expected):
                    return time.perf_counter()
                if time.perf_counter() > deadline or not alive():
                    return None
                self.changed.wait(0.05)


def case_inputs():
    """The static_only map message and its transforms (from the case's bag)."""
    from costmap_2d_py.tools import replay

    folder = os.path.join(common.CONFORMANCE_DATA, CASE)
    events = replay.read_bag_events(os.path.join(folder, "input.bag"))
    grid = next(msg for _, topic, msg, _ in events if topic == "/map")
    transforms = {}
    for _, topic, msg, _ in events:
        if topic in ("/tf", "/tf_static"):
            for ts in msg.transforms:
                transforms.setdefault(ts.child_frame_id, ts)
    golden = np.load(os.path.join(folder, "golden_costmap.npy"))
    return grid, list(transforms.values()), golden


def expected_big_grid(occupancy):
    """What the node must publish for the big map: the static + inflation
    costmap of the case's parameters over `occupancy`, computed offline."""
    from costmap_2d_py.host import InMemoryHost
    from costmap_2d_py.tools import replay
    from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS
    from costmap_2d_py.ros.publisher import translate_costs

    params = replay.load_params_yaml(os.path.join(common.CONFORMANCE_DATA, CASE, "params.yaml"))
    host = InMemoryHost("/" + NODE_NAME, params=params, now=10.0)
    host.transforms.set("map", "base_link", (1.0, 1.0, 0.0))
    host.publish("/map", common.light_occupancy_grid(occupancy, 0.05, -10.0, -10.0, "map", 9.0), latch=True)
    costmap_ros = Costmap2DROS("costmap", host, wait_for_transform=False)
    costmap_ros.update_map()
    return translate_costs(costmap_ros.get_costmap().costmap)


def big_map_message(occupancy):
    import rospy
    from nav_msgs.msg import OccupancyGrid
    from rospy.numpy_msg import numpy_msg

    msg = numpy_msg(OccupancyGrid)()
    msg.header.frame_id = "map"
    msg.header.stamp = rospy.Time.now()
    msg.info.resolution = 0.05
    msg.info.height, msg.info.width = occupancy.shape
    msg.info.origin.position.x = -10.0
    msg.info.origin.position.y = -10.0
    msg.info.origin.orientation.w = 1.0
    msg.data = occupancy.reshape(-1)
    return msg


def private_master(procs, log_dir, log_name):
    """Start a roscore on a free loopback port (one of `procs`) and point
    this process at it; returns the environment for the nodes to start."""
    import rosgraph

    port = free_port()
    env = dict(os.environ)
    env["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % port
    env["ROS_HOSTNAME"] = "127.0.0.1"
    env.setdefault("ROS_HOME", os.path.join(common.REPO, "build", "ros_home"))
    os.environ.update({k: env[k] for k in ("ROS_MASTER_URI", "ROS_HOSTNAME", "ROS_HOME")})
    common.progress("roscore on port %d" % port)
    procs.start(["roscore", "-p", str(port)], env, os.path.join(log_dir, log_name))
    deadline = time.monotonic() + 30
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise RuntimeError("the ROS master did not come up within 30 s")
        time.sleep(0.1)
    return env


def run(args):
    import rosparam

    cpp = common.load_cpp_reference()
    out_dir = os.path.join(common.REPO, "build", "bench")
    log_dir = os.path.join(out_dir, "node_logs")
    os.makedirs(log_dir, exist_ok=True)
    procs = Processes()
    cache_dir = tempfile.mkdtemp(prefix="bench_numba_cache_")
    results = {"cold": [], "warm": []}
    big = {}
    try:
        env = private_master(procs, log_dir, "roscore.log")
        params = rosparam.load_file(os.path.join(common.CONFORMANCE_DATA, CASE, "params.yaml"))
        for data, namespace in params:
            rosparam.upload_params(namespace, data)

        import rospy
        import tf2_ros
        from nav_msgs.msg import OccupancyGrid
        from rospy.numpy_msg import numpy_msg

        rospy.init_node("bench_probe", anonymous=True, disable_signals=True)
        grid_msg, transforms, golden = case_inputs()
        broadcaster = tf2_ros.StaticTransformBroadcaster()
        broadcaster.sendTransform(transforms)
        map_pub = rospy.Publisher("/map", numpy_msg(OccupancyGrid), latch=True, queue_size=1)
        plain = numpy_msg(OccupancyGrid)()
        for slot in OccupancyGrid.__slots__:
            setattr(plain, slot, getattr(grid_msg, slot))
        map_pub.publish(plain)
        probe = GridProbe()
        time.sleep(0.5)

        runs = [("cold", True)] + [("warm", False)] * args.warm_runs
        for index, (kind, cold) in enumerate(runs):
            last = index == len(runs) - 1
            if cold:
                shutil.rmtree(cache_dir, ignore_errors=True)
                os.makedirs(cache_dir)
            node_env = dict(env)
            node_env["NUMBA_CACHE_DIR"] = cache_dir
            probe.reset()
            t0 = time.perf_counter()
            prefix = ["--prefix", args.node_prefix] if args.node_prefix else []
            node = procs.start(["rosrun"] + prefix + ["costmap_2d_py", "node", "__name:=" + NODE_NAME], node_env,
                               os.path.join(log_dir, "node_%d_%s.log" % (index, kind)))
            got = probe.wait_for(golden, t0 + args.timeout, lambda: node.poll() is None)
            if got is None:
                raise RuntimeError("%s start: no costmap equal to the golden one within %.0f s (see %s)"
                                   % (kind, args.timeout, log_dir))
            memory = common.proc_status(node.pid)
            sample = {"seconds": got - t0, "cpu": common.proc_cpu_seconds(node.pid),
                      "rss": memory["VmRSS"], "hwm": memory["VmHWM"]}
            results[kind].append(sample)
            common.progress("node: %s start %.2f s (cpu %.2f s, VmHWM %.0f MB)"
                            % (kind, sample["seconds"], sample["cpu"], sample["hwm"]))
            if last and args.big_size:
                big = big_map(args, probe, map_pub, node)
            procs.stop(node)
    finally:
        procs.stop_all()
        shutil.rmtree(cache_dir, ignore_errors=True)

    case_cpp = cpp["cases"][CASE]
    rows = []
    note = "rosrun to a grid equal to the golden costmap, %s params + map" % CASE
    rows.append(common.row("node start-up", "cold numba cache: time to first costmap",
                           [r["seconds"] for r in results["cold"]], budget=("max", 30.0),
                           notes=note + "; node CPU %.2f s" % common.median([r["cpu"] for r in results["cold"]])))
    rows.append(common.row("node start-up", "warm numba cache: time to first costmap",
                           [r["seconds"] for r in results["warm"]], budget=("max", 2.0),
                           cpp=case_cpp["start_to_ready_wall_s"],
                           notes=note + "; node CPU %.2f s" % common.median([r["cpu"] for r in results["warm"]]),
                           cpp_note="wall_s.node_start_to_ready of the lockstep run (not the same event)"))
    rows.append(common.row("node start-up", "warm: node CPU to first costmap", [r["cpu"] for r in results["warm"]],
                           metric="cpu", cpp=case_cpp["startup_cpu_s"], cpp_note="node_cpu_s.startup"))
    rows.append(common.row("node memory", "VmHWM after start-up (%s, 400 x 400)" % CASE,
                           [r["hwm"] for r in results["warm"]], unit="MB", metric="rss", budget=("max", 200.0),
                           cpp=case_cpp["peak_rss_mb"],
                           notes="VmRSS %.0f MB" % common.median([r["rss"] for r in results["warm"]])))
    if big:
        size = "%d x %d" % (args.big_size, args.big_size)
        rows.append(common.row("node big map", "%s map published -> inflated costmap received" % size,
                               [big["seconds"]], notes="node CPU %.2f s for it" % big["cpu"]))
        rows.append(common.row("node big map", "VmHWM after the %s map" % size, [big["hwm"]], unit="MB",
                               metric="rss", budget=("max", 540.0), cpp=cpp["big_map"]["peak_rss_mb"],
                               notes="VmRSS %.0f MB" % big["rss"]))
        rows.append(common.row("node big map", "node CPU per update cycle, %s static map" % size,
                               [1e3 * v for v in big["cycle_cpu"]], unit="ms", metric="cpu",
                               cpp=cpp["big_map"]["ordinary_cycle_ms"], budget=("ratio", 1.0),
                               notes="(utime + stime) over %.0f s / cycles at update_frequency; one sample a second;"
                                     " the probe received %d updates" % (STEADY_SECONDS, big["updates"]),
                               cpp_note=cpp["big_map"]["ordinary_cycle_note"]))
    return rows


def big_map(args, probe, map_pub, node):
    occupancy = common.floor_plan(args.big_size, 0.05)
    common.progress("node: computing the expected %d x %d costmap offline" % (args.big_size, args.big_size))
    expected = expected_big_grid(occupancy)
    msg = big_map_message(occupancy)
    cpu0 = common.proc_cpu_seconds(node.pid)
    t0 = time.perf_counter()
    map_pub.publish(msg)
    got = probe.wait_for(expected, t0 + args.timeout, lambda: node.poll() is None)
    if got is None:
        raise RuntimeError("big map: no matching %d x %d costmap within %.0f s" % (args.big_size, args.big_size,
                                                                                  args.timeout))
    cpu1 = common.proc_cpu_seconds(node.pid)
    memory = common.proc_status(node.pid)
    common.progress("node: big map in %.2f s (cpu %.2f s, VmHWM %.0f MB); measuring cycles"
                    % (got - t0, cpu1 - cpu0, memory["VmHWM"]))
    time.sleep(1.0)
    cycle_cpu = []
    updates0 = probe.update_count
    frequency = 5.0  # the case's update_frequency
    for _ in range(int(STEADY_SECONDS)):
        c0, w0 = common.proc_cpu_seconds(node.pid), time.perf_counter()
        time.sleep(1.0)
        c1, w1 = common.proc_cpu_seconds(node.pid), time.perf_counter()
        cycle_cpu.append((c1 - c0) / ((w1 - w0) * frequency))
    memory = common.proc_status(node.pid)
    return {"seconds": got - t0, "cpu": cpu1 - cpu0, "hwm": memory["VmHWM"], "rss": memory["VmRSS"],
            "cycle_cpu": cycle_cpu, "updates": probe.update_count - updates0}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--warm-runs", type=int, default=3)
    parser.add_argument("--big-size", type=int, default=4000, help="0: skip the big map")
    parser.add_argument("--timeout", type=float, default=180.0)
    parser.add_argument("--node-prefix", default="",
                        help="rosrun --prefix for the node, e.g. 'py-spy record -o start.svg --' (profiling; the "
                             "memory figures are then the prefix's)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    rows = run(args)
    common.emit(rows, ["--json", args.json] if args.json else [], title="node")
    return 0


if __name__ == "__main__":
    sys.exit(main())
