"""Footprint collision checking on any Costmap2D: Nav2's FootprintCollisionChecker, without ROS.

A footprint is an (N, 2) float array of x, y in metres (footprint.py's
convention), the polygon implicitly closed. Costs come back as floats, as
Nav2 returns doubles: 0.0 .. 255.0, the values of cost_values.

The rules are Nav2's (nav2_costmap_2d/src/footprint_collision_checker.cpp);
the kernels (kernels/collision.py) walk the lines:

- `footprint_cost(footprint)` (world frame): LETHAL_OBSTACLE when any vertex
  lies outside the grid; else the highest cost along the outline, edge by
  edge, stopping at the first lethal edge (see kernels/collision.py for why
  NO_INFORMATION can still win over a later lethal edge);
- `footprint_cost_at_pose(x, y, theta, footprint)`: the robot-frame
  footprint placed at the pose first;
- `line_cost(x0, x1, y0, y1)`: cells, Nav2's argument order (both x first);
- `point_cost(x, y)`: one cell.

With `unknown_is_valid` (Nav2's constructor flag) NO_INFORMATION cells do
not count, so they cannot mask a lethal one.

Each query reads the grid under the costmap's own mutex (`get_mutex()`),
the lock the update loop of a live Costmap2DROS writes under.
"""

import threading

import numpy as np

from costmap_2d_py import cost_values
from costmap_2d_py.footprint import as_footprint, transform_footprint
from costmap_2d_py.kernels import collision as _kernels


class CollisionCheckerException(Exception):
    """The costmap or the footprint needed for a check is not available (Nav2's name)."""


class IllegalPoseException(CollisionCheckerException):
    """A pose whose centre lies off the grid (Nav2's name)."""


def _mutex(costmap):
    get_mutex = getattr(costmap, "get_mutex", None)
    return get_mutex() if get_mutex is not None else threading.RLock()


class FootprintCollisionChecker:
    """Costs of footprints, lines and cells on a Costmap2D.

    costmap: a Costmap2D (or None, then set_costmap before a query);
    unknown_is_valid: NO_INFORMATION cells are passed over (Nav2's flag).
    """

    def __init__(self, costmap=None, unknown_is_valid=False):
        self.costmap = costmap
        self.unknown_is_valid = bool(unknown_is_valid)

    def set_costmap(self, costmap):
        self.costmap = costmap

    def get_costmap(self):
        return self.costmap

    def _grid(self):
        if self.costmap is None:
            raise CollisionCheckerException("no costmap: call set_costmap first")
        return self.costmap

    def world_to_map(self, wx, wy):
        """The cell (mx, my) holding (wx, wy) metres, or None off the grid."""
        return self._grid().world_to_map(wx, wy)

    def point_cost(self, x, y):
        """The cost of cell (x, y), as a float; ValueError off the grid."""
        costmap = self._grid()
        with _mutex(costmap):
            self._check_cells(costmap, np.array([[x, y]], dtype=np.int64))
            return float(costmap.get_cost(int(x), int(y)))

    def line_cost(self, x0, x1, y0, y1):
        """The cost of the cells from (x0, y0) to (x1, y1) (Nav2's argument order).

        Both ends must be cells of the grid (ValueError otherwise: Nav2 would
        read outside its array).
        """
        costmap = self._grid()
        with _mutex(costmap):
            self._check_cells(costmap, np.array([[x0, y0], [x1, y1]], dtype=np.int64))
            return float(_kernels.line_cost(costmap.get_char_map(), costmap.size_x, int(x0), int(y0),
                                            int(x1), int(y1), self.unknown_is_valid))

    def footprint_cost(self, footprint):
        """The cost of a footprint already in the grid's frame, (N, 2) metres, N >= 1."""
        points = as_footprint(footprint)
        if points.shape[0] == 0:
            raise ValueError("footprint_cost needs at least one point, got an empty footprint")
        costmap = self._grid()
        with _mutex(costmap):
            mx, my, valid = costmap.world_to_map_array(points[:, 0], points[:, 1])
            if not valid.all():
                return float(cost_values.LETHAL_OBSTACLE)
            cells = np.stack([mx, my], axis=1).astype(np.int64)
            return float(_kernels.polygon_outline_cost(costmap.get_char_map(), costmap.size_x, cells,
                                                       self.unknown_is_valid))

    def footprint_cost_at_pose(self, x, y, theta, footprint):
        """footprint_cost of a robot-frame footprint placed at (x, y) metres, theta radians."""
        return self.footprint_cost(transform_footprint(x, y, theta, footprint))

    @staticmethod
    def _check_cells(costmap, cells):
        inside = ((cells[:, 0] >= 0) & (cells[:, 0] < costmap.size_x)
                  & (cells[:, 1] >= 0) & (cells[:, 1] < costmap.size_y))
        if not inside.all():
            bad = cells[np.argmin(inside)]
            raise ValueError("cell (%d, %d) is outside the %d x %d grid"
                             % (bad[0], bad[1], costmap.size_x, costmap.size_y))
