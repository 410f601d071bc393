"""Observation and ObservationBuffer: sensor clouds in the global frame, kept for a while (observation_buffer.cpp).

An ObservationBuffer receives a sensor's points in the sensor's frame,
transforms them into the costmap's global frame the way tf2_sensor_msgs
does (float32 Eigen arithmetic), keeps the points whose height lies in
[min_obstacle_height, max_obstacle_height], and holds the resulting
Observations for observation_persistence seconds (or only the newest one
when that is 0). Times are compared in integer nanoseconds, as ros::Time
and ros::Duration do.
"""

import threading

import numpy as np

from costmap_2d_py.host import Stamp, Transform, TransformException
from costmap_2d_py.kernels import obstacle as _obstacle_kernels
from costmap_2d_py.sensor_data import nsec_to_sec, sec_to_nsec, stamp_to_nsec


def _duration_to_sec(nsec):
    """ros::Duration(nsec).toSec(): whole seconds plus 1e-9 * nanoseconds."""
    return nsec_to_sec(nsec)


class Observation:
    """One sensor reading in the global frame.

    origin: (3,) float64, the sensor origin (metres, global frame).
    cloud: (N, 3) float32, the points (metres, global frame).
    obstacle_range, raytrace_range: metres; marking uses points nearer than
    obstacle_range, clearing traces at most raytrace_range.
    obstacle_min_range, raytrace_min_range: metres (Nav2's, 0 by default):
    marking skips points nearer than obstacle_min_range, clearing starts
    raytrace_min_range along each ray.
    stamp: the cloud's stamp, given in seconds (or a Time-like), or exactly
    as integer nanoseconds with stamp_nsec=; kept as `stamp_nsec`.
    frame_id: the frame of origin and cloud.
    """

    __slots__ = ("origin", "cloud", "obstacle_range", "raytrace_range", "stamp_nsec", "frame_id",
                 "obstacle_min_range", "raytrace_min_range")

    def __init__(self, origin=(0.0, 0.0, 0.0), cloud=None, obstacle_range=0.0, raytrace_range=0.0,
                 stamp=0.0, frame_id="", stamp_nsec=None, obstacle_min_range=0.0, raytrace_min_range=0.0):
        self.origin = np.array(origin, dtype=np.float64).reshape(3)
        if cloud is None:
            cloud = np.zeros((0, 3), dtype=np.float32)
        cloud = np.asarray(cloud, dtype=np.float32)
        if cloud.ndim != 2 or cloud.shape[1] != 3:
            raise ValueError("an observation's cloud must be (N, 3), got shape %s" % (cloud.shape,))
        self.cloud = np.ascontiguousarray(cloud)
        self.obstacle_range = float(obstacle_range)
        self.raytrace_range = float(raytrace_range)
        self.obstacle_min_range = float(obstacle_min_range)
        self.raytrace_min_range = float(raytrace_min_range)
        self.stamp_nsec = int(stamp_nsec) if stamp_nsec is not None else stamp_to_nsec(stamp)
        self.frame_id = frame_id

    @property
    def stamp(self):
        return nsec_to_sec(self.stamp_nsec)

    def __repr__(self):
        return "Observation(origin=%s, %d points, obstacle_range=%g, raytrace_range=%g)" % (
            self.origin.tolist(), self.cloud.shape[0], self.obstacle_range, self.raytrace_range)


def transform_cloud(points, transform):
    """Apply a transform to (N, 3) float32 points as tf2_sensor_msgs'
    doTransform does: everything in float32, the rotation matrix built from
    the float32 quaternion with Eigen's toRotationMatrix formula, and each
    coordinate ((m0 * x + m1 * y) + m2 * z) + t, every step rounded to
    float32. Returns a new (N, 3) float32 array."""
    return _transform(points, transform, False, 0.0, 0.0)


def transform_and_filter_cloud(points, transform, min_z, max_z):
    """transform_cloud, keeping the points whose global z (as a double) is
    within [min_z, max_z] (the observation buffer's height filter; NaN is
    not), in one kernel pass. Returns a new (M, 3) float32 array."""
    return _transform(points, transform, True, min_z, max_z)


def _transform(points, transform, filter_z, min_z, max_z):
    qx, qy, qz, qw = transform.get_quaternion()
    tx, ty, tz = transform.translation.tolist()
    pts = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 3)
    return _obstacle_kernels.transform_points_quaternion_f32(pts, float(qx), float(qy), float(qz), float(qw),
                                                             tx, ty, tz, filter_z, float(min_z), float(max_z))


def transform_point(point, transform):
    """Apply a transform to one point in float64 as tf2::Transform does
    (basis row . p + origin, summed left to right). Returns (3,) float64."""
    p = np.asarray(point, dtype=np.float64).reshape(3)
    r = transform.rotation
    t = transform.translation
    return np.array([(r[i, 0] * p[0] + r[i, 1] * p[1] + r[i, 2] * p[2]) + t[i] for i in range(3)])


class ObservationBuffer:
    """The observations of one sensor source, in the global frame.

    topic_name: for log lines. observation_keep_time, expected_update_rate:
    seconds (0 = keep only the newest / never stale). min/max_obstacle_height:
    metres, global frame z. obstacle_range, raytrace_range: metres, passed on
    to each Observation. host: gives lookup_transform, now() and logging.
    global_frame: the costmap's frame. sensor_frame: the frame of the sensor
    origin ("" = the cloud's own frame). tf_tolerance: seconds, for
    set_global_frame. stale_warn_period: seconds between two "has not been
    updated" warnings (0: every check, as the reference).
    obstacle_min_range, raytrace_min_range: metres, Nav2's, passed on to
    each Observation (0 gives costmap_2d's behaviour).
    """

    def __init__(self, topic_name, observation_keep_time, expected_update_rate, min_obstacle_height,
                 max_obstacle_height, obstacle_range, raytrace_range, host, global_frame, sensor_frame,
                 tf_tolerance, stale_warn_period=0.0, obstacle_min_range=0.0, raytrace_min_range=0.0):
        self.host = host
        # 0: warn at every is_current() that finds the buffer stale, as the
        # reference does (every update cycle); > 0: at most once a period.
        self.stale_warn_period = float(stale_warn_period)
        self.topic_name = topic_name
        self.observation_keep_time_nsec = sec_to_nsec(observation_keep_time)
        self.expected_update_rate_nsec = sec_to_nsec(expected_update_rate)
        self.min_obstacle_height = float(min_obstacle_height)
        self.max_obstacle_height = float(max_obstacle_height)
        self.obstacle_range = float(obstacle_range)
        self.raytrace_range = float(raytrace_range)
        self.obstacle_min_range = float(obstacle_min_range)
        self.raytrace_min_range = float(raytrace_min_range)
        self.global_frame = global_frame
        self.sensor_frame = sensor_frame
        self.tf_tolerance = float(tf_tolerance)
        self.last_updated_nsec = sec_to_nsec(host.now())
        # newest first, as the reference's std::list with push_front
        self.observation_list = []
        self._lock = threading.RLock()

    # -- the reference's lock()/unlock() -------------------------------------
    def lock(self):
        self._lock.acquire()

    def unlock(self):
        self._lock.release()

    def __enter__(self):
        self._lock.acquire()
        return self

    def __exit__(self, *exc):
        self._lock.release()
        return False

    @property
    def observation_keep_time(self):
        return _duration_to_sec(self.observation_keep_time_nsec)

    @property
    def expected_update_rate(self):
        return _duration_to_sec(self.expected_update_rate_nsec)

    @property
    def last_updated(self):
        return nsec_to_sec(self.last_updated_nsec)

    def _lookup(self, target_frame, source_frame, stamp_sec):
        # tf2 answers a same-frame request with the identity before looking at the frames.
        if target_frame == source_frame:
            return Transform(np.eye(3), np.zeros(3), stamp_sec, target_frame, source_frame,
                             quaternion=(0.0, 0.0, 0.0, 1.0))
        return self.host.lookup_transform(target_frame, source_frame, stamp_sec)

    # -- buffering ------------------------------------------------------------
    def buffer_cloud(self, points, frame_id, stamp):
        """Add one cloud: points (N, 3) float32 in frame `frame_id`, stamped
        `stamp` (seconds, or a Time-like). Returns True when an observation
        was added, False when a transform failed (logged; nothing kept)."""
        points = np.asarray(points, dtype=np.float32)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError("buffer_cloud needs (N, 3) points, got shape %s" % (points.shape,))
        stamp_nsec = stamp_to_nsec(stamp)
        # exact to the nanosecond for the host (a float of epoch seconds is not)
        stamp_sec = Stamp.from_nsec(stamp_nsec)
        origin_frame = self.sensor_frame if self.sensor_frame != "" else frame_id
        try:
            origin_tf = self._lookup(self.global_frame, origin_frame, stamp_sec)
            # the sensor origin (0, 0, 0) in the global frame is the translation itself
            origin = np.array(origin_tf.translation, dtype=np.float64)
            # the same lookup twice gives the same transform: ask tf once
            cloud_tf = origin_tf if origin_frame == frame_id else self._lookup(self.global_frame, frame_id, stamp_sec)
        except TransformException as ex:
            self.host.error("TF Exception that should never happen for sensor frame: %s, cloud frame: %s, %s"
                            % (self.sensor_frame, frame_id, ex))
            return False
        global_cloud = transform_and_filter_cloud(points, cloud_tf, self.min_obstacle_height,
                                                  self.max_obstacle_height)
        observation = Observation(origin, global_cloud, self.obstacle_range, self.raytrace_range,
                                  frame_id=self.global_frame, stamp_nsec=stamp_nsec,
                                  obstacle_min_range=self.obstacle_min_range,
                                  raytrace_min_range=self.raytrace_min_range)
        self.observation_list.insert(0, observation)
        self.last_updated_nsec = sec_to_nsec(self.host.now())
        self.purge_stale_observations()
        return True

    def get_observations(self, observations=None):
        """Purge stale observations, then append the rest (newest first) to
        `observations` (a new list when None); returns that list."""
        self.purge_stale_observations()
        if observations is None:
            observations = []
        observations.extend(self.observation_list)
        return observations

    def purge_stale_observations(self):
        """Keep only the newest observation when the keep time is 0; else drop
        the first observation older than last_updated - keep_time and all
        after it."""
        if not self.observation_list:
            return
        if self.observation_keep_time_nsec == 0:
            del self.observation_list[1:]
            return
        for index, observation in enumerate(self.observation_list):
            if self.last_updated_nsec - observation.stamp_nsec > self.observation_keep_time_nsec:
                del self.observation_list[index:]
                return

    def is_current(self):
        """True when the buffer was updated within expected_update_rate (always
        when that is 0); warns each time it is not."""
        if self.expected_update_rate_nsec == 0:
            return True
        elapsed = _duration_to_sec(sec_to_nsec(self.host.now()) - self.last_updated_nsec)
        expected = _duration_to_sec(self.expected_update_rate_nsec)
        current = elapsed <= expected
        if not current:
            text = ("The %s observation buffer has not been updated for %.2f seconds, and it should be updated "
                    "every %.2f seconds." % (self.topic_name, elapsed, expected))
            if self.stale_warn_period > 0.0:
                self.host.warn_throttle(self.stale_warn_period, text, key=("stale observation buffer", id(self)))
            else:
                self.host.warn(text)
        return current

    def reset_last_updated(self):
        self.last_updated_nsec = sec_to_nsec(self.host.now())

    def set_global_frame(self, new_global_frame):
        """Move every buffered observation into `new_global_frame`; returns
        False (changing nothing more) when a transform is not available."""
        now = self.host.now()
        if new_global_frame != self.global_frame:
            try:
                self.host.lookup_transform(new_global_frame, self.global_frame, now, self.tf_tolerance)
            except TransformException as ex:
                self.host.error("Transform between %s and %s with tolerance %.2f failed: %s."
                                % (new_global_frame, self.global_frame, self.tf_tolerance, ex))
                return False
        for observation in self.observation_list:
            try:
                origin_tf = self._lookup(new_global_frame, self.global_frame, now)
                cloud_tf = self._lookup(new_global_frame, self.global_frame, observation.stamp)
            except TransformException as ex:
                self.host.error("TF Error attempting to transform an observation from %s to %s: %s"
                                % (self.global_frame, new_global_frame, ex))
                return False
            observation.origin = transform_point(observation.origin, origin_tf)
            observation.cloud = transform_cloud(observation.cloud, cloud_tf)
            observation.frame_id = new_global_frame
        self.global_frame = new_global_frame
        return True
