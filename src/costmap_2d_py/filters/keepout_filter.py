"""KeepoutFilter: mask cells marked occupied become obstacles in the master grid (Nav2's keepout_filter.cpp).

The mask (nav_msgs/OccupancyGrid: -1 unknown, 0 free .. 100 occupied) is
turned into costs as Nav2's Costmap2D(OccupancyGrid) does: -1 ->
NO_INFORMATION, v -> round(v * 254 / 100), so 100 is LETHAL_OBSTACLE and 50
is 127. In the cost pass every master cell of the update window whose
centre lies on a known mask cell takes the mask's cost when it is larger
(or the master cell is NO_INFORMATION); unknown mask cells change nothing.

Frames: when the mask's frame is the costmap's global frame the window is
first cut to the mask's extent, as Nav2 does (each corner of the mask plus
half a mask cell, through worldToMapNoBounds); otherwise the transform
mask_frame <- global_frame (latest, waiting up to transform_tolerance) takes
each master cell centre into the mask's frame. The info message's base and
multiplier should be 0 and 1 (an error is logged otherwise; the mask is
used all the same). A new mask grows the next bounds pass once, as Nav2's
later KeepoutFilter::updateBounds does: by the mask's width and height
counted in master cells from the master's cell (0, 0) (so it covers the
mask when both grids share origin and resolution). Parameters: the
CostmapFilter's.
"""

from costmap_2d_py.filters.costmap_filter import (
    BASE_DEFAULT,
    MULTIPLIER_DEFAULT,
    CostmapFilter,
    mask_to_costs,
)
from costmap_2d_py.host import TransformException
from costmap_2d_py.kernels import filters as _kernels


class KeepoutFilter(CostmapFilter):
    """nav2_costmap_2d::KeepoutFilter. `mask_costs`: the mask as costs
    ((size_y, size_x) uint8), or None before the first mask."""

    def __init__(self):
        super().__init__()
        self.mask_costs = None
        # a new mask asks once for the window of its size (Nav2's has_updated_data_)
        self.has_updated_data = False

    def accept_filter_info(self, msg):
        if float(msg.base) != BASE_DEFAULT or float(msg.multiplier) != MULTIPLIER_DEFAULT:
            self.host.error("KeepoutFilter: For proper use of keepout filter base and multiplier in "
                            "CostmapFilterInfo message should be set to their default values (%f and %f)"
                            % (BASE_DEFAULT, MULTIPLIER_DEFAULT))
        return True

    def store_mask(self, mask):
        costs = mask_to_costs(mask.data)
        self.filter_mask = mask
        self.mask_costs = costs
        self.has_updated_data = True

    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        """After a new mask, grow the bounds once, as Nav2 does: from the
        centre of master cell (0, 0) to that of master cell (mask width,
        mask height) -- the mask's size counted in the master's cells."""
        bounds = super().update_bounds(robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y)
        if not self.enabled:
            return bounds
        with self.filter_lock:
            if not self.has_updated_data:
                return bounds
            size_x, size_y = self.filter_mask.size_x, self.filter_mask.size_y
            self.has_updated_data = False
        min_x, min_y, max_x, max_y = bounds
        master = self.layered_costmap.get_costmap()
        wx, wy = master.map_to_world(0, 0)
        min_x, min_y = min(wx, min_x), min(wy, min_y)
        wx, wy = master.map_to_world(size_x, size_y)
        return min_x, min_y, max(wx, max_x), max(wy, max_y)

    def process(self, master_grid, min_i, min_j, max_i, max_j, pose):
        with self.filter_lock:
            mask = self.filter_mask
            costs = self.mask_costs
        if mask is None:
            self.host.warn_throttle(2.0, "KeepoutFilter: Filter mask was not received",
                                    key=(self.name, "no mask"))
            return
        rotation = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
        translation = (0.0, 0.0)
        transformed = mask.frame_id != self.global_frame
        if transformed:
            try:
                transform = self.host.lookup_transform(mask.frame_id, self.global_frame, 0.0,
                                                       self.transform_tolerance)
            except TransformException as error:
                self.host.error("KeepoutFilter: Failed to get costmap frame (%s) transformation to mask frame (%s) "
                                "with error: %s" % (self.global_frame, mask.frame_id, error))
                return
            rotation = transform.rotation
            translation = transform.translation
            window = (min_i, min_j, max_i, max_j)
        else:
            window = self._same_frame_window(master_grid, mask, min_i, min_j, max_i, max_j)
            if window is None:
                return
        mg_min_x, mg_min_y, mg_max_x, mg_max_y = window
        _kernels.apply_keepout(
            master_grid.costmap, master_grid.origin_x, master_grid.origin_y, master_grid.resolution,
            costs, mask.origin_x, mask.origin_y, mask.resolution,
            mg_min_x, mg_min_y, mg_max_x, mg_max_y, transformed,
            float(rotation[0][0]), float(rotation[0][1]), float(rotation[0][2]), float(translation[0]),
            float(rotation[1][0]), float(rotation[1][1]), float(rotation[1][2]), float(translation[1]))

    @staticmethod
    def _same_frame_window(master_grid, mask, min_i, min_j, max_i, max_j):
        """The part of the window the mask overlaps, in master cells, or None."""
        half_cell = 0.5 * mask.resolution
        mg_min_x, mg_min_y = master_grid.world_to_map_no_bounds(mask.origin_x + half_cell,
                                                                mask.origin_y + half_cell)
        if mg_min_x >= max_i or mg_min_y >= max_j:
            return None
        mg_min_x = max(min_i, mg_min_x)
        mg_min_y = max(min_j, mg_min_y)
        mg_max_x, mg_max_y = master_grid.world_to_map_no_bounds(
            mask.origin_x + mask.size_x * mask.resolution + half_cell,
            mask.origin_y + mask.size_y * mask.resolution + half_cell)
        if mg_max_x <= min_i or mg_max_y <= min_j:
            return None
        return mg_min_x, mg_min_y, min(max_i, mg_max_x), min(max_j, mg_max_y)
