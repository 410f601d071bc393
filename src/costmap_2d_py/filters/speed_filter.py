"""SpeedFilter: publishes the speed limit of the mask cell under the robot (Nav2's speed_filter.cpp).

Parameters: the CostmapFilter's, and speed_limit_topic ("speed_limit",
resolved in the node's namespace), where costmap_2d_py/SpeedLimit messages
go (nav2_msgs/SpeedLimit's fields). The info message's type says how to
read the mask: SPEED_FILTER_PERCENT (1, percent of the maximum speed) or
SPEED_FILTER_ABSOLUTE (2, m/s); any other type is an error and no mask is
subscribed. At every cost pass the robot's position (the bounds pass's
pose, taken into the mask's frame) picks a mask cell whose value v gives

* v == 0: no limit (speed_limit 0.0);
* v == -1: an error is logged, nothing is published;
* otherwise base + multiplier * v (base and multiplier as the message's
  float32 values), replaced by 0.0 (no limit) when it is outside [0, 100]
  for a percentage or below 0 for m/s (warned).

A robot off the mask, or a transform that is not available, publishes
nothing. A message goes out only when the limit differs from the last one
published (the first differs from 0.0), stamped now, in the global frame.
The filter leaves the master grid alone.
"""

from types import SimpleNamespace

from costmap_2d_py.filters.costmap_filter import (
    SPEED_FILTER_ABSOLUTE,
    SPEED_FILTER_PERCENT,
    CostmapFilter,
    light_header,
    world_to_mask,
)
from costmap_2d_py.params import param_str

SPEED_LIMIT_TYPE = "costmap_2d_py/SpeedLimit"
SPEED_MASK_UNKNOWN = -1
SPEED_MASK_NO_LIMIT = 0
NO_SPEED_LIMIT = 0.0


class SpeedFilter(CostmapFilter):
    """nav2_costmap_2d::SpeedFilter (without Nav2's later path look-ahead).

    Attributes: base, multiplier, percentage (from the info message),
    speed_limit (the last computed), speed_limit_prev (the last published).
    """

    def __init__(self):
        super().__init__()
        self.speed_limit_topic = "speed_limit"
        self.speed_limit_pub = None
        self.base = 0.0
        self.multiplier = 1.0
        self.percentage = False
        self.speed_limit = NO_SPEED_LIMIT
        self.speed_limit_prev = NO_SPEED_LIMIT

    def on_filter_initialized(self):
        self.speed_limit_topic = param_str(self.host, "speed_limit_topic", "speed_limit")
        if self.speed_limit_pub is None:
            self.speed_limit_pub = self.global_host.advertise(self.speed_limit_topic, SPEED_LIMIT_TYPE, queue_size=1)
        self.base = 0.0
        self.multiplier = 1.0
        self.percentage = False

    def reset_filter(self):
        super().reset_filter()
        with self.filter_lock:
            pub, self.speed_limit_pub = self.speed_limit_pub, None
        if pub is not None:
            pub.unregister()

    def accept_filter_info(self, msg):
        # float32 fields, kept as the doubles they widen to
        self.base = float(msg.base)
        self.multiplier = float(msg.multiplier)
        kind = int(msg.type)
        if kind == SPEED_FILTER_PERCENT:
            self.percentage = True
            self.host.info("SpeedFilter: Using expressed in a percent from maximum speed speed_limit = %f + "
                           "filter_mask_data * %f" % (self.base, self.multiplier))
        elif kind == SPEED_FILTER_ABSOLUTE:
            self.percentage = False
            self.host.info("SpeedFilter: Using absolute speed_limit = %f + filter_mask_data * %f"
                           % (self.base, self.multiplier))
        else:
            self.host.error("SpeedFilter: Mode is not supported")
            return False
        return True

    def get_speed_limit_at_pose(self, x, y):
        """The speed limit at the global-frame point (x, y), or None when there
        is none to publish (off the mask, no transform, an unknown cell)."""
        with self.filter_lock:
            mask = self.filter_mask
            base, multiplier, percentage = self.base, self.multiplier, self.percentage
        point = self.transform_pose(x, y, mask.frame_id)
        if point is None:
            return None
        cell = world_to_mask(mask, point[0], point[1])
        if cell is None:
            return None
        mx, my = cell
        value = int(mask.data[my, mx])
        if value == SPEED_MASK_NO_LIMIT:
            return NO_SPEED_LIMIT
        if value == SPEED_MASK_UNKNOWN:
            self.host.error("SpeedFilter: Found unknown cell in filter_mask[%i, %i], which is invalid for this "
                            "kind of filter" % (mx, my))
            return None
        limit = value * multiplier + base
        if percentage:
            if limit < 0.0 or limit > 100.0:
                self.host.warn("SpeedFilter: Speed limit in filter_mask[%i, %i] is %f%%, out of bounds of "
                               "[0, 100]. Setting it to no-limit value." % (mx, my, limit))
                limit = NO_SPEED_LIMIT
        elif limit < 0.0:
            self.host.warn("SpeedFilter: Speed limit in filter_mask[%i, %i] is less than 0 m/s, which can not be "
                           "true. Setting it to no-limit value." % (mx, my))
            limit = NO_SPEED_LIMIT
        return limit

    def process(self, master_grid, min_i, min_j, max_i, max_j, pose):
        with self.filter_lock:
            has_mask = self.filter_mask is not None
        if not has_mask:
            self.host.warn_throttle(2.0, "SpeedFilter: Filter mask was not received", key=(self.name, "no mask"))
            return
        limit = self.get_speed_limit_at_pose(pose[0], pose[1])
        if limit is None:
            return
        self.speed_limit = limit
        if limit == self.speed_limit_prev:
            return
        if limit != NO_SPEED_LIMIT:
            self.host.debug("SpeedFilter: Speed limit is set to %f" % limit)
        else:
            self.host.debug("SpeedFilter: Speed limit is set to its default value")
        message = SimpleNamespace(header=light_header(self.global_frame, self.host.now()),
                                  percentage=bool(self.percentage), speed_limit=float(limit))
        with self.filter_lock:
            pub = self.speed_limit_pub
        if pub is not None:
            pub.publish(message)
        self.speed_limit_prev = limit
