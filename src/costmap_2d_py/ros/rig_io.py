"""The rig's node I/O: the simulated robot's and the map publisher's topics, tf, /clock, parameters and logs, built from arrays.

sim/robot.py and sim/map_publisher.py compute; the two node classes here
are all they say to ROS. Stamps come in as int nanoseconds.
"""

import time

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped, Twist
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry
from nav_msgs.srv import GetMap, GetMapResponse
from rosgraph_msgs.msg import Clock
from rospy.numpy_msg import numpy_msg
from sensor_msgs.msg import LaserScan, PointCloud2, PointField
from std_msgs.msg import Float32
from tf2_msgs.msg import TFMessage

from .conversions import time_from_ns


def own_arguments(argv):
    """The command line without ROS's remappings and special arguments (rospy.myargv)."""
    return rospy.myargv(argv)


def transform_stamped(parent, child, t_ns, xyz, quaternion):
    """A geometry_msgs/TransformStamped from a translation and an (x, y, z, w) quaternion."""
    t = TransformStamped()
    t.header.frame_id = parent
    t.header.stamp = time_from_ns(t_ns)
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(v) for v in xyz)
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
     t.transform.rotation.w) = (float(v) for v in quaternion)
    return t


def cloud_message(points, frame_id, t_ns):
    """(height, width, 3) float32 -> numpy_msg(sensor_msgs/PointCloud2) with
    x, y, z float32 at offsets 0, 4, 8 and point_step 16 (NaN: no return)."""
    height, width = points.shape[:2]
    packed = np.zeros((height, width, 4), dtype="<f4")
    packed[:, :, :3] = points
    msg = numpy_msg(PointCloud2)()
    msg.header.frame_id = frame_id
    msg.header.stamp = time_from_ns(t_ns)
    msg.height, msg.width = height, width
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate("xyz")]
    msg.is_bigendian = False
    msg.point_step = 16
    msg.row_step = 16 * width
    msg.data = packed.tobytes()  # uint8[] goes out as bytes
    msg.is_dense = bool(np.isfinite(points).all())
    return msg


def scan_message(frame, t_ns, laser, scan_time, ranges):
    """numpy_msg(sensor_msgs/LaserScan) of `laser`'s geometry (a
    sim.world.LaserModel) with `ranges` (float32), no intensities."""
    scan = numpy_msg(LaserScan)()
    scan.header.frame_id, scan.header.stamp = frame, time_from_ns(t_ns)
    scan.angle_min, scan.angle_max = laser.angle_min, laser.angle_max
    scan.angle_increment = laser.angle_increment
    scan.time_increment = 0.0
    scan.scan_time = scan_time
    scan.range_min, scan.range_max = laser.range_min, laser.range_max
    scan.ranges = np.asarray(ranges, dtype=np.float32)
    scan.intensities = np.zeros(0, dtype=np.float32)
    return scan


def grid_message(grid, stamp):
    """map_io.MapGrid -> numpy_msg(nav_msgs/OccupancyGrid) stamped `stamp` (a
    rospy.Time), as map_server publishes it (map_load_time = the stamp)."""
    msg = numpy_msg(OccupancyGrid)()
    msg.header.frame_id = grid.frame
    msg.header.stamp = stamp
    info = msg.info
    info.map_load_time = stamp
    info.resolution = float(grid.resolution)
    info.width = grid.width
    info.height = grid.height
    info.origin.position.x = float(grid.origin_x)
    info.origin.position.y = float(grid.origin_y)
    info.origin.position.z = 0.0
    qx, qy, qz, qw = grid.origin_quaternion()
    info.origin.orientation.x, info.origin.orientation.y = qx, qy
    info.origin.orientation.z, info.origin.orientation.w = qz, qw
    msg.data = grid.data.reshape(-1)
    return msg


class _RigNode:
    """A rospy node: init, private parameters, logs, clock."""

    def __init__(self, name, argv, **init_options):
        self.args = own_arguments(argv)
        rospy.init_node(name, argv=argv, **init_options)

    @staticmethod
    def private_param(name, default=None):
        return rospy.get_param("~" + name, default)

    @staticmethod
    def private_params(names):
        """{name: value} of the private parameters among `names` that are set."""
        return {name: rospy.get_param("~" + name) for name in names if rospy.has_param("~" + name)}

    @property
    def use_sim_time(self):
        return bool(rospy.get_param("/use_sim_time", False))

    @staticmethod
    def now_ns():
        """ROS time (simulated or wall) in nanoseconds; 0 before a clock runs."""
        return rospy.Time.now().to_nsec()

    @staticmethod
    def is_shutdown():
        return rospy.is_shutdown()

    @staticmethod
    def spin():
        rospy.spin()

    loginfo = staticmethod(rospy.loginfo)
    logwarn = staticmethod(rospy.logwarn)
    logfatal = staticmethod(rospy.logfatal)


class SimRobotNode(_RigNode):
    """The simulated robot's outputs: /clock, /tf and the static tree,
    odometry, a LaserScan, an organised PointCloud2."""

    def advertise(self, own_clock, odom_topic, scan_topic, cloud_topic):
        self._clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if own_clock else None
        self._tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=100)
        self._odom_pub = rospy.Publisher(odom_topic, Odometry, queue_size=10)
        self._scan_pub = rospy.Publisher(scan_topic, numpy_msg(LaserScan), queue_size=5)
        self._cloud_pub = rospy.Publisher(cloud_topic, numpy_msg(PointCloud2), queue_size=2)
        self._static = tf2_ros.StaticTransformBroadcaster()

    def follow_velocity_commands(self, cmd_vel_topic):
        """Subscribe geometry_msgs/Twist on cmd_vel_topic, and advertise ~clearance (std_msgs/Float32)."""
        self._clearance_pub = rospy.Publisher("~clearance", Float32, queue_size=10)
        self._command = None  # ((v, w), ROS time of arrival in ns), swapped whole by rospy's thread

        def on_twist(msg):
            self._command = ((float(msg.linear.x), float(msg.angular.z)), self.now_ns())

        self._cmd_vel_sub = rospy.Subscriber(cmd_vel_topic, Twist, on_twist, queue_size=1)

    def velocity_command(self):
        """The last velocity command and when it came: ((v m/s, w rad/s), t_ns), or None before one."""
        return self._command

    def publish_clearance(self, metres):
        self._clearance_pub.publish(Float32(data=float(metres)))

    def send_static_transforms(self, transforms):
        """[(parent, child, (x, y, z), (qx, qy, qz, qw))], latched on /tf_static, stamped 0."""
        self._static.sendTransform([transform_stamped(parent, child, 0, xyz, q)
                                    for parent, child, xyz, q in transforms])

    def publish_clock(self, t_ns):
        self._clock_pub.publish(Clock(clock=time_from_ns(t_ns)))

    def publish_odometry(self, frame, child, t_ns, x, y, quaternion, v, w):
        """odom -> base on /tf, and the same pose (with the twist) as nav_msgs/Odometry."""
        self._tf_pub.publish(TFMessage([transform_stamped(frame, child, t_ns, (x, y, 0.0), quaternion)]))
        odom = Odometry()
        odom.header.frame_id, odom.header.stamp, odom.child_frame_id = frame, time_from_ns(t_ns), child
        odom.pose.pose.position.x, odom.pose.pose.position.y = x, y
        (odom.pose.pose.orientation.x, odom.pose.pose.orientation.y, odom.pose.pose.orientation.z,
         odom.pose.pose.orientation.w) = quaternion
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = v, w
        self._odom_pub.publish(odom)

    def publish_scan(self, frame, t_ns, laser, scan_time, ranges):
        """A LaserScan of `laser`'s geometry (a sim.world.LaserModel) with `ranges` (float32)."""
        self._scan_pub.publish(scan_message(frame, t_ns, laser, scan_time, ranges))

    def publish_cloud(self, frame, t_ns, points):
        self._cloud_pub.publish(cloud_message(points, frame, t_ns))


class MapServerNode(_RigNode):
    """map_server's publishing half: `map` and `map_metadata` latched, the
    `static_map` service."""

    def __init__(self, name, argv):
        super().__init__(name, argv, anonymous=False)

    def serve_map(self, grid):
        """Publish `grid` (a map_io.MapGrid) stamped with the time of loading
        (in simulated time, once a clock runs) and serve it."""
        if self.use_sim_time:
            while rospy.Time.now().is_zero() and not rospy.is_shutdown():
                time.sleep(0.01)
        msg = grid_message(grid, rospy.Time.now())
        rospy.loginfo("Read a %d X %d map @ %.3f m/cell" % (grid.width, grid.height, grid.resolution))
        self._metadata_pub = rospy.Publisher("map_metadata", MapMetaData, queue_size=1, latch=True)
        self._metadata_pub.publish(msg.info)
        self._map_pub = rospy.Publisher("map", numpy_msg(OccupancyGrid), queue_size=1, latch=True)
        self._map_pub.publish(msg)

        def serve(_request):
            rospy.loginfo("Sending map")
            return GetMapResponse(map=msg)

        self._service = rospy.Service("static_map", GetMap, serve)
