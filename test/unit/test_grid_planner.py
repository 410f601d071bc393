"""Tests of examples/grid_planner.py: A* on costs, the follower, the cost overlay and the offline run.

The A* paths are compared with a plain-Python Dijkstra over the same cost
model (the cheapest total is unique even where the paths tie).
"""

import heapq
import importlib.util
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from costmap_2d_py.costmap_2d import Costmap2D

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
_spec = importlib.util.spec_from_file_location("grid_planner", os.path.join(REPO, "examples", "grid_planner.py"))
grid_planner = importlib.util.module_from_spec(_spec)
# Registered under its name before it runs, as `import grid_planner` does: numba's
# cache entries name the module their kernels came from ("<dynamic>" otherwise,
# which the example run and navigate.py cannot load).
sys.modules["grid_planner"] = grid_planner
_spec.loader.exec_module(grid_planner)


def step_cost(cost, diagonal, unknown_cost=200.0):
    cost = unknown_cost if cost == 255 else cost
    return (math.sqrt(2.0) if diagonal else 1.0) * (grid_planner.NEUTRAL_COST + grid_planner.COST_FACTOR * cost)


def dijkstra(costs, start, goal):
    """Cheapest total from start to goal (cells (x, y)) with the planner's cost model (no escape), or None."""
    size_y, size_x = costs.shape
    best = {start: 0.0}
    heap = [(0.0, start)]
    done = set()
    while heap:
        total, (x, y) = heapq.heappop(heap)
        if (x, y) in done:
            continue
        done.add((x, y))
        if (x, y) == goal:
            return total
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx, dy) == (0, 0) or not (0 <= nx < size_x and 0 <= ny < size_y):
                    continue
                c = int(costs[ny, nx])
                if 253 <= c <= 254:
                    continue
                new = total + step_cost(c, dx != 0 and dy != 0)
                if new < best.get((nx, ny), math.inf):
                    best[(nx, ny)] = new
                    heapq.heappush(heap, (new, (nx, ny)))
    return None


def path_total(costmap, path):
    mx, my, valid = costmap.world_to_map_array(path[:, 0], path[:, 1])
    assert valid.all()
    steps = np.abs(np.diff(mx)) + np.abs(np.diff(my))
    assert ((np.abs(np.diff(mx)) <= 1) & (np.abs(np.diff(my)) <= 1) & (steps > 0)).all(), "not 8-connected"
    return sum(step_cost(int(costmap.costmap[y, x]), s == 2) for x, y, s in zip(mx[1:], my[1:], steps))


def test_paths_are_cheapest():
    rng = np.random.default_rng(3)
    found = 0
    for trial in range(40):
        costmap = Costmap2D(30, 20, 0.1, -1.0, 0.5, 0)
        costmap.costmap[:, :] = rng.choice(np.array([0, 0, 0, 40, 120, 252, 253, 254, 255], np.uint8), size=(20, 30))
        start, goal = (0, 0), (29, 19)
        costmap.costmap[0, 0] = costmap.costmap[19, 29] = 0
        path = grid_planner.plan(costmap, costmap.map_to_world(*start), costmap.map_to_world(*goal), escape_cells=0)
        want = dijkstra(costmap.costmap, start, goal)
        if want is None:
            assert path is None, trial
            continue
        found += 1
        assert tuple(costmap.world_to_map(*path[0])) == start and tuple(costmap.world_to_map(*path[-1])) == goal
        assert path_total(costmap, path) == pytest.approx(want, rel=1e-12), trial
    assert found >= 10


def test_walls_unknown_and_the_escape_from_an_inscribed_start():
    costmap = Costmap2D(20, 10, 0.5, 0.0, 0.0, 0)
    costmap.costmap[:, 10] = 254
    assert grid_planner.plan(costmap, (1.0, 1.0), (9.0, 1.0)) is None
    costmap.costmap[5, 10] = 255
    through = grid_planner.plan(costmap, (1.0, 1.0), (9.0, 1.0))
    assert through is not None and (5, 10) in {costmap.world_to_map(*p)[::-1] for p in through}
    assert grid_planner.plan(costmap, (1.0, 1.0), (9.0, 1.0), unknown_cost=-1.0) is None
    # the robot stopped inside an inscribed ring: it may leave through it, nobody else may pass
    costmap = Costmap2D(20, 20, 0.1, 0.0, 0.0, 0)
    costmap.costmap[8:13, 8:13] = 253
    assert grid_planner.plan(costmap, (1.05, 1.05), (1.85, 1.85)) is not None
    assert grid_planner.plan(costmap, (1.05, 1.05), (1.85, 1.85), escape_cells=0) is None
    assert grid_planner.plan(costmap, (0.15, 1.05), (1.95, 1.05), escape_cells=0) is not None  # around it
    assert grid_planner.plan(costmap, (0.15, 1.05), (1.05, 1.05)) is None  # goal inscribed
    assert grid_planner.plan(costmap, (-0.1, 1.0), (1.0, 1.0)) is None  # start off the grid


def test_wall_cost_and_the_circumscribed_cost():
    costmap = Costmap2D(30, 11, 0.1, 0.0, 0.0, 0)
    costmap.costmap[4:7, 10:20] = 180  # a block of high cost across the middle, open above and below
    around = grid_planner.plan(costmap, (0.55, 0.55), (2.95, 0.55), wall_cost=180)
    assert max(costmap.get_cost(*costmap.world_to_map(*p)) for p in around) == 0
    costmap.costmap[:, 10:20] = 180  # no way around: walls from 180 close it, 181 does not
    assert grid_planner.plan(costmap, (0.55, 0.55), (2.95, 0.55), wall_cost=180) is None
    assert grid_planner.plan(costmap, (0.55, 0.55), (2.95, 0.55), wall_cost=181) is not None
    # a robot standing in the band may cross it within escape_cells (7 columns to go from column 12)
    assert grid_planner.plan(costmap, (1.25, 0.55), (2.95, 0.55), wall_cost=180, escape_cells=6) is None
    assert grid_planner.plan(costmap, (1.25, 0.55), (2.95, 0.55), wall_cost=180, escape_cells=7) is not None
    square = [[0.3, 0.3], [0.3, -0.3], [-0.3, -0.3], [-0.3, 0.3]]
    assert grid_planner.circumscribed_cost(square, 2.0) == int(252 * math.exp(-2.0 * (0.3 * math.sqrt(2) - 0.3)))


def test_the_follower_drives_a_unicycle_to_the_end():
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    dense = np.concatenate([np.linspace(path[i], path[i + 1], 21)[:-1] for i in range(2)] + [path[-1:]])
    follower = grid_planner.PathFollower(dense, speed=0.5, goal_tolerance=0.1)
    x, y, yaw, dt, worst = 0.0, 0.0, math.pi, 0.05, 0.0  # facing away: it turns in place first
    for _ in range(1000):
        v, w = follower.command(x, y, yaw)
        if (v, w) == (0.0, 0.0):
            break
        x, y, yaw = x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw + w * dt
        worst = max(worst, min(abs(y) if x < 2.0 else abs(x - 2.0), math.hypot(x - 2.0, y)))
    assert follower.reached(x, y) and math.hypot(x - 2.0, y - 2.0) <= 0.1
    assert worst < 0.35  # it stays near the path
    ahead = grid_planner.PathFollower(dense).poses_ahead(1.0, step=0.25)
    assert np.allclose(ahead[:, 0], [0.0, 0.25, 0.5, 0.75, 1.0]) and np.allclose(ahead[:, 1:], 0.0)


def test_overlay_keeps_the_higher_cost_through_the_transform():
    target = Costmap2D(40, 40, 0.1, 0.0, 0.0, 10)
    source = Costmap2D(10, 10, 0.1, 0.0, 0.0, 5)
    source.set_cost(2, 0, 254)  # centre (0.25, 0.05) in the source frame
    grid_planner.overlay_costs(target, source, (2.0, 1.0, math.pi / 2))
    # rotated by 90 degrees and moved: (0.25, 0.05) -> (2.0 - 0.05, 1.0 + 0.25)
    assert target.get_cost(*target.world_to_map(1.95, 1.25)) == 254
    assert int((target.costmap == 254).sum()) == 1 and int((target.costmap == 10).sum()) == 1599


def test_offline_run_plans_every_demo_goal():
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "src"))
    result = subprocess.run(["/usr/bin/python3", "examples/grid_planner.py"], cwd=REPO, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    lines = result.stdout.splitlines()
    # 0.26 x 0.21 m after padding: circumscribed 0.3342 m, inscribed 0.21 m, cost_scaling_factor 3
    wall = int(252 * math.exp(-3.0 * (math.hypot(0.26, 0.21) - 0.21)))
    assert lines[0] == "walls from cost %d (the demo footprint's circumscribed radius)" % wall == lines[0]
    assert wall == 173
    goals = lines[1:]
    assert len(goals) == 3 and all("no path" not in line for line in goals)
    assert all(int(line.rsplit(" ", 1)[1]) < wall for line in goals)  # the footprint clear, turned any way
