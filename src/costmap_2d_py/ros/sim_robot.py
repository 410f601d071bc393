"""The demo's simulated robot (`rosrun costmap_2d_py sim_robot`): drives a loop through a map, publishes tf, a laser scan and a depth cloud.

    rosrun costmap_2d_py sim_robot _map_file:=maps/demo_floor.yaml

The world is the map_server map ~map_file (every occupied cell a column
~wall_height tall) plus ~obstacles that the map does not show (boxes and
cylinders, see sim.SimWorld.add_obstacles), so that the costmap's sensor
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
"""

import math
import sys
import time

import numpy as np

from .. import sim
from ..footprint import transform_footprint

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


# --------------------------------------------------------------------------
# ROS


def _transform(parent, child, stamp, x, y, z, quaternion):
    from geometry_msgs.msg import TransformStamped

    t = TransformStamped()
    t.header.frame_id = parent
    t.header.stamp = stamp
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
     t.transform.rotation.w) = quaternion
    return t


def _rpy_quaternion(roll, pitch, yaw):
    from ..host import matrix_to_quaternion

    return tuple(float(v) for v in matrix_to_quaternion(sim.rotation_rpy(roll, pitch, yaw)))


def cloud_message(points, frame_id, stamp):
    """(height, width, 3) float32 -> numpy_msg(sensor_msgs/PointCloud2) with
    x, y, z float32 at offsets 0, 4, 8 and point_step 16."""
    from rospy.numpy_msg import numpy_msg
    from sensor_msgs.msg import PointCloud2, PointField

    height, width = points.shape[:2]
    packed = np.zeros((height, width, 4), dtype="<f4")
    packed[:, :, :3] = points
    msg = numpy_msg(PointCloud2)()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.height, msg.width = height, width
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate("xyz")]
    msg.is_bigendian = False
    msg.point_step = 16
    msg.row_step = 16 * width
    msg.data = packed.tobytes()  # uint8[] goes out as bytes
    msg.is_dense = bool(np.isfinite(points).all())
    return msg


def _read_params(rospy):
    params = {}
    for key in list(DEFAULTS) + ["map_file", "waypoints", "obstacles", "appearing_obstacles", "laser", "camera",
                                 "start_pose"]:
        if rospy.has_param("~" + key):
            params[key] = rospy.get_param("~" + key)
    return params


def main(argv=None):
    argv = list(sys.argv if argv is None else argv)
    import rospy
    import tf2_ros
    from nav_msgs.msg import Odometry
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float32
    from rospy.numpy_msg import numpy_msg
    from sensor_msgs.msg import LaserScan, PointCloud2
    from tf2_msgs.msg import TFMessage

    from ..map_io import MapFormatError, load_map

    rospy.init_node("sim_robot", argv=argv)
    params = _read_params(rospy)
    map_file = params.get("map_file")
    if not map_file:
        rospy.logfatal("sim_robot: the parameter ~map_file (a map_server YAML) is required")
        return 2
    try:
        grid = load_map(map_file)
        robot = SimRobot(params, grid)
    except (MapFormatError, ValueError) as exc:
        rospy.logfatal("sim_robot: %s" % exc)
        return 1
    if robot.driver is None:
        rospy.logwarn("sim_robot: no ~waypoints: the robot stands still")
    p = robot.p

    use_sim_time = bool(rospy.get_param("/use_sim_time", False))
    own_clock = use_sim_time and bool(p["publish_clock"])
    clock_rate = float(p["clock_rate"])
    time_scale = float(p["time_scale"])
    if clock_rate <= 0 or time_scale <= 0:
        rospy.logfatal("sim_robot: ~clock_rate and ~time_scale must be > 0")
        return 2

    def every(rate_name):
        rate = float(p[rate_name])
        return max(1, int(round(clock_rate / rate))) if rate > 0 else 0

    tf_every, scan_every, cloud_every = every("tf_rate"), every("scan_rate"), every("cloud_rate")

    clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if own_clock else None
    tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=100)
    odom_pub = rospy.Publisher(p["odom_topic"], Odometry, queue_size=10)
    scan_pub = rospy.Publisher(p["scan_topic"], numpy_msg(LaserScan), queue_size=5)
    cloud_pub = rospy.Publisher(p["cloud_topic"], numpy_msg(PointCloud2), queue_size=2)
    clearance_pub = rospy.Publisher("~clearance", Float32, queue_size=10)
    # the last velocity command and the loop stamp it arrived at (a list: written by rospy's thread)
    command = []

    def on_cmd_vel(msg):
        command[:] = [(msg.linear.x, msg.angular.z), latest[0]]

    latest = [None]
    rospy.Subscriber(p["cmd_vel_topic"], Twist, on_cmd_vel, queue_size=1)
    cmd_vel_timeout = float(p["cmd_vel_timeout"])

    static = tf2_ros.StaticTransformBroadcaster()
    zero = rospy.Time(0)
    ox, oy, oyaw = robot.odom_offset
    lx, ly, lz, lyaw = robot.laser_pose
    cx, cy, cz, pitch = robot.camera_pose
    static.sendTransform([
        _transform(p["map_frame"], p["odom_frame"], zero, ox, oy, 0.0, sim.yaw_quaternion(oyaw)),
        _transform(p["base_frame"], p["laser_frame"], zero, lx, ly, lz, sim.yaw_quaternion(lyaw)),
        _transform(p["base_frame"], p["camera_frame"], zero, cx, cy, cz, _rpy_quaternion(0.0, pitch, 0.0)),
        _transform(p["camera_frame"], p["optical_frame"], zero, 0.0, 0.0, 0.0,
                   _rpy_quaternion(*sim.OPTICAL_IN_CAMERA_RPY)),
    ])
    rospy.loginfo("sim_robot: %s, %d waypoints, %s time%s" % (
        map_file, len(params.get("waypoints") or []), "simulated" if use_sim_time else "wall",
        " (publishing /clock at %g Hz, x%g)" % (clock_rate, time_scale) if own_clock else ""))

    def now():
        return rospy.Time.now()

    # the first stamp: our own clock's start, or a running clock
    if own_clock:
        t_sim = rospy.Time.from_sec(float(p["clock_start"]))
    else:
        while not rospy.is_shutdown() and now().is_zero():
            time.sleep(0.01)
        t_sim = now()
    tick_ns = int(round(1e9 / clock_rate))
    wall_period = 1.0 / (clock_rate * time_scale) if own_clock else 1.0 / clock_rate
    wall_start = time.monotonic()
    last_drive = None
    last_stamp = None
    tick = 0
    while not rospy.is_shutdown():
        if own_clock:
            stamp = t_sim + rospy.Duration(0, tick * tick_ns) if tick else t_sim
            clock_pub.publish(Clock(clock=stamp))
        else:
            stamp = now()
            if last_stamp is not None and stamp <= last_stamp:
                time.sleep(0.001)  # the external clock has not moved: publish nothing twice
                continue
        last_stamp = stamp
        latest[0] = stamp
        if tf_every and tick % tf_every == 0:
            if last_drive is not None:
                velocity = None
                if command:
                    (v, w), at = command
                    fresh = at is not None and (stamp - at).to_sec() <= cmd_vel_timeout
                    velocity = (v, w) if fresh else (0.0, 0.0)
                for spec in robot.drive((stamp - last_drive).to_sec(), velocity):
                    rospy.loginfo("sim_robot: a %s appeared at (%g, %g)" % (spec.get("type", "box"), spec["x"],
                                                                            spec["y"]))
            last_drive = stamp
            x, y, yaw = robot.odom_pose()
            q = sim.yaw_quaternion(yaw)
            tf_pub.publish(TFMessage([_transform(p["odom_frame"], p["base_frame"], stamp, x, y, 0.0, q)]))
            odom = Odometry()
            odom.header.frame_id, odom.header.stamp, odom.child_frame_id = p["odom_frame"], stamp, p["base_frame"]
            odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
            (odom.pose.pose.orientation.x, odom.pose.pose.orientation.y, odom.pose.pose.orientation.z,
             odom.pose.pose.orientation.w) = q
            odom.twist.twist.linear.x, odom.twist.twist.angular.z = robot.v, robot.w
            odom_pub.publish(odom)
            clearance_pub.publish(Float32(data=robot.clearance()))
        if scan_every and tick % scan_every == 0:
            laser = robot.laser
            scan = numpy_msg(LaserScan)()
            scan.header.frame_id, scan.header.stamp = p["laser_frame"], stamp
            scan.angle_min, scan.angle_max = laser.angle_min, laser.angle_max
            scan.angle_increment = laser.angle_increment
            scan.time_increment = 0.0
            scan.scan_time = scan_every / clock_rate
            scan.range_min, scan.range_max = laser.range_min, laser.range_max
            scan.ranges = robot.scan()
            scan.intensities = np.zeros(0, dtype=np.float32)
            scan_pub.publish(scan)
        if cloud_every and tick % cloud_every == 0:
            cloud_pub.publish(cloud_message(robot.cloud(), p["optical_frame"], stamp))
        tick += 1
        # pace on the wall clock (with our own clock, sleeping in ROS time would wait for ourselves)
        delay = wall_start + tick * wall_period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        elif delay < -0.5:
            wall_start = time.monotonic() - tick * wall_period  # fell behind: do not race to catch up
    return 0


if __name__ == "__main__":
    sys.exit(main())
