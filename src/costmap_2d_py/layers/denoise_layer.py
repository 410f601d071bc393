"""DenoiseLayer: removes small isolated groups of obstacle cells from the master grid (Nav2's nav2_costmap_2d::DenoiseLayer).

Behaviour, rule for rule from nav2_costmap_2d/plugins/denoise_layer.cpp:

* parameters in the layer's namespace: enabled (True), minimal_group_size
  (2), group_connectivity_type (8). A minimal_group_size of 1 or less
  (warned) changes nothing; a group_connectivity_type other than 4 or 8 is
  warned about and 8 is used;
* the bounds pass leaves the bounds alone; the cost pass works on the master
  grid inside the update window only (cells outside it are background);
* obstacles are LETHAL_OBSTACLE and INSCRIBED_INFLATED_OBSTACLE cells, and
  NO_INFORMATION cells when the master's default value is not
  NO_INFORMATION (track_unknown_space false); a removed cell becomes
  FREE_SPACE;
* minimal_group_size 2 takes the fast path (an obstacle cell with no
  obstacle neighbour goes), larger sizes label the connected groups and
  free those smaller than minimal_group_size;
* reset() makes it not current until the next cost pass.

Put it after the obstacle / voxel layers and before the inflation layer.
The per-cell work is in kernels/denoise.py.
"""

from costmap_2d_py import cost_values
from costmap_2d_py.kernels import denoise as _kernels
from costmap_2d_py.layer import Layer
from costmap_2d_py.params import param_bool, param_int


class DenoiseLayer(Layer):
    """nav2_costmap_2d::DenoiseLayer for ROS 1 costmaps.

    Attributes: minimal_group_size (>= 1), group_connectivity_type (4 or 8).
    """

    def __init__(self):
        super().__init__()
        self.minimal_group_size = 2
        self.group_connectivity_type = 8

    def on_initialize(self):
        host = self.host
        self.enabled = param_bool(host, "enabled", True)
        minimal_group_size = param_int(host, "minimal_group_size", 2)
        if minimal_group_size <= 1:
            host.warn("DenoiseLayer::onInitialize(): param minimal_group_size: %d. A value of 1 or less means "
                      "that all map cells will be left as they are." % minimal_group_size)
            self.minimal_group_size = 1
        else:
            self.minimal_group_size = minimal_group_size
        connectivity = param_int(host, "group_connectivity_type", 8)
        if connectivity == 4:
            self.group_connectivity_type = 4
        else:
            self.group_connectivity_type = 8
            if connectivity != 8:
                host.warn("DenoiseLayer::onInitialize(): param group_connectivity_type: %d. Possible values are "
                          "4 (neighbors pixels are connected horizontally and vertically) or 8 (neighbors pixels "
                          "are connected horizontally, vertically and diagonally). The default value 8 will be "
                          "used" % connectivity)
        self.current = True

    def reset(self):
        self.current = False

    def is_clearable(self):
        return False

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        if not self.enabled:
            return
        min_i, min_j = max(0, int(min_i)), max(0, int(min_j))
        max_i = min(int(max_i), master_grid.size_x)
        max_j = min(int(max_j), master_grid.size_y)
        if min_i >= max_i or min_j >= max_j:
            return
        unknown_is_obstacle = master_grid.get_default_value() != cost_values.NO_INFORMATION
        self.denoise(master_grid.costmap, min_i, min_j, max_i, max_j, unknown_is_obstacle)
        self.current = True

    def denoise(self, grid, min_i, min_j, max_i, max_j, unknown_is_obstacle):
        """Denoise the window of `grid` ((size_y, size_x) uint8, in place);
        returns how many cells were freed."""
        if self.minimal_group_size <= 1:
            return 0
        eight = self.group_connectivity_type == 8
        if self.minimal_group_size == 2:
            return int(_kernels.remove_single_cells(grid, min_i, min_j, max_i, max_j, eight, unknown_is_obstacle))
        return int(_kernels.remove_small_groups(grid, min_i, min_j, max_i, max_j, eight, unknown_is_obstacle,
                                                self.minimal_group_size))
