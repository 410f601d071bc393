"""StaticLayer: copies an occupancy-grid map (nav_msgs/OccupancyGrid on `map_topic`) into the costmap.

Behaviour follows costmap_2d::StaticLayer (noetic) rule for rule: the map's
bytes go through interpretValue (here a 256-entry table), a map of another
size/resolution/origin resizes the whole (non-rolling) costmap, map updates
(map_msgs/OccupancyGridUpdate on `<map_topic>_updates`) rewrite a window, and
the bounds pass asks only for the window that changed since the last cycle.

Deliberate differences, all about robustness or not blocking:
  * the reference blocks in onInitialize until the first map arrives; here
    the layer is simply not current (`is_current()` False) until it does;
  * a map or update that would read or write outside its arrays (wrong data
    length, a window past the map edge, a bad resolution, too many cells) is
    dropped with one log line naming the topic, the field and the value, and
    the map already held is kept.
"""


import numpy as np

from .. import cost_values
from ..host import TransformException
from ..layer import CostmapLayer
from ..maps import (
    DEFAULT_MAX_MAP_CELLS,
    MapDataError,
    grid_data_to_array,
    validate_grid_info,
    validate_update_window,
)
from ..params import param_bool, param_int, param_str

# Seconds between two log lines about the same kind of bad message.
_BAD_MESSAGE_LOG_PERIOD = 1.0


def interpretation_table(track_unknown_space, unknown_cost_value, lethal_threshold, trinary_costmap):
    """The static layer's value map as a lookup table.

    Index: an occupancy byte taken as unsigned char (so -1 is 255). Value:
    the cost (uint8). `unknown_cost_value` and `lethal_threshold` are the
    reference's unsigned-char members: the parameter `unknown_cost_value`
    wrapped modulo 256 (-1 -> 255) and `lethal_cost_threshold` clamped to
    0..100, which is what the caller passes. Returns a (256,) uint8 array.
    """
    unknown = int(unknown_cost_value) & 0xFF
    lethal = int(lethal_threshold)
    values = np.arange(256, dtype=np.int64)
    table = np.empty(256, dtype=np.uint8)

    # Scaled costs: double(value) / threshold * 254, truncated as the
    # conversion of a double to unsigned char does. Only reached for
    # value < threshold, so the threshold is > 0 there and scale < 1.
    below = values < lethal
    if lethal > 0:
        scaled = np.trunc(values.astype(np.float64) / float(lethal) * float(cost_values.LETHAL_OBSTACLE))
        table[:] = np.where(below, scaled, 0).astype(np.uint8)
    if trinary_costmap:
        table[below] = cost_values.FREE_SPACE
    table[~below] = cost_values.LETHAL_OBSTACLE
    # The unknown test comes first in the reference, so it wins over lethal.
    table[unknown] = cost_values.NO_INFORMATION if track_unknown_space else cost_values.FREE_SPACE
    return table


class StaticLayer(CostmapLayer):
    """costmap_2d::StaticLayer.

    Private parameters (the layer's namespace), with the reference's defaults:
      map_topic "map" (resolved in the node namespace), first_map_only False,
      subscribe_to_updates False, track_unknown_space True, use_maximum False,
      lethal_cost_threshold 100, unknown_cost_value -1, trinary_costmap True,
      enabled True (dynamic_reconfigure), this package's max_map_cells
      (100_000_000): larger maps are refused, and Nav2's
      footprint_clearing_enabled (False): the robot's footprint is cleared
      to FREE_SPACE in this layer's costs at every cost pass (the footprint
      placed by the last bounds pass that got past its early returns).
    """

    def __init__(self):
        super().__init__()
        self.global_frame = ""
        self.map_frame = ""
        self.map_topic = ""
        self.first_map_only = False
        self.subscribe_to_updates = False
        self.track_unknown_space = True
        self.use_maximum = False
        self.trinary_costmap = True
        self.lethal_threshold = 100
        self.unknown_cost_value = 255
        self.max_map_cells = DEFAULT_MAX_MAP_CELLS
        self.footprint_clearing_enabled = False
        self.transformed_footprint = np.zeros((0, 2), dtype=np.float64)
        self.map_received = False
        self.has_updated_data = False
        # The window of this layer's grid (cells) changed since the last
        # bounds pass: the reference's x_, y_, width_, height_.
        self.changed_x = 0
        self.changed_y = 0
        self.changed_width = 0
        self.changed_height = 0
        self._table = interpretation_table(True, 255, 100, True)
        self._map_sub = None
        self._update_sub = None
        # The resolved topic of the map subscription. Like roscpp's
        # Subscriber::getTopic(), it outlives shutting the subscription down,
        # so re-initialising with the same topic does not resubscribe.
        self._subscribed_topic = None
        self._waiting_for_map = False

    # -- life cycle ----------------------------------------------------------
    def on_initialize(self):
        host = self.host
        self.current = True
        self.global_frame = self.layered_costmap.get_global_frame_id()

        map_topic = param_str(host, "map_topic", "map")
        self.first_map_only = param_bool(host, "first_map_only", False)
        self.subscribe_to_updates = param_bool(host, "subscribe_to_updates", False)
        self.track_unknown_space = param_bool(host, "track_unknown_space", True)
        self.use_maximum = param_bool(host, "use_maximum", False)
        lethal = param_int(host, "lethal_cost_threshold", 100)
        unknown = param_int(host, "unknown_cost_value", -1)
        self.trinary_costmap = param_bool(host, "trinary_costmap", True)
        self.max_map_cells = param_int(host, "max_map_cells", DEFAULT_MAX_MAP_CELLS)
        self.footprint_clearing_enabled = param_bool(host, "footprint_clearing_enabled", False)

        # Both are unsigned char members in the reference.
        self.lethal_threshold = max(min(lethal, 100), 0)
        self.unknown_cost_value = unknown & 0xFF
        self._table = interpretation_table(
            self.track_unknown_space, self.unknown_cost_value, self.lethal_threshold, self.trinary_costmap
        )

        resolved = self.global_host.resolve(map_topic)
        if self._subscribed_topic != resolved:
            host.info("Requesting the map...")
            if self._map_sub is not None:
                self._map_sub.unregister()
            self.map_topic = resolved
            self._subscribed_topic = resolved
            # Cleared before subscribing: a latched map may be delivered
            # from inside subscribe().
            self.map_received = False
            self.has_updated_data = False
            self.current = False
            self._waiting_for_map = True
            self._map_sub = self.global_host.subscribe(map_topic, "nav_msgs/OccupancyGrid", self.incoming_map, 1)
        else:
            self.has_updated_data = True
            # Not blocking here: still not current while the first map is awaited.
            self.current = self.map_received

        # The reference creates its dynamic_reconfigure server here, which
        # calls reconfigureCB at once with the parameter's value.
        self.reconfigure({"enabled": param_bool(host, "enabled", True)})

    def reconfigure(self, config):
        """dynamic_reconfigure (GenericPlugin.cfg): toggling `enabled` asks for
        the whole map to be rewritten at the next cycle."""
        enabled = bool(config.get("enabled", self.enabled))
        if enabled != self.enabled:
            self.enabled = enabled
            self.has_updated_data = True
            self.changed_x = self.changed_y = 0
            self.changed_width = self.size_x
            self.changed_height = self.size_y

    def match_size(self):
        # A rolling costmap moves with the robot; the static map keeps its own geometry.
        if not self.layered_costmap.is_rolling():
            super().match_size()

    def activate(self):
        self.on_initialize()

    def deactivate(self):
        if self._map_sub is not None:
            self._map_sub.unregister()
            self._map_sub = None
        if self.subscribe_to_updates and self._update_sub is not None:
            self._update_sub.unregister()
            self._update_sub = None

    def reset(self):
        if self.first_map_only:
            self.has_updated_data = True
        else:
            self.on_initialize()

    # -- messages ----------------------------------------------------------------
    def _drop(self, kind, topic, error):
        self.host.error_throttle(
            _BAD_MESSAGE_LOG_PERIOD,
            "StaticLayer %s: dropping the %s on %s: %s; keeping the map it already has"
            % (self.name, kind, topic, error),
            key=(self.name, kind),
        )

    def incoming_map(self, new_map):
        """nav_msgs/OccupancyGrid callback (any object with its fields)."""
        topic = self.map_topic
        try:
            info = new_map.info
            size_x, size_y, resolution, origin_x, origin_y = validate_grid_info(
                info.width, info.height, info.resolution,
                info.origin.position.x, info.origin.position.y, self.max_map_cells,
            )
            frame_id = new_map.header.frame_id
            data = grid_data_to_array(new_map.data, size_x, size_y)
        except MapDataError as error:
            self._drop("map", topic, error)
            return
        except AttributeError as error:
            self._drop("map", topic, "the message lacks a field (%s)" % error)
            return

        # Costs computed outside the lock: the table lookup is the slow part.
        costs = self._table[data.view(np.uint8)]

        self.host.debug("Received a %d X %d map at %f m/pix" % (size_x, size_y, resolution))
        with self.layered_costmap.get_costmap().get_mutex():
            master = self.layered_costmap.get_costmap()
            if not self.layered_costmap.is_rolling() and (
                master.size_x != size_x
                or master.size_y != size_y
                or master.resolution != resolution
                or master.origin_x != origin_x
                or master.origin_y != origin_y
            ):
                # Resizes every layer, this one included, and locks the size
                # against the costmap's own width/height parameters.
                self.host.info("Resizing costmap to %d X %d at %f m/pix" % (size_x, size_y, resolution))
                self.layered_costmap.resize_map(size_x, size_y, resolution, origin_x, origin_y, True)
            elif (
                self.size_x != size_x
                or self.size_y != size_y
                or self.resolution != resolution
                or self.origin_x != origin_x
                or self.origin_y != origin_y
            ):
                self.host.info("Resizing static layer to %d X %d at %f m/pix" % (size_x, size_y, resolution))
                self.resize_map(size_x, size_y, resolution, origin_x, origin_y)

            if not self.layered_costmap.is_rolling():
                # Lock the size even when the master already had the map's
                # geometry. The reference does not, so its next
                # dynamic_reconfigure (of any field) resizes the master and
                # wipes the map.
                self.layered_costmap.size_locked = True
            self.costmap[:, :] = costs
            self.map_frame = frame_id
            self.changed_x = self.changed_y = 0
            self.changed_width = self.size_x
            self.changed_height = self.size_y
            self.map_received = True
            self.has_updated_data = True
            self.current = True

        if self.first_map_only:
            self.host.info("Shutting down the map subscriber. first_map_only flag is on")
            if self._map_sub is not None:
                self._map_sub.unregister()
                self._map_sub = None

        if self._waiting_for_map:
            # What the reference logs when its blocking wait in onInitialize ends.
            self._waiting_for_map = False
            self.host.info("Received a %d X %d map at %f m/pix" % (self.size_x, self.size_y, self.resolution))
            if self.subscribe_to_updates:
                self.host.info("Subscribing to updates")
                if self._update_sub is not None:
                    self._update_sub.unregister()
                self._update_sub = self.global_host.subscribe(
                    self._update_topic_name(), "map_msgs/OccupancyGridUpdate", self.incoming_update, 10
                )

    def _update_topic_name(self):
        return self.map_topic + "_updates"

    def incoming_update(self, update):
        """map_msgs/OccupancyGridUpdate callback: rewrite the window it covers."""
        topic = self._update_topic_name()
        with self.layered_costmap.get_costmap().get_mutex():
            try:
                x0, y0, width, height = validate_update_window(
                    update.x, update.y, update.width, update.height, self.size_x, self.size_y
                )
                data = grid_data_to_array(update.data, width, height)
            except MapDataError as error:
                self._drop("update", topic, error)
                return
            except AttributeError as error:
                self._drop("update", topic, "the message lacks a field (%s)" % error)
                return
            self.costmap[y0:y0 + height, x0:x0 + width] = self._table[data.view(np.uint8)]
            self.changed_x, self.changed_y = x0, y0
            self.changed_width, self.changed_height = width, height
            self.has_updated_data = True

    # -- the two passes ------------------------------------------------------------
    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        # The reference cannot get here without a map (it blocks until one
        # arrives); without one there is nothing to bound.
        if not self.map_received:
            return min_x, min_y, max_x, max_y
        if not self.layered_costmap.is_rolling() and not (self.has_updated_data or self.has_extra_bounds):
            return min_x, min_y, max_x, max_y

        min_x, min_y, max_x, max_y = self.use_extra_bounds(min_x, min_y, max_x, max_y)

        # The changed window in this layer's own coordinates, the far corner
        # taken at the centre of the cell just past it, as the reference does.
        wx, wy = self.map_to_world(self.changed_x, self.changed_y)
        min_x = min(wx, min_x)
        min_y = min(wy, min_y)
        wx, wy = self.map_to_world(self.changed_x + self.changed_width, self.changed_y + self.changed_height)
        max_x = max(wx, max_x)
        max_y = max(wy, max_y)

        self.has_updated_data = False
        if self.footprint_clearing_enabled:
            # Nav2's updateFootprint: only reached when the bounds pass is
            # (a rolling costmap, or new data); the last footprint stays otherwise
            min_x, min_y, max_x, max_y = self.touch_footprint(robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y)
        return min_x, min_y, max_x, max_y

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        if not self.map_received:
            return
        if self.footprint_clearing_enabled and self.enabled:
            # Nav2: the footprint is cleared in this layer's own costs, for good
            self.set_convex_polygon_cost(self.transformed_footprint, cost_values.FREE_SPACE)
        if not self.layered_costmap.is_rolling():
            # Same geometry as the master: merge cell for cell.
            if self.use_maximum:
                self.update_with_max(master_grid, min_i, min_j, max_i, max_j)
            else:
                self.update_with_true_overwrite(master_grid, min_i, min_j, max_i, max_j)
            return
        self._update_costs_rolling(master_grid, min_i, min_j, max_i, max_j)

    def _update_costs_rolling(self, master_grid, min_i, min_j, max_i, max_j):
        """Sample the static map at the centre of every master cell of the
        window, through the map_frame <- global_frame transform."""
        try:
            transform = self.host.lookup_transform(self.map_frame, self.global_frame, 0.0)
        except TransformException as error:
            self.host.error(str(error))
            return

        min_i, min_j = max(0, int(min_i)), max(0, int(min_j))
        max_i = min(int(max_i), master_grid.size_x)
        max_j = min(int(max_j), master_grid.size_y)
        if max_i <= min_i or max_j <= min_j:
            return

        # Cell centres in the global frame, as Costmap2D::mapToWorld computes them.
        geometry = self.layered_costmap.get_costmap()
        wx, _ = geometry.map_to_world_array(np.arange(min_i, max_i), 0)
        _, wy = geometry.map_to_world_array(0, np.arange(min_j, max_j))
        wx, wy = np.meshgrid(wx, wy)

        # tf2::Transform * Vector3(wx, wy, 0): each row of the basis dotted
        # with the point, left to right, then the origin added. The z term is
        # a multiplication by zero and changes nothing but the sign of a zero.
        rot, trans = transform.rotation, transform.translation
        px = (rot[0, 0] * wx + rot[0, 1] * wy) + trans[0]
        py = (rot[1, 0] * wx + rot[1, 1] * wy) + trans[1]

        mx, my, valid = self.world_to_map_array(px.ravel(), py.ravel())
        valid = np.asarray(valid, dtype=bool).reshape(px.shape)
        if not valid.any():
            return
        mx = np.asarray(mx).reshape(px.shape)[valid]
        my = np.asarray(my).reshape(px.shape)[valid]
        jj, ii = np.nonzero(valid)
        jj += min_j
        ii += min_i

        values = self.costmap[my, mx]
        master = master_grid.costmap
        if self.use_maximum:
            # A plain max: NO_INFORMATION (255) wins, as std::max does in the reference.
            values = np.maximum(values, master[jj, ii])
        master[jj, ii] = values


# -- parameters, read as roscpp's typed nh.param does ------------------------------



