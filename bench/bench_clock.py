#!/usr/bin/env python3
"""Simulated time: what the live node spends on a simulator's /clock, by clock rate.

    /usr/bin/python3 bench/bench_clock.py [--rates 0,100,1000] [--seconds 10] [--json OUT.json]

A simulator publishes /clock far faster than a costmap updates: `rosbag play
--clock` at 100 Hz, a Gazebo world that does not throttle its clock at its
physics rate (1 kHz by default). Each message reaches every rospy process
that uses simulated time. This plays the local_laser case's parameters
(rolling 6 x 6 m, obstacle + inflation, update_frequency 5 Hz) into
`rosrun costmap_2d_py node` with a private roscore; the probe (this process)
publishes /clock at each rate, paced at 1x by the wall clock, and
odom -> base_link on /tf at 50 Hz of simulated time (map -> odom and
base_link -> base_laser on /tf_static). Rate 0 is the reference: wall-clock
time, no /clock, the same tf.

For each rate the node is started afresh; after it has published 10
footprints (10 update cycles), its CPU (utime + stime of every thread, from
/proc) is read over --seconds of wall time and given per second and per
update cycle (footprints received meanwhile). The C++ node has no figure
here: roscpp's clock callback stores the time.
"""

import argparse
import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402
from bench_node import Processes, private_master  # noqa: E402

NODE_NAME = "costmap_node"
FOOTPRINT_TOPIC = "/costmap_node/costmap/footprint"
CASE = "local_laser"
TF_HZ = 50.0


class Probe:
    """Publishes /clock (or nothing, with wall-clock time) and the robot's tf; counts footprints."""

    def __init__(self):
        import rospy
        import tf2_ros
        from geometry_msgs.msg import PolygonStamped, TransformStamped
        from rosgraph_msgs.msg import Clock
        from tf2_msgs.msg import TFMessage

        self.rospy = rospy
        self.Clock = Clock
        self.TFMessage = TFMessage
        self.TransformStamped = TransformStamped
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=None)
        self.tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=None)
        self.static = tf2_ros.StaticTransformBroadcaster()
        self.lock = threading.Lock()
        self.footprints = 0
        rospy.Subscriber(FOOTPRINT_TOPIC, PolygonStamped, self._footprint, queue_size=10)
        self.stop = threading.Event()
        self.thread = None

    def _footprint(self, _msg):
        with self.lock:
            self.footprints += 1

    def count(self):
        with self.lock:
            return self.footprints

    def _transform(self, parent, child, stamp, x=0.0):
        t = self.TransformStamped()
        t.header.frame_id = parent
        t.header.stamp = stamp
        t.child_frame_id = child
        t.transform.translation.x = x
        t.transform.rotation.w = 1.0
        return t

    def start(self, rate_hz):
        rospy = self.rospy
        t0 = rospy.Time(1000, 0) if rate_hz else rospy.Time.from_sec(time.time())
        self.static.sendTransform([self._transform("map", "odom", t0),
                                   self._transform("base_link", "base_laser", t0, 0.2)])
        self.stop.clear()
        self.thread = threading.Thread(target=self._run, args=(rate_hz,), daemon=True)
        self.thread.start()

    def _run(self, rate_hz):
        rospy = self.rospy
        sim0_ns = 1000 * 10 ** 9
        wall0 = time.perf_counter()
        next_clock = 0.0
        next_tf = 0.0
        while not self.stop.is_set():
            elapsed = time.perf_counter() - wall0
            if rate_hz and elapsed >= next_clock:
                self.clock_pub.publish(self.Clock(clock=rospy.Time(0, sim0_ns + int(elapsed * 1e9))))
                next_clock += 1.0 / rate_hz
            if elapsed >= next_tf:
                stamp = (rospy.Time(0, sim0_ns + int(elapsed * 1e9)) if rate_hz
                         else rospy.Time.from_sec(time.time()))
                self.tf_pub.publish(self.TFMessage([self._transform("odom", "base_link", stamp)]))
                next_tf += 1.0 / TF_HZ
            wake = min(next_clock if rate_hz else next_tf, next_tf)
            delay = wake - (time.perf_counter() - wall0)
            if delay > 0:
                time.sleep(delay)

    def halt(self):
        self.stop.set()
        if self.thread is not None:
            self.thread.join()


def measure(procs, probe, env, log_dir, rate_hz, seconds, node_prefix):
    import rosparam

    rosparam.set_param("/use_sim_time", "true" if rate_hz else "false")
    probe.start(rate_hz)
    start = probe.count()
    node = procs.start(["rosrun"] + (["--prefix", node_prefix] if node_prefix else [])
                       + ["costmap_2d_py", "node", "__name:=" + NODE_NAME], env,
                       os.path.join(log_dir, "clock_%d.log" % rate_hz))
    deadline = time.monotonic() + 60
    while probe.count() < start + 10:
        if time.monotonic() > deadline or node.poll() is not None:
            probe.halt()
            procs.stop(node)
            raise RuntimeError("rate %d Hz: the node ran no 10 update cycles within 60 s (see %s)"
                               % (rate_hz, log_dir))
        time.sleep(0.05)
    cpu0, cycles0, wall0 = common.proc_cpu_seconds(node.pid), probe.count(), time.perf_counter()
    time.sleep(seconds)
    cpu1, cycles1, wall1 = common.proc_cpu_seconds(node.pid), probe.count(), time.perf_counter()
    probe.halt()
    procs.stop(node)
    cycles = cycles1 - cycles0
    return {"rate_hz": rate_hz, "cpu_s": cpu1 - cpu0, "wall_s": wall1 - wall0, "cycles": cycles}


def run(args):
    import rosparam

    log_dir = os.path.join(common.REPO, "build", "bench", "node_logs")
    os.makedirs(log_dir, exist_ok=True)
    procs = Processes()
    results = []
    try:
        env = private_master(procs, log_dir, "clock_roscore.log")
        for data, namespace in rosparam.load_file(os.path.join(common.CONFORMANCE_DATA, CASE, "params.yaml")):
            rosparam.upload_params(namespace, data)
        import rospy

        # the probe keeps wall-clock time: it makes the clock, it does not follow it
        rospy.init_node("bench_clock_probe", anonymous=True, disable_signals=True)
        probe = Probe()
        time.sleep(0.5)
        for _ in range(args.runs):
            for rate_hz in args.rates:
                sample = measure(procs, probe, env, log_dir, rate_hz, args.seconds, args.node_prefix)
                results.append(sample)
                common.progress("clock: %4d Hz: node CPU %.1f %% of a core, %.2f ms per update cycle (%d cycles)"
                                % (rate_hz, 100 * sample["cpu_s"] / sample["wall_s"],
                                   1e3 * sample["cpu_s"] / max(1, sample["cycles"]), sample["cycles"]))
    finally:
        procs.stop_all()

    rows = []
    for rate_hz in args.rates:
        samples = [s for s in results if s["rate_hz"] == rate_hz]
        what = "wall-clock time, no /clock" if rate_hz == 0 else "/clock at %d Hz" % rate_hz
        rows.append(common.row("node sim time", "%s: node CPU per second" % what,
                               [100 * s["cpu_s"] / s["wall_s"] for s in samples], unit="%", metric="cpu",
                               notes="%s params, tf at %.0f Hz, over %.0f s; %% of one core"
                                     % (CASE, TF_HZ, args.seconds)))
        rows.append(common.row("node sim time", "%s: node CPU per update cycle" % what,
                               [1e3 * s["cpu_s"] / max(1, s["cycles"]) for s in samples], unit="ms", metric="cpu",
                               notes="CPU over the footprints received (one per cycle, 5 Hz)"))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rates", default="0,100,1000",
                        type=lambda text: [int(v) for v in text.split(",") if v.strip()],
                        help="/clock rates in Hz, 0 for wall-clock time (default 0,100,1000)")
    parser.add_argument("--seconds", type=float, default=10.0, help="measuring window per run (default 10)")
    parser.add_argument("--runs", type=int, default=1, help="rounds over the rates (default 1)")
    parser.add_argument("--node-prefix", default="", help="a rosrun --prefix for the node (e.g. a profiler)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    common.emit(run(args), argv if argv is not None else sys.argv[1:], title="bench_clock")


if __name__ == "__main__":
    main()
