"""VoxelLayer: the obstacle layer with a 3D voxel grid behind its 2D cells (voxel_layer.cpp).

Follows costmap_2d::VoxelLayer (noetic) rule for rule:

* everything of the ObstacleLayer (sources, buffers, footprint clearing,
  combination), plus parameters in the layer's namespace: publish_voxel_map
  (False) and VoxelPlugin.cfg's enabled (True), footprint_clearing_enabled
  (True), max_obstacle_height (2.0 m, [0, 50]), origin_z (0 m, >= 0),
  z_resolution (0.2 m, [0, 50]), z_voxels (10, [0, 16]), unknown_threshold
  (15, [0, 16]), mark_threshold (0, [0, 16]) and combination_method (1,
  [0, 2]), read at start-up (clamped, as the dynamic_reconfigure server
  does) and through `reconfigure`. The unknown threshold used is
  unknown_threshold + (16 - z_voxels): a column always has 16 "unknown"
  bits, the ones above z_voxels included;
* marking: a point is dropped when higher than max_obstacle_height, not
  nearer its sensor than obstacle_range, nearer than Nav2's
  obstacle_min_range (0 by default), or outside the grid (a point below
  origin_z counts in the bottom voxel); its voxel is marked, and when the
  column then holds more than mark_threshold marked voxels the 2D cell
  becomes LETHAL and the bounds grow to the point;
* clearing: from the sensor origin (which must lie inside the 3D grid) to
  each point, stopped two cells short of it and clipped to [origin_z,
  max_obstacle_height - 0.01] and to the map's x / y extent, the voxels are
  cleared (from Nav2's raytrace_min_range on, 0 by default); a column left with at most mark_threshold marked voxels becomes
  FREE_SPACE, or NO_INFORMATION when it has more unknown voxels than the
  threshold allows;
* a rolling window moves the voxel columns with the 2D cells;
* with publish_voxel_map the grid goes out on ~<layer>/voxel_grid after
  every bounds pass, and the clipped ray ends on ~<layer>/clearing_endpoints
  while someone listens.

The per-point work runs in kernels/voxel.py, one call per observation.
"""

import numpy as np

from costmap_2d_py import cost_values
from costmap_2d_py.costmap_2d import c_int
from costmap_2d_py.kernels import voxel as _kernels
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
from costmap_2d_py.params import param_bool, param_double, param_int
from costmap_2d_py.voxel_grid import VoxelGrid

VOXEL_BITS = 16
VOXEL_GRID_TYPE = "costmap_2d_py/VoxelGrid"
CLEARING_ENDPOINTS_TYPE = "sensor_msgs/PointCloud"
_INF = float("inf")

# VoxelPlugin.cfg: name -> (kind, default, min, max)
CONFIG_FIELDS = {
    "enabled": ("bool", True, None, None),
    "footprint_clearing_enabled": ("bool", True, None, None),
    "max_obstacle_height": ("double", 2.0, 0.0, 50.0),
    "origin_z": ("double", 0.0, 0.0, _INF),
    "z_resolution": ("double", 0.2, 0.0, 50.0),
    "z_voxels": ("int", 10, 0, 16),
    "unknown_threshold": ("int", 15, 0, 16),
    "mark_threshold": ("int", 0, 0, 16),
    "combination_method": ("int", 1, 0, 2),
}


def _clamp(kind, value, low, high):
    if kind == "bool":
        return bool(value)
    value = float(value) if kind == "double" else int(value)
    if high is not None and value > high:
        value = high
    if low is not None and value < low:
        value = low
    return value


class VoxelLayer(ObstacleLayer):
    """costmap_2d::VoxelLayer.

    Attributes besides the ObstacleLayer's: voxel_grid (VoxelGrid, the
    layer's size x z_voxels), size_z, origin_z, z_resolution (metres),
    unknown_threshold (with the 16 - z_voxels added), mark_threshold,
    publish_voxel.
    """

    dynamic_reconfigure_config = "VoxelPlugin"

    def __init__(self):
        super().__init__()
        self.voxel_grid = VoxelGrid(0, 0, 0)
        self.size_z = 10
        self.origin_z = 0.0
        self.z_resolution = 0.2
        self.unknown_threshold = 15 + (VOXEL_BITS - 10)
        self.mark_threshold = 0
        self.publish_voxel = False
        self.voxel_pub = None
        self.clearing_endpoints_pub = None
        self._config = {name: spec[1] for name, spec in CONFIG_FIELDS.items()}

    # -- life cycle ----------------------------------------------------------
    def on_initialize(self):
        # The obstacle layer's start-up ends with the first reconfigure, which
        # here is VoxelPlugin's (read_reconfigure_params / reconfigure below).
        ObstacleLayer.on_initialize(self)
        self.publish_voxel = param_bool(self.host, "publish_voxel_map", False)
        if self.publish_voxel:
            self.voxel_pub = self.host.advertise("voxel_grid", VOXEL_GRID_TYPE, queue_size=1)
        self.clearing_endpoints_pub = self.host.advertise("clearing_endpoints", CLEARING_ENDPOINTS_TYPE,
                                                          queue_size=1)

    def read_reconfigure_params(self):
        """VoxelPlugin.cfg's fields from the layer's parameters, read as
        roscpp does and clamped to the cfg's ranges (the server's start-up)."""
        host = self.host
        readers = {"bool": param_bool, "double": param_double, "int": param_int}
        return {
            name: _clamp(kind, readers[kind](host, name, default), low, high)
            for name, (kind, default, low, high) in CONFIG_FIELDS.items()
        }

    def reconfigure(self, config):
        """dynamic_reconfigure (VoxelPlugin.cfg): a dict of the cfg's fields
        (missing ones keep their last value; values are clamped to the cfg's
        ranges). As the reference's reconfigureCB, it ends with match_size,
        which empties the layer's grid and voxel grid."""
        # The dynamic_reconfigure thread must not resize the grids under a
        # running update cycle, which holds the master grid's mutex.
        with self.layered_costmap.get_costmap().get_mutex(), self.get_mutex():
            self._reconfigure(config)

    def _reconfigure(self, config):
        merged = dict(self._config)
        for name, value in config.items():
            spec = CONFIG_FIELDS.get(name)
            if spec is None:
                # e.g. publish_voxel_map: the reference reads it only at start-up
                continue
            kind, _, low, high = spec
            merged[name] = _clamp(kind, value, low, high)
        self._config = merged
        self.enabled = merged["enabled"]
        self.footprint_clearing_enabled = merged["footprint_clearing_enabled"]
        self.max_obstacle_height = merged["max_obstacle_height"]
        self.size_z = merged["z_voxels"]
        self.origin_z = merged["origin_z"]
        self.z_resolution = merged["z_resolution"]
        self.unknown_threshold = merged["unknown_threshold"] + (VOXEL_BITS - self.size_z)
        self.mark_threshold = merged["mark_threshold"]
        self.combination_method = merged["combination_method"]
        self.match_size()

    def match_size(self):
        # Both grids under the layer's mutex: whoever takes it (clear_non_lethal,
        # the kernels' callers) sees them the same size.
        with self.get_mutex():
            ObstacleLayer.match_size(self)
            self.voxel_grid.resize(self.size_x, self.size_y, self.size_z)

    def reset(self):
        ObstacleLayer.reset(self)
        self.reset_maps()

    def reset_maps(self):
        """Every 2D cell to default_value and every voxel to unknown."""
        with self.get_mutex():
            ObstacleLayer.reset_maps(self)
            self.voxel_grid.reset()

    # -- geometry ------------------------------------------------------------------
    def world_to_map_3d_float(self, wx, wy, wz):
        """World metres -> fractional voxel coordinates (mx, my, mz), or None
        outside the grid (worldToMap3DFloat)."""
        mx, my, mz, ok = _kernels.world_to_map_3d_float(
            float(wx), float(wy), float(wz), self.origin_x, self.origin_y, self.origin_z, self.resolution,
            self.z_resolution, self.size_x, self.size_y, self.size_z)
        return (mx, my, mz) if ok else None

    def world_to_map_3d(self, wx, wy, wz):
        """World metres -> voxel (mx, my, mz), or None outside the grid (worldToMap3D)."""
        mx, my, mz, ok = _kernels.world_to_map_3d(
            float(wx), float(wy), float(wz), self.origin_x, self.origin_y, self.origin_z, self.resolution,
            self.z_resolution, self.size_x, self.size_y, self.size_z)
        return (int(mx), int(my), int(mz)) if ok else None

    def _voxel_data(self):
        # The kernels index the 2D map with voxel column offsets: the two
        # grids must agree (the reference asserts it after every resize).
        vg = self.voxel_grid
        if vg.size_x() != self.size_x or vg.size_y() != self.size_y:
            raise RuntimeError("VoxelLayer %s: voxel grid %d x %d does not match the layer's %d x %d"
                               % (self.name, vg.size_x(), vg.size_y(), self.size_x, self.size_y))
        return vg.get_data()

    # -- the bounds pass ------------------------------------------------------------
    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        # The obstacle layer's pass (roll, extra bounds, clear, mark, footprint)
        # with this class's update_origin / raytrace_freespace / mark_observations.
        bounds = ObstacleLayer.update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y)
        if self.enabled and self.publish_voxel:
            self.publish_voxel_grid()
        return bounds

    def mark_observations(self, observations, min_x, min_y, max_x, max_y):
        """Mark every observation's points in the voxel grid (see the module
        docstring); LETHAL where a column is marked enough. Returns the bounds."""
        with self.get_mutex():
            data = self._voxel_data()
            flat = self.get_char_map()
            for obs in observations:
                if obs.cloud.shape[0] == 0:
                    continue
                ox, oy, oz = (float(v) for v in obs.origin)
                min_x, min_y, max_x, max_y = _kernels.mark_observation(
                    data, flat, self.size_x, self.size_y, self.voxel_grid.size_z(), obs.cloud, ox, oy, oz,
                    obs.obstacle_range * obs.obstacle_range, float(self.max_obstacle_height),
                    self.origin_x, self.origin_y, float(self.origin_z), self.resolution, float(self.z_resolution),
                    int(self.mark_threshold), cost_values.LETHAL_OBSTACLE, min_x, min_y, max_x, max_y,
                    obs.obstacle_min_range * obs.obstacle_min_range)
        return min_x, min_y, max_x, max_y

    def raytrace_freespace(self, observation, min_x, min_y, max_x, max_y):
        """Clear the voxels from the observation's origin to each of its points
        and update the 2D cells of the columns crossed; returns the bounds."""
        cloud = observation.cloud
        if cloud.shape[0] == 0:
            return min_x, min_y, max_x, max_y
        ox, oy, oz = (float(v) for v in observation.origin)
        if self.world_to_map_3d_float(ox, oy, oz) is None:
            self.host.warn_throttle(
                1.0,
                "The origin for the sensor at (%.2f, %.2f, %.2f) is out of map bounds. So, the costmap cannot "
                "raytrace for it." % (ox, oy, oz),
                key="VoxelLayer.raytraceFreespace.origin")
            return min_x, min_y, max_x, max_y

        publish_clearing_points = (self.clearing_endpoints_pub is not None
                                   and self.clearing_endpoints_pub.get_num_connections() > 0)
        endpoints = np.empty((cloud.shape[0], 3), dtype=np.float64)
        with self.get_mutex():
            data = self._voxel_data()
            min_x, min_y, max_x, max_y, traced = _kernels.clear_observation(
                data, self.get_char_map(), self.size_x, self.size_y, self.voxel_grid.size_z(), cloud, ox, oy, oz,
                self.origin_x, self.origin_y, float(self.origin_z), self.resolution, float(self.z_resolution),
                self.origin_x + self.get_size_in_meters_x(), self.origin_y + self.get_size_in_meters_y(),
                float(self.max_obstacle_height), int(self.unknown_threshold), int(self.mark_threshold),
                cost_values.FREE_SPACE, cost_values.NO_INFORMATION, float(observation.raytrace_range),
                int(self.cell_distance(observation.raytrace_range)), min_x, min_y, max_x, max_y, endpoints,
                int(self.cell_distance(observation.raytrace_min_range)), float(observation.raytrace_min_range))

        if publish_clearing_points:
            self._publish_clearing_endpoints(observation, endpoints[:traced])
        return min_x, min_y, max_x, max_y

    def _publish_clearing_endpoints(self, observation, endpoints):
        # sensor_msgs/PointCloud as a plain dict; the points are float32 like Point32.
        message = {
            "header": {"frame_id": self.global_frame, "stamp": observation.stamp, "seq": 0},
            "points": endpoints.astype(np.float32),
            "channels": [],
        }
        try:
            self.clearing_endpoints_pub.publish(message)
        except (TypeError, ValueError) as error:
            # a host that cannot convert this light message must not stop the update
            self.host.warn_throttle(
                10.0, "VoxelLayer %s: cannot publish clearing_endpoints: %s" % (self.name, error),
                key=(self.name, "clearing_endpoints"))

    def voxel_grid_message(self):
        """The costmap_2d/VoxelGrid message of the current grid, as a dict:
        header {frame_id, stamp}, data (uint32 copy, size_x * size_y),
        origin {x, y, z}, resolutions {x, y, z} (metres), size_x, size_y, size_z."""
        vg = self.voxel_grid
        return {
            "header": {"frame_id": self.global_frame, "stamp": self.host.now()},
            "data": vg.get_data().copy(),
            "origin": {"x": self.origin_x, "y": self.origin_y, "z": float(self.origin_z)},
            "resolutions": {"x": self.resolution, "y": self.resolution, "z": float(self.z_resolution)},
            "size_x": vg.size_x(),
            "size_y": vg.size_y(),
            "size_z": vg.size_z(),
        }

    def publish_voxel_grid(self):
        if self.voxel_pub is not None:
            self.voxel_pub.publish(self.voxel_grid_message())

    # -- rolling window ---------------------------------------------------------------
    def update_origin(self, new_origin_x, new_origin_y):
        """Move the origin by whole cells, keeping the 2D costs and voxel columns
        that stay on the grid; the rest become default_value / unknown.

        The shift is (int)((new - old) / resolution) cells per axis and the
        new origin old + shift * resolution, as in the reference.
        """
        with np.errstate(divide="ignore", invalid="ignore"):
            cell_ox = c_int(float(np.divide(np.float64(new_origin_x - self.origin_x), self.resolution)))
            cell_oy = c_int(float(np.divide(np.float64(new_origin_y - self.origin_y), self.resolution)))
        new_grid_ox = self.origin_x + cell_ox * self.resolution
        new_grid_oy = self.origin_y + cell_oy * self.resolution

        size_x, size_y = self.size_x, self.size_y
        lower_left_x = min(max(cell_ox, 0), size_x)
        lower_left_y = min(max(cell_oy, 0), size_y)
        upper_right_x = min(max(cell_ox + size_x, 0), size_x)
        upper_right_y = min(max(cell_oy + size_y, 0), size_y)
        cell_size_x = upper_right_x - lower_left_x
        cell_size_y = upper_right_y - lower_left_y

        with self.get_mutex():
            voxels = self._voxel_data().reshape(size_y, size_x)
            kept = (slice(lower_left_y, lower_left_y + cell_size_y), slice(lower_left_x, lower_left_x + cell_size_x))
            local_map = self.costmap[kept].copy()
            local_voxel_map = voxels[kept].copy()

            self.reset_maps()
            self.origin_x = new_grid_ox
            self.origin_y = new_grid_oy

            start_x = lower_left_x - cell_ox
            start_y = lower_left_y - cell_oy
            moved = (slice(start_y, start_y + cell_size_y), slice(start_x, start_x + cell_size_x))
            if cell_size_x > 0 and cell_size_y > 0:
                self.costmap[moved] = local_map
                voxels[moved] = local_voxel_map

    # -- clearing a window ------------------------------------------------------------
    def clear_non_lethal(self, wx, wy, w_size_x, w_size_y, clear_no_info):
        """In the w_size_x x w_size_y metre window centred on (wx, wy), make
        every cell that is not LETHAL (and, unless clear_no_info, not
        NO_INFORMATION) FREE_SPACE with an empty voxel column. The window is
        found and cleared under the layer's mutex, in one geometry."""
        with self.get_mutex():
            if self.world_to_map(wx, wy) is None:
                return
            start_x = wx - w_size_x / 2
            start_y = wy - w_size_y / 2
            end_x = start_x + w_size_x
            end_y = start_y + w_size_y
            start_x = max(self.origin_x, start_x)
            start_y = max(self.origin_y, start_y)
            end_x = min(self.origin_x + self.get_size_in_meters_x(), end_x)
            end_y = min(self.origin_y + self.get_size_in_meters_y(), end_y)
            start = self.world_to_map(start_x, start_y)
            end = self.world_to_map(end_x, end_y)
            if start is None or end is None:
                return
            (map_sx, map_sy), (map_ex, map_ey) = start, end
            window = (slice(map_sy, map_ey + 1), slice(map_sx, map_ex + 1))
            cells = self.costmap[window]
            columns = self._voxel_data().reshape(self.size_y, self.size_x)[window]
            clear = cells != cost_values.LETHAL_OBSTACLE
            if not clear_no_info:
                clear &= cells != cost_values.NO_INFORMATION
            cells[clear] = cost_values.FREE_SPACE
            columns[clear] = 0
