"""Costmap2DROS: a LayeredCostmap wired to frames, tf, topics, threads and reconfigure.

The reference's costmap_2d::Costmap2DROS (noetic) point by point, on any
host (costmap_2d_py.host.Host): RosHost in the live node, InMemoryHost or
ReplayHost offline. Construction does what the reference's constructor does,
in its order:

 1. global_frame ("map") and robot_base_frame ("base_link");
 2. wait until robot_base_frame -> global_frame can be looked up, warning
    every 5 s (skipped with wait_for_transform=False);
 3. rolling_window, track_unknown_space, always_send_full_costmap, and the
    LayeredCostmap;
 4. parameter migration (pre-Hydro parameters -> a `plugins` list), then
    every plugin in order: "Using plugin" log, parent parameters copied into
    its namespace, created through the ClassLoader, added, initialised as
    "<costmap name>/<plugin name>" (and, on a ROS host, given its
    dynamic_reconfigure server);
 5. the footprint topics: a geometry_msgs/Polygon subscription and a
    geometry_msgs/PolygonStamped publisher, both on "footprint" by default
    (searchParam of footprint_topic / published_footprint_topic), then the
    footprint from the parameters (unpadded; the padding arrives with the
    first reconfigure);
 6. the Costmap2DPublisher on "costmap" / "costmap_updates" (and the exact
    costs on "costmap_raw" / "costmap_raw_updates"), and the costmap's
    services (services.py);
 7. the costmap's own dynamic_reconfigure (Costmap2D.cfg), whose first call
    sets transform_tolerance and the frequencies, resizes the grid when no
    layer locked its size, pads and re-derives the footprint, and starts the
    map update loop.

The footprint name clash (one topic name, Polygon in and PolygonStamped out)
is kept, since users and tools rely on the reference's topic names. On a
RosHost the subscription then takes any message type (rospy.AnyMsg) and
keeps only geometry_msgs/Polygon ones, so our own PolygonStamped output is
never mistaken for input and the md5 mismatch cannot produce the endless
connection errors it would in rospy (see ros_host.py). The publisher is
advertised before the subscription is made (the reference does the reverse;
nothing else depends on the order).

Threads are optional. With `update_loop=True` (the default on a live host,
i.e. one with `live = True`, such as RosHost) a thread runs update_map()
and publish_step() at update_frequency, as the reference's mapUpdateLoop.
That is the only thread: costmap_2d 1.17.3 makes a 10 Hz movement-check
timer but never starts it, so no movement check runs here either
(movement_check() is there to call by hand). Between cycles the loop waits
on the host's clock (RosHost: rospy's time condition, woken by /clock),
not by polling it.
Without it (InMemoryHost, ReplayHost) nothing runs by itself: the caller
steps `update_map()` and `publish_step()` in its own clock, which is how the
offline replay reproduces the node cycle for cycle.

Locks, and the one order they are taken in (a thread holding a lock takes
only locks further down the list; every lock but dynamic_reconfigure's is
re-entrant):

 0. a reconfigure server's own lock, held while its callback runs:
    dynamic_reconfigure's `Server.mutex` live, `ParamReconfigure._lock`
    offline; one per cfg (the costmap's, each layer's). A callback never
    makes a request of its own server.
 1. `Costmap2DROS._configuration_lock`: the costmap's configuration (the
    tolerance and frequencies, the footprint padding, the unpadded and
    padded footprints, old_config), the life of the update loop thread and
    `_shut_down`. Taken by reconfigure (Costmap2D.cfg), by every change of
    footprint (set_unpadded_robot_footprint: the footprint topic's
    callback, the reconfigure's re-padding) and by shutdown. Never
    taken by the update loop thread: reconfigure and shutdown join that
    thread while they hold it.
 2. the master grid's mutex, `layered_costmap.get_costmap().get_mutex()`:
    everything an update cycle reads or writes. Held by a whole cycle (both
    passes, and the read of the footprint it publishes), and by whatever
    must land between two cycles: resize_map, the swap of the padded
    footprint (set_footprint), reset_layers, every layer's reconfigure
    (_layer_reconfigure_callback), start / stop / pause / resume (the flags
    stop_updates, initialized, stopped), the static layer's map callbacks,
    the publisher.
 3. a layer's own locks: `CostmapLayer.get_mutex()` (the voxel layer's
    2D and voxel grids), the inflation layer's `inflation_access`.
 4. the obstacle layer's transform gates (`_TransformGate._lock`).
 5. observation buffers, the publisher's window (`Costmap2DPublisher._lock`),
    the inflation kernels' `_PARALLEL_KERNEL_LOCK`.
 6. the host's locks (RosHost's shared lock, InMemoryHost's, the throttled
    logger's), under which nothing else is taken.

A service, a callback or a tool thread that reads or writes the master
grid or a layer's grid (clearing, cost queries, raw-cost publishing) takes
the master grid's mutex, then the layer's own lock where it has one; one
that changes the configuration goes through reconfigure or
set_unpadded_robot_footprint, which take lock 1.

rospy is never imported by this module; RosHost is only imported when no
host is given.
"""

import math
import threading
import time
from types import SimpleNamespace

import numpy as np

from .. import footprint as footprint_mod
from .. import host as host_mod
from ..host import Host, parent_namespace
from ..layered_costmap import LayeredCostmap
from ..params import param_bool, param_str
from . import migration
from .reconfigure import COSTMAP_2D_FIELDS, ParamReconfigure, layer_config_name

_NS_PER_S = 1000000000
_TRANSFORM_WAIT_WARN_PERIOD_S = 5.0

_shared_loader = None
_shared_loader_lock = threading.Lock()


def _default_plugin_loader():
    """One ClassLoader per process: reading the plugin manifests crawls rospkg."""
    global _shared_loader
    with _shared_loader_lock:
        if _shared_loader is None:
            from .plugin_loader import ClassLoader

            _shared_loader = ClassLoader()
        return _shared_loader


# --------------------------------------------------------------------------
# Small pieces with the reference's arithmetic


def duration_ns(seconds):
    """ros::Duration(double) in integer nanoseconds (floor of the seconds,
    the fraction rounded to the nearest nanosecond)."""
    whole = math.floor(seconds)
    return int(whole) * _NS_PER_S + int(round((seconds - whole) * 1e9))


def time_ns(seconds):
    """A host clock reading (float seconds) -> integer nanoseconds."""
    return int(round(seconds * 1e9))


def _as_float32_value(value):
    """A double stored in a C++ float member, read back as a double."""
    return float(np.float32(value))


class _Rate:
    """ros::Rate on a host clock: keeps a cycle start, sleeps to the next
    multiple of the period, and remembers how long the last cycle took
    (all in integer nanoseconds).

    wait_until_ns(deadline_ns, since_ns, stop_event), when the host has it
    (RosHost), blocks until the clock reaches the deadline, goes back before
    since_ns, or the event is set; without it the clock is polled."""

    _POLL_S = 0.005

    def __init__(self, frequency, now_ns, stop_event, wait_until_ns=None):
        self.cycle_ns = duration_ns(1.0 / frequency)
        self._now_ns = now_ns
        self._stop = stop_event
        self._wait_until_ns = wait_until_ns
        self.start_ns = now_ns()
        self.actual_cycle_ns = 0

    def sleep(self):
        expected_end = self.start_ns + self.cycle_ns
        actual_end = self._now_ns()
        if actual_end < self.start_ns:  # time went backwards (a bag loop)
            expected_end = actual_end + self.cycle_ns
        sleep_ns = expected_end - actual_end
        self.actual_cycle_ns = actual_end - self.start_ns
        self.start_ns = expected_end
        if sleep_ns <= 0:
            if actual_end > expected_end + self.cycle_ns:
                self.start_ns = actual_end
            return False
        if self._wait_until_ns is not None:
            self._wait_until_ns(expected_end, actual_end, self._stop)
            return True
        # Poll the host clock (it may be simulated time that moves in jumps),
        # waking at once when the loop is asked to stop.
        while not self._stop.is_set():
            now = self._now_ns()
            if now >= expected_end or now < actual_end:
                break
            self._stop.wait(min((expected_end - now) / 1e9, self._POLL_S))
        return True


# --------------------------------------------------------------------------


class Costmap2DROS:
    """A costmap named `name` (parameters under <host namespace>/<name>).

    host: a Host in the node's private namespace (the reference's "~"), or a
        tf2_ros.Buffer (then a RosHost over it is made), or None (the
        process's default RosHost).
    global_host: a Host in the node's namespace (the reference's g_nh, where
        layers resolve topic names); default: the parent of `host`'s namespace.
    wait_for_transform: block in the constructor until the robot pose can be
        looked up, as the reference does; False for replay / offline use
        (on an offline host whose transform never comes, True waits forever).
    update_loop: run the map update loop in a thread; default: True on a
        live host (`host.live`), else False.
    plugin_loader: a plugin_loader.ClassLoader (default: one per process).
    """

    def __init__(self, name, host=None, global_host=None, wait_for_transform=True, update_loop=None,
                 plugin_loader=None):
        if host is None or not isinstance(host, Host):
            from . import ros_host

            host = ros_host.default_host() if host is None else ros_host.RosHost(tf_buffer=host)
        self.name = name
        self.node_host = host
        self.host = host.child(name)
        self.global_host = global_host if global_host is not None else host.child(parent_namespace(host.namespace))
        live = bool(getattr(host, "live", False))
        self._use_threads = live if update_loop is None else bool(update_loop)

        self.transform_tolerance = 0.3
        self.footprint_padding = 0.0  # a float member in the reference
        self.unpadded_footprint = np.zeros((0, 2))
        self.padded_footprint = np.zeros((0, 2))
        self.publish_cycle_ns = -_NS_PER_S
        self.last_publish_ns = 0
        self.map_update_frequency = 0.0
        self.pose_available = True  # until an update cycle finds none
        self.update_cycles = 0  # update cycles run (for the diagnostics' rate)
        self.stop_updates = False
        self.initialized = True
        self.stopped = False
        self.robot_stopped = False
        self.old_config = None
        self._configuration_lock = threading.RLock()  # lock 1 of the module docstring's order
        self._shut_down = False  # set by shutdown(): no reconfigure restarts the loop after it
        self._update_thread = None
        self._update_stop = host_mod.WakingEvent()
        self._layer_servers = []
        self._reconfigure_server = None

        private = self.host
        self.global_frame = param_str(private, "global_frame", "map")
        self.robot_base_frame = param_str(private, "robot_base_frame", "base_link")

        if wait_for_transform:
            self._wait_for_transform()

        rolling_window = param_bool(private, "rolling_window", False)
        track_unknown_space = param_bool(private, "track_unknown_space", False)
        always_send_full_costmap = param_bool(private, "always_send_full_costmap", False)
        self.layered_costmap = LayeredCostmap(self.global_frame, rolling_window, track_unknown_space)
        self.layered_costmap.set_logger(private.log, private.now)

        self._load_plugins(plugin_loader)

        # Footprint topics (see the module docstring for the shared name).
        topic_param = private.search_param("footprint_topic") or "footprint_topic"
        footprint_topic = param_str(private, topic_param, "footprint")
        topic_param = private.search_param("published_footprint_topic") or "published_footprint"
        published_topic = param_str(private, topic_param, "footprint")
        self.footprint_pub = private.advertise(published_topic, "geometry_msgs/PolygonStamped", False, 1)
        self.footprint_sub = private.subscribe(footprint_topic, "geometry_msgs/Polygon",
                                               self.set_unpadded_robot_footprint_polygon, 1)

        self.set_unpadded_robot_footprint(footprint_mod.make_footprint_from_params(private))

        from .publisher import Costmap2DPublisher

        self.publisher = Costmap2DPublisher(private, self.layered_costmap.get_costmap(), self.global_frame,
                                            "costmap", always_send_full_costmap)
        for publication, on_subscribe in ((self.publisher.costmap_pub, self.publisher.on_new_subscription),
                                          (self.publisher.costmap_raw_pub, self.publisher.on_new_raw_subscription)):
            add_callback = getattr(publication, "add_subscriber_callback", None)
            if add_callback is not None:
                add_callback(on_subscribe)

        from .health import IsCurrentPublisher
        from .services import CostmapServices

        self.services = CostmapServices(self)
        self.is_current_publisher = IsCurrentPublisher(self)

        self.stop_updates = False
        self.initialized = True
        self.stopped = False
        self.robot_stopped = False

        server_factory = getattr(private, "reconfigure_server", None)
        if server_factory is not None:
            self._reconfigure_server = server_factory("Costmap2D", self.reconfigure)
        else:
            self._reconfigure_server = ParamReconfigure(COSTMAP_2D_FIELDS, private, self.reconfigure)

    # -- construction steps ------------------------------------------------------
    def _host_ok(self):
        ok = getattr(self.node_host, "ok", None)
        return ok() if ok is not None else True

    def _sleep(self, seconds):
        sleep = getattr(self.node_host, "sleep", None)
        if sleep is not None:
            sleep(seconds)
        else:
            time.sleep(seconds)

    def _wait_for_transform(self):
        host = self.host
        last_error = host.now()
        while self._host_ok():
            try:
                host.lookup_transform(self.global_frame, self.robot_base_frame, 0.0, 0.1)
                return
            except host_mod.TransformException as exc:
                tf_error = str(exc)
            if not getattr(self.node_host, "live", False):
                # lookups do not wait on offline hosts: pace the retries here
                self._sleep(0.1)
            if last_error + _TRANSFORM_WAIT_WARN_PERIOD_S < host.now():
                host.warn("Timed out waiting for transform from %s to %s to become available before running "
                          "costmap, tf error: %s" % (self.robot_base_frame, self.global_frame, tf_error))
                last_error = host.now()

    def _load_plugins(self, plugin_loader):
        private = self.host
        plugins = migration.migrate(private, log=private, name=self.name, copy_parents=False)
        if not plugins:
            return
        loader = plugin_loader if plugin_loader is not None else _default_plugin_loader()
        server_factory = getattr(private, "reconfigure_server", None)
        for plugin_name, plugin_type in plugins:
            private.info('%s: Using plugin "%s"' % (self.name, plugin_name))
            migration.copy_parent_parameters(private, plugin_name, plugin_type)
            plugin = loader.create_instance(plugin_type)
            self.layered_costmap.add_plugin(plugin)
            layer_host = private.child(plugin_name)
            plugin.initialize(self.layered_costmap, self.name + "/" + plugin_name, layer_host, self.global_host)
            # The reference's layers start their own dynamic_reconfigure
            # server in onInitialize. Ours read the same parameters there and
            # get a live server from here when there is one to talk to.
            cfg_name = layer_config_name(plugin)
            if server_factory is not None and cfg_name is not None:
                layer_server = layer_host.reconfigure_server(cfg_name, self._layer_reconfigure_callback(plugin))
                self._layer_servers.append(layer_server)

    def _layer_reconfigure_callback(self, plugin):
        """The callback of a layer's dynamic_reconfigure server: the layer's
        reconfigure under the master grid's mutex, so that new parameters
        land between two update cycles, never between the bounds and the
        cost pass of one (whatever the layer; the voxel layer takes the
        mutex itself too)."""
        master = self.layered_costmap.get_costmap()

        def reconfigure_layer(config):
            with master.get_mutex():
                plugin.reconfigure(config)

        return reconfigure_layer

    # -- dynamic_reconfigure ---------------------------------------------------------
    def reconfigure(self, config):
        """The reference's reconfigureCB for a Costmap2D.cfg `config` (dict):
        stop the update loop, take the tolerance and frequencies, resize the
        grid (unless a layer locked its size), re-pad and re-derive the
        footprint, restart the loop."""
        with self._configuration_lock:
            if self._shut_down:
                # a request that waited for shutdown() to release the lock
                self.host.debug("%s: ignoring a reconfigure after shutdown" % self.name)
                return
            self.transform_tolerance = float(config["transform_tolerance"])
            self._stop_update_loop()
            map_update_frequency = float(config["update_frequency"])
            publish_frequency = float(config["publish_frequency"])
            if publish_frequency > 0:
                self.publish_cycle_ns = duration_ns(1 / publish_frequency)
            else:
                self.publish_cycle_ns = -_NS_PER_S

            resolution = float(config["resolution"])
            if not self.layered_costmap.is_size_locked():
                if resolution > 0.0:
                    # (unsigned int)(metres / resolution), as the reference
                    size_x = max(0, int(config["width"] / resolution))
                    size_y = max(0, int(config["height"] / resolution))
                    self.layered_costmap.resize_map(size_x, size_y, resolution, float(config["origin_x"]),
                                                    float(config["origin_y"]))
                else:
                    self.host.error("%s: resolution must be > 0 to size the costmap, got %r; keeping the "
                                    "current size" % (self.name, resolution))

            if self.footprint_padding != float(config["footprint_padding"]):
                self.footprint_padding = _as_float32_value(config["footprint_padding"])
                self.set_unpadded_robot_footprint(self.unpadded_footprint)

            self._read_footprint_from_config(config, self.old_config)
            self.old_config = dict(config)

            self.map_update_frequency = map_update_frequency
            # as the reference: no loop thread at all for a frequency of 0
            if self._use_threads and map_update_frequency > 0.0:
                self._start_update_loop(map_update_frequency)

    def _read_footprint_from_config(self, new_config, old_config):
        # Only a change of footprint or robot_radius counts, so that a
        # reconfigure of another field keeps a footprint received on the topic.
        # The first call always applies (the reference compares against an
        # unset config whose footprint string is empty).
        if (old_config is not None and new_config["footprint"] == old_config["footprint"]
                and new_config["robot_radius"] == old_config["robot_radius"]):
            return
        text = new_config["footprint"]
        if text != "" and text != "[]":
            points = footprint_mod.make_footprint_from_string(text, log=self.host.log)
            if points is not None:
                self.set_unpadded_robot_footprint(points)
            else:
                self.host.error("Invalid footprint string from dynamic reconfigure")
        else:
            # robot_radius may be 0 here: that is what the user asked for
            self.set_unpadded_robot_footprint(footprint_mod.make_footprint_from_radius(new_config["robot_radius"]))

    def update_configuration(self, changes):
        """Apply Costmap2D.cfg changes (name -> value) as a reconfigure request
        does: through the live server when there is one."""
        return self._reconfigure_server.update_configuration(changes)

    # -- footprint -----------------------------------------------------------------
    def set_unpadded_robot_footprint(self, points):
        """Set the footprint ((N, 2) metres, robot frame) before padding; the
        padded one goes to the LayeredCostmap.

        Under the configuration lock, so that a reconfigure re-padding the
        current footprint cannot overwrite one arriving from the topic; the
        padded footprint is swapped under the master grid's mutex, so that
        an update cycle publishes the footprint its layers used."""
        unpadded = footprint_mod.as_footprint(points)
        with self._configuration_lock:
            padded = footprint_mod.pad_footprint(unpadded, self.footprint_padding)
            with self.layered_costmap.get_costmap().get_mutex():
                self.unpadded_footprint = unpadded
                self.padded_footprint = padded
                self.layered_costmap.set_footprint(padded)

    def set_unpadded_robot_footprint_polygon(self, polygon):
        """geometry_msgs/Polygon callback (any object with .points of x, y).

        A stamped polygon (ours, published on the same name) is ignored: it
        is not a Polygon, and roscpp would refuse its connection."""
        if hasattr(polygon, "polygon") or hasattr(polygon, "header"):
            return
        try:
            points = footprint_mod.to_point_vector(polygon)
            problem = _footprint_problem(points)
        except (AttributeError, TypeError, ValueError) as exc:
            problem = str(exc)
        if problem is not None:
            # the reference takes any polygon; fewer than 3 points make the
            # inscribed radius DBL_MAX, an empty one stops every update cycle
            self.host.error_throttle(1.0, "%s: dropping a footprint message on %s: %s; keeping the current footprint"
                                     % (self.name, self.host.resolve("footprint"), problem), key="footprint_msg")
            return
        self.set_unpadded_robot_footprint(points)

    def get_robot_footprint(self):
        """The padded footprint, (N, 2) float64 metres in robot_base_frame."""
        return self.padded_footprint.copy()

    def get_unpadded_robot_footprint(self):
        return self.unpadded_footprint.copy()

    def get_oriented_footprint(self):
        """The padded footprint at the current robot pose, (N, 2) float64 in
        global_frame; an empty (0, 2) array when the pose is not available."""
        pose = self.get_robot_pose()
        if pose is None:
            return np.zeros((0, 2))
        x, y, yaw, _ = pose
        return footprint_mod.transform_footprint(x, y, yaw, self.padded_footprint)

    # -- pose ----------------------------------------------------------------------
    def get_robot_pose(self):
        """(x, y, yaw, stamp) of robot_base_frame in global_frame (metres,
        radians, seconds), or None with the reference's throttled error."""
        host = self.host
        current_time = host.now()
        try:
            # the current time when possible (never a pose from the future), else the latest;
            # a lookup at the current time fails exactly when canTransform would say no,
            # so the reference's canTransform + lookupTransform is one lookup here
            try:
                x, y, yaw, stamp = host.lookup_pose_2d(self.global_frame, self.robot_base_frame, current_time)
            except host_mod.TransformException:
                x, y, yaw, stamp = host.lookup_pose_2d(self.global_frame, self.robot_base_frame, 0.0)
        except host_mod.ConnectivityException as exc:
            host.error_throttle(1.0, "Connectivity Error looking up robot pose: %s\n" % exc, key="pose_connectivity")
            return None
        except host_mod.ExtrapolationException as exc:
            host.error_throttle(1.0, "Extrapolation Error looking up robot pose: %s\n" % exc,
                                key="pose_extrapolation")
            return None
        except host_mod.TransformException as exc:
            # LookupException, and anything else tf may raise
            host.error_throttle(1.0, "No Transform available Error looking up robot pose: %s\n" % exc,
                                key="pose_lookup")
            return None
        if current_time - stamp > self.transform_tolerance:
            host.warn_throttle(1.0, "Costmap2DROS transform timeout. Current time: %.4f, global_pose stamp: %.4f, "
                               "tolerance: %.4f" % (current_time, stamp, self.transform_tolerance),
                               key="pose_timeout")
            return None
        return x, y, yaw, stamp

    # -- one cycle (thread-free API) ---------------------------------------------------
    def update_map(self):
        """One update cycle: robot pose, LayeredCostmap.update_map, then the
        oriented padded footprint published stamped now. Returns True when
        the cycle ran."""
        if self.stop_updates:
            return False
        pose = self.get_robot_pose()
        self.pose_available = pose is not None
        if pose is None:
            self.is_current_publisher.check()
            return False
        x, y, yaw, _ = pose
        mutex = self.layered_costmap.get_costmap().get_mutex()
        with mutex:
            if self.stop_updates:
                return False  # paused or stopped while the pose was looked up
            self.layered_costmap.update_map(x, y, yaw)
            footprint = self.padded_footprint  # the one this cycle's layers used
        now = self.host.now()
        self.publisher.note_update(now)
        points = footprint_mod.transform_footprint_xyz32(x, y, yaw, footprint)
        self.footprint_pub.publish(_polygon_stamped(self.global_frame, now, points))
        with mutex:
            # a pause() or stop() that came meanwhile keeps it False
            if not self.stop_updates:
                self.initialized = True
        self.update_cycles += 1
        self.is_current_publisher.check()
        return True

    def publish_step(self):
        """The publishing half of a loop cycle: hand the updated window to the
        publisher, and publish when last_publish + 1/publish_frequency < now
        (strictly). Returns True when it published."""
        if self.publish_cycle_ns <= 0 or not self.layered_costmap.is_initialized():
            return False
        x0, xn, y0, yn = self.layered_costmap.get_updated_bounds()
        self.publisher.update_bounds(x0, xn, y0, yn)
        now_ns = self._now_ns()
        # after a jump back in time (a bag played again) publish at once: the
        # reference waits until the clock is back where it was
        if self.last_publish_ns + self.publish_cycle_ns < now_ns or now_ns < self.last_publish_ns:
            self.publisher.publish_costmap()
            self.last_publish_ns = now_ns
            return True
        return False

    # -- threads -------------------------------------------------------------------
    def _now_ns(self):
        # exact integer time where the host has it (ros::Time compares integers)
        now_ns = getattr(self.host, "now_ns", None)
        return now_ns() if now_ns is not None else time_ns(self.host.now())

    def _start_update_loop(self, frequency):
        self._update_stop = host_mod.WakingEvent()
        self._update_thread = threading.Thread(target=self._map_update_loop, args=(frequency, self._update_stop),
                                               name="%s_map_update" % self.name, daemon=True)
        self._update_thread.start()

    def _stop_update_loop(self):
        thread = self._update_thread
        if thread is None:
            return
        self._update_stop.set()
        if thread is not threading.current_thread():
            thread.join()
        self._update_thread = None

    def _map_update_loop(self, frequency, stop):
        if frequency == 0.0:
            return  # the user does not want the loop to run
        rate = _Rate(frequency, self._now_ns, stop, getattr(self.host, "wait_until_ns", None))
        desired_ns = duration_ns(1 / frequency)
        # a live host hands this loop the sensor messages that came since its
        # last iteration, to be processed first (ros/deferred.py)
        make_drainer = getattr(self.host, "deferred_deliveries", None)
        drainer = make_drainer() if make_drainer is not None else None
        try:
            while self._host_ok() and not stop.is_set():
                start = time.perf_counter()
                try:
                    if drainer is not None:
                        drainer.drain()
                    self.update_map()
                    self.host.debug("Map update time: %.9f" % (time.perf_counter() - start))
                    self.publish_step()
                except Exception as exc:  # keep the node alive: log and go on next cycle
                    if not self._host_ok() or stop.is_set():
                        break  # the node is shutting down under us (closed topics)
                    self.host.error_throttle(1.0, "%s: map update cycle failed: %s: %s"
                                             % (self.name, type(exc).__name__, exc), key="update_cycle")
                rate.sleep()
                if rate.actual_cycle_ns > desired_ns and not stop.is_set():
                    self.host.warn("Map update loop missed its desired rate of %.4fHz... the loop actually took "
                                   "%.4f seconds" % (frequency, rate.actual_cycle_ns / 1e9))
        finally:
            if drainer is not None:
                drainer.close()

    def movement_check(self):
        """The reference's movementCB (its 10 Hz timer is never started, so
        nothing calls this on its own): looks the pose up (its failure is
        logged) and keeps robot_stopped (always True once a pose was seen, as
        the reference compares the new pose with itself)."""
        if self.get_robot_pose() is None:
            self.host.warn_throttle(1.0, "Could not get robot pose, cancelling reconfiguration",
                                    key="movement_check")
            self.robot_stopped = False
        else:
            self.robot_stopped = True

    # -- life cycle ------------------------------------------------------------------
    def _wait_initialized(self):
        # Only a running loop can complete the cycle waited for.
        while (self._update_thread is not None and self._update_thread.is_alive() and self._host_ok()
               and not self.initialized):
            time.sleep(0.01)

    # start / stop / pause / resume change the life-cycle flags, and the
    # layers' subscriptions, under the master grid's mutex: between two
    # update cycles, never inside one.
    def start(self):
        """Resume after stop() (layers re-activated) or pause(); with the loop
        running, returns after the next completed update cycle."""
        with self.layered_costmap.get_costmap().get_mutex():
            if self.stopped:
                for plugin in self.layered_costmap.get_plugins():
                    plugin.activate()
                self.stopped = False
            self.stop_updates = False
        self._wait_initialized()

    def stop(self):
        """Stop updating and deactivate every layer (unsubscribe)."""
        with self.layered_costmap.get_costmap().get_mutex():
            self.stop_updates = True
            for plugin in self.layered_costmap.get_plugins():
                plugin.deactivate()
            self.initialized = False
            self.stopped = True

    def pause(self):
        with self.layered_costmap.get_costmap().get_mutex():
            self.stop_updates = True
            self.initialized = False

    def resume(self):
        with self.layered_costmap.get_costmap().get_mutex():
            self.stop_updates = False
        self._wait_initialized()

    def reset_layers(self):
        """Clear the master grid to its default value and reset every layer,
        under the master grid's mutex (as the reference): between two update
        cycles, never inside one (LayeredCostmap.reset_layers)."""
        self.layered_costmap.reset_layers()

    def shutdown(self):
        """Stop the threads and the servers and drop the topics (the
        reference's destructor)."""
        with self._configuration_lock:
            self._shut_down = True
            self._stop_update_loop()
        self.services.shutdown()
        self.is_current_publisher.unregister()
        for server in [self._reconfigure_server] + self._layer_servers:
            if server is not None:
                server.shutdown()
        for plugin in self.layered_costmap.get_plugins():
            plugin.deactivate()
        for handle in (self.footprint_sub, self.footprint_pub, self.publisher.costmap_pub,
                       self.publisher.costmap_update_pub, self.publisher.costmap_raw_pub,
                       self.publisher.costmap_raw_update_pub):
            try:
                handle.unregister()
            except Exception:  # already gone with the node: nothing left to release
                pass

    # -- accessors -------------------------------------------------------------------
    def is_current(self):
        """Every enabled layer is current (the reference's rule) and the last
        update cycle had a robot pose: without one nothing is updated, while
        the reference keeps reporting the verdict of its last cycle."""
        return self.pose_available and self.layered_costmap.is_current()

    def is_stopped(self):
        return self.stopped

    def get_name(self):
        return self.name

    def get_transform_tolerance(self):
        return self.transform_tolerance

    def get_costmap(self):
        return self.layered_costmap.get_costmap()

    def get_layered_costmap(self):
        return self.layered_costmap

    def get_global_frame_id(self):
        return self.global_frame

    def get_base_frame_id(self):
        return self.robot_base_frame


def _footprint_problem(points):
    """What makes an (N, 2) footprint unusable (fewer than 3 points, a
    coordinate that is not finite), or None."""
    if points.shape[0] < 3:
        return "it has %d points, a footprint needs at least 3" % points.shape[0]
    if not np.isfinite(points).all():
        bad = points[~np.isfinite(points).all(axis=1)][0]
        return "the point (%r, %r) is not finite" % (float(bad[0]), float(bad[1]))
    return None


class _LightPolygon:
    """polygon of a light PolygonStamped: xyz32, the (N, 3) float32 vertices
    (a RosHost publication sends their bytes as they are), and points, the
    same as objects with x, y, z (Python floats), built when first read."""

    __slots__ = ("xyz32", "_points")

    def __init__(self, xyz32):
        self.xyz32 = xyz32
        self._points = None

    @property
    def points(self):
        if self._points is None:
            self._points = [SimpleNamespace(x=px, y=py, z=pz) for px, py, pz in self.xyz32.tolist()]
        return self._points


def _polygon_stamped(frame_id, stamp, xyz32):
    """A light geometry_msgs/PolygonStamped: header.stamp in float seconds,
    polygon.xyz32 and polygon.points (see _LightPolygon)."""
    return SimpleNamespace(header=SimpleNamespace(seq=0, stamp=stamp, frame_id=frame_id),
                           polygon=_LightPolygon(xyz32))
