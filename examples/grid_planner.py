#!/usr/bin/python3
"""A small global planner and path follower on a Costmap2D: A* over the costs (numba), pure pursuit, no ROS.

    /usr/bin/python3 examples/grid_planner.py

examples/navigate.py drives the demo robot with it. Run as a script it
plans offline on the demo's floor map (maps/demo_floor.yaml through a
static layer and an inflation layer with the demo's parameters, the
demo's global costmap without its sensors) from the demo's start through
its goals, and prints each path.

The planner (`plan`) is A* over the 8-connected cells: a step into a cell
costs its length in cells times (neutral_cost + cost_factor * cost), as
navfn and global_planner weigh costs, and cells at `wall_cost` or above are
walls (NO_INFORMATION costs `unknown_cost`, or is a wall when that is
negative). The default wall_cost, INSCRIBED_INFLATED_OBSTACLE, keeps a round
robot clear; for any other shape `circumscribed_cost` gives the cost at the
footprint's circumscribed radius, so that the robot may turn anywhere on the
path. The heuristic, neutral_cost per cell of straight-line distance, never
overestimates, so the path is a cheapest one. A robot standing on a wall
cell that is not lethal (stopped close to something) may leave through such
cells within `escape_cells` of its start.
"""

import heapq
import math
import os
import sys

import numba
import numpy as np

from costmap_2d_py import cost_values

NEUTRAL_COST = 50.0
COST_FACTOR = 0.8
_SQRT2 = math.sqrt(2.0)


@numba.njit(cache=True, nogil=True)
def _astar(costs, start, goal, neutral_cost, cost_factor, unknown_cost, wall_cost, escape_cells):
    """Flat cell indices from start to goal (both included), or an empty array when there is no path."""
    size_y, size_x = costs.shape
    count = size_x * size_y
    best = np.full(count, np.inf)
    parent = np.full(count, -1, dtype=np.int64)
    closed = np.zeros(count, dtype=np.bool_)
    start_x, start_y = start % size_x, start // size_x
    goal_x, goal_y = goal % size_x, goal // size_x
    best[start] = 0.0
    heap = [(0.0, np.int64(start))]
    while len(heap) > 0:
        _, cell = heapq.heappop(heap)
        if closed[cell]:
            continue
        closed[cell] = True
        if cell == goal:
            break
        cx, cy = cell % size_x, cell // size_x
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nx, ny = cx + dx, cy + dy
                if (dx == 0 and dy == 0) or nx < 0 or ny < 0 or nx >= size_x or ny >= size_y:
                    continue
                neighbour = ny * size_x + nx
                if closed[neighbour]:
                    continue
                cost = np.float64(costs[ny, nx])
                if cost == cost_values.NO_INFORMATION:
                    if unknown_cost < 0.0:
                        continue
                    cost = unknown_cost
                elif cost >= wall_cost:
                    near_start = max(abs(nx - start_x), abs(ny - start_y)) <= escape_cells
                    if not (near_start and cost < cost_values.LETHAL_OBSTACLE):
                        continue
                    cost = min(cost, np.float64(cost_values.MAX_NON_OBSTACLE))
                step = 1.0 if dx == 0 or dy == 0 else _SQRT2
                total = best[cell] + step * (neutral_cost + cost_factor * cost)
                if total < best[neighbour]:
                    best[neighbour] = total
                    parent[neighbour] = cell
                    remaining = neutral_cost * math.hypot(nx - goal_x, ny - goal_y)
                    heapq.heappush(heap, (total + remaining, np.int64(neighbour)))
    if not closed[goal]:
        return np.zeros(0, dtype=np.int64)
    length = 1
    cell = goal
    while cell != start:
        cell = parent[cell]
        length += 1
    path = np.empty(length, dtype=np.int64)
    cell = goal
    for k in range(length - 1, -1, -1):
        path[k] = cell
        cell = parent[cell]
    return path


def plan(costmap, start, goal, neutral_cost=NEUTRAL_COST, cost_factor=COST_FACTOR, unknown_cost=200.0,
         wall_cost=cost_values.INSCRIBED_INFLATED_OBSTACLE, escape_cells=6):
    """A cheapest path on `costmap` (a Costmap2D) from start (x, y) to goal (x, y), metres.

    Returns an (N, 2) float64 array of cell centres from the start's cell
    to the goal's, or None when either lies off the grid, the goal's cell
    is a wall, or nothing connects them.
    """
    start_cell = costmap.world_to_map(*start)
    goal_cell = costmap.world_to_map(*goal)
    if start_cell is None or goal_cell is None:
        return None
    goal_cost = costmap.get_cost(*goal_cell)
    if wall_cost <= goal_cost < cost_values.NO_INFORMATION:
        return None
    cells = _astar(np.ascontiguousarray(costmap.costmap), costmap.get_index(*start_cell),
                   costmap.get_index(*goal_cell), float(neutral_cost), float(cost_factor), float(unknown_cost),
                   float(wall_cost), int(escape_cells))
    if cells.size == 0:
        return None
    mx, my = cells % costmap.size_x, cells // costmap.size_x
    return np.stack(costmap.map_to_world_array(mx, my), axis=1)


def circumscribed_cost(footprint, cost_scaling_factor):
    """The inflation layer's cost at the footprint's circumscribed radius
    (252 exp(-factor (circumscribed - inscribed)), truncated): a path whose
    cells all cost less keeps every part of the footprint, turned any way,
    off lethal cells."""
    from costmap_2d_py.footprint import calculate_min_and_max_distances

    inscribed, circumscribed = calculate_min_and_max_distances(footprint)
    return int(cost_values.MAX_NON_OBSTACLE * math.exp(-float(cost_scaling_factor) * (circumscribed - inscribed)))


def path_length(path):
    """Length of a polyline (N, 2), metres."""
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


def overlay_costs(target, source, source_to_target):
    """Raise `target`'s costs (a Costmap2D, written) to `source`'s where the grids overlap.

    source_to_target: (x, y, yaw) of the source grid's frame in the
    target's. Each source cell centre lands in one target cell, which keeps
    the higher of the two costs (a local costmap's fresh obstacles onto a
    copy of the global one, for replanning).
    """
    ox, oy, yaw = source_to_target
    mx, my = np.meshgrid(np.arange(source.size_x), np.arange(source.size_y))
    sx, sy = source.map_to_world_array(mx.ravel(), my.ravel())
    c, s = math.cos(yaw), math.sin(yaw)
    tx, ty, valid = target.world_to_map_array(ox + c * sx - s * sy, oy + s * sx + c * sy)
    flat = target.get_char_map()
    np.maximum.at(flat, ty[valid].astype(np.int64) * target.size_x + tx[valid], source.costmap.ravel()[valid])


class PathFollower:
    """Pure pursuit along an open path ((N, 2) metres) to its last point.

    command(x, y, yaw) gives (v, w), m/s and rad/s: towards the path point
    `lookahead` metres beyond the robot's progress, turning in place first
    when that point is more than `turn_in_place` radians off the heading,
    slowing down over the last metre; (0, 0) once within `goal_tolerance`
    of the end.
    """

    def __init__(self, path, speed=0.45, lookahead=0.6, max_angular_speed=1.0, goal_tolerance=0.2,
                 turn_in_place=0.8):
        self.path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        seg = np.diff(self.path, axis=0)
        self.cumulative = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
        self.total_length = float(self.cumulative[-1])
        self.speed, self.lookahead = float(speed), float(lookahead)
        self.max_angular_speed, self.goal_tolerance = float(max_angular_speed), float(goal_tolerance)
        self.turn_in_place = float(turn_in_place)
        self.progress = 0.0

    def point_at(self, s):
        s = min(max(s, 0.0), self.total_length)
        return np.array([np.interp(s, self.cumulative, self.path[:, 0]), np.interp(s, self.cumulative, self.path[:, 1])])

    def _update_progress(self, x, y):
        # the nearest path point within a short window ahead of the last progress
        window = (self.cumulative >= self.progress - 0.1) & (self.cumulative <= self.progress + 1.5)
        if window.any():
            d = np.hypot(self.path[:, 0] - x, self.path[:, 1] - y)
            d[~window] = np.inf
            self.progress = max(self.progress, float(self.cumulative[int(np.argmin(d))]))

    def reached(self, x, y):
        end = self.path[-1]
        return math.hypot(end[0] - x, end[1] - y) <= self.goal_tolerance

    def command(self, x, y, yaw):
        if self.reached(x, y):
            return 0.0, 0.0
        self._update_progress(x, y)
        tx, ty = self.point_at(self.progress + self.lookahead)
        alpha = math.atan2(ty - y, tx - x) - yaw
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        if abs(alpha) > self.turn_in_place:
            return 0.0, math.copysign(self.max_angular_speed, alpha)
        to_goal = math.hypot(self.path[-1][0] - x, self.path[-1][1] - y)
        v = min(self.speed * max(0.2, math.cos(alpha)), max(0.1, self.speed * to_goal))
        w = 2.0 * v * math.sin(alpha) / max(math.hypot(tx - x, ty - y), 1e-6)
        return v, max(-self.max_angular_speed, min(self.max_angular_speed, w))

    def poses_ahead(self, distance, step=0.1):
        """(K, 3) poses (x, y, heading along the path) from the progress point up to `distance` metres on."""
        s = np.arange(self.progress, min(self.progress + distance, self.total_length) + 1e-9, step)
        points = np.array([self.point_at(v) for v in s])
        after = np.array([self.point_at(v + 0.05) for v in s])
        before = np.array([self.point_at(v - 0.05) for v in s])
        heading = np.arctan2(after[:, 1] - before[:, 1], after[:, 0] - before[:, 0])
        return np.column_stack([points, heading])


# --------------------------------------------------------------------------
# Offline: the demo's goals on the demo floor

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEMO_START = (-8.0, 0.0)


def demo_global_costmap():
    """The demo's global costmap from its map alone: static + inflation, the demo's footprint and parameters."""
    import yaml

    from costmap_2d_py.host import InMemoryHost
    from costmap_2d_py.layered_costmap import LayeredCostmap
    from costmap_2d_py.layers.inflation_layer import InflationLayer
    from costmap_2d_py.layers.static_layer import StaticLayer
    from costmap_2d_py.map_io import load_map
    from costmap_2d_py.footprint import pad_footprint

    with open(os.path.join(REPO, "config", "demo", "costmap_common_params.yaml")) as f:
        common = yaml.safe_load(f)
    params = {"n": {"c": {"inflation_layer": common["inflation_layer"],
                          "static_layer": {"map_topic": "/map", "subscribe_to_updates": False}}}}
    host = InMemoryHost("/", params=params)
    layered = LayeredCostmap("map", rolling_window=False, track_unknown=True)
    for name, layer in (("static_layer", StaticLayer()), ("inflation_layer", InflationLayer())):
        layered.add_plugin(layer)
        layer.initialize(layered, "c/" + name, host.child("/n/c/" + name), host)
    layered.set_footprint(pad_footprint(common["footprint"], common["footprint_padding"]))
    grid = load_map(os.path.join(REPO, "maps", "demo_floor.yaml"))
    from types import SimpleNamespace as Msg

    origin = Msg(position=Msg(x=grid.origin_x, y=grid.origin_y, z=0.0), orientation=Msg(x=0.0, y=0.0, z=0.0, w=1.0))
    height, width = np.asarray(grid.data).shape
    host.publish("/map", Msg(header=Msg(frame_id="map", stamp=0.0), data=np.asarray(grid.data).ravel(),
                             info=Msg(width=width, height=height, resolution=grid.resolution, origin=origin)),
                 latch=True)
    layered.update_map(DEMO_START[0], DEMO_START[1], 0.0)
    return layered.get_costmap()


def main():
    import yaml

    with open(os.path.join(REPO, "config", "demo", "navigate.yaml")) as f:
        goals = yaml.safe_load(f)["goals"]
    costmap = demo_global_costmap()
    with open(os.path.join(REPO, "config", "demo", "costmap_common_params.yaml")) as f:
        common = yaml.safe_load(f)
    from costmap_2d_py.footprint import pad_footprint

    wall_cost = circumscribed_cost(pad_footprint(common["footprint"], common["footprint_padding"]),
                                   common["inflation_layer"]["cost_scaling_factor"])
    print("walls from cost %d (the demo footprint's circumscribed radius)" % wall_cost)
    here = DEMO_START
    for i, goal in enumerate(goals, 1):
        path = plan(costmap, here, goal, wall_cost=wall_cost)
        if path is None:
            print("goal %d (%g, %g): no path" % (i, goal[0], goal[1]))
            return 1
        mx, my, _ = costmap.world_to_map_array(path[:, 0], path[:, 1])
        print("goal %d (%g, %g): %d cells, %.2f m, highest cost %d"
              % (i, goal[0], goal[1], len(path), path_length(path), int(costmap.costmap[my, mx].max())))
        here = goal
    return 0


if __name__ == "__main__":
    # Run the module under its own name, as navigate.py and the tests import
    # it: numba's on-disk cache records the module a kernel was compiled in,
    # and an entry written from "__main__" does not load elsewhere.
    import grid_planner  # noqa: E402  (this file, beside the script)

    sys.exit(grid_planner.main())
