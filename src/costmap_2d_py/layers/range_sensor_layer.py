"""RangeSensorLayer: sonar and IR sensor_msgs/Range readings as a probabilistic occupancy grid (range_sensor_layer.cpp).

Follows range_sensor_layer::RangeSensorLayer 0.5.0 (DLu/navigation_layers,
noetic) rule for rule:

* parameters, in the layer's namespace: ns (""), topics (["/sonar"]; each
  topic is ns + "/" + name, subscribed from the layer's namespace, queue
  100), input_sensor_type ("ALL"; "VARIABLE", "FIXED"; case-insensitive,
  anything else is an error and works as ALL), use_decay (False),
  pixel_decay (10 s), transform_tolerance_ (0.3 s: the reference's name
  has the trailing underscore); RangeSensorLayer.cfg's enabled (True), phi
  (1.2), inflate_cone (1, in [0, 1]), no_readings_timeout (0 s, >= 0),
  clear_threshold (0.2) and mark_threshold (0.8) (in [0, 1]),
  clear_on_max_reading (False), read at start-up and through `reconfigure`;
* the layer's own grid holds probabilities as costs (p * 254, starting at
  127 = 0.5); messages are buffered as they arrive and applied at the
  bounds pass, in arrival order: ALL takes a reading with
  min_range == max_range as FIXED and any other as VARIABLE; FIXED accepts
  only -inf (an object, at min_range) and +inf (nothing: a clearing reading
  with clear_on_max_reading, else ignored); VARIABLE ignores readings
  outside [min_range, max_range] and, with clear_on_max_reading, clears on
  range == max_range;
* each reading, transformed to the global frame at its stamp (waiting up
  to transform_tolerance_), updates every cell of the box spanned by the
  sensor origin and the cone's two sides at 1.2 times the reading (or, with
  inflate_cone < 1, of the partly inflated triangle) with the sensor model
  (kernels/range_sensor.py) and grows the layer's bounds;
* bounds as 0.5.0 has them: the first pass asks for the whole map, and
  after each pass the layer's box restarts at min = DBL_MAX,
  max = DBL_MIN (the smallest positive double, not -DBL_MAX: later
  versions fixed this), so from the second pass on the upper bounds the
  layer reports are never below 0 (readings or not): a window that holds
  anything reaches up to x = 0 and y = 0;
* the cost pass writes LETHAL_OBSTACLE where the probability cost is above
  to_cost(mark_threshold), FREE_SPACE where it is below
  to_cost(clear_threshold), over an unknown or lower master cost only;
* is_current: false after `enabled` changed, or after a bounds pass that
  found no reading for more than no_readings_timeout (when > 0, with a
  warning every 2 s); true again after each cost pass.

Thread safety: one lock, the reading buffer's, taken by the topic
callbacks to append and by the bounds pass (which holds the master grid's
mutex) to take the buffer; reconfigure takes the master grid's mutex. The
order is master mutex, then buffer lock; nothing else is taken under the
buffer lock.

Where this layer adds to the reference: a reading that is malformed, NaN,
out of [min_range, max_range] (other than +inf), or whose frame cannot be
transformed gets one throttled line naming its topic, field and value. It
is otherwise handled exactly as the reference handles it (a NaN reading of
a VARIABLE sensor is processed as the C++ processes it: it changes no
cell, but it counts as a reading and replaces the bounds gathered so far
in the pass with NaN, which the master then ignores). The reference's
per-cell ROS_DEBUG lines are not reproduced. The kernels are compiled (or
loaded from numba's cache) at start-up, not in the first cycle that has a
reading.
"""

import sys
import threading

import numpy as np

from costmap_2d_py import sensor_data
from costmap_2d_py.host import TransformException
from costmap_2d_py.kernels import range_sensor as _kernels
from costmap_2d_py.layer import CostmapLayer
from costmap_2d_py.params import param_bool, param_double, param_str

DBL_MAX = sys.float_info.max
DBL_MIN = sys.float_info.min  # std::numeric_limits<double>::min(): the smallest positive normal double

VARIABLE = "VARIABLE"
FIXED = "FIXED"
ALL = "ALL"
INPUT_SENSOR_TYPES = (VARIABLE, FIXED, ALL)

DEFAULT_TOPICS = ["/sonar"]
SUBSCRIBER_QUEUE_SIZE = 100
_BAD_INPUT_LOG_PERIOD = 5.0
_NO_ECHO_LOG_PERIOD = 60.0

# RangeSensorLayer.cfg: name, kind, default, min, max (None: unbounded)
CONFIG_FIELDS = (
    ("enabled", "bool", True, None, None),
    ("phi", "double", 1.2, None, None),
    ("inflate_cone", "double", 1.0, 0.0, 1.0),
    ("no_readings_timeout", "double", 0.0, 0.0, None),
    ("clear_threshold", "double", 0.2, 0.0, 1.0),
    ("mark_threshold", "double", 0.8, 0.0, 1.0),
    ("clear_on_max_reading", "bool", False, None, None),
)


def _ascii_upper(text):
    """boost::to_upper in the classic locale: a-z only."""
    return "".join(chr(ord(c) - 32) if "a" <= c <= "z" else c for c in text)


def _transform_point(transform, x):
    """(x, 0, 0) through a host.Transform as tf2::Transform * Vector3 computes
    it (row dot product left to right, then the origin): the (x, y) result."""
    rot, trans = transform.rotation, transform.translation
    out_x = float(rot[0, 0]) * x + float(rot[0, 1]) * 0.0 + float(rot[0, 2]) * 0.0 + float(trans[0])
    out_y = float(rot[1, 0]) * x + float(rot[1, 1]) * 0.0 + float(rot[1, 2]) * 0.0 + float(trans[1])
    return out_x, out_y


def warm_up_kernels():
    """Call the kernels once on a one-cell grid, with the argument types the layer passes,
    so that their compilation (or their load from numba's cache) happens at start-up, not
    in the first update cycle that has a reading. Changes nothing."""
    grid = np.full(1, 127, dtype=np.uint8)
    master = np.full(1, 255, dtype=np.uint8)
    _kernels.update_cone(grid, 1, 1, 0.0, 0.0, 1.0, 0.5, 0.5, 0.5, 0.5, 0.0, 0.25, 1.2, 1.0, False, False,
                         np.zeros(0, dtype=np.float64), 0.0, 203, 50, 0.0, 0.0, 0.0, 0.0)
    _kernels.update_costs_thresholded(master, grid, 1, 0, 0, 1, 1, 203, 50)
    _kernels.remove_outdated(grid, np.full(1, np.nan), 0.0)
    _kernels.to_cost(0.5)


class RangeSensorLayer(CostmapLayer):
    """range_sensor_layer::RangeSensorLayer.

    Attributes: phi_v, inflate_cone, no_readings_timeout, clear_threshold,
    mark_threshold, clear_on_max_reading (the cfg's), input_sensor_type,
    topics (resolved names), use_decay, pixel_decay, transform_tolerance,
    buffered_readings, last_reading_time_ns, max_angle (the last reading's
    half field of view), min_x / min_y / max_x / max_y (the bounds gathered
    since the last pass), marked_time (use_decay: per cell, the time it was
    last marked, NaN when unmarked).
    """

    dynamic_reconfigure_config = "RangeSensorLayer"

    def __init__(self):
        super().__init__()
        self.phi_v = 1.2
        self.inflate_cone = 1.0
        self.no_readings_timeout = 0.0
        self.clear_threshold = 0.2
        self.mark_threshold = 0.8
        self.clear_on_max_reading = False
        self.max_angle = 0.0
        self.global_frame = ""
        self.input_sensor_type = ALL
        self.topics = []
        self.use_decay = False
        self.pixel_decay = 10.0
        self.transform_tolerance = 0.3
        self.buffered_readings = 0
        self.last_reading_time_ns = 0
        self.min_x = self.min_y = -DBL_MAX
        self.max_x = self.max_y = DBL_MAX
        self.marked_time = np.zeros(0, dtype=np.float64)
        self._buffer = []  # (topic, RangeReading), in arrival order
        self._buffer_lock = threading.Lock()
        self._subscriptions = []
        self._process = self.process_range_msg
        # the reference starts its reconfigure server only at the end of a
        # successful start-up; until then (or for good, after an invalid
        # topic list) reconfigure requests change nothing
        self._reconfigurable = False

    # -- life cycle ----------------------------------------------------------
    def on_initialize(self):
        host = self.host
        self.current = True
        self.buffered_readings = 0
        self.last_reading_time_ns = self._now_ns()
        warm_up_kernels()
        self.default_value = int(_kernels.to_cost(0.5))
        self.match_size()
        self.min_x = self.min_y = -DBL_MAX
        self.max_x = self.max_y = DBL_MAX

        topics_ns = param_str(host, "ns", "")
        topic_names = host.param("topics", list(DEFAULT_TOPICS))
        sensor_type_name = param_str(host, "input_sensor_type", ALL)
        self.use_decay = param_bool(host, "use_decay", False)
        self.pixel_decay = param_double(host, "pixel_decay", 10.0)
        self.transform_tolerance = param_double(host, "transform_tolerance_", 0.3)

        sensor_type_name = _ascii_upper(sensor_type_name)
        host.info("%s: %s as input_sensor_type given" % (self.name, sensor_type_name))
        if sensor_type_name in INPUT_SENSOR_TYPES:
            self.input_sensor_type = sensor_type_name
        else:
            host.error("%s: Invalid input sensor type: %s" % (self.name, sensor_type_name))
            self.input_sensor_type = ALL
        self._process = {VARIABLE: self.process_variable_range_msg, FIXED: self.process_fixed_range_msg,
                         ALL: self.process_range_msg}[self.input_sensor_type]

        if not isinstance(topic_names, (list, tuple)):
            host.error("Invalid topic names list: it must be a non-empty list of strings")
            return
        if len(topic_names) < 1:
            host.warn("Empty topic names list: range sensor layer will have no effect on costmap")

        for index, topic in enumerate(topic_names):
            if not isinstance(topic, str):
                host.warn("Invalid topic names list: element %d is not a string, so it will be ignored" % index)
                continue
            topic_name = topics_ns
            if topic_name and not topic_name.endswith("/"):
                topic_name += "/"
            topic_name += topic
            resolved = host.resolve(topic_name)
            self.topics.append(resolved)
            self._subscriptions.append(host.subscribe(
                topic_name, "sensor_msgs/Range",
                lambda message, source=resolved: self.buffer_incoming_range_msg(message, source),
                SUBSCRIBER_QUEUE_SIZE))
            host.info("RangeSensorLayer: subscribed to topic %s" % resolved)

        # the reference's dynamic_reconfigure server calls reconfigureCB at
        # once with the parameters' values (the cfg's defaults when unset)
        self._reconfigurable = True
        self.reconfigure(self.read_reconfigure_params())
        self.global_frame = self.layered_costmap.get_global_frame_id()

    def read_reconfigure_params(self):
        """RangeSensorLayer.cfg's fields from the layer's parameters, as the
        dynamic_reconfigure server reads them at start-up (limits applied)."""
        config = {}
        for name, kind, default, low, high in CONFIG_FIELDS:
            if kind == "bool":
                config[name] = param_bool(self.host, name, default)
                continue
            value = param_double(self.host, name, default)
            if high is not None and value > high:
                value = high
            if low is not None and value < low:
                value = low
            config[name] = value
        return config

    def reconfigure(self, config):
        """dynamic_reconfigure (RangeSensorLayer.cfg): a dict of the cfg's fields.
        A change of `enabled` makes the layer not current until its next cost pass."""
        if not self._reconfigurable:
            return
        with self._master_mutex():
            self.phi_v = float(config.get("phi", self.phi_v))
            self.inflate_cone = float(config.get("inflate_cone", self.inflate_cone))
            self.no_readings_timeout = float(config.get("no_readings_timeout", self.no_readings_timeout))
            self.clear_threshold = float(config.get("clear_threshold", self.clear_threshold))
            self.mark_threshold = float(config.get("mark_threshold", self.mark_threshold))
            self.clear_on_max_reading = bool(config.get("clear_on_max_reading", self.clear_on_max_reading))
            enabled = bool(config.get("enabled", self.enabled))
            if self.enabled != enabled:
                self.enabled = enabled
                self.current = False

    def _master_mutex(self):
        return self.layered_costmap.get_costmap().get_mutex()

    def activate(self):
        """Forget the readings waiting for the next pass (the subscriptions stay)."""
        with self._buffer_lock:
            self._buffer = []

    def deactivate(self):
        """Forget the readings waiting for the next pass (the subscriptions stay)."""
        with self._buffer_lock:
            self._buffer = []

    def reset(self):
        self.host.debug("Reseting range sensor layer...")
        self.deactivate()
        self.reset_maps()
        self.current = True
        self.activate()

    # -- time ----------------------------------------------------------------
    def _now_ns(self):
        return sensor_data.sec_to_nsec(self.host.now())

    # -- messages ------------------------------------------------------------
    def bad_input(self, topic, field, value, reason, level="warn", period=_BAD_INPUT_LOG_PERIOD):
        """The project's bad-input line: throttled, naming the topic, the field and the value."""
        self.host.log_throttle(period, level, "RangeSensorLayer %s: topic %s: %s = %s: %s"
                               % (self.name, topic, field, value, reason), key=(self.name, topic, field, level))

    def buffer_incoming_range_msg(self, message, topic=""):
        """A sensor_msgs/Range from a subscription: kept for the next bounds pass."""
        try:
            reading = sensor_data.range_to_reading(message)
        except sensor_data.SensorDataError as error:
            self.bad_input(topic, error.field, error.value, "%s; the message is dropped" % error.reason)
            return
        with self._buffer_lock:
            self._buffer.append((topic, reading))

    def update_costmap(self):
        """Apply every buffered reading, in arrival order."""
        with self._buffer_lock:
            readings, self._buffer = self._buffer, []
        for topic, reading in readings:
            self._process(topic, reading)

    def process_range_msg(self, topic, reading):
        """input_sensor_type ALL: FIXED when min_range == max_range, else VARIABLE."""
        if reading.min_range == reading.max_range:
            self.process_fixed_range_msg(topic, reading)
        else:
            self.process_variable_range_msg(topic, reading)

    def process_fixed_range_msg(self, topic, reading):
        """A fixed-distance ranger: -inf = an object at min_range, +inf = nothing there."""
        if not np.isinf(reading.range):
            self.host.error_throttle(
                1.0, "Fixed distance ranger (min_range == max_range) in frame %s sent invalid value. "
                "Only -Inf (== object detected) and Inf (== no object detected) are valid." % reading.frame_id,
                key="RangeSensorLayer.processFixedRangeMsg")
            self.bad_input(topic, "range", repr(float(reading.range)),
                           "a fixed ranger's reading must be -inf or +inf; the reading is ignored")
            return
        clear_sensor_cone = False
        if reading.range > 0:
            if not self.clear_on_max_reading:
                return
            clear_sensor_cone = True
        self.update_costmap_with(topic, reading._replace(range=reading.min_range), clear_sensor_cone)

    def process_variable_range_msg(self, topic, reading):
        """A variable-distance ranger: a reading in [min_range, max_range]."""
        if reading.range < reading.min_range or reading.range > reading.max_range:
            if np.isposinf(reading.range):
                self.bad_input(topic, "range", "inf", "no echo (REP 117); the reading is ignored, as in "
                               "range_sensor_layer", level="info", period=_NO_ECHO_LOG_PERIOD)
            else:
                self.bad_input(topic, "range", repr(float(reading.range)),
                               "outside [min_range, max_range] = [%r, %r]; the reading is ignored"
                               % (float(reading.min_range), float(reading.max_range)))
            return
        if np.isnan(reading.range):
            self.bad_input(topic, "range", "nan", "processed as range_sensor_layer does: no cell changes, "
                           "and the bounds gathered so far in this cycle are lost")
        clear_sensor_cone = bool(reading.range == reading.max_range and self.clear_on_max_reading)
        self.update_costmap_with(topic, reading, clear_sensor_cone)

    def _can_transform(self, frame, stamp):
        try:
            return bool(self.host.can_transform(self.global_frame, frame, stamp, self.transform_tolerance))
        except TransformException:
            return False

    def update_costmap_with(self, topic, reading, clear_sensor_cone):
        """One reading into the layer's grid (the reference's updateCostmap(msg, clear))."""
        self.max_angle = float(reading.field_of_view / np.float32(2))
        frame, stamp = reading.frame_id, reading.stamp
        transform = None
        if self._can_transform(frame, stamp):
            try:
                transform = self.host.lookup_transform(self.global_frame, frame, stamp)
            except TransformException:
                transform = None
        if transform is None:
            self.host.error_throttle(1.0, "Range sensor layer can't transform from %s to %s at %f"
                                     % (self.global_frame, frame, sensor_data.stamp_to_sec(stamp)),
                                     key="RangeSensorLayer.updateCostmap.transform")
            self.bad_input(topic, "header.frame_id", repr(frame), "no transform to %s at %.3f; the reading is "
                           "dropped" % (self.global_frame, sensor_data.stamp_to_sec(stamp)))
            return

        range_m = float(reading.range)
        ox, oy = _transform_point(transform, 0.0)
        tx, ty = _transform_point(transform, range_m)
        if self.use_decay and self.marked_time.shape[0] != self.size_x * self.size_y:
            self.marked_time = np.full(self.size_x * self.size_y, np.nan)
        reading_time = sensor_data.nsec_to_sec(self.last_reading_time_ns)
        self.min_x, self.min_y, self.max_x, self.max_y = _kernels.update_cone(
            self.get_char_map(), self.size_x, self.size_y, self.origin_x, self.origin_y, self.resolution,
            ox, oy, tx, ty, range_m, self.max_angle, self.phi_v, self.inflate_cone, clear_sensor_cone,
            self.use_decay, self.marked_time, reading_time, self._mark_cost(), self._clear_cost(),
            self.min_x, self.min_y, self.max_x, self.max_y)
        self.buffered_readings += 1
        self.last_reading_time_ns = self._now_ns()
        if self.use_decay:
            removal_time = sensor_data.nsec_to_sec(self.last_reading_time_ns) - self.pixel_decay
            _kernels.remove_outdated(self.get_char_map(), self.marked_time, removal_time)

    def _mark_cost(self):
        return int(_kernels.to_cost(self.mark_threshold))

    def _clear_cost(self):
        return int(_kernels.to_cost(self.clear_threshold))

    # -- the bounds pass ---------------------------------------------------------
    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        if self.layered_costmap.is_rolling():
            self.update_origin(robot_x - self.get_size_in_meters_x() / 2,
                               robot_y - self.get_size_in_meters_y() / 2)
        self.update_costmap()

        # std::min(*min_x, min_x_) and std::max(*max_x, max_x_), argument
        # order kept: a NaN bound of the layer leaves the master's alone
        min_x = min(min_x, self.min_x)
        min_y = min(min_y, self.min_y)
        max_x = max(max_x, self.max_x)
        max_y = max(max_y, self.max_y)
        self.min_x = self.min_y = DBL_MAX
        self.max_x = self.max_y = DBL_MIN

        if not self.enabled:
            self.current = True
            return min_x, min_y, max_x, max_y

        if self.buffered_readings == 0 and self.no_readings_timeout > 0.0:
            elapsed = sensor_data.nsec_to_sec(self._now_ns() - self.last_reading_time_ns)
            if elapsed > self.no_readings_timeout:
                self.host.warn_throttle(
                    2.0, "No range readings received for %.2f seconds, while expected at least every %.2f seconds."
                    % (elapsed, self.no_readings_timeout), key="RangeSensorLayer.updateBounds.no_readings")
                self.current = False
        return min_x, min_y, max_x, max_y

    # -- the cost pass -----------------------------------------------------------
    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        if not self.enabled:
            return
        min_i, min_j = max(0, int(min_i)), max(0, int(min_j))
        max_i = min(int(max_i), master_grid.size_x, self.size_x)
        max_j = min(int(max_j), master_grid.size_y, self.size_y)
        if max_i > min_i and max_j > min_j:
            _kernels.update_costs_thresholded(master_grid.get_char_map(), self.get_char_map(), master_grid.size_x,
                                              min_i, min_j, max_i, max_j, self._mark_cost(), self._clear_cost())
        self.buffered_readings = 0
        self.current = True
