"""The demo's simulated robot (`rosrun costmap_2d_py sim_robot`): drives a loop through a map, publishes tf, a laser scan and a depth cloud.

    rosrun costmap_2d_py sim_robot _map_file:=maps/demo_floor.yaml

The world is the map_server map ~map_file (every occupied cell a column
~wall_height tall) plus ~obstacles that the map does not show (boxes and
cylinders, see sim/world.py's SimWorld.add_obstacles), so that the costmap's sensor
layers have something of their own to mark, and ~appearing_obstacles: the
same, each with `appear_within` (metres), put into the world when the robot
first comes that close to its (x, y) (a box that turns up in the robot's
way). The robot follows the closed loop ~waypoints ([[x, y], ...] in the
map frame) with pure pursuit at ~speed m/s, starting on the first waypoint
facing the second (or at ~start_pose [x, y, yaw] without waypoints;
with ~follow_waypoints false it waits there for commands), until
a geometry_msgs/Twist arrives on ~cmd_vel_topic (cmd_vel): from then on it
drives at the commanded linear.x and angular.z, and stands still when the
last command is older than ~cmd_vel_timeout seconds.

Published:
* tf: ~map_frame -> ~odom_frame (static, ~odom_offset [x, y, yaw]: the
  odometry frame is slightly off the map, as after a localisation
  correction), ~odom_frame -> ~base_frame at ~tf_rate (50 Hz), and static
  ~base_frame -> ~laser_frame (~laser_pose [x, y, z, yaw]) and
  ~base_frame -> ~camera_frame (~camera_pose [x, y, z, pitch]) ->
  ~optical_frame (the REP 103 optical rotation);
* ~odom_topic (nav_msgs/Odometry) with each odom -> base_link transform;
* ~clearance (std_msgs/Float32) with each of them: the distance in metres
  from the robot's ~footprint ([[x, y], ...], base frame) to the nearest
  column of the world (sim.SimWorld.clearance; 0 inside one, 3 when none
  is within 3 m): the ground truth the demo reports;
* ~scan_topic (sensor_msgs/LaserScan) at ~scan_rate (12.5 Hz): ~laser/beams
  (720) beams over ~laser/fov_deg (270), range_max ~laser/range_max (8 m),
  gaussian noise ~laser/noise_std, +inf where nothing is within range and
  range_max on a ~laser/dropout_rate fraction of beams;
* ~cloud_topic (sensor_msgs/PointCloud2) at ~cloud_rate (6.25 Hz): an
  organised ~camera/width x ~camera/height (80 x 60) cloud in the optical
  frame, float32 x, y, z with point_step 16, NaN where there is no return
  (is_dense false).

Time: in wall time (the default) every stamp is the wall clock. When
/use_sim_time is true and ~publish_clock is true (default), this node is the
clock: simulated time starts at ~clock_start seconds and advances by
1 / ~clock_rate (100 Hz) per tick, published on /clock, ~time_scale times
faster than the wall clock. With /use_sim_time true and ~publish_clock
false it follows someone else's /clock. Sensor data and tf of one tick
carry that tick's stamp, tf first.

The robot, its sensors and the tick schedule are computed here; the node's
topics, tf, /clock and parameters are ros/rig_io.py's SimRobotNode.
"""

import math
import sys
import time

import numpy as np

from ..footprint import transform_footprint
from ..host import matrix_to_quaternion
from ..map_io import MapFormatError, load_map
from . import world as sim

DEFAULTS = {
    "map_frame": "map",
    "odom_frame": "odom",
    "base_frame": "base_link",
    "laser_frame": "laser",
    "camera_frame": "camera_link",
    "optical_frame": "camera_depth_optical_frame",
    "odom_offset": [0.3, -0.2, 0.03],
    "laser_pose": [0.15, 0.0, 0.25, 0.0],
    "camera_pose": [0.1, 0.0, 0.45, 0.35],
    "wall_height": 2.0,
    "speed": 0.4,
    "lookahead": 0.6,
    "max_angular_speed": 1.2,
    "clock_rate": 100.0,
    "tf_rate": 50.0,
    "scan_rate": 12.5,
    "cloud_rate": 6.25,
    "publish_clock": True,
    "time_scale": 1.0,
    "clock_start": 100.0,
    "seed": 0,
    "scan_topic": "scan",
    "cloud_topic": "camera/depth/points",
    "odom_topic": "odom",
    "follow_waypoints": True,
    "cmd_vel_topic": "cmd_vel",
    "cmd_vel_timeout": 0.5,
    "footprint": [[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]],
}
LASER_DEFAULTS = {"beams": 720, "fov_deg": 270.0, "range_min": 0.05, "range_max": 8.0, "noise_std": 0.01,
                  "dropout_rate": 0.005}
NS_PER_S = 10 ** 9
# the private parameters the robot reads besides DEFAULTS
EXTRA_PARAMS = ("map_file", "waypoints", "obstacles", "appearing_obstacles", "laser", "camera", "start_pose")
CAMERA_DEFAULTS = {"width": 80, "height": 60, "hfov_deg": 58.0, "vfov_deg": 45.0, "min_depth": 0.3,
                   "max_depth": 4.0, "noise_std": 0.002, "noise_quadratic": 0.002}


def _appearing(specs):
    """~appearing_obstacles checked now (the world gets them later): each an
    obstacle of SimWorld.add_obstacles with a number `appear_within` >= 0."""
    probe = sim.SimWorld(np.zeros((1, 1), dtype=np.float32), 1.0)
    checked = []
    for i, spec in enumerate(specs):
        try:
            within = float(spec["appear_within"])
            if not (math.isfinite(within) and within >= 0.0):
                raise ValueError("appear_within must be a number >= 0")
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError("~appearing_obstacles %d (%r): %s" % (i, spec, exc)) from None
        probe.add_obstacles([spec])
        checked.append(dict(spec))
    return checked


def _pose2d_matrix(x, y, yaw):
    return np.array([[math.cos(yaw), -math.sin(yaw), x], [math.sin(yaw), math.cos(yaw), y], [0.0, 0.0, 1.0]])


def _numbers(name, value, count):
    try:
        values = [float(v) for v in value]
    except (TypeError, ValueError):
        raise ValueError("~%s must be a list of %d numbers, got %r" % (name, count, value)) from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError("~%s must be a list of %d finite numbers, got %r" % (name, count, value))
    return values


class SimRobot:
    """The robot, its world and its sensors; `params` holds the private
    parameters (DEFAULTS plus map_file, waypoints, obstacles,
    appearing_obstacles, laser, camera, start_pose)."""

    def __init__(self, params, grid):
        p = dict(DEFAULTS)
        p.update({k: v for k, v in params.items() if k in DEFAULTS})
        self.p = p
        self.map_file = params.get("map_file", "")
        self.world = sim.SimWorld.from_map(grid, wall_height=float(p["wall_height"]))
        self.world.add_obstacles(params.get("obstacles") or [])
        self.pending_obstacles = _appearing(params.get("appearing_obstacles") or [])
        self.appeared = []
        self.footprint = np.array([_numbers("footprint", point, 2) for point in p["footprint"]])
        if self.footprint.shape[0] < 3:
            raise ValueError("~footprint must have at least 3 points, got %r" % (p["footprint"],))
        waypoints = params.get("waypoints") or []
        self.driver = sim.PurePursuit(waypoints, speed=float(p["speed"]), lookahead=float(p["lookahead"]),
                                      max_angular_speed=float(p["max_angular_speed"])) if waypoints else None
        laser = dict(LASER_DEFAULTS, **(params.get("laser") or {}))
        self.laser = sim.LaserModel(int(laser["beams"]), math.radians(float(laser["fov_deg"])),
                                    float(laser["range_min"]), float(laser["range_max"]),
                                    float(laser["noise_std"]), float(laser["dropout_rate"]))
        camera = dict(CAMERA_DEFAULTS, **(params.get("camera") or {}))
        self.camera = sim.DepthCameraModel(int(camera["width"]), int(camera["height"]),
                                           math.radians(float(camera["hfov_deg"])),
                                           math.radians(float(camera["vfov_deg"])), float(camera["min_depth"]),
                                           float(camera["max_depth"]), float(camera["noise_std"]),
                                           float(camera["noise_quadratic"]))
        self.rng = np.random.default_rng(int(p["seed"]))
        self.odom_offset = _numbers("odom_offset", p["odom_offset"], 3)
        self.laser_pose = _numbers("laser_pose", p["laser_pose"], 4)
        self.camera_pose = _numbers("camera_pose", p["camera_pose"], 4)
        self.follow_waypoints = bool(p["follow_waypoints"])
        if self.driver is not None:
            self.x, self.y, self.yaw = self.driver.start_pose()
        else:
            start = params.get("start_pose") or [0.0, 0.0, 0.0]
            self.x, self.y, self.yaw = _numbers("start_pose", start, 3)
        self.v = self.w = 0.0
        # camera_link in base_link, and the optical frame in the map for a given base pose
        self.camera_rotation = sim.rotation_rpy(0.0, self.camera_pose[3], 0.0)
        self.optical_rotation = sim.rotation_rpy(*sim.OPTICAL_IN_CAMERA_RPY)

    def drive(self, dt, velocity=None):
        """Advance the robot by dt seconds: at `velocity` (v m/s, w rad/s) when
        given, else along the waypoints (nothing moves without them). Returns
        the appearing obstacles that came into the world on the way."""
        if dt <= 0.0 or (velocity is None and (self.driver is None or not self.follow_waypoints)):
            self.v = self.w = 0.0
            return []
        if velocity is not None:
            self.v, self.w = float(velocity[0]), float(velocity[1])
        else:
            self.v, self.w = self.driver.command(self.x, self.y, self.yaw)
        self.x, self.y, self.yaw = sim.integrate_unicycle(self.x, self.y, self.yaw, self.v, self.w, dt)
        near = [spec for spec in self.pending_obstacles
                if math.hypot(float(spec["x"]) - self.x, float(spec["y"]) - self.y) <= float(spec["appear_within"])]
        if near:
            self.world.add_obstacles(near)
            self.pending_obstacles = [spec for spec in self.pending_obstacles if spec not in near]
            self.appeared.extend(near)
        return near

    def clearance(self, max_distance=3.0):
        """Metres from the footprint at the current pose to the nearest column of the world."""
        return self.world.clearance(transform_footprint(self.x, self.y, self.yaw, self.footprint), max_distance)

    def odom_pose(self):
        """(x, y, yaw) of base_link in the odom frame: inverse(map->odom) * map->base."""
        ox, oy, oyaw = self.odom_offset
        m = np.linalg.solve(_pose2d_matrix(ox, oy, oyaw), _pose2d_matrix(self.x, self.y, self.yaw))
        return float(m[0, 2]), float(m[1, 2]), math.atan2(m[1, 0], m[0, 0])

    def _base_rotation(self):
        return sim.rotation_rpy(0.0, 0.0, self.yaw)

    def scan(self):
        """LaserScan ranges (float32) from the current pose."""
        lx, ly, lz, lyaw = self.laser_pose
        rot = self._base_rotation()
        position = np.array([self.x, self.y, 0.0]) + rot @ np.array([lx, ly, lz])
        return self.laser.scan(self.world, position, rot @ sim.rotation_rpy(0.0, 0.0, lyaw), self.rng)

    def cloud(self):
        """Organised (height, width, 3) float32 points in the optical frame."""
        cx, cy, cz, _ = self.camera_pose
        rot = self._base_rotation()
        position = np.array([self.x, self.y, 0.0]) + rot @ np.array([cx, cy, cz])
        optical = rot @ self.camera_rotation @ self.optical_rotation
        return self.camera.points(self.world, position, optical, self.rng)


def rpy_quaternion(roll, pitch, yaw):
    """(x, y, z, w) of a fixed-axis roll, pitch, yaw rotation."""
    return tuple(float(v) for v in matrix_to_quaternion(sim.rotation_rpy(roll, pitch, yaw)))


def static_transforms(robot):
    """The tree's fixed part: [(parent, child, (x, y, z), (qx, qy, qz, qw))]:
    map -> odom, base -> laser, base -> camera, camera -> optical."""
    p = robot.p
    ox, oy, oyaw = robot.odom_offset
    lx, ly, lz, lyaw = robot.laser_pose
    cx, cy, cz, pitch = robot.camera_pose
    return [
        (p["map_frame"], p["odom_frame"], (ox, oy, 0.0), sim.yaw_quaternion(oyaw)),
        (p["base_frame"], p["laser_frame"], (lx, ly, lz), sim.yaw_quaternion(lyaw)),
        (p["base_frame"], p["camera_frame"], (cx, cy, cz), rpy_quaternion(0.0, pitch, 0.0)),
        (p["camera_frame"], p["optical_frame"], (0.0, 0.0, 0.0), rpy_quaternion(*sim.OPTICAL_IN_CAMERA_RPY)),
    ]


def every_ticks(clock_rate, rate):
    """A publication at `rate` Hz on a `clock_rate` Hz tick: every how many
    ticks (0: never)."""
    return max(1, int(round(clock_rate / rate))) if rate > 0 else 0


def run(robot, node):
    """The tick loop: drive, tf + odometry, scan and cloud on their own
    periods, each tick's outputs stamped with the tick; paced on the wall
    clock. `node` is a ros.rig_io.SimRobotNode (or anything with its
    methods). Returns the exit status."""
    p = robot.p
    own_clock = node.use_sim_time and bool(p["publish_clock"])
    clock_rate = float(p["clock_rate"])
    time_scale = float(p["time_scale"])
    if clock_rate <= 0 or time_scale <= 0:
        node.logfatal("sim_robot: ~clock_rate and ~time_scale must be > 0")
        return 2
    tf_every = every_ticks(clock_rate, float(p["tf_rate"]))
    scan_every = every_ticks(clock_rate, float(p["scan_rate"]))
    cloud_every = every_ticks(clock_rate, float(p["cloud_rate"]))
    node.advertise(own_clock, p["odom_topic"], p["scan_topic"], p["cloud_topic"])
    node.follow_velocity_commands(p["cmd_vel_topic"])
    cmd_vel_timeout_ns = int(round(float(p["cmd_vel_timeout"]) * NS_PER_S))
    node.send_static_transforms(static_transforms(robot))
    node.loginfo("sim_robot: %s, %d waypoints, %s time%s" % (
        robot.map_file, 0 if robot.driver is None else len(robot.driver.starts),
        "simulated" if node.use_sim_time else "wall",
        " (publishing /clock at %g Hz, x%g)" % (clock_rate, time_scale) if own_clock else ""))

    # the first stamp: our own clock's start, or a running clock
    if own_clock:
        start_ns = int(round(float(p["clock_start"]) * NS_PER_S))
    else:
        while not node.is_shutdown() and node.now_ns() == 0:
            time.sleep(0.01)
        start_ns = node.now_ns()
    tick_ns = int(round(NS_PER_S / clock_rate))
    wall_period = 1.0 / (clock_rate * time_scale) if own_clock else 1.0 / clock_rate
    wall_start = time.monotonic()
    last_drive_ns = None
    last_stamp_ns = None
    tick = 0
    while not node.is_shutdown():
        if own_clock:
            stamp_ns = start_ns + tick * tick_ns
            node.publish_clock(stamp_ns)
        else:
            stamp_ns = node.now_ns()
            if last_stamp_ns is not None and stamp_ns <= last_stamp_ns:
                time.sleep(0.001)  # the external clock has not moved: publish nothing twice
                continue
        last_stamp_ns = stamp_ns
        if tf_every and tick % tf_every == 0:
            if last_drive_ns is not None:
                velocity = None
                command = node.velocity_command()
                if command is not None:
                    (v, w), at_ns = command
                    velocity = (v, w) if stamp_ns - at_ns <= cmd_vel_timeout_ns else (0.0, 0.0)
                for spec in robot.drive((stamp_ns - last_drive_ns) / NS_PER_S, velocity):
                    node.loginfo("sim_robot: a %s appeared at (%g, %g)" % (spec.get("type", "box"), spec["x"],
                                                                           spec["y"]))
            last_drive_ns = stamp_ns
            x, y, yaw = robot.odom_pose()
            node.publish_odometry(p["odom_frame"], p["base_frame"], stamp_ns, x, y, sim.yaw_quaternion(yaw),
                                  robot.v, robot.w)
            node.publish_clearance(robot.clearance())
        if scan_every and tick % scan_every == 0:
            node.publish_scan(p["laser_frame"], stamp_ns, robot.laser, scan_every / clock_rate, robot.scan())
        if cloud_every and tick % cloud_every == 0:
            node.publish_cloud(p["optical_frame"], stamp_ns, robot.cloud())
        tick += 1
        # pace on the wall clock (with our own clock, sleeping in ROS time would wait for ourselves)
        delay = wall_start + tick * wall_period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        elif delay < -0.5:
            wall_start = time.monotonic() - tick * wall_period  # fell behind: do not race to catch up
    return 0


def main(argv=None):
    from ..ros.rig_io import SimRobotNode

    node = SimRobotNode("sim_robot", list(sys.argv if argv is None else argv))
    params = node.private_params(list(DEFAULTS) + list(EXTRA_PARAMS))
    map_file = params.get("map_file")
    if not map_file:
        node.logfatal("sim_robot: the parameter ~map_file (a map_server YAML) is required")
        return 2
    try:
        robot = SimRobot(params, load_map(map_file))
    except (MapFormatError, ValueError) as exc:
        node.logfatal("sim_robot: %s" % exc)
        return 1
    if robot.driver is None:
        node.logwarn("sim_robot: no ~waypoints: the robot stands still")
    return run(robot, node)


if __name__ == "__main__":
    sys.exit(main())
