"""LayeredCostmap: the master grid and the ordered plugins that fill it.

The heart of the design is `update_map`'s two passes: every enabled layer
grows a bounding box (world metres), the box is clamped to the map and the
master grid is reset inside it, then every enabled layer writes its costs
into that window, in plugin order.
"""

import math
import threading

import numpy as np

from . import cost_values
from .costmap_2d import Costmap2D
from .footprint import calculate_min_and_max_distances


class LayeredCostmap:
    def __init__(self, global_frame, rolling_window, track_unknown, log=None):
        self.costmap = Costmap2D()
        self.costmap.set_default_value(cost_values.NO_INFORMATION if track_unknown else cost_values.FREE_SPACE)
        self.global_frame = global_frame
        self.rolling_window = bool(rolling_window)
        self.plugins = []
        self.initialized = False
        self.size_locked = False
        self.current = False
        self.minx = self.miny = 0.0
        self.maxx = self.maxy = 0.0
        self.bx0 = self.bxn = self.by0 = self.byn = 0
        self.footprint = np.zeros((0, 2))
        # the reference's initial radii, in force until set_footprint
        self.inscribed_radius = 0.1
        self.circumscribed_radius = 1.0
        self._log = log
        self._last_illegal_warning = None
        self._clock = None

    # -- accessors (the reference's getters) -----------------------------------
    def get_costmap(self):
        return self.costmap

    def get_global_frame_id(self):
        return self.global_frame

    def is_rolling(self):
        return self.rolling_window

    def is_track_unknown(self):
        return self.costmap.get_default_value() == cost_values.NO_INFORMATION

    def get_plugins(self):
        return self.plugins

    def add_plugin(self, plugin):
        self.plugins.append(plugin)

    def is_size_locked(self):
        return self.size_locked

    def is_initialized(self):
        return self.initialized

    def get_bounds(self):
        """The last update's bounding box in metres: (minx, miny, maxx, maxy)."""
        return self.minx, self.miny, self.maxx, self.maxy

    def get_updated_bounds(self):
        """The cells written by the last update that had a non-empty window:
        (x0, xn, y0, yn), half-open."""
        return self.bx0, self.bxn, self.by0, self.byn

    def get_footprint(self):
        return self.footprint

    def get_inscribed_radius(self):
        return self.inscribed_radius

    def get_circumscribed_radius(self):
        return self.circumscribed_radius

    # -- changes ---------------------------------------------------------------
    def resize_map(self, size_x, size_y, resolution, origin_x, origin_y, size_locked=False):
        """Resize the master grid and tell every plugin to match it."""
        with self.costmap.get_mutex():
            self.size_locked = bool(size_locked)
            self.costmap.resize_map(size_x, size_y, resolution, origin_x, origin_y)
            for plugin in self.plugins:
                plugin.match_size()

    def set_footprint(self, footprint):
        """Set the footprint (N, 2) metres; recompute the radii; notify plugins.

        Takes the master grid's mutex: a footprint from the topic's thread
        lands between two update cycles, never inside one."""
        with self.costmap.get_mutex():
            self.footprint = np.asarray(footprint, dtype=np.float64).reshape(-1, 2)
            self.inscribed_radius, self.circumscribed_radius = calculate_min_and_max_distances(self.footprint)
            for plugin in self.plugins:
                plugin.on_footprint_changed()

    def set_logger(self, log, clock=None):
        """log(level, text) receives the warnings of update_map; clock() gives
        seconds for their throttling."""
        self._log = log
        self._clock = clock

    def _warn_illegal_bounds(self, prev, now, plugin):
        if self._log is None:
            return
        t = self._clock() if self._clock is not None else None
        if t is not None and self._last_illegal_warning is not None and 0.0 <= t - self._last_illegal_warning < 1.0:
            return
        self._last_illegal_warning = t
        self._log(
            "warn",
            "Illegal bounds change, was [tl: (%f, %f), br: (%f, %f)], but is now [tl: (%f, %f), br: (%f, %f)]. "
            "The offending layer is %s" % (prev + now + (plugin.get_name(),)),
        )

    def update_map(self, robot_x, robot_y, robot_yaw):
        """One update cycle at the robot pose (global frame, metres / rad)."""
        with self.costmap.get_mutex():
            if self.rolling_window:
                new_origin_x = robot_x - self.costmap.get_size_in_meters_x() / 2
                new_origin_y = robot_y - self.costmap.get_size_in_meters_y() / 2
                self.costmap.update_origin(new_origin_x, new_origin_y)

            if not self.plugins:
                return

            bounds = (1e30, 1e30, -1e30, -1e30)
            for plugin in self.plugins:
                if not plugin.is_enabled():
                    continue
                prev = bounds
                bounds = tuple(plugin.update_bounds(robot_x, robot_y, robot_yaw, *bounds))
                if bounds[0] > prev[0] or bounds[1] > prev[1] or bounds[2] < prev[2] or bounds[3] < prev[3]:
                    self._warn_illegal_bounds(prev, bounds, plugin)
            self.minx, self.miny, self.maxx, self.maxy = bounds

            x0, y0 = self.costmap.world_to_map_enforce_bounds(self.minx, self.miny)
            xn, yn = self.costmap.world_to_map_enforce_bounds(self.maxx, self.maxy)
            x0 = max(0, x0)
            xn = min(self.costmap.size_x, xn + 1)
            y0 = max(0, y0)
            yn = min(self.costmap.size_y, yn + 1)

            if xn < x0 or yn < y0:
                return

            self.costmap.reset_map(x0, y0, xn, yn)
            for plugin in self.plugins:
                if plugin.is_enabled():
                    plugin.update_costs(self.costmap, x0, y0, xn, yn)

            self.bx0, self.bxn, self.by0, self.byn = x0, xn, y0, yn
            # noetic: initialised by the first update that wrote a window
            # (Costmap2DROS publishes only from then on), not by resize_map
            self.initialized = True

    # -- clearing (what the clearing services call) -------------------------------
    def get_plugin(self, name):
        """The plugin called `name` (its name in `plugins`, or its full
        "<costmap>/<name>"), or None."""
        for plugin in self.plugins:
            if name in (plugin.get_short_name(), plugin.get_name()):
                return plugin
        return None

    def get_named_plugins(self, names, field="plugins"):
        """The plugins called `names` (see get_plugin), each once; ValueError naming the first unknown one."""
        found = []
        for name in names:
            plugin = self.get_plugin(name)
            if plugin is None:
                known = ", ".join(p.get_short_name() for p in self.plugins) or "none"
                raise ValueError("%s: no layer named %r (layers: %s)" % (field, name, known))
            if plugin not in found:
                found.append(plugin)
        return found

    def reset_layers(self, names=()):
        """Reset layers, under the master grid's mutex, as Costmap2DROS's
        resetLayers: with no names, the master grid to its default value and
        every plugin reset; with names (see get_plugin), only those plugins,
        each layer with a grid then asking for the whole map as extra
        bounds so the next cycle recomputes the master everywhere. An
        unknown name raises ValueError before anything changes. Returns the
        plugins reset."""
        with self.costmap.get_mutex():
            plugins = self.get_named_plugins(names) if names else list(self.plugins)
            if not names:
                top = self.costmap
                top.reset_map(0, 0, top.get_size_in_cells_x(), top.get_size_in_cells_y())
            for plugin in plugins:
                plugin.reset()
                if names and hasattr(plugin, "add_extra_bounds"):
                    ox, oy = plugin.origin_x, plugin.origin_y
                    plugin.add_extra_bounds(ox, oy, ox + plugin.get_size_in_meters_x(),
                                            oy + plugin.get_size_in_meters_y())
            return plugins

    def clear_region(self, x, y, reset_distance, inside=True, names=()):
        """Nav2's clearRegion around (x, y) metres in the global frame: in
        every clearable plugin (or the named ones, which must keep a grid),
        the square of side reset_distance (metres) centred there is cleared
        (inside=True, clear_around_robot) or everything but it
        (inside=False, clear_except_region); see
        CostmapLayer.clear_region_around. Under the master grid's mutex.
        ValueError, with nothing changed, for a reset_distance that is not
        finite and >= 0, a non-finite position or a bad name. Returns
        [(plugin, (x0, y0, x1, y1))]."""
        for field, value in (("reset_distance", reset_distance), ("x", x), ("y", y)):
            try:
                finite = math.isfinite(float(value))
            except (TypeError, ValueError):
                finite = False
            if not finite:
                raise ValueError("%s: %r is not a finite number" % (field, value))
        if reset_distance < 0:
            raise ValueError("reset_distance: %r is negative" % (reset_distance,))
        with self.costmap.get_mutex():
            if names:
                plugins = self.get_named_plugins(names)
                for plugin in plugins:
                    if not hasattr(plugin, "clear_region_around"):
                        raise ValueError("plugins: layer %r keeps no grid of its own, there is nothing to clear"
                                         % plugin.get_short_name())
            else:
                plugins = [p for p in self.plugins if p.is_clearable() and hasattr(p, "clear_region_around")]
            return [(p, p.clear_region_around(x, y, reset_distance, inside)) for p in plugins]

    def is_current(self):
        """True when every enabled plugin is current."""
        current = True
        for plugin in self.plugins:
            if plugin.is_enabled():
                current = current and plugin.is_current()
        self.current = current
        return current
