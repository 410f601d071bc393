"""Tests of collision.py (FootprintCollisionChecker) and kernels/collision.py.

The first group asserts the numbers of Nav2's own test
(nav2_costmap_2d/test/unit/footprint_collision_checker_test.cpp) on the same
grids. The rest compare the kernels with a plain-Python transcription of
Nav2's loops (nav2_util::LineIterator, lineCost, footprintCost) on random
grids, lines and polygons.
"""

import math

import numpy as np
import pytest

from costmap_2d_py import cost_values
from costmap_2d_py.collision import CollisionCheckerException, FootprintCollisionChecker
from costmap_2d_py.costmap_2d import Costmap2D

LETHAL = cost_values.LETHAL_OBSTACLE
UNKNOWN = cost_values.NO_INFORMATION


def square(half):
    """Nav2's makeSquare: (-h, -h), (-h, h), (h, h), (h, -h)."""
    return np.array([[-half, -half], [-half, half], [half, half], [half, -half]])


SQUARE_1 = np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])


# --------------------------------------------------------------------------
# Nav2's test cases


def test_basic():
    checker = FootprintCollisionChecker(Costmap2D(100, 100, 0.1, 0.0, 0.0, 0))
    diamond = np.array([[-0.5, 0.0], [0.0, 0.5], [0.5, 0.0], [0.0, -0.5]])
    assert checker.footprint_cost_at_pose(5.0, 5.0, 0.0, diamond) == 0.0


def test_point_cost():
    checker = FootprintCollisionChecker(Costmap2D(100, 100, 0.1, 0.0, 0.0, 0))
    assert checker.point_cost(50, 50) == 0.0


def test_world_to_map():
    costmap = Costmap2D(100, 100, 0.1, 0.0, 0.0, 0)
    checker = FootprintCollisionChecker(costmap)
    assert checker.point_cost(*checker.world_to_map(1.0, 1.0)) == 0.0
    costmap.set_cost(50, 50, 200)
    assert checker.world_to_map(5.0, 5.0) == (50, 50)
    assert checker.point_cost(*checker.world_to_map(5.0, 5.0)) == 200.0


def test_footprint_at_pose_with_movement():
    costmap = Costmap2D(100, 100, 0.1, 0.0, 0.0, LETHAL)
    costmap.costmap[40:61, 40:61] = 0
    checker = FootprintCollisionChecker(costmap)
    assert checker.footprint_cost_at_pose(5.0, 5.0, 0.0, SQUARE_1) == 0.0
    assert checker.footprint_cost_at_pose(5.0, 4.9, 0.0, SQUARE_1) == 254.0
    assert checker.footprint_cost_at_pose(5.0, 5.2, 0.0, SQUARE_1) == 254.0


def test_point_and_line_cost():
    costmap = Costmap2D(100, 100, 0.1, 0.0, 0.0, 0)
    costmap.set_cost(62, 50, LETHAL)
    costmap.set_cost(39, 60, LETHAL)
    checker = FootprintCollisionChecker(costmap)
    assert checker.footprint_cost_at_pose(5.0, 5.0, 0.0, SQUARE_1) == 0.0
    assert checker.footprint_cost_at_pose(4.9, 5.0, 0.0, SQUARE_1) == 254.0
    assert checker.footprint_cost_at_pose(5.2, 5.0, 0.0, SQUARE_1) == 254.0


def test_unknown_is_valid_does_not_hide_lethal():
    costmap = Costmap2D(100, 100, 0.1, 0.0, 0.0, 0)
    costmap.costmap[48:53, 44:46] = UNKNOWN  # rows j 48..52, columns i 44, 45: the left edge
    costmap.costmap[54:57, 48:53] = LETHAL  # rows 54..56, columns 48..52: the top edge
    assert FootprintCollisionChecker(costmap).footprint_cost_at_pose(5.0, 5.0, 0.0, square(0.5)) == 255.0
    checker = FootprintCollisionChecker(costmap, unknown_is_valid=True)
    assert checker.footprint_cost_at_pose(5.0, 5.0, 0.0, square(0.5)) == 254.0


def test_unknown_is_valid_ignores_unknown_only_footprint():
    costmap = Costmap2D(100, 100, 0.1, 0.0, 0.0, UNKNOWN)
    assert FootprintCollisionChecker(costmap).footprint_cost_at_pose(5.0, 5.0, 0.0, square(0.5)) == 255.0
    checker = FootprintCollisionChecker(costmap, unknown_is_valid=True)
    assert checker.footprint_cost_at_pose(5.0, 5.0, 0.0, square(0.5)) == 0.0


# --------------------------------------------------------------------------
# Out of the grid, bad input


def test_a_vertex_off_the_grid_is_lethal():
    costmap = Costmap2D(20, 20, 0.1, 1.0, 2.0, 0)
    checker = FootprintCollisionChecker(costmap)
    inside = np.array([[1.05, 2.05], [2.95, 2.05], [2.95, 3.95]])
    assert checker.footprint_cost(inside) == 0.0
    for off in ([0.99, 2.05], [3.0, 2.05], [1.05, 1.99], [1.05, 4.0]):
        assert checker.footprint_cost(np.vstack([inside, [off]])) == 254.0
    # off the grid even where the only earlier edge is unknown: lethal, not 255
    costmap.costmap[:, :] = UNKNOWN
    assert checker.footprint_cost(np.vstack([inside, [[5.0, 5.0]]])) == 254.0
    assert checker.footprint_cost(inside) == 255.0


def test_bad_arguments():
    checker = FootprintCollisionChecker()
    with pytest.raises(CollisionCheckerException):
        checker.point_cost(0, 0)
    checker.set_costmap(Costmap2D(10, 5, 0.1, 0.0, 0.0, 0))
    with pytest.raises(ValueError):
        checker.footprint_cost(np.zeros((0, 2)))
    with pytest.raises(ValueError):
        checker.line_cost(0, 10, 0, 0)  # x1 = 10 is off a 10-wide grid
    with pytest.raises(ValueError):
        checker.point_cost(0, 5)
    with pytest.raises(ValueError):
        checker.point_cost(-1, 0)
    assert checker.world_to_map(1.0, 0.2) is None


def test_a_single_point_is_its_cell():
    costmap = Costmap2D(10, 10, 0.5, 0.0, 0.0, 0)
    costmap.set_cost(3, 4, 77)
    checker = FootprintCollisionChecker(costmap)
    assert checker.footprint_cost(np.array([[1.6, 2.2]])) == 77.0
    assert checker.footprint_cost(np.array([[0.1, 0.1]])) == 0.0


# --------------------------------------------------------------------------
# Against a transcription of Nav2's loops


def line_iterator(x0, y0, x1, y1):
    """nav2_util::LineIterator, step for step: the cells from (x0, y0) to (x1, y1)."""
    deltax, deltay = abs(x1 - x0), abs(y1 - y0)
    xinc1 = xinc2 = 1 if x1 >= x0 else -1
    yinc1 = yinc2 = 1 if y1 >= y0 else -1
    if deltax >= deltay:
        xinc1, yinc2 = 0, 0
        den, num, numadd, numpixels = deltax, deltax // 2, deltay, deltax
    else:
        xinc2, yinc1 = 0, 0
        den, num, numadd, numpixels = deltay, deltay // 2, deltax, deltay
    x, y, cells = x0, y0, []
    for _ in range(numpixels + 1):
        cells.append((x, y))
        num += numadd
        if num >= den:
            num -= den
            x += xinc1
            y += yinc1
        x += xinc2
        y += yinc2
    return cells


def nav2_line_cost(grid, x0, x1, y0, y1, unknown_is_valid):
    line = 0.0
    for x, y in line_iterator(x0, y0, x1, y1):
        point = float(grid[y, x])
        if point == LETHAL:
            return point
        if unknown_is_valid and point == UNKNOWN:
            continue
        line = max(line, point)
    return line


def nav2_footprint_cost(costmap, points, unknown_is_valid):
    def to_map(wx, wy):
        if wx < costmap.origin_x or wy < costmap.origin_y:
            return None
        mx, my = int((wx - costmap.origin_x) / costmap.resolution), int((wy - costmap.origin_y) / costmap.resolution)
        return (mx, my) if mx < costmap.size_x and my < costmap.size_y else None

    first = to_map(*points[0])
    if first is None:
        return float(LETHAL)
    x0, y0 = first
    cost = 0.0
    for i in range(len(points) - 1):
        nxt = to_map(*points[i + 1])
        if nxt is None:
            return float(LETHAL)
        cost = max(nav2_line_cost(costmap.costmap, x0, nxt[0], y0, nxt[1], unknown_is_valid), cost)
        x0, y0 = nxt
        if cost == LETHAL:
            return cost
    return max(nav2_line_cost(costmap.costmap, first[0], x0, first[1], y0, unknown_is_valid), cost)


def test_lines_visit_the_line_iterator_cells():
    rng = np.random.default_rng(11)
    costmap = Costmap2D(37, 23, 0.1, 0.0, 0.0, 0)
    for _ in range(400):
        x0, x1 = (int(v) for v in rng.integers(0, 37, 2))
        y0, y1 = (int(v) for v in rng.integers(0, 23, 2))
        assert [tuple(c) for c in costmap.raytrace_line(x0, y0, x1, y1).tolist()] == line_iterator(x0, y0, x1, y1)


def test_line_cost_matches_nav2():
    rng = np.random.default_rng(12)
    costmap = Costmap2D(41, 29, 0.05, -1.0, 0.5, 0)
    for trial in range(300):
        values = np.array([0, 1, 100, 252, 253, LETHAL, UNKNOWN], dtype=np.uint8)
        weights = [0.5, 0.1, 0.1, 0.1, 0.1, 0.02, 0.08]
        costmap.costmap[:, :] = rng.choice(values, size=costmap.costmap.shape, p=weights)
        x0, x1 = (int(v) for v in rng.integers(0, 41, 2))
        y0, y1 = (int(v) for v in rng.integers(0, 29, 2))
        for unknown_is_valid in (False, True):
            checker = FootprintCollisionChecker(costmap, unknown_is_valid)
            assert checker.line_cost(x0, x1, y0, y1) == nav2_line_cost(costmap.costmap, x0, x1, y0, y1,
                                                                       unknown_is_valid), trial


def test_footprint_cost_matches_nav2():
    rng = np.random.default_rng(13)
    costmap = Costmap2D(60, 50, 0.1, -2.0, 1.0, 0)
    robot = np.array([[0.6, 0.3], [0.2, 0.5], [-0.6, 0.4], [-0.6, -0.4], [0.3, -0.45]])
    seen = set()
    for trial in range(500):
        values = np.array([0, 30, 128, 252, 253, LETHAL, UNKNOWN], dtype=np.uint8)
        costmap.costmap[:, :] = rng.choice(values, size=costmap.costmap.shape,
                                           p=[0.93, 0.02, 0.02, 0.01, 0.01, 0.005, 0.005])
        x, y = rng.uniform(-2.5, 4.5), rng.uniform(0.5, 6.5)  # some poses put vertices off the grid
        theta = rng.uniform(-math.pi, math.pi)
        placed = [(x + px * math.cos(theta) - py * math.sin(theta), y + px * math.sin(theta) + py * math.cos(theta))
                  for px, py in robot]
        for unknown_is_valid in (False, True):
            want = nav2_footprint_cost(costmap, placed, unknown_is_valid)
            got = FootprintCollisionChecker(costmap, unknown_is_valid).footprint_cost_at_pose(x, y, theta, robot)
            assert got == want, trial
            seen.add(want)
    assert {0.0, 253.0, 254.0, 255.0} <= seen  # the cases that matter were met


def test_read_only_grid():
    costmap = Costmap2D(10, 10, 0.1, 0.0, 0.0, 0)
    costmap.set_cost(5, 5, 99)
    costmap.costmap.flags.writeable = False
    checker = FootprintCollisionChecker(costmap)
    assert checker.footprint_cost_at_pose(0.55, 0.55, 0.0, square(0.1)) == 0.0
    assert checker.footprint_cost_at_pose(0.55, 0.55, 0.0, square(0.05)) == 99.0
    assert checker.line_cost(0, 9, 0, 9) == 99.0
