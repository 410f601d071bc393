"""Tests of sim/robot.py: the demo robot on the bundled map (its pose, frames, scan and cloud, the static tree), no master."""

import math
import os

import numpy as np
import pytest
import yaml

from costmap_2d_py.map_io import load_map
from costmap_2d_py.sim import robot as sim_robot
from costmap_2d_py.sim import world as sim

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

pytestmark = pytest.mark.filterwarnings("ignore:tostring:DeprecationWarning")


@pytest.fixture(scope="module")
def demo():
    with open(os.path.join(REPO, "config", "demo", "sim_robot.yaml")) as handle:
        params = yaml.safe_load(handle)
    return params, load_map(os.path.join(REPO, "maps", "demo_floor.yaml"))


def exact(params):
    """The demo's parameters with noiseless sensors and 721 beams (one straight ahead, one at +-90 degrees)."""
    return dict(params, laser={"beams": 721, "noise_std": 0.0, "dropout_rate": 0.0},
                camera={"noise_std": 0.0, "noise_quadratic": 0.0})


def test_start_pose_and_odom_frame(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(params, grid)
    assert (robot.x, robot.y, robot.yaw) == (-8.0, 0.0, 0.0)  # the first waypoint, facing the second
    x, y, yaw = robot.odom_pose()
    # map -> odom is (0.3, -0.2, 0.03): base_link in odom = that transform's inverse applied to (-8, 0, 0)
    c, s = math.cos(0.03), math.sin(0.03)
    assert (x, y) == pytest.approx((c * -8.3 + s * 0.2, -s * -8.3 + c * 0.2))
    assert yaw == pytest.approx(-0.03)


def test_scan_in_the_corridor(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(exact(params), grid)
    ranges = robot.scan()
    assert ranges.shape == (721,) and ranges.dtype == np.float32
    # laser at (-7.85, 0, 0.25): the corridor's north wall 1 m to the left; to the right the
    # south door (x -8.5..-7.5) opens onto the hall, whose far wall is at y = -6.8
    assert ranges[600] == pytest.approx(1.0, abs=1e-6) and ranges[120] == pytest.approx(6.8, abs=1e-5)
    assert math.isinf(ranges[360])
    # at -135 degrees the beam meets the south wall at x = -8.85, beside the door
    assert ranges[0] == pytest.approx(1.0 / math.cos(math.radians(45.0)), abs=1e-5)


def test_cloud_sees_floor_and_the_low_step(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(exact(params), grid)
    robot.x, robot.y, robot.yaw = -7.0, -0.6, 0.0  # 1.4 m before the step, looking at it
    pts = robot.cloud()
    assert pts.shape == (60, 80, 3) and pts.dtype == np.float32
    # back to the map frame: optical -> camera_link -> base_link -> map
    cx, cy, cz, pitch = robot.camera_pose
    rot = sim.rotation_rpy(0, 0, robot.yaw) @ robot.camera_rotation @ robot.optical_rotation
    origin = np.array([robot.x, robot.y, 0.0]) + sim.rotation_rpy(0, 0, robot.yaw) @ [cx, cy, cz]
    valid = np.isfinite(pts[:, :, 2])
    world = pts[valid].astype(np.float64) @ rot.T + origin
    assert valid[-1].all()  # the bottom row sees the floor right in front
    assert np.abs(world[:, 2]).min() < 1e-4  # floor points
    on_step = (world[:, 0] > -5.95) & (world[:, 0] < -5.25) & (np.abs(world[:, 2] - 0.12) < 1e-4)
    assert on_step.sum() > 10  # the step's top, seen from above


def test_drive_follows_the_loop(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(params, grid)
    for _ in range(50):
        robot.drive(0.02)
    assert robot.x == pytest.approx(-7.6, abs=0.01) and abs(robot.y) < 0.01
    assert robot.v == pytest.approx(0.4)


def test_static_tree(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(params, grid)
    tree = {(parent, child): (xyz, q) for parent, child, xyz, q in sim_robot.static_transforms(robot)}
    assert sorted(tree) == [("base_link", "camera_link"), ("base_link", "laser"),
                            ("camera_link", "camera_depth_optical_frame"), ("map", "odom")]
    xyz, q = tree[("map", "odom")]
    assert xyz == (0.3, -0.2, 0.0)
    assert q == pytest.approx((0.0, 0.0, math.sin(0.015), math.cos(0.015)))
    # the optical frame: z forward, x right, y down in camera_link (REP 103)
    _, q = tree[("camera_link", "camera_depth_optical_frame")]
    assert q == pytest.approx((-0.5, 0.5, -0.5, 0.5))


def test_every_ticks():
    assert sim_robot.every_ticks(100.0, 12.5) == 8
    assert sim_robot.every_ticks(100.0, 6.25) == 16
    assert sim_robot.every_ticks(100.0, 0.0) == 0


def test_bad_parameters_are_named(demo):
    params, grid = demo
    with pytest.raises(ValueError, match="odom_offset"):
        sim_robot.SimRobot(dict(params, odom_offset=[1.0, 2.0]), grid)
    with pytest.raises(ValueError, match="obstacle 0"):
        sim_robot.SimRobot(dict(params, obstacles=[{"type": "box", "x": 1.0}]), grid)


def test_velocity_commands_and_the_box_that_appears(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(exact(params), grid)
    box = params["appearing_obstacles"][0]  # x 1.5, y 0, 0.6 x 0.8 m, appears within 3 m
    assert (box["x"], box["y"], box["size_x"], box["appear_within"]) == (1.5, 0.0, 0.6, 3.0)
    appeared = []
    while robot.x < -1.0:
        appeared += [(round(robot.x, 3), spec["x"]) for spec in robot.drive(0.02, velocity=(0.5, 0.0))]
    assert robot.v == 0.5 and robot.w == 0.0 and abs(robot.y) < 1e-12 and robot.yaw == 0.0
    # it came into the world on the first step that ended within 3 m of (1.5, 0)
    assert len(appeared) == 1 and appeared[0][1] == 1.5 and -1.5 <= appeared[0][0] <= -1.49
    # the laser, 0.15 m ahead of the base, sees the box's near face at x = 1.2 straight ahead
    ranges = robot.scan()
    assert ranges[360] == pytest.approx(1.2 - (robot.x + 0.15), abs=1e-5)
    assert robot.drive(0.02, velocity=(0.0, 1.0)) == [] and robot.yaw == pytest.approx(0.02)


def test_without_waypoint_following_it_waits_for_commands(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(dict(params, follow_waypoints=False), grid)
    robot.drive(0.5)
    assert (robot.x, robot.y, robot.yaw, robot.v) == (-8.0, 0.0, 0.0, 0.0)
    robot.drive(0.5, velocity=(0.2, 0.0))
    assert robot.x == pytest.approx(-7.9)


def test_clearance_of_the_footprint(demo):
    params, grid = demo
    robot = sim_robot.SimRobot(params, grid)
    # at the start, (-8, 0) in the corridor, the walls are 0.7 .. 1 m away
    assert 0.7 < robot.clearance() < 1.0
    assert robot.clearance() == pytest.approx(brute_min_distance(robot), abs=1e-12)
    robot.x, robot.y = 1.5, 0.0
    robot.world.add_obstacles([{"type": "box", "x": 1.5, "y": 0.0, "size_x": 0.1, "size_y": 0.1, "height": 0.5}])
    assert robot.clearance() == 0.0


def brute_min_distance(robot):
    c, s = math.cos(robot.yaw), math.sin(robot.yaw)
    fp = robot.footprint
    poly = np.column_stack([robot.x + c * fp[:, 0] - s * fp[:, 1], robot.y + s * fp[:, 0] + c * fp[:, 1]])
    ys, xs = np.nonzero(robot.world.heights > 0)
    px = robot.world.origin_x + (xs + 0.5) * robot.world.resolution
    py = robot.world.origin_y + (ys + 0.5) * robot.world.resolution
    best = 3.0
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        f = np.clip(((px - a[0]) * e[0] + (py - a[1]) * e[1]) / (e @ e), 0, 1)
        best = min(best, float(np.hypot(px - (a[0] + f * e[0]), py - (a[1] + f * e[1])).min()))
    return best


def test_bad_appearing_obstacles_are_named(demo):
    params, grid = demo
    with pytest.raises(ValueError, match="appearing_obstacles 0"):
        sim_robot.SimRobot(dict(params, appearing_obstacles=[{"type": "box", "x": 1.0, "y": 0.0, "size_x": 1.0,
                                                             "size_y": 1.0, "height": 1.0}]), grid)
    with pytest.raises(ValueError, match="obstacle 0"):
        sim_robot.SimRobot(dict(params, appearing_obstacles=[{"type": "cone", "x": 1.0, "appear_within": 2}]), grid)
