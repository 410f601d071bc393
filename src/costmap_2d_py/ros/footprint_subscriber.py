"""FootprintSubscriber: the robot's footprint from a costmap's footprint topic (Nav2's FootprintSubscriber).

A costmap publishes its padded footprint, placed at the robot's pose, on
`~<costmap>/footprint` (geometry_msgs/PolygonStamped, in the global frame).
`get_footprint_raw()` gives the last one as it came; `get_footprint_in_robot_frame()`
takes it back into `robot_base_frame` with the robot's pose at the
polygon's stamp (translated by -x, -y, then rotated by -yaw, as Nav2 does),
so that it can be placed at any other pose.

The last message is swapped in whole under `self._lock`; readers copy it out.
"""

import threading
from types import SimpleNamespace

from ..footprint import to_point_vector, transform_footprint
from ..host import ExtrapolationException, Stamp, TransformException, quaternion_to_yaw
from ..sensor_data import nsec_to_sec, stamp_to_nsec

POLYGON_STAMPED = "geometry_msgs/PolygonStamped"


class FootprintSubscriber:
    """Listens to `topic_name` (PolygonStamped) through `host` (default: rospy).

    robot_base_frame: the frame the footprint is wanted in;
    transform_tolerance: seconds; when tf has no transform at the polygon's
        stamp, the latest one is used if it is at most this much older.
    """

    def __init__(self, topic_name, robot_base_frame="base_link", transform_tolerance=0.3, host=None):
        if host is None:
            from .costmap_subscriber import _default_host

            host = _default_host()
        self.host = host
        self.topic_name = topic_name
        self.robot_base_frame = robot_base_frame
        self.transform_tolerance = float(transform_tolerance)
        self._lock = threading.Lock()
        self._last = None  # (points (N, 2), frame_id, stamp_ns)
        self._sub = host.subscribe(topic_name, POLYGON_STAMPED, self.footprint_callback, queue_size=1)

    def footprint_callback(self, msg):
        try:
            points = to_point_vector(msg.polygon)
            entry = (points, msg.header.frame_id, stamp_to_nsec(msg.header.stamp))
        except (ValueError, TypeError, AttributeError) as error:
            self.host.warn_throttle(5.0, "FootprintSubscriber %s: footprint dropped: %s" % (self.topic_name, error),
                                    key=(self.topic_name, "footprint"))
            return
        with self._lock:
            self._last = entry

    def is_footprint_received(self):
        with self._lock:
            return self._last is not None

    def get_footprint_raw(self):
        """(points (N, 2) float64, header) of the last polygon, or None; header has frame_id and stamp_ns."""
        with self._lock:
            last = self._last
        if last is None:
            return None
        points, frame_id, stamp_ns = last
        return points.copy(), SimpleNamespace(frame_id=frame_id, stamp_ns=stamp_ns)

    def get_footprint_in_robot_frame(self):
        """(points (N, 2), header) in robot_base_frame, or None when there is no
        footprint yet or no transform to take it there."""
        raw = self.get_footprint_raw()
        if raw is None:
            return None
        points, header = raw
        pose = self._robot_pose(header.frame_id, header.stamp_ns)
        if pose is None:
            return None
        x, y, yaw, stamp_ns = pose
        in_robot = transform_footprint(0.0, 0.0, -yaw, transform_footprint(-x, -y, 0.0, points))
        return in_robot, SimpleNamespace(frame_id=self.robot_base_frame, stamp_ns=stamp_ns)

    def _robot_pose(self, frame_id, stamp_ns):
        try:
            transform = self.host.lookup_transform(frame_id, self.robot_base_frame, Stamp.from_nsec(stamp_ns))
        except ExtrapolationException:
            try:
                transform = self.host.lookup_transform(frame_id, self.robot_base_frame, 0.0)
            except TransformException:
                return None
            if abs(transform.stamp - nsec_to_sec(stamp_ns)) > self.transform_tolerance:
                return None
        except TransformException:
            return None
        yaw = quaternion_to_yaw(*transform.get_quaternion())  # tf2::getYaw of the pose's orientation
        return (float(transform.translation[0]), float(transform.translation[1]), yaw,
                stamp_to_nsec(transform.stamp) if transform.stamp else stamp_ns)

    def shutdown(self):
        self._sub.unregister()
