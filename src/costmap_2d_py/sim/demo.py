"""The demo runner (`make demo`, scripts/run_demo): a private ROS graph running launch/demo.launch, watched, pictured and stopped.

    scripts/run_demo [--seconds N] [--drive-timeout N] [--no-navigate] [--rviz] [--sim-time [--time-scale X]]

Environment: DEMO_SECONDS (default 20), DEMO_DRIVE_TIMEOUT (default 300),
DEMO_NAVIGATE=0 (the waypoint loop instead of the navigator), RVIZ=1 (open
launch/costmap.rviz in rviz when a display and rviz exist), DEMO_SIM_TIME=1,
DEMO_TIME_SCALE.

What it does, in order:
1. starts roscore on a free loopback port (ROS_MASTER_URI
   http://127.0.0.1:PORT, ROS_HOSTNAME 127.0.0.1; logs in build/demo/log),
   in its own process group;
2. subscribes (this process is the node /demo_monitor) to /rosout_agg and
   to each costmap's costmap, costmap_updates and footprint, then
   roslaunches costmap_2d_py demo.launch in another process group;
3. once both costmaps have published, asks the costmap node to log at
   DEBUG (rospy's ~set_logger_level) so that its per-cycle "Map update
   time" lines reach /rosout, and watches for DEMO_SECONDS, and, with the
   navigator (examples/navigate.py, node /navigate), until it has driven
   the robot through its goals and written its report (at most
   DEMO_DRIVE_TIMEOUT seconds); /sim_robot/clearance gives the smallest
   distance between the robot's footprint and anything in the world;
4. writes build/demo/global_costmap.png and local_costmap.png (the last
   full grid with every update after it applied, the footprint drawn; the
   grids also as <name>.npy, int8 row 0 = origin row, and <name>.json) and
   prints the report: update rate per costmap (footprints per second: one
   per update cycle), cycle period (footprint inter-arrival) and cycle time
   (the node's "Map update time", attributed to a costmap by the footprint
   it published just before logging it) as median and p95, publish counts,
   the warnings and errors the nodes logged, and the drive: goals reached,
   the time taken, stops and replans, the highest footprint cost at the
   robot on the local costmap and the minimum clearance; with the path
   driven drawn on the global costmap in build/demo/global_costmap_path.png;
5. stops everything it started (SIGINT to each process group, then SIGTERM,
   then SIGKILL), also on Ctrl-C or an error.

Exit status 0 when both costmaps updated and published, every demo node
stayed up, the PNGs were written and (with the navigator) every goal was
reached with the footprint never on a lethal cell; otherwise 1 with the
reason.

The bookkeeping is here; the monitor node's subscriptions, services and
master queries are ros/demo_monitor.py.
"""

import argparse
import bisect
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import Counter

import numpy as np

from ..tools.render import write_png
from .ports import free_port

COSTMAPS = ("global_costmap", "local_costmap")
NODE = "/costmap_node"
DEMO_NODES = ("/map_server", "/sim_robot", "/costmap_node", "/costmap_markers")
VOXEL_TOPIC = "/costmap_node/local_costmap/voxel_layer/voxel_grid"
CYCLE_LOG = re.compile(r"^Map update time: ([0-9.eE+-]+)")


class DemoError(Exception):
    """A failure of the demo, with the message to print."""


def _show(path):
    """A path as the user would type it: relative below the working directory, else absolute."""
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def percentile(values, q):
    return float(np.percentile(np.asarray(values, dtype=np.float64), q)) if len(values) else float("nan")


class Processes:
    """Child processes, each the leader of its own process group."""

    def __init__(self):
        self.children = []  # (name, Popen)

    def start(self, name, argv, log_path, env=None):
        log = open(log_path, "w")
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, env=env)
        log.close()
        self.children.append((name, proc))
        return proc

    def stop_all(self):
        """Stop in reverse start order: SIGINT (as Ctrl-C), then SIGTERM, then SIGKILL."""
        for name, proc in reversed(self.children):
            for sig, wait_s in ((signal.SIGINT, 15.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
                try:
                    os.killpg(proc.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    proc.wait(wait_s)
                    # the leader is gone; make sure nothing of its group is left behind
                    try:
                        os.killpg(proc.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    break
                except subprocess.TimeoutExpired:
                    print("demo: %s did not stop on %s" % (name, signal.Signals(sig).name), flush=True)
        self.children = []


class CostmapWatch:
    """What arrives from one costmap: grids, updates, footprints."""

    def __init__(self, name):
        self.name = name
        self.lock = threading.Lock()
        self.grid = None  # int8 (h, w) copy of the last full grid, updates applied
        self.info = None
        self.frame = ""
        self.footprint = None
        self.full_count = 0
        self.update_count = 0
        self.footprint_wall = []
        self.footprint_stamps = []
        self.first_full_wall = None

    def on_grid(self, data, resolution, origin_xy, frame):
        """A full grid: int8 (height, width), row 0 the origin row (copied)."""
        data = np.array(data, dtype=np.int8)
        with self.lock:
            self.grid = data
            self.info = {"resolution": float(resolution), "origin": [float(origin_xy[0]), float(origin_xy[1]), 0.0]}
            self.frame = frame
            self.full_count += 1
            if self.first_full_wall is None:
                self.first_full_wall = time.monotonic()

    def on_update(self, x, y, patch):
        """An update window: int8 (height, width) whose first cell is (x, y)."""
        with self.lock:
            self.update_count += 1
            if self.grid is None:
                return
            height, width = patch.shape
            self.grid[y:y + height, x:x + width] = patch

    def on_footprint(self, points, stamp_s):
        """The footprint polygon ((N, 2) metres) of one update cycle, stamped stamp_s."""
        with self.lock:
            self.footprint = np.array(points, dtype=np.float64).reshape(-1, 2)
            self.footprint_wall.append(time.monotonic())
            self.footprint_stamps.append(float(stamp_s))

    def snapshot(self):
        with self.lock:
            return {
                "full": self.full_count, "updates": self.update_count,
                "footprint_wall": list(self.footprint_wall), "footprint_stamps": list(self.footprint_stamps),
            }


class LogWatch:
    """/rosout_agg: the node's cycle times and everybody's warnings."""

    def __init__(self, own_name):
        self.own_name = own_name
        self.lock = threading.Lock()
        self.cycle_samples = []  # (stamp s, seconds)
        self.problems = Counter()  # (level, node, text) -> count
        self.died = []

    def on_log(self, node, level, text, stamp_s):
        """One /rosout line: the node's name, its level (DEBUG, INFO, WARN,
        ERROR, FATAL), the text, its stamp in seconds."""
        if node == self.own_name:
            return
        with self.lock:
            if level == "DEBUG":
                match = CYCLE_LOG.match(text)
                if match and node == NODE:
                    self.cycle_samples.append((float(stamp_s), float(match.group(1))))
            elif level in ("WARN", "ERROR", "FATAL"):
                # numbers vary from one line to the next; count the lines by their words
                text = re.sub(r"[-+]?\d+(\.\d+)?", "#", text.strip().splitlines()[0] if text.strip() else "")
                self.problems[(level, node, text)] += 1


def attribute_cycles(samples, stamps_by_costmap, window=(float("-inf"), float("inf")), tolerance=0.05):
    """Cycle-time samples -> {costmap: [seconds]} plus a count of samples
    that match no costmap. A sample belongs to the costmap whose last
    footprint stamp at or before the sample's stamp is nearest (each cycle
    publishes its footprint just before it logs its time); ties within a
    millisecond are not attributed."""
    result = {name: [] for name in stamps_by_costmap}
    unattributed = 0
    for stamp, seconds in samples:
        if not (window[0] <= stamp <= window[1]):
            continue
        best = []
        for name, stamps in stamps_by_costmap.items():
            i = bisect.bisect_right(stamps, stamp + 1e-9) - 1
            if i >= 0 and stamp - stamps[i] <= tolerance:
                best.append((stamp - stamps[i], name))
        best.sort()
        if not best or (len(best) > 1 and best[1][0] - best[0][0] < 0.001):
            unattributed += 1
        else:
            result[best[0][1]].append(seconds)
    return result, unattributed


def parse_args(argv):
    env = os.environ
    parser = argparse.ArgumentParser(prog="run_demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=float(env.get("DEMO_SECONDS", "") or 20.0),
                        help="how long to watch once both costmaps run (env DEMO_SECONDS, default 20)")
    parser.add_argument("--drive-timeout", type=float, default=float(env.get("DEMO_DRIVE_TIMEOUT", "") or 300.0),
                        help="seconds the navigator may take for all its goals (env DEMO_DRIVE_TIMEOUT)")
    parser.add_argument("--no-navigate", dest="navigate", action="store_false",
                        default=env.get("DEMO_NAVIGATE", "1") not in ("0", "false"),
                        help="the robot drives its waypoint loop, no navigator (env DEMO_NAVIGATE=0)")
    parser.add_argument("--rviz", action="store_true", default=env.get("RVIZ", "") not in ("", "0"),
                        help="also open launch/costmap.rviz in rviz (env RVIZ=1)")
    parser.add_argument("--sim-time", action="store_true", default=env.get("DEMO_SIM_TIME", "") not in ("", "0"),
                        help="run in simulated time, sim_robot publishing /clock (env DEMO_SIM_TIME=1)")
    parser.add_argument("--time-scale", type=float, default=float(env.get("DEMO_TIME_SCALE", "") or 1.0),
                        help="with --sim-time: simulated seconds per wall second")
    parser.add_argument("--startup-timeout", type=float, default=180.0,
                        help="seconds to wait for both costmaps (a first run compiles the kernels)")
    parser.add_argument("--out", default=None, help="output directory (default build/demo)")
    args = parser.parse_args(argv)
    if not args.seconds > 0:
        parser.error("--seconds must be > 0")
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    # the repository: the working directory when it is one (make runs us there), else
    # where this file really lives (the devel space reaches it through symlinks)
    repo = os.getcwd()
    if not os.path.isfile(os.path.join(repo, "launch", "demo.launch")):
        repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__)))))
    out_dir = os.path.abspath(args.out or os.path.join(repo, "build", "demo"))
    log_dir = os.path.join(out_dir, "log")
    shutil.rmtree(log_dir, ignore_errors=True)
    os.makedirs(log_dir, exist_ok=True)

    port = free_port()
    os.environ["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % port
    os.environ["ROS_HOSTNAME"] = "127.0.0.1"
    os.environ.pop("ROS_IP", None)
    os.environ["ROS_LOG_DIR"] = log_dir
    os.environ.setdefault("ROS_HOME", os.path.join(repo, "build", "ros_home"))

    procs = Processes()

    def on_signal(signum, _frame):
        raise KeyboardInterrupt("signal %d" % signum)

    signal.signal(signal.SIGTERM, on_signal)
    monitor = []  # the monitor node, once it runs
    try:
        return _run(args, repo, out_dir, log_dir, port, procs, monitor)
    except DemoError as exc:
        print("demo: FAILED: %s" % exc, flush=True)
        return 1
    except KeyboardInterrupt:
        print("demo: interrupted", flush=True)
        return 130
    finally:
        if monitor:
            monitor[0].shutdown("demo over")
        procs.stop_all()
        print("demo: stopped everything it started (logs: %s)" % _show(log_dir), flush=True)


def _wait_for_master(timeout):
    from ..ros.demo_monitor import master_online

    deadline = time.monotonic() + timeout
    while not master_online():
        if time.monotonic() > deadline:
            raise DemoError("the ROS master did not come up within %.0f s (see roscore.log)" % timeout)
        time.sleep(0.1)


def _run(args, repo, out_dir, log_dir, port, procs, monitor_box):
    from ..ros.demo_monitor import DemoMonitor

    print("demo: roscore at %s (logs: %s)" % (os.environ["ROS_MASTER_URI"], _show(log_dir)), flush=True)
    roscore = procs.start("roscore", ["roscore", "-p", str(port)], os.path.join(log_dir, "roscore.log"))
    _wait_for_master(30.0)

    monitor = DemoMonitor("demo_monitor")
    monitor_box.append(monitor)
    logs = LogWatch(monitor.name)
    monitor.watch_logs(logs.on_log)
    watches = {}
    for name in COSTMAPS:
        watch = CostmapWatch(name)
        monitor.watch_costmap("%s/%s/" % (NODE, name), watch.on_grid, watch.on_update, watch.on_footprint)
        watches[name] = watch
    map_info = {}
    monitor.watch_map_size("/map", lambda width, height, resolution: map_info.update(
        width=width, height=height, resolution=resolution))
    voxel_count = [0]  # counted, not decoded
    monitor.count_messages(VOXEL_TOPIC, lambda: voxel_count.__setitem__(0, voxel_count[0] + 1))

    clearance = []  # (wall s, metres), from the simulated robot
    monitor.watch_float("/sim_robot/clearance", lambda metres: clearance.append((time.monotonic(), metres)))
    report_path = os.path.join(out_dir, "navigate.json")
    if os.path.exists(report_path):
        os.remove(report_path)
    launch_args = ["use_sim_time:=%s" % ("true" if args.sim_time else "false"),
                   "time_scale:=%g" % args.time_scale, "navigate:=%s" % ("true" if args.navigate else "false"),
                   "navigate_report:=%s" % (report_path if args.navigate else "")]
    print("demo: roslaunch costmap_2d_py demo.launch %s (%s time)"
          % (" ".join(launch_args), "simulated" if args.sim_time else "wall"), flush=True)
    launch = procs.start("roslaunch", ["roslaunch", "costmap_2d_py", "demo.launch"] + launch_args,
                         os.path.join(log_dir, "roslaunch.log"))

    started = time.monotonic()
    print("demo: waiting up to %.0f s for both costmaps (a first run compiles the numba kernels)"
          % args.startup_timeout, flush=True)
    while not all(w.full_count and w.footprint_wall for w in watches.values()):
        _check_alive(roscore, launch, log_dir)
        if time.monotonic() - started > args.startup_timeout:
            missing = [n for n, w in watches.items() if not (w.full_count and w.footprint_wall)]
            raise DemoError("no costmap and footprint from %s within %.0f s; last lines of the node's log:\n%s"
                            % (", ".join(missing), args.startup_timeout, _tail_node_log(log_dir)))
        time.sleep(0.1)
    startup_s = time.monotonic() - started
    print("demo: both costmaps up after %.1f s; watching for %g s" % (startup_s, args.seconds), flush=True)

    _enable_cycle_logging(monitor)
    rviz = _start_rviz(args, repo, procs, log_dir)

    before = {n: w.snapshot() for n, w in watches.items()}
    window_start_wall = time.monotonic()
    window_start_ros = monitor.ros_time_s()
    deadline = window_start_wall + args.seconds
    drive_deadline = window_start_wall + args.drive_timeout
    if args.navigate:
        print("demo: the navigator drives through its goals (at most %g s)" % args.drive_timeout, flush=True)
    while time.monotonic() < deadline or (args.navigate and not os.path.exists(report_path)
                                          and time.monotonic() < drive_deadline):
        _check_alive(roscore, launch, log_dir)
        time.sleep(0.2)
    window_s = time.monotonic() - window_start_wall
    window_end_ros = monitor.ros_time_s()
    after = {n: w.snapshot() for n, w in watches.items()}

    alive = _nodes_alive(monitor)
    written = _write_pictures(watches, out_dir)
    failures = _report(args, watches, before, after, window_s, (window_start_ros, window_end_ros), logs,
                       startup_s, map_info, voxel_count[0], alive, written)
    if args.navigate:
        failures += _drive_report(report_path, list(clearance), watches["global_costmap"], out_dir)

    if rviz is not None and rviz.poll() is None:
        print("demo: rviz is open; close its window (or press Ctrl-C) to stop the demo", flush=True)
        while rviz.poll() is None:
            _check_alive(roscore, launch, log_dir)
            time.sleep(0.5)
    if failures:
        raise DemoError("; ".join(failures))
    print("demo: ok", flush=True)
    return 0


def _tail_node_log(log_dir, lines=30):
    for root, _dirs, files in os.walk(log_dir):
        for name in sorted(files):
            if name.startswith("costmap_node") and name.endswith("stdout.log"):
                with open(os.path.join(root, name), errors="replace") as handle:
                    return "".join(handle.readlines()[-lines:])
    launch_log = os.path.join(log_dir, "roslaunch.log")
    if os.path.exists(launch_log):
        with open(launch_log, errors="replace") as handle:
            return "".join(handle.readlines()[-lines:])
    return "(no log found)"


def _check_alive(roscore, launch, log_dir):
    if roscore.poll() is not None:
        raise DemoError("roscore exited (status %s); see %s/roscore.log" % (roscore.returncode, log_dir))
    if launch.poll() is not None:
        raise DemoError("roslaunch exited (status %s); last lines:\n%s" % (launch.returncode, _tail_node_log(log_dir)))


def _enable_cycle_logging(monitor):
    error = monitor.set_logger_level(NODE, "rosout", "debug", timeout_s=10.0)
    if error:
        print("demo: could not switch the costmap node to DEBUG logging (%s): no cycle times" % error, flush=True)


def _start_rviz(args, repo, procs, log_dir):
    if not args.rviz:
        return None
    if not os.environ.get("DISPLAY"):
        print("demo: RVIZ=1 but there is no display ($DISPLAY is not set): skipping rviz", flush=True)
        return None
    if shutil.which("rviz") is None:
        print("demo: RVIZ=1 but rviz is not installed (Debian: apt-get install rviz): skipping rviz", flush=True)
        return None
    config = os.path.join(repo, "launch", "costmap.rviz")
    print("demo: rviz -d %s" % _show(config), flush=True)
    return procs.start("rviz", ["rviz", "-d", config], os.path.join(log_dir, "rviz.log"))


def _nodes_alive(monitor):
    names = monitor.node_names()
    if names is None:
        return {name: False for name in DEMO_NODES}
    return {name: name in names for name in DEMO_NODES}


def _write_pictures(watches, out_dir):
    written = {}
    os.makedirs(out_dir, exist_ok=True)
    for name, watch in watches.items():
        with watch.lock:
            grid = None if watch.grid is None else watch.grid.copy()
            info, footprint = watch.info, watch.footprint
        if grid is None:
            continue
        path = os.path.join(out_dir, "%s.png" % name)
        write_png(path, grid, info, footprint)
        written[name] = path
        # the grid itself, as the replay tool writes it (row 0 = the origin row)
        np.save(os.path.join(out_dir, "%s.npy" % name), grid)
        with open(os.path.join(out_dir, "%s.json" % name), "w") as handle:
            json.dump(dict(info, width=int(grid.shape[1]), height=int(grid.shape[0]), frame=watch.frame,
                           footprint=[] if footprint is None else footprint.tolist()), handle, indent=1)
    return written


def _drive_report(report_path, clearance, watch, out_dir):
    """The navigator's drive: report lines, the path picture, and what failed."""
    print("  drive (examples/navigate.py):")
    if not os.path.exists(report_path):
        print("    no report from the navigator (%s)" % _show(report_path))
        return ["the navigator wrote no report (it did not finish its goals in time)"]
    with open(report_path) as handle:
        report = json.load(handle)
    failures = []
    for i, goal in enumerate(report["goals"], 1):
        print("    goal %d (%g, %g): %s in %.1f s" % (i, goal["goal"][0], goal["goal"][1],
                                                     "reached" if goal["reached"] else "NOT reached", goal["seconds"]))
    print("    goals reached: %d of %d in %.1f s; %d stops for something in the way, %d replans"
          % (report["reached"], report["total"], report["seconds"], report["stops"], report["replans"]))
    print("    highest footprint cost at the robot on the local costmap: %d (lethal is 254)"
          % report["max_footprint_cost"])
    driven = np.array([row[1:] for row in report["driven"]], dtype=np.float64).reshape(-1, 2)
    if clearance:
        print("    minimum clearance between the footprint and the world: %.3f m"
              % min(value for _wall, value in clearance))
    if report["reached"] != report["total"]:
        failures.append("the navigator reached %d of %d goals" % (report["reached"], report["total"]))
    if report["max_footprint_cost"] >= 254:
        failures.append("the footprint met a lethal cell on the way")
    with watch.lock:
        grid = None if watch.grid is None else watch.grid.copy()
        info = watch.info
    if grid is not None and len(driven) > 1:
        path = os.path.join(out_dir, "global_costmap_path.png")
        write_png(path, grid, info, paths=[(driven, (0, 90, 255))])
        print("    wrote %s (the path driven, in blue, on the global costmap)" % _show(path))
    else:
        failures.append("no path picture (no global grid or no path driven)")
    return failures


def _report(args, watches, before, after, window_s, window_ros, logs, startup_s, map_info, voxel_count, alive,
            written):
    failures = []
    print("", flush=True)
    print("demo report (%g s watched, %s time%s; startup %.1f s)" % (
        window_s, "simulated" if args.sim_time else "wall",
        ", x%g" % args.time_scale if args.sim_time else "", startup_s))
    if map_info:
        print("  /map: %d x %d cells at %.3f m" % (map_info["width"], map_info["height"], map_info["resolution"]))
    with logs.lock:
        samples = list(logs.cycle_samples)
        problems = logs.problems.copy()
    stamps = {n: after[n]["footprint_stamps"] for n in watches}
    # the watched window in the node's clock (ROS time: simulated or wall), from its own stamps
    in_window = [t for n in watches for t in after[n]["footprint_stamps"][len(before[n]["footprint_stamps"]):]]
    window_ros = (min(in_window), max(in_window) + 1.0) if in_window else window_ros
    cycles, unattributed = attribute_cycles(samples, stamps, window_ros)
    print("  rates and periods in ROS time, from the footprint each update cycle publishes")
    print("  %-14s %7s %8s %19s %19s %6s %8s  %s" % (
        "costmap", "cycles", "rate Hz", "period med/p95 ms", "cycle med/p95 ms", "full", "updates", "grid"))
    for name, watch in watches.items():
        b, a = before[name], after[name]
        cycle_stamps = a["footprint_stamps"][len(b["footprint_stamps"]):]
        n_cycles = len(cycle_stamps)
        span = cycle_stamps[-1] - cycle_stamps[0] if n_cycles > 1 else 0.0
        rate = (n_cycles - 1) / span if span > 0 else 0.0
        periods = np.diff(cycle_stamps) * 1000.0 if n_cycles > 1 else []
        times = np.asarray(cycles.get(name, []), dtype=np.float64) * 1000.0
        full, updates = a["full"] - b["full"], a["updates"] - b["updates"]
        with watch.lock:
            shape = "-" if watch.grid is None else "%d x %d %s" % (watch.grid.shape[1], watch.grid.shape[0],
                                                                  watch.frame)
        print("  %-14s %7d %8.2f %9.0f/%-9.0f %9.1f/%-9.1f %6d %8d  %s" % (
            name, n_cycles, rate, percentile(periods, 50), percentile(periods, 95), percentile(times, 50),
            percentile(times, 95), full, updates, shape))
        if n_cycles == 0:
            failures.append("%s ran no update cycle while watched" % name)
        if full + updates == 0:
            failures.append("%s published nothing while watched" % name)
        if name not in written:
            failures.append("no picture of %s (no grid received)" % name)
    if unattributed:
        print("  (%d cycle-time samples matched no single costmap)" % unattributed)
    if not samples:
        print("  (no cycle times: the node's DEBUG lines did not arrive)")
    print("  voxel grids received: %d" % voxel_count)
    for name, path in written.items():
        print("  wrote %s" % _show(path))
    dead = [n for n, ok in alive.items() if not ok]
    if dead:
        failures.append("node(s) not running at the end: %s" % ", ".join(dead))
    total = sum(problems.values())
    by_level = Counter()
    for (level, _node, _text), count in problems.items():
        by_level[level] += count
    print("  warnings/errors logged (whole run): %s" % (
        ", ".join("%d %s" % (by_level[k], k) for k in ("WARN", "ERROR", "FATAL") if by_level[k]) or "none"))
    for (level, node, text), count in problems.most_common(8):
        print("    %4dx %-5s %s: %s" % (count, level, node, text[:150]))
    if total > 8 and len(problems) > 8:
        print("    ... and %d more kinds" % (len(problems) - 8))
    if by_level["FATAL"]:
        failures.append("a node logged FATAL")
    sys.stdout.flush()
    return failures


if __name__ == "__main__":
    sys.exit(main())
