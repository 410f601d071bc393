"""ObstacleLayer: marks what laser scans and point clouds hit, clears the free space before it (obstacle_layer.cpp).

Follows costmap_2d::ObstacleLayer (noetic) rule for rule:

* parameters, in the layer's namespace: track_unknown_space (the costmap's),
  transform_tolerance (0.2 s), observation_sources ("", whitespace
  separated); per source, in <layer>/<source>: topic (the source name),
  sensor_frame (""), observation_persistence (0 s), expected_update_rate
  (0 s), data_type ("PointCloud"; or "PointCloud2", "LaserScan"),
  min_obstacle_height (0 m), max_obstacle_height (2 m), inf_is_valid
  (False), clearing (False), marking (True), and obstacle_range (2.5 m) /
  raytrace_range (3.0 m) found by searchParam from the source's namespace
  upwards, and likewise Nav2's obstacle_min_range / raytrace_min_range (0 m:
  points nearer than obstacle_min_range do not mark; clearing starts
  raytrace_min_range along each ray); ObstaclePlugin.cfg's enabled (True), footprint_clearing_enabled
  (True), max_obstacle_height (2.0, clamped to [0, 50]) and
  combination_method (1) are read at start-up and through `reconfigure`;
* the bounds pass: roll the grid with a rolling costmap, take the pending
  extra bounds, raytrace every clearing observation (only when every
  marking buffer is current), mark every marking observation, then touch
  the robot's footprint; the cost pass clears the footprint polygon and
  merges with Overwrite (0), Maximum (1) or nothing (anything else).

Incoming messages wait, as behind the reference's tf2 MessageFilter (queue
50; a LaserScan also needs the transform 0.05 s after its stamp), until
the transform from their frame to the global frame (and to sensor_frame
when set) is available at their stamp; waiting messages are tried again
on every new message of the source and at every bounds pass, and dropped
(with a log line) once older than the transform cache (10 s) or pushed out
of the queue.

The per-point work of marking and clearing runs in numba kernels
(kernels/obstacle.py), one call per observation.
"""

import collections
import math
import threading

import numpy as np

from costmap_2d_py import cost_values
from costmap_2d_py import sensor_data
from costmap_2d_py.host import TransformException
from costmap_2d_py.kernels import obstacle as _kernels
from costmap_2d_py.layer import CostmapLayer
from costmap_2d_py.observation import ObservationBuffer
from costmap_2d_py.params import param_bool, param_double, param_int, param_str, searched_double

_BAD_MESSAGE_LOG_PERIOD = 5.0
# A stale source is checked at every update cycle; say so once a second, not
# at the update rate as the reference does.
_STALE_BUFFER_LOG_PERIOD = 1.0
_DATA_TYPES = ("PointCloud2", "PointCloud", "LaserScan")
_MESSAGE_TYPES = {
    "LaserScan": "sensor_msgs/LaserScan",
    "PointCloud": "sensor_msgs/PointCloud",
    "PointCloud2": "sensor_msgs/PointCloud2",
}
# tf2_ros::MessageFilter as the reference sets it up
_FILTER_QUEUE_SIZE = 50
_LASER_TIME_TOLERANCE = 0.05
# tf2's default cache: a message older than this can never be transformed
_TF_CACHE_TIME = 10.0
_MAX_OBSTACLE_HEIGHT_RANGE = (0.0, 50.0)  # ObstaclePlugin.cfg


class _TransformGate:
    """Holds a source's messages until they can be transformed (tf2_ros::MessageFilter's role).

    A message passes when, for every target frame, the transform from its
    frame is available at its stamp (and at stamp + tolerance when that is
    not 0). `deliver(msg)` gets the messages that pass, oldest first.
    """

    def __init__(self, layer, source, target_frames, tolerance, deliver):
        self.layer = layer
        self.source = source
        self.target_frames = list(target_frames)
        self.tolerance = float(tolerance)
        self.deliver = deliver
        self.queue = collections.deque()
        self._lock = threading.RLock()
        # the host's transform generation at which every waiting message was
        # last found not transformable (None: not known, try them all again)
        self._tried_generation = None

    def _header(self, msg):
        header = msg.header
        frame = header.frame_id
        stamp = sensor_data.stamp_to_sec(header.stamp)
        return frame, stamp

    def _transformable(self, frame, stamp):
        # the filter strips one leading '/' before asking tf2
        frame = frame[1:] if frame.startswith("/") else frame
        # the later time first: a message that waits (the next transform has
        # not come) is then found waiting with one question, not two
        for target in self.target_frames:
            if self.tolerance != 0.0 and not self.layer.can_transform(target, frame, stamp + self.tolerance):
                return False
            if not self.layer.can_transform(target, frame, stamp):
                return False
        return True

    def add(self, msg):
        """A new message from the subscription."""
        with self._lock:
            self.flush()
            # the generation the waiting messages were tried at (none waits: any)
            tried = self._tried_generation if self.queue else None
            try:
                frame, stamp = self._header(msg)
            except (AttributeError, TypeError, ValueError) as error:
                self.layer.drop_message(self.source, "header", "?", "unreadable header (%s)" % error)
                return
            if frame == "":
                self.layer.drop_message(self.source, "header.frame_id", "''", "is empty")
                return
            # like the filter, a message that can be transformed passes at
            # once, even ahead of older ones still waiting
            generation = self.layer.host.transform_generation()
            if self._transformable(frame, stamp):
                self.deliver(msg)
                return
            # the new message was tried at `generation`, the others at `tried`
            self._tried_generation = generation if not self.queue or generation == tried else None
            self.queue.append((msg, frame, stamp))
            if len(self.queue) > _FILTER_QUEUE_SIZE:
                _, old_frame, old_stamp = self.queue.popleft()
                self.layer.drop_message(
                    self.source, "header.stamp", "%.3f" % old_stamp,
                    "the wait queue of %d messages is full; dropped the oldest (frame %s)"
                    % (_FILTER_QUEUE_SIZE, old_frame))

    def flush(self):
        """Deliver every waiting message that can now be transformed; drop
        those too old to ever be."""
        with self._lock:
            if not self.queue:
                return
            now = self.layer.host.now()
            generation = self.layer.host.transform_generation()
            if generation is not None and generation == self._tried_generation and not any(
                    stamp + _TF_CACHE_TIME < now for _, _, stamp in self.queue):
                return  # no transform came since they were tried, and none is too old yet
            self._tried_generation = generation
            waiting = collections.deque()
            while self.queue:
                msg, frame, stamp = self.queue.popleft()
                if self._transformable(frame, stamp):
                    self.deliver(msg)
                elif stamp + _TF_CACHE_TIME < now:
                    self.layer.drop_message(
                        self.source, "header.stamp", "%.3f" % stamp,
                        "no transform from %s to %s arrived within %.0f s"
                        % (frame, " and ".join(self.target_frames), _TF_CACHE_TIME))
                else:
                    waiting.append((msg, frame, stamp))
            self.queue = waiting


class ObstacleLayer(CostmapLayer):
    """costmap_2d::ObstacleLayer.

    Attributes other layers (the VoxelLayer) rely on: rolling_window,
    max_obstacle_height, footprint_clearing_enabled, combination_method,
    observation_buffers, marking_buffers, clearing_buffers,
    transformed_footprint ((N, 2) float64, metres), global_frame.
    """

    def __init__(self):
        super().__init__()
        self.rolling_window = False
        self.global_frame = ""
        self.max_obstacle_height = 2.0
        self.footprint_clearing_enabled = True
        self.combination_method = 1
        self.transform_tolerance = 0.2
        self.observation_buffers = []
        self.marking_buffers = []
        self.clearing_buffers = []
        self.static_marking_observations = []
        self.static_clearing_observations = []
        self.transformed_footprint = np.zeros((0, 2), dtype=np.float64)
        # per source: name, topic, message type, callback, gate, subscription
        self.observation_subscribers = []
        self._source_of_buffer = {}

    # -- life cycle ----------------------------------------------------------
    def on_initialize(self):
        host = self.host
        self.rolling_window = self.layered_costmap.is_rolling()

        track_unknown_space = param_bool(host, "track_unknown_space", self.layered_costmap.is_track_unknown())
        self.default_value = cost_values.NO_INFORMATION if track_unknown_space else cost_values.FREE_SPACE

        # The reference calls its own (CostmapLayer's) matchSize here, not a subclass's.
        CostmapLayer.match_size(self)
        self.current = True

        self.global_frame = self.layered_costmap.get_global_frame_id()
        self.transform_tolerance = param_double(host, "transform_tolerance", 0.2)

        topics_string = param_str(host, "observation_sources", "")
        host.info("    Subscribed to Topics: %s" % topics_string)

        for source in topics_string.split():
            self._add_source(source)

        # The reference's dynamic_reconfigure server calls reconfigureCB at
        # once with the parameters' values (the cfg's defaults when unset).
        self.reconfigure(self.read_reconfigure_params())

    def _add_source(self, source):
        host = self.host
        source_host = host.child(source)
        topic = param_str(source_host, "topic", source)
        sensor_frame = param_str(source_host, "sensor_frame", "")
        observation_keep_time = param_double(source_host, "observation_persistence", 0.0)
        expected_update_rate = param_double(source_host, "expected_update_rate", 0.0)
        data_type = param_str(source_host, "data_type", "PointCloud")
        min_obstacle_height = param_double(source_host, "min_obstacle_height", 0.0)
        max_obstacle_height = param_double(source_host, "max_obstacle_height", 2.0)
        inf_is_valid = param_bool(source_host, "inf_is_valid", False)
        clearing = param_bool(source_host, "clearing", False)
        marking = param_bool(source_host, "marking", True)

        if data_type not in _DATA_TYPES:
            text = "Only topics that use point clouds or laser scans are currently supported"
            host.fatal(text)
            raise RuntimeError(text)

        # searchParam from the source's namespace upwards, as the reference does
        obstacle_range = searched_double(source_host, "obstacle_range", 2.5)
        raytrace_range = searched_double(source_host, "raytrace_range", 3.0)
        # Nav2's minimum ranges (0: costmap_2d's behaviour), found the same way
        obstacle_min_range = searched_double(source_host, "obstacle_min_range", 0.0)
        raytrace_min_range = searched_double(source_host, "raytrace_min_range", 0.0)

        host.debug("Creating an observation buffer for source %s, topic %s, frame %s" % (source, topic, sensor_frame))
        buffer = ObservationBuffer(topic, observation_keep_time, expected_update_rate, min_obstacle_height,
                                   max_obstacle_height, obstacle_range, raytrace_range, host, self.global_frame,
                                   sensor_frame, self.transform_tolerance,
                                   stale_warn_period=_STALE_BUFFER_LOG_PERIOD,
                                   obstacle_min_range=obstacle_min_range, raytrace_min_range=raytrace_min_range)
        self.observation_buffers.append(buffer)
        self._source_of_buffer[id(buffer)] = source
        if marking:
            self.marking_buffers.append(buffer)
        if clearing:
            self.clearing_buffers.append(buffer)

        host.debug(
            "Created an observation buffer for source %s, topic %s, global frame: %s, "
            "expected update rate: %.2f, observation persistence: %.2f"
            % (source, topic, self.global_frame, expected_update_rate, observation_keep_time))

        tolerance = 0.0
        if data_type == "LaserScan":
            callback = self.laser_scan_valid_inf_callback if inf_is_valid else self.laser_scan_callback
            tolerance = _LASER_TIME_TOLERANCE
        else:
            if inf_is_valid:
                host.warn("obstacle_layer: inf_is_valid option is not applicable to PointCloud observations.")
            callback = self.point_cloud_callback if data_type == "PointCloud" else self.point_cloud2_callback

        targets = [self.global_frame]
        if sensor_frame != "":
            targets.append(sensor_frame)
        gate = _TransformGate(self, source, targets, tolerance, lambda msg, cb=callback, b=buffer: cb(msg, b))
        entry = {"source": source, "topic": topic, "type": _MESSAGE_TYPES[data_type], "gate": gate, "sub": None}
        self.observation_subscribers.append(entry)
        self._subscribe(entry)

    def _subscribe(self, entry):
        entry["sub"] = self.global_host.subscribe(entry["topic"], entry["type"], entry["gate"].add, _FILTER_QUEUE_SIZE)

    def read_reconfigure_params(self):
        """ObstaclePlugin.cfg's fields from the layer's parameters, as the
        dynamic_reconfigure server reads them at start-up (bounds applied)."""
        host = self.host
        low, high = _MAX_OBSTACLE_HEIGHT_RANGE
        return {
            "enabled": param_bool(host, "enabled", True),
            "footprint_clearing_enabled": param_bool(host, "footprint_clearing_enabled", True),
            "max_obstacle_height": min(max(param_double(host, "max_obstacle_height", 2.0), low), high),
            "combination_method": param_int(host, "combination_method", 1),
        }

    def reconfigure(self, config):
        """dynamic_reconfigure (ObstaclePlugin.cfg): a dict of the cfg's fields."""
        self.enabled = bool(config.get("enabled", self.enabled))
        self.footprint_clearing_enabled = bool(config.get("footprint_clearing_enabled",
                                                          self.footprint_clearing_enabled))
        self.max_obstacle_height = float(config.get("max_obstacle_height", self.max_obstacle_height))
        self.combination_method = int(config.get("combination_method", self.combination_method))

    def activate(self):
        """Subscribe again and restart every buffer's staleness clock."""
        for entry in self.observation_subscribers:
            if entry["sub"] is not None:
                entry["sub"].unregister()
            self._subscribe(entry)
        for buffer in self.observation_buffers:
            buffer.reset_last_updated()

    def deactivate(self):
        for entry in self.observation_subscribers:
            if entry["sub"] is not None:
                entry["sub"].unregister()
                entry["sub"] = None

    def is_clearable(self):
        return True

    def reset(self):
        self.deactivate()
        self.reset_maps()
        self.current = True
        self.activate()

    # -- transforms ----------------------------------------------------------------
    def can_transform(self, target_frame, source_frame, stamp):
        # tf2 answers a same-frame request before looking at the frames
        if target_frame == source_frame:
            return True
        try:
            return bool(self.host.can_transform(target_frame, source_frame, stamp))
        except TransformException:
            return False

    def process_pending_observations(self):
        """Try the messages waiting for their transforms again (called at every
        bounds pass; a host that knows when transforms arrive may call it too)."""
        for entry in self.observation_subscribers:
            entry["gate"].flush()

    # -- messages ----------------------------------------------------------------
    def drop_message(self, source, field, value, reason):
        """The project's bad-input rule: one throttled line naming the source,
        the field and the value; the message is not used."""
        self.host.warn_throttle(
            _BAD_MESSAGE_LOG_PERIOD,
            "ObstacleLayer %s: dropping a message from source %s: %s = %s: %s"
            % (self.name, source, field, value, reason),
            key=(self.name, source, field),
        )

    def _source_name(self, buffer):
        return self._source_of_buffer.get(id(buffer), buffer.topic_name)

    def get_observation_sources(self):
        """[(source name, its ObservationBuffer)] in observation_sources order."""
        return [(self._source_name(buffer), buffer) for buffer in self.observation_buffers]

    def _buffer(self, buffer, points, header):
        with buffer:
            buffer.buffer_cloud(points, header.frame_id, header.stamp)

    def _laser_scan(self, message, buffer, inf_is_valid):
        source = self._source_name(buffer)
        try:
            # The reference projects with transformLaserScanToPointCloud into
            # the scan's own frame. tf2 answers a same-frame lookup with the
            # identity without looking at the frame, so the transform cannot
            # fail and the projectLaser fallback (high_fidelity=False) is never
            # taken; what can fail is ros::Time arithmetic on the end time of a
            # malformed scan, and the reference then ignores the scan.
            sensor_data.check_scan_duration(message)
            sensor_data.check_scan_geometry(message)
            points = sensor_data.laser_scan_to_points(message, inf_is_valid=inf_is_valid, high_fidelity=True)
        except sensor_data.SensorDataError as error:
            self.drop_message(source, error.field, error.value, error.reason)
            return
        except AttributeError as error:
            self.drop_message(source, "LaserScan", "?", "the message lacks a field (%s)" % error)
            return
        self._note_no_return_readings(source, message, inf_is_valid)
        self._buffer(buffer, points, message.header)

    def _note_no_return_readings(self, source, message, inf_is_valid):
        """NaN, inf and out-of-range readings are valid (REP 117) and, as in
        the reference, mark and clear nothing; say so at most once a minute
        per source, so a user whose sensor leaves no trace learns why."""
        key = (self.name, source, "no_return")
        if not self.host.throttle_due(60.0, key):
            return  # the line would be throttled away: no need to count
        ranges = np.ascontiguousarray(message.ranges, dtype=np.float32)
        if ranges.size == 0:
            return
        nan, pos_inf, neg_inf, below, at_or_above = _kernels.count_no_return(
            ranges, np.float32(message.range_min), np.float32(message.range_max))
        unused = nan + neg_inf + below + at_or_above + (0 if inf_is_valid else pos_inf)
        if unused == 0:
            return
        self.host.log_throttle(
            60.0, "info",
            lambda: "%s: source %s: %d of %d LaserScan ranges give no point (NaN %d, +inf %d, -inf %d, below "
            "range_min %d, at or above range_max %d)%s; they neither mark nor clear"
            % (self.name, source, unused, ranges.size, nan, pos_inf, neg_inf, below, at_or_above,
               "; +inf is taken as range_max (inf_is_valid)" if inf_is_valid else ""),
            key=key)

    def laser_scan_callback(self, message, buffer):
        """A LaserScan that passed the transform wait: project it, buffer it."""
        self._laser_scan(message, buffer, inf_is_valid=False)

    def laser_scan_valid_inf_callback(self, message, buffer):
        """As laser_scan_callback, with +inf readings taken as range_max - 0.1 mm."""
        self._laser_scan(message, buffer, inf_is_valid=True)

    def point_cloud_callback(self, message, buffer):
        """A legacy sensor_msgs/PointCloud: its points, as converted to a PointCloud2."""
        try:
            points = sensor_data.point_cloud_to_points(message)
        except sensor_data.SensorDataError as error:
            self.drop_message(self._source_name(buffer), error.field, error.value, error.reason)
            return
        except AttributeError as error:
            self.drop_message(self._source_name(buffer), "PointCloud", "?",
                              "the message lacks a field (%s)" % error)
            return
        self._buffer(buffer, points, message.header)

    def point_cloud2_callback(self, message, buffer):
        """A sensor_msgs/PointCloud2: its x, y, z fields."""
        try:
            points = sensor_data.point_cloud2_to_points(message)
        except sensor_data.SensorDataError as error:
            self.drop_message(self._source_name(buffer), error.field, error.value, error.reason)
            return
        except AttributeError as error:
            self.drop_message(self._source_name(buffer), "PointCloud2", "?",
                              "the message lacks a field (%s)" % error)
            return
        self._buffer(buffer, points, message.header)

    # -- static observations -------------------------------------------------------
    def add_static_observation(self, observation, marking, clearing):
        if marking:
            self.static_marking_observations.append(observation)
        if clearing:
            self.static_clearing_observations.append(observation)

    def clear_static_observations(self, marking, clearing):
        if marking:
            self.static_marking_observations = []
        if clearing:
            self.static_clearing_observations = []

    def _collect(self, buffers, static):
        current = True
        observations = []
        for buffer in buffers:
            with buffer:
                buffer.get_observations(observations)
                current = buffer.is_current() and current
        observations.extend(static)
        return current, observations

    def get_marking_observations(self):
        """(all marking buffers current, their observations + the static ones)."""
        return self._collect(self.marking_buffers, self.static_marking_observations)

    def get_clearing_observations(self):
        """(all clearing buffers current, their observations + the static ones)."""
        return self._collect(self.clearing_buffers, self.static_clearing_observations)

    # -- the bounds pass ------------------------------------------------------------
    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        # The reference's filter hands messages to the buffers whenever their
        # transforms arrive, enabled or not; here that happens at the latest now.
        self.process_pending_observations()
        if self.rolling_window:
            self.update_origin(robot_x - self.get_size_in_meters_x() / 2,
                               robot_y - self.get_size_in_meters_y() / 2)
        if not self.enabled:
            return min_x, min_y, max_x, max_y
        bounds = self.use_extra_bounds(min_x, min_y, max_x, max_y)

        current, observations = self.get_marking_observations()
        clearing_observations = []
        # `current && getClearingObservations(...)`: not asked once a marking buffer is stale
        if current:
            current, clearing_observations = self.get_clearing_observations()
        self.current = current

        for observation in clearing_observations:
            bounds = self.raytrace_freespace(observation, *bounds)
        bounds = self.mark_observations(observations, *bounds)
        return self.update_footprint(robot_x, robot_y, robot_yaw, *bounds)

    def mark_observations(self, observations, min_x, min_y, max_x, max_y):
        """Mark LETHAL every point of `observations` no higher than
        max_obstacle_height, nearer its origin than obstacle_range and not
        nearer than obstacle_min_range; returns the grown bounds."""
        flat = self.get_char_map()
        for obs in observations:
            if obs.cloud.shape[0] == 0:
                continue
            ox, oy, oz = (float(v) for v in obs.origin)
            min_x, min_y, max_x, max_y = _kernels.mark_points(
                flat, self.size_x, self.size_y, self.origin_x, self.origin_y, self.resolution,
                obs.cloud, ox, oy, oz, obs.obstacle_range * obs.obstacle_range, self.max_obstacle_height,
                cost_values.LETHAL_OBSTACLE, min_x, min_y, max_x, max_y,
                obs.obstacle_min_range * obs.obstacle_min_range)
        return min_x, min_y, max_x, max_y

    def raytrace_freespace(self, observation, min_x, min_y, max_x, max_y):
        """Clear (FREE_SPACE) the cells between the observation's origin and
        each of its points, within raytrace_range, from raytrace_min_range
        on; returns the grown bounds."""
        ox = float(observation.origin[0])
        oy = float(observation.origin[1])
        cell = self.world_to_map(ox, oy)
        if cell is None:
            self.host.warn_throttle(
                1.0,
                "The origin for the sensor at (%.2f, %.2f) is out of map bounds. So, the costmap cannot "
                "raytrace for it." % (ox, oy),
                key="ObstacleLayer.raytraceFreespace.origin")
            return min_x, min_y, max_x, max_y
        x0, y0 = cell
        map_end_x = self.origin_x + self.size_x * self.resolution
        map_end_y = self.origin_y + self.size_y * self.resolution
        min_x, min_y, max_x, max_y = self.touch(ox, oy, min_x, min_y, max_x, max_y)
        if observation.cloud.shape[0] == 0:
            return min_x, min_y, max_x, max_y
        cell_raytrace_range = self.cell_distance(observation.raytrace_range)
        return _kernels.raytrace_points(
            self.get_char_map(), self.size_x, self.size_y, self.origin_x, self.origin_y, self.resolution,
            map_end_x, map_end_y, observation.cloud, ox, oy, x0, y0, cell_raytrace_range,
            float(observation.raytrace_range), cost_values.FREE_SPACE, min_x, min_y, max_x, max_y,
            self.cell_distance(observation.raytrace_min_range), float(observation.raytrace_min_range))

    def update_raytrace_bounds(self, ox, oy, wx, wy, range_m, min_x, min_y, max_x, max_y):
        """Touch the end of the ray (ox, oy) -> (wx, wy), cut to range_m metres."""
        dx = wx - ox
        dy = wy - oy
        full_distance = math.hypot(dx, dy)
        if full_distance != 0.0:
            ratio = range_m / full_distance
        else:
            ratio = math.nan if range_m == 0.0 or range_m != range_m else math.copysign(math.inf, range_m)
        scale = ratio if ratio < 1.0 else 1.0
        return self.touch(ox + dx * scale, oy + dy * scale, min_x, min_y, max_x, max_y)

    def update_footprint(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        """Place the footprint at the robot's pose (kept in transformed_footprint
        for the cost pass) and grow the bounds to hold it."""
        if not self.footprint_clearing_enabled:
            return min_x, min_y, max_x, max_y
        return self.touch_footprint(robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y)

    # -- the cost pass ---------------------------------------------------------------
    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        if self.footprint_clearing_enabled:
            self.set_convex_polygon_cost(self.transformed_footprint, cost_values.FREE_SPACE)
        if self.combination_method == 0:
            self.update_with_overwrite(master_grid, min_i, min_j, max_i, max_j)
        elif self.combination_method == 1:
            self.update_with_max(master_grid, min_i, min_j, max_i, max_j)
        # any other value: leave the master grid alone
