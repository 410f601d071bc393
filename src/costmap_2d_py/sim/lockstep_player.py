"""Lockstep player: plays a recorded case's bag to a live costmap node in simulated time and collects its outputs.

    rosrun costmap_2d_py lockstep_player CASE_DIR --out DIR [--node-cmd "rosrun costmap_2d_py node"]

A case folder holds params.yaml (a rosparam file: costmap_node: costmap: ...)
and input.bag. The player is a ROS node of its own on a running master. It
owns /clock and gives it only the update-cycle times, so the node's cycles
see exactly the inputs the C++ costmap_2d saw when the golden grid was
recorded:

1. /use_sim_time is set; with --node-cmd the case's parameters are set under
   their top-level keys (/costmap_node/...) and the node is started in a
   session of its own (stopped, and its parameters deleted, at the end);
2. the first message of every latched topic of the bag (the map, the static
   tf) goes out at once, on a latched publisher;
3. pre-roll: /clock runs at 1x from T0 - preroll with the bag's first
   odom -> base_link (every child frame's first /tf transform) re-stamped,
   until the node has published a footprint, is connected to every bag
   topic it subscribes to, to /clock and to our subscribers of its outputs,
   and has cycled twice more;
4. lockstep: the clock jumps to T0 - 3 cycles (a forward jump of more than
   two cycles makes the node's rate restart its schedule there, as
   ros::Rate does, so its cycles then fall on the ticks T0 + k / f), and for
   every tick: the bag messages stamped at or before it that are not yet
   out (tf first, then the rest, each in stamp order), a settle, /clock set
   to the tick, and a wait for the footprint stamped with the tick (the node
   publishes it right after each LayeredCostmap update);
5. the final grid comes from a fresh subscriber of the costmap topic (the
   node sends the full grid to every new subscriber), with the last
   footprint and the last voxel grid of each voxel layer.

The settle is an event where it can be: when the node's process runs on this
machine (its pid is known, or found through its XML-RPC API), the player
waits until the node has read every byte we sent it (its sockets' receive
queues in /proc/net/tcp are empty) and none of its threads is runnable
(/proc/<pid>/task/*/stat) in two samples in a row, i.e. the tick's
callbacks have run; then a short floor (min_settle_s). Without a pid, a
fixed settle of settle_s plus settle_s_per_mb per MB published.

The schedule, the settle and the bookkeeping are here; every word said to
or heard from ROS goes through ros/lockstep_io.py's LockstepWire, and the
bag is read by ros/bag_io.py. The pure parts import without a ROS master.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import yaml


NS_PER_S = 10 ** 9
TF_TOPICS = ("/tf", "/tf_static")
DEFAULT_NODE_NAME = "/costmap_node"
DEFAULT_COSTMAP = "costmap"
# thread states of /proc/<pid>/task/<tid>/stat that mean "has work to do"
_BUSY_STATES = ("R", "D")


class PlayError(Exception):
    """The run could not be completed (node died, never got ready, missed a tick)."""


# --------------------------------------------------------------------------
# The case: parameters, bag, schedule


class BagEvent:
    """One recorded message, kept serialized.

    t_ns: the bag time (int nanoseconds); data: the serialized message (bytes);
    definition: the message definition text (for the publisher's header).
    """

    __slots__ = ("t_ns", "topic", "datatype", "md5sum", "data", "definition", "latched")

    def __init__(self, t_ns, topic, datatype, md5sum, data, definition="", latched=False):
        self.t_ns = int(t_ns)
        self.topic = topic
        self.datatype = datatype
        self.md5sum = md5sum
        self.data = data
        self.definition = definition
        self.latched = bool(latched)

    def __repr__(self):
        return "BagEvent(%d, %r, %r, %d bytes%s)" % (self.t_ns, self.topic, self.datatype, len(self.data),
                                                    ", latched" if self.latched else "")


def read_bag(path):
    """Every message of a bag as BagEvents sorted by bag time (equal stamps in record order)."""
    from ..ros.bag_io import read_raw_records

    return [BagEvent(*record) for record in read_raw_records(path)]


def split_latched(events):
    """(the first message of each latched topic, the rest in time order)."""
    first, rest, seen = [], [], set()
    for event in events:
        if event.latched and event.topic not in seen:
            first.append(event)
        else:
            rest.append(event)
        seen.add(event.topic)
    return first, rest


def bag_start_ns(events):
    """T0: the first stamp of a message that is not a latched topic's first
    (the map and the static tf may be stamped earlier), else the first stamp."""
    _, rest = split_latched(events)
    return (rest or events)[0].t_ns


def tick_schedule(t0_ns, t_last_ns, cycle_ns, lead_cycles=3):
    """The lockstep ticks: T0 - lead_cycles cycles up to the first tick at or
    after the last message, one cycle apart (int nanoseconds, a list)."""
    if cycle_ns <= 0:
        raise ValueError("the cycle must be positive, got %r ns" % cycle_ns)
    if t_last_ns < t0_ns:
        raise ValueError("the last message (%d ns) is before T0 (%d ns)" % (t_last_ns, t0_ns))
    n_end = -(-(t_last_ns - t0_ns) // cycle_ns)  # ceiling division
    return [t0_ns + k * cycle_ns for k in range(-lead_cycles, n_end + 1)]


def tick_batches(events, ticks):
    """For each tick, the events due at it (stamp <= tick, not due earlier),
    as (tf_events, other_events): tf first, the rest after, each in stamp
    order. Events after the last tick are not played."""
    batches = []
    index = 0
    for tick in ticks:
        tf_part, rest = [], []
        while index < len(events) and events[index].t_ns <= tick:
            (tf_part if events[index].topic in TF_TOPICS else rest).append(events[index])
            index += 1
        batches.append((tf_part, rest))
    return batches


def costmap_params(params, node_name=DEFAULT_NODE_NAME, costmap=DEFAULT_COSTMAP):
    """The costmap's parameter dict inside a rosparam tree ({} when absent)."""
    tree = params
    for key in (node_name.strip("/").split("/") + [costmap]):
        if not isinstance(tree, dict) or key not in tree:
            return {}
        tree = tree[key]
    return tree if isinstance(tree, dict) else {}


def update_frequency(params, node_name=DEFAULT_NODE_NAME, costmap=DEFAULT_COSTMAP):
    """The costmap's update_frequency (Hz; the reference's default 5.0)."""
    value = float(costmap_params(params, node_name, costmap).get("update_frequency", 5.0))
    if not value > 0.0:
        raise ValueError("lockstep needs update_frequency > 0, got %r" % value)
    return value


def expected_voxel_topics(params, node_name=DEFAULT_NODE_NAME, costmap=DEFAULT_COSTMAP):
    """Voxel grid topics the node will publish: <ns>/<plugin>/voxel_grid for
    each VoxelLayer plugin with publish_voxel_map set (sorted list)."""
    ns = "%s/%s" % (node_name.rstrip("/"), costmap)
    cfg = costmap_params(params, node_name, costmap)
    topics = []
    for plugin in cfg.get("plugins") or []:
        if not isinstance(plugin, dict):
            continue
        name, type_name = plugin.get("name"), str(plugin.get("type", ""))
        layer = cfg.get(name) if name else None
        if type_name.endswith("VoxelLayer") and isinstance(layer, dict) and layer.get("publish_voxel_map"):
            topics.append("%s/%s/voxel_grid" % (ns, name))
    return sorted(topics)


class Case:
    """A case folder: params (the rosparam tree), events (BagEvents), the
    schedule (t0_ns, cycle_ns, ticks), and the golden files when present."""

    def __init__(self, folder, node_name=DEFAULT_NODE_NAME, costmap=DEFAULT_COSTMAP):
        self.folder = os.path.abspath(folder)
        self.name = os.path.basename(self.folder.rstrip("/"))
        params_path = os.path.join(self.folder, "params.yaml")
        bag_path = os.path.join(self.folder, "input.bag")
        for path in (params_path, bag_path):
            if not os.path.isfile(path):
                raise PlayError("%s: no %s" % (self.folder, os.path.basename(path)))
        with open(params_path) as handle:
            self.params = yaml.safe_load(handle) or {}
        if not isinstance(self.params, dict):
            raise PlayError("%s: the top level must be a mapping" % params_path)
        self.node_name = node_name
        self.costmap = costmap
        self.events = read_bag(bag_path)
        if not self.events:
            raise PlayError("%s holds no messages" % bag_path)
        self.cycle_ns = int(round(NS_PER_S / update_frequency(self.params, node_name, costmap)))
        self.t0_ns = bag_start_ns(self.events)
        self.t_last_ns = self.events[-1].t_ns
        self.ticks = tick_schedule(self.t0_ns, self.t_last_ns, self.cycle_ns)
        self.voxel_topics = expected_voxel_topics(self.params, node_name, costmap)

    def golden(self):
        """The golden files as arrays (keys grid, info, footprint, voxel;
        missing files are None)."""
        return load_golden(self.folder)


def load_golden(folder):
    """golden_costmap.npy (int8 (h, w)), golden_info.json, golden_footprint.json,
    voxel_grid.npz of a case folder; None for each file that is missing."""
    def path(name):
        full = os.path.join(folder, name)
        return full if os.path.isfile(full) else None

    golden = {"grid": None, "info": None, "footprint": None, "voxel": None}
    if path("golden_costmap.npy"):
        golden["grid"] = np.load(path("golden_costmap.npy"))
    for key, name in (("info", "golden_info.json"), ("footprint", "golden_footprint.json")):
        if path(name):
            with open(path(name)) as handle:
                golden[key] = json.load(handle)
    if path("voxel_grid.npz"):
        with np.load(path("voxel_grid.npz")) as npz:
            golden["voxel"] = {key: npz[key] for key in npz.files}
    return golden


# --------------------------------------------------------------------------
# Watching the node's process (Linux /proc)


def session_pids(sid, proc="/proc"):
    """Pids of the live processes of session `sid` (a list)."""
    pids = []
    for entry in os.listdir(proc):
        if not entry.isdigit():
            continue
        try:
            with open(os.path.join(proc, entry, "stat")) as handle:
                fields = handle.read().rsplit(")", 1)[1].split()
            if int(fields[3]) == sid:  # fields after the name: state ppid pgrp session ...
                pids.append(int(entry))
        except (OSError, ValueError, IndexError):
            pass
    return pids


def thread_states(pids, proc="/proc"):
    """{(pid, tid): state letter} of every thread of the given processes."""
    states = {}
    for pid in pids:
        task = os.path.join(proc, str(pid), "task")
        try:
            tids = os.listdir(task)
        except OSError:
            continue
        for tid in tids:
            try:
                with open(os.path.join(task, tid, "stat")) as handle:
                    states[(pid, int(tid))] = handle.read().rsplit(")", 1)[1].split()[0]
            except (OSError, ValueError, IndexError):
                pass
    return states


def threads_idle(pids, proc="/proc"):
    """True when no thread of the processes is runnable or in disk sleep."""
    return not any(state in _BUSY_STATES for state in thread_states(pids, proc).values())


def parse_proc_net_tcp(text):
    """/proc/net/tcp(6) text -> {(local_port, remote_port): rx_queue bytes}."""
    queues = {}
    for line in text.splitlines()[1:]:
        fields = line.split()
        if len(fields) < 5:
            continue
        try:
            local_port = int(fields[1].rsplit(":", 1)[1], 16)
            remote_port = int(fields[2].rsplit(":", 1)[1], 16)
            rx_queue = int(fields[4].split(":")[1], 16)
        except (IndexError, ValueError):
            continue
        queues[(local_port, remote_port)] = queues.get((local_port, remote_port), 0) + rx_queue
    return queues


def tcp_receive_queues(proc="/proc"):
    """{(local_port, remote_port): bytes not yet read} over IPv4 and IPv6 sockets."""
    queues = {}
    for name in ("tcp", "tcp6"):
        try:
            with open(os.path.join(proc, "net", name)) as handle:
                text = handle.read()
        except OSError:
            continue
        for key, value in parse_proc_net_tcp(text).items():
            queues[key] = queues.get(key, 0) + value
    return queues


# --------------------------------------------------------------------------
# The node as a child process


class NodeProcess:
    """A command started in a session of its own; stopped by process group."""

    def __init__(self, command, env=None, log_path=None):
        self.command = list(command) if not isinstance(command, str) else ["bash", "-c", "exec " + command]
        self.log_path = log_path
        self._log = open(log_path, "wb") if log_path else subprocess.DEVNULL
        self.popen = subprocess.Popen(self.command, env=env, stdin=subprocess.DEVNULL, stdout=self._log,
                                      stderr=subprocess.STDOUT, start_new_session=True)
        self.pid = self.popen.pid

    def alive(self):
        return self.popen.poll() is None

    def pids(self):
        """Every live process of the node's session (rosrun and its child)."""
        return session_pids(self.pid) or ([self.pid] if self.alive() else [])

    def _group_alive(self):
        try:
            os.killpg(self.pid, 0)
            return True
        except ProcessLookupError:
            return False
        except PermissionError:
            return True

    def stop(self, grace_s=(10.0, 5.0, 5.0)):
        """SIGINT, then SIGTERM, then SIGKILL to the group, each given its grace
        to end the whole group; returns the exit code (None if unknown)."""
        for sig, grace in zip((signal.SIGINT, signal.SIGTERM, signal.SIGKILL), grace_s):
            if not self.alive() and not self._group_alive():
                break
            try:
                os.killpg(self.pid, sig)
            except ProcessLookupError:
                break
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and (self.alive() or self._group_alive()):
                time.sleep(0.02)
        try:
            self.popen.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass
        if self._log is not subprocess.DEVNULL:
            self._log.close()
            self._log = subprocess.DEVNULL
        return self.popen.returncode

    def log_tail(self, lines=40):
        if not self.log_path or not os.path.isfile(self.log_path):
            return ""
        with open(self.log_path, "rb") as handle:
            text = handle.read().decode("utf-8", "replace")
        return "\n".join(text.splitlines()[-lines:])


class Outputs:
    """The node's outputs as they arrive, decoded by the wire (ros.lockstep_io)."""

    def __init__(self):
        self.cond = threading.Condition()
        self.footprints = []  # (stamp_ns, frame, points float32 (N, 3))
        self.footprint_stamps = set()
        self.grid_count = 0
        self.update_count = 0
        self.last_update_stamp_ns = None
        self.voxels = {}  # topic -> list of decoded dicts
        self.headers = {}  # topic -> (type, md5sum) of the first message
        self.errors = []

    def note_header(self, topic, type_name, md5sum):
        with self.cond:
            self.headers.setdefault(topic, (type_name, md5sum))

    def note_error(self, text):
        with self.cond:
            self.errors.append(text)
            self.cond.notify_all()

    def add_footprint(self, stamp, frame, points):
        with self.cond:
            self.footprints.append((stamp, frame, points))
            self.footprint_stamps.add(stamp)
            self.cond.notify_all()

    def add_grid(self):
        with self.cond:
            self.grid_count += 1
            self.cond.notify_all()

    def add_update(self, stamp):
        with self.cond:
            self.update_count += 1
            self.last_update_stamp_ns = stamp
            self.cond.notify_all()

    def add_voxel(self, topic, voxel):
        """voxel: {"stamp_ns", "frame", "data" uint32 (size_y, size_x), "origin",
        "resolutions", "size"}."""
        with self.cond:
            self.voxels.setdefault(topic, []).append(voxel)
            self.cond.notify_all()

    def wait(self, predicate, timeout_s):
        """Wait until predicate() (called under the lock) holds; its last value."""
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while True:
                value = predicate()
                left = deadline - time.monotonic()
                if value or left <= 0:
                    return value
                self.cond.wait(min(left, 0.1))


# --------------------------------------------------------------------------
# The result


class PlayResult:
    """What a run collected.

    grid: int8 (height, width), row 0 the origin row (the final full grid);
    info: resolution, origin [x, y, z], width, height, frame, stamp_ns;
    footprint: {"stamp_ns", "frame", "points" float32 (N, 3)} (the last one);
    voxels: {topic: {"data" uint32 (size_y, size_x), "origin" float32 (3,),
    "resolutions" (3,), "size" (3,), "stamp_ns", "frame"}} (the last of each);
    headers: {topic: (type, md5sum)} from the connection headers;
    master_types: {topic: type} as the master lists the node's topics;
    stats: counts and durations (seconds).
    """

    def __init__(self):
        self.grid = None
        self.info = None
        self.footprint = None
        self.footprint_count = 0
        self.voxels = {}
        self.headers = {}
        self.master_types = {}
        self.stats = {}


def write_result(result, out_dir):
    """costmap.npy, info.json, footprint.json, voxel_grid.npz (one voxel topic:
    the golden layout) or voxel_grid_<layer>.npz (several), run.json."""
    os.makedirs(out_dir, exist_ok=True)
    np.save(os.path.join(out_dir, "costmap.npy"), result.grid)
    with open(os.path.join(out_dir, "info.json"), "w") as handle:
        json.dump(result.info, handle, indent=1)
    footprint = None
    if result.footprint is not None:
        footprint = {"stamp_ns": result.footprint["stamp_ns"], "frame": result.footprint["frame"],
                     "points": result.footprint["points"].astype(float).tolist()}
    with open(os.path.join(out_dir, "footprint.json"), "w") as handle:
        json.dump({"last": footprint, "count": result.footprint_count}, handle)
    for topic, voxel in sorted(result.voxels.items()):
        name = "voxel_grid.npz" if len(result.voxels) == 1 else "voxel_grid_%s.npz" % topic.split("/")[-2]
        np.savez_compressed(os.path.join(out_dir, name), data=voxel["data"], origin=voxel["origin"],
                            resolutions=voxel["resolutions"], size=voxel["size"],
                            stamp_ns=np.int64(voxel["stamp_ns"]), topic=np.array(topic))
    with open(os.path.join(out_dir, "run.json"), "w") as handle:
        json.dump({"headers": result.headers, "master_types": result.master_types, "stats": result.stats},
                  handle, indent=1)


# --------------------------------------------------------------------------
# The player


class LockstepPlayer:
    """Plays `case` (a Case) to the node `case.node_name` on the master this
    process is connected to (ros.lockstep_io.init_node must have run).

    node_pids: a callable returning the node's pids (for the settle events),
        or None to look the node up through the master once it runs.
    node_alive: a callable, False once the node has died (or None).
    Times are wall seconds; settle_s / settle_s_per_mb are used only when
    the node's process cannot be watched.
    """

    def __init__(self, case, node_pids=None, node_alive=None, preroll_s=120.0, step_s=0.01,
                 ready_cycles=2, ready_timeout_s=120.0, tick_timeout_s=60.0, idle_timeout_s=30.0,
                 min_settle_s=0.002, settle_s=0.04, settle_s_per_mb=0.025, final_timeout_s=30.0,
                 log=None):
        self.case = case
        self.node_name = case.node_name
        self.ns = "%s/%s" % (case.node_name.rstrip("/"), case.costmap)
        self._node_pids = node_pids
        self._node_alive = node_alive
        self.preroll_s = preroll_s
        self.step_s = step_s
        self.ready_cycles = ready_cycles
        self.ready_timeout_s = ready_timeout_s
        self.tick_timeout_s = tick_timeout_s
        self.idle_timeout_s = idle_timeout_s
        self.min_settle_s = min_settle_s
        self.settle_s = settle_s
        self.settle_s_per_mb = settle_s_per_mb
        self.final_timeout_s = final_timeout_s
        self._log = log or (lambda text: None)
        self.outputs = Outputs()
        self.wire = None
        self._pids = None
        self._first_tf = None
        self.master_types = {}
        self.stats = {"ticks": 0, "idle_timeouts": 0, "settle": "unknown"}

    # -- set-up ----------------------------------------------------------------
    def open(self):
        """Publishers of /clock and of every bag topic (latched ones latched, their
        first message sent now) and subscribers of the node's outputs."""
        from ..ros.lockstep_io import LockstepWire

        self.wire = LockstepWire(self.node_name)
        self.wire.open(self.case.events)
        first, self._pending = split_latched(self.case.events)
        for event in first:
            self.wire.publish(event)
        out = self.outputs
        self.wire.subscribe(self.ns + "/footprint", "footprint", out)
        self.wire.subscribe(self.ns + "/costmap", "grid", out)
        self.wire.subscribe(self.ns + "/costmap_updates", "update", out)
        for topic in self.case.voxel_topics:
            self.wire.subscribe(topic, "voxel", out)

    def close(self):
        if self.wire is not None:
            self.wire.close()
            self.wire = None

    def _publish_restamped_tf(self, t_ns):
        if self._first_tf is None:
            self._first_tf = self.wire.first_transforms(self.case.events, self.case.t0_ns)
        self.wire.publish_restamped(self._first_tf, t_ns)

    def _check_alive(self, when):
        if self._node_alive is not None and not self._node_alive():
            raise PlayError("the node exited %s" % when)

    # -- the settle --------------------------------------------------------------
    def _wait_settled(self, topics, nbytes):
        """After publishing to `topics`: wait until the node has read it all and
        is idle (see the module text); the fixed settle when it cannot be watched."""
        if not self._pids:
            time.sleep(self.settle_s + self.settle_s_per_mb * nbytes / 1e6)
            return True
        pairs = self.wire.connection_ports(topics)
        deadline = time.monotonic() + self.idle_timeout_s
        streak = 0
        while True:
            drained = True
            if pairs:
                queues = tcp_receive_queues()
                drained = all(queues.get(pair, 0) == 0 for pair in pairs)
            if drained and threads_idle(self._pids):
                streak += 1
                if streak >= 2:
                    break
            else:
                streak = 0
            if time.monotonic() > deadline:
                self.stats["idle_timeouts"] += 1
                self._log("WARNING: the node was not idle within %.1f s; going on" % self.idle_timeout_s)
                return False
            time.sleep(0.001)
        time.sleep(self.min_settle_s)
        return True

    # -- the run ----------------------------------------------------------------
    def run(self):
        """Pre-roll, lockstep, final grid; returns a PlayResult."""
        started = time.monotonic()
        self._preroll()
        ready = time.monotonic()
        self._lockstep()
        played = time.monotonic()
        result = self._collect()
        self.stats.update({"preroll_s": round(ready - started, 3), "lockstep_s": round(played - ready, 3),
                           "final_s": round(time.monotonic() - played, 3)})
        result.stats = dict(self.stats)
        return result

    def _ready(self):
        """None when the node is ready to play, else what it still lacks."""
        wire = self.wire
        subscribed, published = wire.node_state()
        self.master_types = published
        inputs = [t for t in sorted(subscribed) if wire.publishes(t)]
        missing = [t for t in inputs if not wire.connected_to_node(t)]
        if not wire.connected_to_node("/clock"):
            missing.append("/clock")
        for topic in published:
            if topic.endswith("/voxel_grid"):
                wire.subscribe(topic, "voxel", self.outputs)  # a voxel layer not found in the params
        for topic in wire.subscribed():
            if topic not in published:
                missing.append("%s (not advertised yet)" % topic)
            elif not wire.subscriber_connected(topic):
                missing.append("%s (our subscriber)" % topic)
        self.stats["node_inputs"] = inputs
        return missing or None

    def _preroll(self):
        out = self.outputs
        clock = self.case.t0_ns - int(round(self.preroll_s * NS_PER_S))
        jump = self.case.ticks[0]
        step_ns = int(round(self.step_s * NS_PER_S))
        if clock <= 0:
            raise PlayError("the pre-roll of %.0f s would start before time 0" % self.preroll_s)
        deadline = time.monotonic() + self.ready_timeout_s
        next_check = 0.0
        lacking = "a footprint"
        ready_count = None
        k = 0
        while True:
            self._check_alive("during start-up")
            if k % 5 == 0:
                self._publish_restamped_tf(clock)
            self.wire.set_clock(clock)
            time.sleep(self.step_s)
            clock += step_ns
            k += 1
            now = time.monotonic()
            if now > deadline or clock >= jump - 4 * self.case.cycle_ns:
                raise PlayError("the node was not ready after %.0f s of pre-roll (lacking: %s)"
                                % (now - deadline + self.ready_timeout_s, lacking))
            with out.cond:
                count = len(out.footprints)
            if ready_count is not None:
                if count >= ready_count + self.ready_cycles:
                    break
                continue
            if count == 0 or now < next_check:
                continue
            next_check = now + 0.25
            missing = self._ready()
            if missing:
                lacking = ", ".join(missing)
                continue
            if self._pids is None:
                self._pids = self._node_pids() if self._node_pids else None
                if not self._pids:
                    from ..ros.lockstep_io import node_pid_from_master

                    pid = node_pid_from_master(self.node_name)
                    self._pids = [pid] if pid else None
            self.stats["settle"] = "events (node pids %s)" % self._pids if self._pids else "fixed"
            ready_count = count
        self._log("node ready: inputs %s, settle by %s" % (self.stats.get("node_inputs"), self.stats["settle"]))
        # let the pre-roll's last cycle end before the clock jumps
        self._wait_settled([], 0)

    def _lockstep(self):
        out = self.outputs
        case = self.case
        latencies = []
        for tick, (tf_part, rest) in zip(case.ticks, tick_batches(self._pending, case.ticks)):
            self._check_alive("during playback (tick %.3f)" % (tick / 1e9))
            if tick < case.t0_ns:
                self._publish_restamped_tf(tick)
                self._wait_settled(["/tf"], 0)
            if tf_part:
                for event in tf_part:
                    self.wire.publish(event)
                self._wait_settled(sorted(set(e.topic for e in tf_part)), sum(len(e.data) for e in tf_part))
            if rest:
                for event in rest:
                    self.wire.publish(event)
                self._wait_settled(sorted(set(e.topic for e in rest)), sum(len(e.data) for e in rest))
            if not tf_part and not rest and tick >= case.t0_ns:
                self._wait_settled([], 0)  # the last tick's cycle must be over before the clock moves
            sent = time.monotonic()
            self.wire.set_clock(tick)
            if not out.wait(lambda: tick in out.footprint_stamps, self.tick_timeout_s):
                self._check_alive("during playback (tick %.3f)" % (tick / 1e9))
                raise PlayError("no footprint stamped %.3f within %.0f s of setting the clock to it"
                                % (tick / 1e9, self.tick_timeout_s))
            latencies.append(time.monotonic() - sent)
            self.stats["ticks"] += 1
        self.stats["tick_to_footprint_s"] = {"median": round(float(np.median(latencies)), 4),
                                             "max": round(float(np.max(latencies)), 4)}

    def _collect(self):
        out = self.outputs
        last_tick = self.case.ticks[-1]
        result = PlayResult()
        for topic in [t for t in self.wire.subscribed() if t.endswith("/voxel_grid")]:
            # the voxel grid goes out during the cycle, on a connection of its own
            out.wait(lambda: any(v["stamp_ns"] == last_tick for v in out.voxels.get(topic, [])), 10.0)
        self._wait_settled([], 0)
        # a new subscriber of the costmap topic gets the full grid
        topic = self.ns + "/costmap"
        try:
            fresh = self.wire.fresh_grid(topic, self.final_timeout_s)
        except ValueError as error:
            raise PlayError(str(error))
        if fresh is None:
            raise PlayError("a new subscriber of %s got no grid within %.0f s" % (topic, self.final_timeout_s))
        result.grid, result.info, header = fresh
        with out.cond:
            result.headers = dict(out.headers)
            result.headers[topic + " (new subscriber)"] = header
            if out.footprints:
                stamp, frame, points = out.footprints[-1]
                result.footprint = {"stamp_ns": stamp, "frame": frame, "points": points}
            result.footprint_count = len(out.footprints)
            result.voxels = {t: v[-1] for t, v in out.voxels.items() if v}
            self.stats.update({"full_grids": out.grid_count, "updates": out.update_count,
                               "decode_errors": list(out.errors)})
        result.master_types = dict(self.master_types)
        return result


# --------------------------------------------------------------------------
# A whole case against a node started here


def play_case(case_dir, node_cmd, log_path=None, env=None, log=None, **player_options):
    """Set the case's parameters, start `node_cmd` (a list, or a string for
    bash), play the case to it, stop it, delete the parameters; a PlayResult
    (stats["node_log"] names the node's output file). The player's node must
    run (ros.lockstep_io.init_node). PlayError carries the node's last log lines."""
    from ..ros.lockstep_io import CaseParameters

    case = Case(case_dir)
    player = LockstepPlayer(case, log=log, **player_options)
    node = None
    started = time.monotonic()
    with CaseParameters(case.params):
        try:
            player.open()
            node = NodeProcess(node_cmd, env=env, log_path=log_path)
            player._node_pids = node.pids
            player._node_alive = node.alive
            try:
                result = player.run()
            except PlayError as error:
                tail = node.log_tail()
                raise PlayError("%s: %s%s" % (case.name, error, ("\n--- node output (last lines) ---\n" + tail)
                                              if tail else ""))
        finally:
            player.close()
            stopping = time.monotonic()
            if node is not None:
                node.stop()
            stop_s = time.monotonic() - stopping
    result.stats["node_log"] = log_path
    result.stats["node_rc"] = node.popen.returncode
    result.stats["node_stop_s"] = round(stop_s, 3)
    result.stats["total_s"] = round(time.monotonic() - started, 3)
    return result


def compare_with_golden(result, golden):
    """Lines that say how a result compares with a case's golden files."""
    lines = []
    grid = golden.get("grid")
    if grid is not None:
        if grid.shape == result.grid.shape:
            lines.append("grid: %d / %d cells equal" % (int(np.count_nonzero(grid == result.grid)), grid.size))
        else:
            lines.append("grid: shape %s, golden %s" % (result.grid.shape, grid.shape))
    info = golden.get("info")
    if info:
        diffs = [key for key in ("width", "height", "resolution", "origin", "frame", "stamp_ns")
                 if key in info and info[key] != result.info[key]]
        lines.append("info: %s" % ("equal" if not diffs else "different in " + ", ".join(diffs)))
    footprint = (golden.get("footprint") or {}).get("last")
    if footprint and result.footprint is not None:
        same = np.array_equal(np.asarray(footprint["points"], dtype=np.float32), result.footprint["points"])
        lines.append("last footprint: %s" % ("equal" if same else "different"))
    voxel = golden.get("voxel")
    if voxel is not None:
        topic = str(voxel.get("topic", ""))
        mine = result.voxels.get(topic) or (next(iter(result.voxels.values())) if result.voxels else None)
        same = mine is not None and np.array_equal(mine["data"], voxel["data"])
        lines.append("voxel grid: %s" % ("equal" if same else "different or missing"))
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(prog="lockstep_player", description=__doc__.split("\n\n")[0])
    parser.add_argument("case", help="case folder (params.yaml, input.bag; golden_* files are compared)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--node-cmd", default=None,
                        help="start this node command (bash) with the case's parameters, stop it at the end; "
                             "without it, plays to a node already running (its parameters loaded)")
    parser.add_argument("--node-name", default=DEFAULT_NODE_NAME)
    parser.add_argument("--node-pid", type=int, default=None, help="pid of an already running node")
    parser.add_argument("--tick-timeout", type=float, default=60.0, help="s to wait for a tick's footprint")
    parser.add_argument("--settle-ms", type=float, default=40.0, help="fixed settle when the node cannot be watched")
    parser.add_argument("--min-settle-ms", type=float, default=2.0, help="settle after the node went idle")
    from ..ros import lockstep_io

    args = parser.parse_args(lockstep_io.own_arguments(sys.argv if argv is None else ["lockstep_player"] + argv)[1:])
    lockstep_io.init_node("lockstep_player")

    def log(text):
        print("[lockstep_player] %s" % text, flush=True)

    options = {"tick_timeout_s": args.tick_timeout, "settle_s": args.settle_ms / 1e3,
               "min_settle_s": args.min_settle_ms / 1e3, "log": log}
    try:
        if args.node_cmd:
            os.makedirs(args.out, exist_ok=True)
            result = play_case(args.case, args.node_cmd, log_path=os.path.join(args.out, "node.log"), **options)
        else:
            case = Case(args.case, node_name=args.node_name)
            pids = [args.node_pid] if args.node_pid else None
            player = LockstepPlayer(case, node_pids=(lambda: pids) if pids else None, **options)
            # the node's parameters are loaded already: only /use_sim_time is set (and restored)
            with lockstep_io.CaseParameters(case.params, set_tree=False):
                try:
                    player.open()
                    result = player.run()
                finally:
                    player.close()
    except PlayError as error:
        log("FAILED: %s" % error)
        lockstep_io.shutdown("failed")
        return 2
    write_result(result, args.out)
    log("%s: %dx%d grid in %s, %d ticks -> %s" % (os.path.basename(os.path.abspath(args.case)), result.info["width"],
                                                result.info["height"], result.info["frame"],
                                                result.stats["ticks"], args.out))
    for line in compare_with_golden(result, load_golden(args.case)):
        log(line)
    lockstep_io.shutdown("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
