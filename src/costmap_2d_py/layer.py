"""The layer plugin interface: Layer, and CostmapLayer (a layer with its own grid).

A layer takes part in the two-pass update of `LayeredCostmap.update_map`:
first `update_bounds` grows the window that needs recomputing (in world
metres), then `update_costs` writes the master grid inside that window (in
cells). Layers meet ROS only through their host (see `host.py`).
"""

import numpy as np

from . import cost_values
from .costmap_2d import Costmap2D
from .footprint import place_footprint
from .kernels import combine

_NO_INFORMATION = cost_values.NO_INFORMATION


class Layer:
    """Base class of every costmap plugin.

    After `initialize`, a layer has:
      layered_costmap  the LayeredCostmap it belongs to
      name             its full name, "<costmap>/<plugin>" as in the reference
      host             a host whose namespace is the layer's private one
                       (the reference's NodeHandle("~/" + name))
      global_host      a host in the node's namespace (the reference's g_nh),
                       used to resolve topic names such as "scan" or "/map"
    """

    def __init__(self):
        self.layered_costmap = None
        self.name = ""
        self.host = None
        self.global_host = None
        self.current = False
        self.enabled = False

    # -- life cycle ------------------------------------------------------
    def initialize(self, parent, name, host, global_host=None):
        self.layered_costmap = parent
        self.name = name
        self.host = host
        self.global_host = global_host if global_host is not None else host
        self.on_initialize()

    def on_initialize(self):
        """Read parameters, subscribe. Called once from `initialize`."""

    def activate(self):
        """Restart after `deactivate` (e.g. resubscribe)."""

    def deactivate(self):
        """Stop publishers and subscribers."""

    def reset(self):
        """Forget what the layer knows."""

    # -- the two passes ----------------------------------------------------
    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        """Grow the window (metres) this layer needs recomputed; return the
        new (min_x, min_y, max_x, max_y). A layer may only grow it."""
        return min_x, min_y, max_x, max_y

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        """Write the master grid in the cell window [min_i, max_i) x [min_j, max_j)."""

    # -- notifications -----------------------------------------------------
    def match_size(self):
        """The master grid changed size, resolution or origin."""

    def on_footprint_changed(self):
        """The LayeredCostmap's footprint changed."""

    # -- state -----------------------------------------------------------
    def is_current(self):
        return self.current

    def is_enabled(self):
        return self.enabled

    def get_name(self):
        return self.name

    def get_short_name(self):
        """The plugin's name in the costmap's `plugins` list: `name` after its last "/"."""
        return self.name.rsplit("/", 1)[-1]

    def is_clearable(self):
        """Whether the clear_around_robot / clear_except_region services clear
        this layer when no layer is named (Nav2's isClearable). A layer with
        its own grid that forgets sensor data says True."""
        return False

    def get_footprint(self):
        return self.layered_costmap.get_footprint()


class CostmapLayer(Layer, Costmap2D):
    """A layer that keeps its own grid, the size of the master grid, and
    merges it into the master with one of the update_with_* rules."""

    def __init__(self):
        Layer.__init__(self)
        Costmap2D.__init__(self)
        self.has_extra_bounds = False
        self.extra_min_x = 1e6
        self.extra_max_x = -1e6
        self.extra_min_y = 1e6
        self.extra_max_y = -1e6

    def is_discretized(self):
        return True

    def match_size(self):
        master = self.layered_costmap.get_costmap()
        self.resize_map(
            master.size_x, master.size_y, master.resolution, master.origin_x, master.origin_y
        )

    # -- bounds helpers ----------------------------------------------------
    @staticmethod
    def touch(x, y, min_x, min_y, max_x, max_y):
        """Grow the bounds to include the point (x, y); returns the new bounds."""
        return min(x, min_x), min(y, min_y), max(x, max_x), max(y, max_y)

    def add_extra_bounds(self, mx0, my0, mx1, my1):
        """Ask for an extra window (metres) to be recomputed at the next cycle,
        e.g. after a map update arrived between cycles."""
        self.extra_min_x = min(mx0, self.extra_min_x)
        self.extra_max_x = max(mx1, self.extra_max_x)
        self.extra_min_y = min(my0, self.extra_min_y)
        self.extra_max_y = max(my1, self.extra_max_y)
        self.has_extra_bounds = True

    def use_extra_bounds(self, min_x, min_y, max_x, max_y):
        """Fold the pending extra window into the bounds and forget it."""
        if not self.has_extra_bounds:
            return min_x, min_y, max_x, max_y
        out = (
            min(self.extra_min_x, min_x),
            min(self.extra_min_y, min_y),
            max(self.extra_max_x, max_x),
            max(self.extra_max_y, max_y),
        )
        self.extra_min_x = 1e6
        self.extra_min_y = 1e6
        self.extra_max_x = -1e6
        self.extra_max_y = -1e6
        self.has_extra_bounds = False
        return out

    def touch_footprint(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        """Place the footprint at the robot's pose (kept in
        self.transformed_footprint, (N, 2) metres) and grow the bounds to
        hold it; returns the new bounds."""
        self.transformed_footprint, low_x, low_y, high_x, high_y = place_footprint(
            robot_x, robot_y, robot_yaw, self.get_footprint())
        if self.transformed_footprint.shape[0]:
            min_x, min_y, max_x, max_y = self.touch(low_x, low_y, min_x, min_y, max_x, max_y)
            min_x, min_y, max_x, max_y = self.touch(high_x, high_y, min_x, min_y, max_x, max_y)
        return min_x, min_y, max_x, max_y

    # -- combination rules ---------------------------------------------------
    def _combine(self, kernel, master_grid, min_i, min_j, max_i, max_j):
        if not self.enabled:
            return
        min_i, min_j = max(0, int(min_i)), max(0, int(min_j))
        max_i = min(int(max_i), master_grid.size_x, self.size_x)
        max_j = min(int(max_j), master_grid.size_y, self.size_y)
        if max_i <= min_i or max_j <= min_j:
            return
        kernel(master_grid.get_char_map(), self.get_char_map(), master_grid.size_x, min_i, min_j, max_i, max_j)

    def update_with_max(self, master_grid, min_i, min_j, max_i, max_j):
        """Keep the larger cost; the layer's unknown cells leave the master alone,
        and a master unknown cell takes any known layer cost."""
        self._combine(combine.update_with_max, master_grid, min_i, min_j, max_i, max_j)

    def update_with_true_overwrite(self, master_grid, min_i, min_j, max_i, max_j):
        """Copy the layer over the master, unknown cells included."""
        self._combine(combine.update_with_true_overwrite, master_grid, min_i, min_j, max_i, max_j)

    def update_with_overwrite(self, master_grid, min_i, min_j, max_i, max_j):
        """Copy the layer's known cells over the master."""
        self._combine(combine.update_with_overwrite, master_grid, min_i, min_j, max_i, max_j)

    def update_with_addition(self, master_grid, min_i, min_j, max_i, max_j):
        """Add the layer's known costs to the master, saturating at
        INSCRIBED_INFLATED_OBSTACLE - 1."""
        self._combine(combine.update_with_addition, master_grid, min_i, min_j, max_i, max_j)

    def clear_area(self, start_x, start_y, end_x, end_y, invert_area=False):
        """Set to NO_INFORMATION every cell outside the open window (start, end)
        — or, with invert_area, every cell strictly inside it — as the
        reference does (it skips a cell when inside != invert_area)."""
        grid = self.costmap
        cols = np.arange(self.size_x)
        rows = np.arange(self.size_y)
        xs = (start_x < cols) & (cols < end_x)
        ys = (start_y < rows) & (rows < end_y)
        inside = ys[:, None] & xs[None, :]
        # The reference skips the cells for which (inside != invert) holds.
        grid[inside == bool(invert_area)] = _NO_INFORMATION

    def clear_window(self, start_x, start_y, end_x, end_y, inside=True):
        """Nav2's CostmapLayer::clearArea: the cell window [start_x, end_x) x
        [start_y, end_y), clamped into the grid, set to NO_INFORMATION
        (inside=True), or every cell outside it (inside=False). The layer is
        not current until its next update, as in Nav2. Returns the clamped
        window (x0, y0, x1, y1)."""
        x0, x1 = (min(max(int(v), 0), self.size_x) for v in (start_x, end_x))
        y0, y1 = (min(max(int(v), 0), self.size_y) for v in (start_y, end_y))
        with self.get_mutex():
            self.current = False
            grid = self.costmap
            if inside:
                grid[y0:y1, x0:x1] = _NO_INFORMATION
            elif x0 >= x1 or y0 >= y1:
                grid[:, :] = _NO_INFORMATION
            else:
                grid[:y0, :] = _NO_INFORMATION
                grid[y1:, :] = _NO_INFORMATION
                grid[y0:y1, :x0] = _NO_INFORMATION
                grid[y0:y1, x1:] = _NO_INFORMATION
        return x0, y0, x1, y1

    def clear_region_around(self, x, y, reset_distance, inside=True):
        """Nav2's clearLayerRegion: the square of side reset_distance (metres)
        centred on (x, y), its corners taken to cells with
        world_to_map_enforce_bounds, cleared with clear_window (inside=True:
        the square, False: all but the square); then the whole grid is
        asked for as extra bounds, so the next cycle recomputes the master
        everywhere. Returns the cell window (x0, y0, x1, y1) used."""
        start_x = x - reset_distance / 2
        start_y = y - reset_distance / 2
        with self.get_mutex():
            cx0, cy0 = self.world_to_map_enforce_bounds(start_x, start_y)
            cx1, cy1 = self.world_to_map_enforce_bounds(start_x + reset_distance, start_y + reset_distance)
            window = self.clear_window(cx0, cy0, cx1, cy1, inside)
            ox, oy = self.origin_x, self.origin_y
            self.add_extra_bounds(ox, oy, ox + self.get_size_in_meters_x(), oy + self.get_size_in_meters_y())
        return window
