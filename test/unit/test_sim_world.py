"""Tests of costmap_2d_py.sim.world: the world from a map and obstacles, input checks, the laser and
depth-camera models, and the pure-pursuit driver."""

import math

import numpy as np
import pytest

from costmap_2d_py.map_io import MapGrid
from costmap_2d_py.sim import world as sim

RES = 0.05


def walled_world(wall_ix=30, height=2.0, size=(40, 40)):
    """A 2 m x 2 m world (origin 0, 0.05 m cells) with one wall column x = wall_ix."""
    heights = np.zeros(size, dtype=np.float32)
    heights[:, wall_ix] = height
    return sim.SimWorld(heights, RES, 0.0, 0.0)


def test_world_from_map_and_obstacles():
    data = np.zeros((10, 20), dtype=np.int8)
    data[2, 3] = 100
    data[4, 5] = -1
    data[6, 7] = 64
    data[6, 8] = 65
    world = sim.SimWorld.from_map(MapGrid(data, 0.1, -1.0, -0.5), wall_height=1.5)
    assert world.heights.dtype == np.float32
    assert sorted(zip(*np.nonzero(world.heights))) == [(2, 3), (6, 8)]
    assert world.heights[2, 3] == 1.5
    world.add_obstacles([
        {"type": "box", "x": -0.5, "y": 0.0, "size_x": 0.2, "size_y": 0.2, "height": 0.4},
        {"type": "cylinder", "x": 0.5, "y": 0.0, "radius": 0.1, "height": 0.7},
    ])
    # box: cell centres -0.55/-0.45 x -0.05/0.05 -> cells x 4..5, y 4..5
    assert (world.heights[4:6, 4:6] == np.float32(0.4)).all()
    assert int((world.heights == np.float32(0.4)).sum()) == 4
    assert int((world.heights == np.float32(0.7)).sum()) == 4  # centres within 0.1 m of (0.5, 0)
    with pytest.raises(ValueError, match="obstacle 0"):
        world.add_obstacles([{"type": "cone", "x": 0, "y": 0}])
    with pytest.raises(ValueError, match="obstacle 0"):
        world.add_obstacles([{"type": "box", "x": 0, "y": 0}])


def test_raycast_validates_inputs():
    world = walled_world()
    with pytest.raises(ValueError, match="unit"):
        world.raycast((0.5, 1.0, 0.25), [[2.0, 0.0, 0.0]], 8.0)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        world.raycast((0.5, 1.0, 0.25), [[1.0, 0.0]], 8.0)
    with pytest.raises(ValueError, match="heights"):
        sim.SimWorld(np.zeros((0, 3)), RES)
    with pytest.raises(ValueError, match="resolution"):
        sim.SimWorld(np.zeros((3, 3)), 0.0)


def test_laser_model_geometry_and_ranges():
    laser = sim.LaserModel(beams=721, fov=math.radians(270.0), range_max=8.0)
    assert laser.angle_min == pytest.approx(-3 * math.pi / 4)
    assert laser.angle_min + 720 * laser.angle_increment == pytest.approx(laser.angle_max)
    world = walled_world()
    # laser at (0.5, 1.0), facing +x: the middle beam (angle 0) sees the wall at 1.0 m
    ranges = laser.scan(world, (0.5, 1.0, 0.25), np.eye(3))
    assert ranges.dtype == np.float32 and ranges.shape == (721,)
    assert ranges[360] == pytest.approx(1.0)
    # beam at angle a hits the wall plane at 1 / cos(a) while it stays on the grid
    a = laser.angle_min + 350 * laser.angle_increment
    assert ranges[350] == pytest.approx(1.0 / math.cos(a), rel=1e-6)
    # facing -x (yaw pi) the wall is behind the laser's blind 90 degrees? no: +-135 degrees covers it
    behind = laser.scan(world, (0.5, 1.0, 0.25), sim.rotation_rpy(0, 0, math.pi))
    assert np.isinf(behind[300:421]).all()


def test_laser_noise_and_dropouts():
    laser = sim.LaserModel(beams=720, range_max=8.0, noise_std=0.01, dropout_rate=0.05)
    world = walled_world()
    exact = laser.scan(world, (0.5, 1.0, 0.25), np.eye(3))
    noisy = laser.scan(world, (0.5, 1.0, 0.25), np.eye(3), rng=np.random.default_rng(3))
    dropped = noisy == np.float32(8.0)
    assert 10 <= int(dropped.sum()) <= 70  # about 5 % of 720
    hit = np.isfinite(exact) & ~dropped
    err = noisy[hit] - exact[hit]
    assert 0.005 < float(err.std()) < 0.02
    assert np.isinf(noisy[np.isinf(exact) & ~dropped]).all()


def test_depth_camera_sees_a_wall_face_on():
    heights = np.zeros((100, 100), dtype=np.float32)
    heights[:, 80] = 3.0  # wall face at x = 4.0 (origin 0)
    world = sim.SimWorld(heights, RES)
    cam = sim.DepthCameraModel(width=8, height=6, max_depth=4.0, min_depth=0.3)
    rot = sim.rotation_rpy(*sim.OPTICAL_IN_CAMERA_RPY)  # camera_link = world axes
    pts = cam.points(world, (2.0, 2.5, 1.0), rot)
    assert pts.shape == (6, 8, 3) and pts.dtype == np.float32
    # every pixel sees the wall 2 m ahead: depth (optical z) 2.0
    np.testing.assert_allclose(pts[:, :, 2], 2.0, atol=1e-5)
    # optical x is right (-y in the world), y down
    assert pts[0, 0, 0] < 0 and pts[0, 0, 1] < 0 and pts[5, 7, 0] > 0 and pts[5, 7, 1] > 0
    # 3.5 m away with max_depth 3: the wall is out of range; the lower rows still see the floor
    near_cam = sim.DepthCameraModel(width=8, height=6, max_depth=3.0, min_depth=0.3)
    far = near_cam.points(world, (0.5, 2.5, 1.0), rot)
    assert np.isnan(far[:3]).all()
    floor = far[3:][np.isfinite(far[3:, :, 2])]
    assert floor.size and (floor[:, 1] > 0).all()  # below the optical axis
    # looking up (nose up 60 degrees): nothing at all
    up = sim.rotation_rpy(0, math.radians(-60.0), 0) @ rot
    empty = sim.SimWorld(np.zeros((100, 100), dtype=np.float32), RES)
    assert np.isnan(cam.points(empty, (2.0, 2.5, 1.0), up)).all()


def test_depth_camera_pitched_down_sees_the_floor():
    world = sim.SimWorld(np.zeros((100, 100), dtype=np.float32), RES)
    cam = sim.DepthCameraModel(width=4, height=4, vfov=math.radians(30.0), max_depth=10.0)
    pitch = math.radians(45.0)
    rot = sim.rotation_rpy(0, pitch, 0) @ sim.rotation_rpy(*sim.OPTICAL_IN_CAMERA_RPY)
    pts = cam.points(world, (1.0, 2.5, 1.0), rot)
    world_pts = pts.reshape(-1, 3).astype(np.float64) @ rot.T + np.array([1.0, 2.5, 1.0])
    np.testing.assert_allclose(world_pts[:, 2], 0.0, atol=1e-5)


def test_pure_pursuit_drives_a_square_loop():
    square = [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)]
    driver = sim.PurePursuit(square, speed=0.4, lookahead=0.5)
    assert driver.total_length == pytest.approx(14.0)
    x, y, yaw = driver.start_pose()
    assert (x, y, yaw) == (0.0, 0.0, 0.0)
    dt = 0.02
    worst = 0.0
    progress = []
    for _ in range(int(45.0 / dt)):
        v, w = driver.command(x, y, yaw)
        assert 0.0 < v <= 0.4 and abs(w) <= 1.2
        x, y, yaw = sim.integrate_unicycle(x, y, yaw, v, w, dt)
        # distance to the square's outline
        d = min(abs(y) if 0 <= x <= 4 else 9, abs(y - 3) if 0 <= x <= 4 else 9,
                abs(x) if 0 <= y <= 3 else 9, abs(x - 4) if 0 <= y <= 3 else 9)
        worst = max(worst, d)
        progress.append(driver.progress)
    assert worst < 0.25
    # 45 s at up to 0.4 m/s: more than one lap of 14 m, so the progress wrapped around
    assert min(progress[len(progress) // 2:]) < 1.0 and max(progress) > 13.0


def test_integrate_unicycle():
    assert sim.integrate_unicycle(0, 0, 0, 1.0, 0.0, 2.0) == (2.0, 0.0, 0)
    x, y, yaw = sim.integrate_unicycle(0, 0, 0, 1.0, math.pi / 2, 1.0)  # quarter circle of radius 2/pi
    assert (x, y, yaw) == pytest.approx((2 / math.pi, 2 / math.pi, math.pi / 2))


def brute_clearance(world, polygon, max_distance):
    """Distance from the polygon to every column centre, in numpy (0 inside)."""
    ys, xs = np.nonzero(world.heights > 0)
    px = world.origin_x + (xs + 0.5) * world.resolution
    py = world.origin_y + (ys + 0.5) * world.resolution
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    f = np.clip(((px[:, None] - a[:, 0]) * e[:, 0] + (py[:, None] - a[:, 1]) * e[:, 1]) / (e ** 2).sum(axis=1), 0, 1)
    d = np.hypot(px[:, None] - (a[:, 0] + f * e[:, 0]), py[:, None] - (a[:, 1] + f * e[:, 1])).min(axis=1)
    crossing = ((a[:, 1] > py[:, None]) != (b[:, 1] > py[:, None])) & (
        px[:, None] < a[:, 0] + (py[:, None] - a[:, 1]) * e[:, 0] / np.where(e[:, 1] == 0, 1, e[:, 1]))
    inside = crossing.sum(axis=1) % 2 == 1
    d = np.where(inside, 0.0, d)
    return float(min(max_distance, d.min())) if d.size else max_distance


def test_polygon_clearance_against_brute_force():
    rng = np.random.default_rng(5)
    square = np.array([[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]])
    for trial in range(60):
        heights = np.where(rng.random((40, 50)) < 0.01, 1.0, 0.0).astype(np.float32)
        world = sim.SimWorld(heights, 0.1, -2.0, -1.0)
        x, y, yaw = rng.uniform(-1.5, 2.5), rng.uniform(-0.5, 2.5), rng.uniform(-3, 3)
        c, s = np.cos(yaw), np.sin(yaw)
        placed = np.column_stack([x + c * square[:, 0] - s * square[:, 1], y + s * square[:, 0] + c * square[:, 1]])
        assert world.clearance(placed, 1.5) == pytest.approx(brute_clearance(world, placed, 1.5), abs=1e-12), trial


def test_polygon_clearance_inside_and_nothing_near():
    world = sim.SimWorld(np.zeros((20, 20), np.float32), 0.1)
    square = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    assert world.clearance(square, 3.0) == 3.0
    world.add_box(1.0, 1.0, 0.1, 0.1, 0.5)  # the cell centred on (1.05, 1.05), inside the square
    assert world.clearance(square, 3.0) == 0.0
    world = sim.SimWorld(np.zeros((20, 20), np.float32), 0.1)
    world.heights[10, 18] = 1.0  # centre (1.85, 1.05): 0.35 m right of the square's edge x = 1.5
    assert world.clearance(square, 3.0) == pytest.approx(0.35)
    with pytest.raises(ValueError):
        world.clearance(square[:2], 3.0)
