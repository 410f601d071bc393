"""Unit tests of RosHost (ros/ros_host.py) that need no master: its clock and its tf2 lookups.

rospy's clock is scripted (rospy.Time.now patched) and the transforms come
from a tf2_ros.Buffer fed by hand, so no node is initialised.
"""

import threading

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from costmap_2d_py.ros.ros_host import RosHost
from costmap_2d_py.sensor_data import stamp_to_sec

# A time whose float seconds do not give its nanoseconds back: at 1.7e9 s a
# double holds 0.24 us steps, so 123456789 ns comes back as 123456768 ns.
EXACT = rospy.Time(1700000000, 123456789)


class _RecordingBuffer:
    """A tf2_ros.Buffer holding base_link -> map at one stamp, that keeps
    the rospy.Time of every question it is asked (tf2's Python binding
    itself goes through float seconds: the exactness is RosHost's part)."""

    def __init__(self, stamp):
        self._buffer = tf2_ros.Buffer(rospy.Duration(10.0), debug=False)
        transform = TransformStamped()
        transform.header.stamp = stamp
        transform.header.frame_id = "map"
        transform.child_frame_id = "base_link"
        transform.transform.rotation.w = 1.0
        self._buffer.set_transform(transform, "test")
        self.asked = []

    def lookup_transform_core(self, target_frame, source_frame, when):
        self.asked.append(when)
        return self._buffer.lookup_transform_core(target_frame, source_frame, when)

    def can_transform(self, target_frame, source_frame, when, timeout):
        self.asked.append(when)
        return self._buffer.can_transform(target_frame, source_frame, when, timeout)


def test_a_now_reading_stays_exact_while_other_threads_read_the_clock(monkeypatch):
    """A stamp from now() is asked of tf as exactly the rospy.Time it was
    read as, however many now() calls other threads make in between (the
    update thread's pose lookup, the callbacks' clock reads)."""
    assert int(round(stamp_to_sec(EXACT) * 1e9)) != EXACT.to_nsec()  # the float alone is not enough
    clock = iter([rospy.Time(1699999000 + k, 0) for k in range(63)] + [EXACT]
                 + [rospy.Time(1700000001 + k, 0) for k in range(64)])
    clock_lock = threading.Lock()

    def now():
        with clock_lock:
            return next(clock)

    monkeypatch.setattr(rospy.Time, "now", staticmethod(now))
    buffer = _RecordingBuffer(EXACT)
    host = RosHost("/costmap_node", tf_buffer=buffer)
    for _ in range(63):
        host.now()
    stamp = host.now()  # the update thread reads the clock ...
    assert stamp == stamp_to_sec(EXACT)
    other = threading.Thread(target=host.now, name="a callback reading the clock")
    other.start()  # ... another thread reads it too ...
    other.join()
    # ... and the update thread looks its pose up at the time it read
    assert host.can_transform("map", "base_link", stamp)
    host.lookup_transform("map", "base_link", stamp)
    assert [(t.secs, t.nsecs) for t in buffer.asked] == [(EXACT.secs, EXACT.nsecs)] * 2


def test_two_readings_with_the_same_float_seconds_keep_their_own_times(monkeypatch):
    """Two threads that read the clock 20 ns apart get the same float
    seconds; each is still asked of tf as the time it read."""
    later = rospy.Time(EXACT.secs, EXACT.nsecs + 20)
    assert stamp_to_sec(later) == stamp_to_sec(EXACT)
    clock = iter([EXACT, later])
    monkeypatch.setattr(rospy.Time, "now", staticmethod(lambda: next(clock)))
    buffer = _RecordingBuffer(EXACT)
    host = RosHost("/costmap_node", tf_buffer=buffer)
    stamp = host.now()
    other = threading.Thread(target=host.now, name="a callback reading the clock")
    other.start()
    other.join()
    host.lookup_transform("map", "base_link", stamp)
    assert [(t.secs, t.nsecs) for t in buffer.asked] == [(EXACT.secs, EXACT.nsecs)]


def test_float_seconds_from_elsewhere_are_taken_to_the_nearest_nanosecond():
    """A stamp that did not come from now() (a message's float seconds,
    arithmetic on a reading) is asked as the nearest nanosecond."""
    buffer = _RecordingBuffer(rospy.Time(1700000000, 500000000))
    host = RosHost("/costmap_node", tf_buffer=buffer)
    assert host.lookup_transform("map", "base_link", 1700000000.5).stamp == 1700000000.5
    assert host.can_transform("map", "base_link", 1700000000.25 + 0.25)
    assert [(t.secs, t.nsecs) for t in buffer.asked] == [(1700000000, 500000000)] * 2
