"""MarkerLayer: an example third-party layer that marks one fixed world point lethal.

The Python counterpart of navigation_tutorials' simple_layer, kept to the
minimum a layer needs: read parameters from its host, grow the bounds to
cover what it writes, write only inside the window it is given.

Parameters (in the layer's namespace): enabled (bool, true), mark_x, mark_y
(metres in the costmap's global frame, 0.0).
"""

from costmap_2d_py.cost_values import LETHAL_OBSTACLE
from costmap_2d_py.layer import Layer


class MarkerLayer(Layer):
    def on_initialize(self):
        self.enabled = bool(self.host.param("enabled", True))
        self.mark_x = float(self.host.param("mark_x", 0.0))
        self.mark_y = float(self.host.param("mark_y", 0.0))
        self.current = True

    def reconfigure(self, config):
        """Dynamic reconfigure (GenericPlugin.cfg): only `enabled`."""
        if "enabled" in config:
            self.enabled = bool(config["enabled"])

    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        if not self.enabled:
            return min_x, min_y, max_x, max_y
        return (min(min_x, self.mark_x), min(min_y, self.mark_y),
                max(max_x, self.mark_x), max(max_y, self.mark_y))

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        if not self.enabled:
            return
        cell = master_grid.world_to_map(self.mark_x, self.mark_y)
        if cell is None:
            return
        mx, my = cell
        if min_i <= mx < max_i and min_j <= my < max_j:
            master_grid.set_cost(mx, my, LETHAL_OBSTACLE)
