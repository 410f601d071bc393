"""CostmapFilter: the base of the costmap filters, a layer driven by a filter mask and its info message (Nav2's costmap_filter.cpp).

A filter subscribes `filter_info_topic` (costmap_2d_py/CostmapFilterInfo,
nav2_msgs/CostmapFilterInfo's fields); each info message names the mask
topic (nav_msgs/OccupancyGrid), which the filter then subscribes, dropping
the subscription of the previous info message. Both are meant to be
published latched, as Nav2's transient-local publishers are. The filter
never grows the update bounds; the bounds pass only remembers the robot
pose, and the cost pass hands the window and that pose to `process`.

Parameters in the filter's namespace (Nav2's names and defaults): enabled
(True), filter_info_topic (required, resolved in the node's namespace like
the static layer's map_topic), transform_tolerance (0.1 s).

Threads: the info and mask callbacks and `process` share one lock,
`filter_lock`. `process` runs inside the update cycle, which already holds
the master grid's mutex, so the order is: master grid mutex, then
filter_lock; a callback takes filter_lock alone, and subscribes or
unsubscribes only after releasing it.
"""

import threading
from types import SimpleNamespace

import numpy as np

from costmap_2d_py import cost_values
from costmap_2d_py.host import TransformException
from costmap_2d_py.layer import Layer
from costmap_2d_py.maps import DEFAULT_MAX_MAP_CELLS, MapDataError, grid_data_to_array, validate_grid_info
from costmap_2d_py.params import param_bool, param_double, param_str

# nav2_costmap_2d's filter_values.hpp (also the constants of CostmapFilterInfo.msg)
KEEPOUT_FILTER = 0
SPEED_FILTER_PERCENT = 1
SPEED_FILTER_ABSOLUTE = 2
BINARY_FILTER = 3
BASE_DEFAULT = 0.0
MULTIPLIER_DEFAULT = 1.0

FILTER_INFO_TYPE = "costmap_2d_py/CostmapFilterInfo"
FILTER_MASK_TYPE = "nav_msgs/OccupancyGrid"

# Seconds between two log lines about the same kind of bad message.
_BAD_MESSAGE_LOG_PERIOD = 5.0


class FilterMask:
    """A decoded filter mask: the OccupancyGrid's geometry and its int8 data.

    data: (size_y, size_x) int8, row 0 at the origin; resolution metres per
    cell; origin_x, origin_y: metres, the corner of cell (0, 0) (the origin's
    orientation is ignored, as in Nav2); frame_id: the mask's frame.
    """

    __slots__ = ("frame_id", "size_x", "size_y", "resolution", "origin_x", "origin_y", "data")

    def __init__(self, frame_id, size_x, size_y, resolution, origin_x, origin_y, data):
        self.frame_id = frame_id
        self.size_x = size_x
        self.size_y = size_y
        self.resolution = resolution
        self.origin_x = origin_x
        self.origin_y = origin_y
        self.data = data


def decode_filter_mask(msg, max_cells=DEFAULT_MAX_MAP_CELLS):
    """nav_msgs/OccupancyGrid (or anything with its fields) -> FilterMask.

    The data is a view of the message's bytes where it can be (numpy
    message). Raises MapDataError (field, value, reason) for a bad grid.
    """
    info = msg.info
    size_x, size_y, resolution, origin_x, origin_y = validate_grid_info(
        info.width, info.height, info.resolution, info.origin.position.x, info.origin.position.y, max_cells)
    data = grid_data_to_array(msg.data, size_x, size_y)
    return FilterMask(str(msg.header.frame_id), size_x, size_y, resolution, origin_x, origin_y, data)


def world_to_mask(mask, wx, wy):
    """The mask cell (mx, my) holding the point (wx, wy) of the mask's frame,
    or None when it is off the mask (Nav2's worldToMask: below the origin, or
    the truncated index at or past the size)."""
    if not (wx >= mask.origin_x and wy >= mask.origin_y):
        return None
    fx = (wx - mask.origin_x) / mask.resolution
    fy = (wy - mask.origin_y) / mask.resolution
    if fx < mask.size_x and fy < mask.size_y:
        return int(fx), int(fy)
    return None


def transform_xy(transform, x, y):
    """tf2::Transform * Vector3(x, y, 0), x and y only: each basis row dotted
    with the point, left to right, then the origin added."""
    rot, trans = transform.rotation, transform.translation
    px = (rot[0, 0] * x + rot[0, 1] * y + rot[0, 2] * 0.0) + trans[0]
    py = (rot[1, 0] * x + rot[1, 1] * y + rot[1, 2] * 0.0) + trans[1]
    return float(px), float(py)


class CostmapFilter(Layer):
    """nav2_costmap_2d::CostmapFilter. Subclasses implement `process` and
    may refine `accept_filter_info`, `store_mask` and `on_filter_initialized`."""

    def __init__(self):
        super().__init__()
        self.filter_info_topic = ""
        self.mask_topic = ""
        self.transform_tolerance = 0.1
        self.global_frame = ""
        # robot pose (x, y, yaw) of the last bounds pass, global frame
        self.latest_pose = (0.0, 0.0, 0.0)
        self.filter_lock = threading.RLock()
        self.filter_mask = None
        self._info_sub = None
        self._mask_sub = None

    @property
    def filter_name(self):
        return type(self).__name__

    # -- life cycle ----------------------------------------------------------
    def on_initialize(self):
        host = self.host
        self.enabled = param_bool(host, "enabled", True)
        topic = param_str(host, "filter_info_topic", "")
        if not topic:
            text = ("%s %s: the parameter %s/filter_info_topic must name the CostmapFilterInfo topic"
                    % (self.filter_name, self.name, host.namespace))
            host.error("Parameter problem: " + text)
            raise RuntimeError(text)
        self.filter_info_topic = topic
        self.transform_tolerance = param_double(host, "transform_tolerance", 0.1)
        self.initialize_filter(topic)

    def initialize_filter(self, filter_info_topic):
        """Subscribe the info topic (and whatever the subclass needs)."""
        with self.filter_lock:
            self.filter_info_topic = filter_info_topic
            self.global_frame = self.layered_costmap.get_global_frame_id()
            self.on_filter_initialized()
        self.host.info('%s: Subscribing to "%s" topic for filter info...'
                       % (self.filter_name, self.global_host.resolve(filter_info_topic)))
        self._info_sub = self.global_host.subscribe(filter_info_topic, FILTER_INFO_TYPE,
                                                    self.filter_info_callback, 1)

    def on_filter_initialized(self):
        """Called by initialize_filter under filter_lock (e.g. a publisher)."""

    def reset_filter(self):
        """Drop the subscriptions (deactivate)."""
        with self.filter_lock:
            subs = [self._info_sub, self._mask_sub]
            self._info_sub = self._mask_sub = None
        for sub in subs:
            if sub is not None:
                sub.unregister()

    def activate(self):
        self.initialize_filter(self.filter_info_topic)

    def deactivate(self):
        self.reset_filter()

    def reset(self):
        self.reset_filter()
        self.initialize_filter(self.filter_info_topic)
        self.current = False

    def is_active(self):
        """True once a filter mask has arrived."""
        with self.filter_lock:
            return self.filter_mask is not None

    def is_clearable(self):
        return False

    # -- messages ----------------------------------------------------------------
    def drop_message(self, topic, field, value, reason):
        """The project's bad-input rule: one throttled line naming the topic, the field and the value."""
        self.host.warn_throttle(
            _BAD_MESSAGE_LOG_PERIOD,
            "%s %s: dropping a message from %s: %s = %s: %s" % (self.filter_name, self.name, topic, field, value, reason),
            key=(self.name, topic, field))

    def accept_filter_info(self, msg):
        """Check an info message under filter_lock; False drops it (no mask
        subscription is made). The base accepts every message."""
        return True

    def filter_info_callback(self, msg):
        topic = self.global_host.resolve(self.filter_info_topic)
        try:
            mask_topic = str(msg.filter_mask_topic)
            int(msg.type)
            float(msg.base)
            float(msg.multiplier)
        except (AttributeError, TypeError, ValueError) as error:
            self.drop_message(topic, "CostmapFilterInfo", "?", "unreadable (%s)" % error)
            return
        with self.filter_lock:
            old_sub, self._mask_sub = self._mask_sub, None
            if old_sub is None:
                self.host.info("%s: Received filter info from %s topic." % (self.filter_name, topic))
            else:
                self.host.warn("%s: New costmap filter info arrived from %s topic. Updating old filter info."
                               % (self.filter_name, topic))
            accepted = self.accept_filter_info(msg)
            if accepted:
                self.mask_topic = mask_topic
        if old_sub is not None:
            old_sub.unregister()
        if not accepted:
            return
        self.host.info('%s: Subscribing to "%s" topic for filter mask...'
                       % (self.filter_name, self.global_host.resolve(mask_topic)))
        sub = self.global_host.subscribe(mask_topic, FILTER_MASK_TYPE, self.mask_callback, 1)
        with self.filter_lock:
            if self._mask_sub is None and self.mask_topic == mask_topic:
                self._mask_sub = sub
                sub = None
        if sub is not None:
            # another info message won the race; keep its subscription
            sub.unregister()

    def store_mask(self, mask):
        """Keep a decoded mask (under filter_lock); subclasses may convert it
        or refuse it (raise MapDataError)."""
        self.filter_mask = mask

    def mask_callback(self, msg):
        topic = self.global_host.resolve(self.mask_topic)
        try:
            mask = decode_filter_mask(msg)
            with self.filter_lock:
                first = self.filter_mask is None
                self.store_mask(mask)
        except MapDataError as error:
            self.drop_message(topic, error.field, error.value, error.reason)
            return
        except AttributeError as error:
            self.drop_message(topic, "OccupancyGrid", "?", "the message lacks a field (%s)" % error)
            return
        if first:
            self.host.info("%s: Received filter mask from %s topic." % (self.filter_name, topic))
        else:
            self.host.warn("%s: New filter mask arrived from %s topic. Updating old filter mask."
                           % (self.filter_name, topic))

    # -- the two passes ------------------------------------------------------------
    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        if self.enabled:
            self.latest_pose = (robot_x, robot_y, robot_yaw)
        return min_x, min_y, max_x, max_y

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        if not self.enabled:
            return
        self.process(master_grid, int(min_i), int(min_j), int(max_i), int(max_j), self.latest_pose)
        self.current = True

    def process(self, master_grid, min_i, min_j, max_i, max_j, pose):
        """Apply the filter to the master grid window; pose (x, y, yaw) in the global frame."""
        raise NotImplementedError

    # -- helpers ---------------------------------------------------------------------
    def transform_pose(self, x, y, mask_frame):
        """The global-frame point (x, y) in the mask's frame, or None (logged)
        when the transform is not available within transform_tolerance."""
        if mask_frame == self.global_frame:
            return x, y
        try:
            transform = self.host.lookup_transform(mask_frame, self.global_frame, self.host.now(),
                                                   self.transform_tolerance)
        except TransformException as error:
            self.host.error("CostmapFilter: failed to get costmap frame (%s) transformation to mask frame (%s) "
                            "with error: %s" % (self.global_frame, mask_frame, error))
            return None
        return transform_xy(transform, x, y)


def light_header(frame_id, stamp):
    """A header for a light message (what the host's publishers convert)."""
    return SimpleNamespace(frame_id=frame_id, stamp=stamp, seq=0)


def mask_to_costs(data):
    """Nav2's OccupancyGrid -> Costmap2D values: -1 -> NO_INFORMATION (255),
    0..100 -> round(value * 254 / 100) (halves away from zero). data: int8
    array; values outside -1..100 raise MapDataError."""
    values = np.asarray(data, dtype=np.int8)
    bad = (values < -1) | (values > 100)
    if bad.any():
        first = int(values[bad].flat[0])
        raise MapDataError("data", first, "a filter mask holds -1 (unknown) or 0..100")
    costs = np.full(values.shape, cost_values.NO_INFORMATION, dtype=np.uint8)
    known = values >= 0
    # (double) value * (LETHAL_OBSTACLE - FREE_SPACE) / (100 - 0), then std::round
    scaled = values[known].astype(np.float64) * float(cost_values.LETHAL_OBSTACLE - cost_values.FREE_SPACE) / 100.0
    costs[known] = np.floor(scaled + 0.5).astype(np.uint8)
    return costs
