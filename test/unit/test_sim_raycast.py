"""Tests of costmap_2d_py.sim.raycast (through SimWorld.raycast and directly): rays against known walls,
floors and column tops."""

import math

import numpy as np
import pytest

from costmap_2d_py.sim import raycast as sim_kernels
from costmap_2d_py.sim import world as sim

RES = 0.05


def walled_world(wall_ix=30, height=2.0, size=(40, 40)):
    """A 2 m x 2 m world (origin 0, 0.05 m cells) with one wall column x = wall_ix."""
    heights = np.zeros(size, dtype=np.float32)
    heights[:, wall_ix] = height
    return sim.SimWorld(heights, RES, 0.0, 0.0)


def unit(*v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def test_beam_against_a_known_wall():
    world = walled_world()  # the wall's face is at x = 30 * 0.05 = 1.5
    ranges = world.raycast((0.5, 1.0, 0.25), [unit(1, 0, 0), unit(-1, 0, 0), unit(0, 1, 0)], 8.0)
    assert ranges[0] == pytest.approx(1.0, abs=1e-12)
    assert math.isinf(ranges[1]) and math.isinf(ranges[2])  # off the grid: nothing is hit


def test_beam_at_45_degrees_and_from_a_cell_corner():
    world = walled_world()
    ranges = world.raycast((0.5, 0.5, 0.25), [unit(1, 1, 0), unit(1, -1, 0)], 8.0)
    assert ranges[0] == pytest.approx(math.sqrt(2.0), abs=1e-9)
    assert math.isinf(ranges[1])  # leaves the grid at y = 0 before reaching the wall
    # the beam's origin on a cell boundary, heading into the wall
    ranges = world.raycast((1.45, 1.0, 0.25), [unit(1, 0, 0)], 8.0)
    assert ranges[0] == pytest.approx(0.05, abs=1e-12)


def test_max_range_gives_inf():
    world = walled_world()
    ranges = world.raycast((0.5, 1.0, 0.25), [unit(1, 0, 0)], 0.99)
    assert math.isinf(ranges[0])
    ranges = world.raycast((0.5, 1.0, 0.25), [unit(1, 0, 0)], 1.0 + 1e-9)
    assert ranges[0] == pytest.approx(1.0)


def test_rays_hit_the_floor_and_pass_over_low_walls():
    world = walled_world(height=0.1)
    # level at 0.25 m: over the 0.1 m wall, then off the grid
    assert math.isinf(world.raycast((0.5, 1.0, 0.25), [unit(1, 0, 0)], 8.0)[0])
    # 45 degrees down from 0.5 m: the floor at 0.5 m ahead, range 0.5 * sqrt(2)
    assert world.raycast((0.5, 1.0, 0.5), [unit(1, 0, -1)], 8.0)[0] == pytest.approx(0.5 * math.sqrt(2.0))
    # coming down on the top of the wall: z = 0.1 reached at x = 1.52 (inside the column 1.5..1.55)
    direction = unit(1.02, 0, -0.4)
    r = world.raycast((0.5, 1.0, 0.5), [direction], 8.0)[0]
    assert r == pytest.approx(math.hypot(1.02, 0.4))
    # steeper, it lands on the floor before the wall
    r = world.raycast((0.5, 1.0, 0.5), [unit(0.8, 0, -0.5)], 8.0)[0]
    assert r == pytest.approx(math.hypot(0.8, 0.5))


def test_ray_starting_inside_a_column_is_a_zero_range():
    world = walled_world()
    assert world.raycast((1.52, 1.0, 0.25), [unit(1, 0, 0)], 8.0)[0] == 0.0


def test_kernel_single_ray_matches_batch():
    world = walled_world()
    one = sim_kernels.raycast_one(world.heights, 0.0, 0.0, RES, 2.0, 0.5, 1.0, 0.25, 1.0, 0.0, 0.0, 8.0)
    assert one == pytest.approx(1.0)
