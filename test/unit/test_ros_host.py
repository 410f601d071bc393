"""Unit tests of RosHost (ros/ros_host.py) that need no master: its clock, its tf2 lookups, and the tf path from the bytes of a TFMessage.

rospy's clock is scripted (rospy.Time.now patched) and the transforms come
from a tf2_ros.Buffer fed by hand, so no node is initialised.
"""

import io
import struct
import threading
import types

import genpy
import numpy as np
import pytest
import rospy
import tf2_py
import tf2_ros
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from costmap_2d_py.host import Stamp
from costmap_2d_py.ros import ros_host
from costmap_2d_py.ros.ros_host import RosHost, RosNow, set_transforms_from_bytes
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

    def can_transform_core(self, target_frame, source_frame, when):
        # what RosHost.can_transform asks when there is no timeout
        self.asked.append(when)
        return self._buffer.can_transform_core(target_frame, source_frame, when)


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


def test_tf2_is_asked_the_seconds_rospy_time_would_have_given_it():
    """tf2_py turns the time it is given into seconds with to_sec(); a
    tf2_ros.Buffer's core calls get a float whose to_sec() is exactly
    rospy.Time(secs, nsecs).to_sec(), for every kind of stamp, and the
    rospy.Time itself where ros::Time cannot hold the stamp."""
    rng = np.random.default_rng(7)
    stamps = [0.0, 0, rospy.Time(0), Stamp(0, 1), Stamp(5, 2000000003), Stamp(4294967295, 999999999), EXACT]
    for secs, nsecs in zip(rng.integers(0, 1 << 32, 300), rng.integers(0, 10 ** 9, 300)):
        secs, nsecs = int(secs), int(nsecs)
        exact = rospy.Time(secs, nsecs)
        stamps += [exact, Stamp(secs, nsecs), stamp_to_sec(exact), RosNow(stamp_to_sec(exact), exact),
                   RosNow(stamp_to_sec(exact)), float(rng.uniform(0.0, 2e9))]
    for stamp in stamps:
        fast = ros_host._tf_time(stamp)
        assert type(fast.to_sec()) is float
        assert fast.to_sec() == ros_host._to_rostime(stamp).to_sec(), stamp
    for outside in (-0.5, Stamp(-1, 0), float("nan"), float("inf"), 4294967296.0, Stamp(4294967296, 0)):
        assert ros_host._tf_time(outside) is None
    with pytest.raises(TypeError):  # what rospy.Time says of a negative time, as before
        RosHost("/costmap_node", tf_buffer=tf2_ros.Buffer(debug=False)).can_transform("map", "base_link", -0.5)


def test_a_buffer_with_its_own_core_calls_is_asked_with_rospy_time():
    buffer = tf2_ros.Buffer(debug=False)
    assert isinstance(ros_host._core_time(buffer, EXACT), ros_host._TfTime)
    assert isinstance(ros_host._core_time(ros_host.CountingBuffer(debug=False), 3.25), ros_host._TfTime)
    recorded = ros_host._core_time(_RecordingBuffer(EXACT), 3.25)
    assert type(recorded) is rospy.Time and (recorded.secs, recorded.nsecs) == (3, 250000000)


def test_lookups_through_the_float_time_interpolate_as_rospy_time_lookups():
    """Between two transforms tf2 interpolates at the time asked: the host's
    answers equal tf2_ros's own with the rospy.Time, at exact stamps, at
    float seconds, and at 0 (the latest)."""
    buffer = tf2_ros.Buffer(rospy.Duration(10.0), debug=False)
    for secs, nsecs, x, qz in ((1700000000, 100000000, 1.0, 0.0), (1700000000, 300000000, 2.0, 0.6)):
        transform = TransformStamped()
        transform.header.stamp = rospy.Time(secs, nsecs)
        transform.header.frame_id, transform.child_frame_id = "map", "base_link"
        transform.transform.translation.x = x
        transform.transform.rotation.z, transform.transform.rotation.w = qz, (1.0 - qz * qz) ** 0.5
        buffer.set_transform(transform, "test")
    host = RosHost("/costmap_node", tf_buffer=buffer)
    for when in (rospy.Time(1700000000, 123456789), rospy.Time(1700000000, 250000000), rospy.Time(0)):
        expected = buffer.lookup_transform_core("map", "base_link", when)
        for stamp in (when, Stamp(when.secs, when.nsecs), RosNow(stamp_to_sec(when), when)):
            got = host.lookup_transform("map", "base_link", stamp)
            assert got.stamp == stamp_to_sec(expected.header.stamp)
            assert tuple(got.translation) == (expected.transform.translation.x, expected.transform.translation.y,
                                              expected.transform.translation.z)
            assert host.lookup_pose_2d("map", "base_link", stamp)[:2] == (expected.transform.translation.x,
                                                                          expected.transform.translation.y)
            assert host.can_transform("map", "base_link", stamp)
    assert not host.can_transform("map", "base_link", rospy.Time(1700000000, 310000000))
    with pytest.raises(ros_host.host_mod.ExtrapolationException):
        host.lookup_transform("map", "base_link", 1700000000.05)


def _tf_message():
    msg = TFMessage()
    for index, (parent, child, secs, nsecs) in enumerate(
            [("odom", "base_link", 10, 0), ("odom", "base_link", 10, 200000000), ("base_link", "laser", 10, 100)]):
        ts = TransformStamped()
        ts.header.frame_id, ts.child_frame_id = parent, child
        ts.header.stamp = genpy.Time(secs, nsecs)
        ts.transform.translation.x = 0.1 * (index + 1)
        ts.transform.translation.y = -0.05 * index
        ts.transform.rotation.z, ts.transform.rotation.w = 0.6, 0.8
        msg.transforms.append(ts)
    buff = io.BytesIO()
    msg.serialize(buff)
    return msg, buff.getvalue()


def test_bytes_feed_the_buffer_as_the_messages_do():
    msg, raw = _tf_message()
    ours, reference = tf2_py.BufferCore(rospy.Duration(10)), tf2_py.BufferCore(rospy.Duration(10))
    assert set_transforms_from_bytes(ours.set_transform, raw, "pub", TransformStamped()) == 3
    for ts in msg.transforms:
        reference.set_transform(ts, "pub")
    assert ours.all_frames_as_yaml() == reference.all_frames_as_yaml()
    for target, source, when in (("odom", "laser", rospy.Time(10, 100)), ("odom", "laser", rospy.Time(0)),
                                 ("odom", "base_link", rospy.Time(10, 100000000))):
        a = ours.lookup_transform_core(target, source, when)
        b = reference.lookup_transform_core(target, source, when)
        assert (a.transform, a.header.stamp) == (b.transform, b.header.stamp)
    # interpolated half-way between the two odom -> base_link transforms
    assert ours.lookup_transform_core("odom", "base_link", rospy.Time(10, 100000000)).transform.translation.x \
        == pytest.approx(0.15)


def test_bytes_feed_the_stamp_genpy_deserializes_even_past_a_second_of_nanoseconds():
    # a publisher may put nanoseconds of a second or more on the wire:
    # TFMessage.deserialize keeps them as they are (no canon, unlike a lone
    # Header's), and tf2 gets that Time's to_sec; the bytes path must give
    # tf2 the very same double
    _, raw = _tf_message()
    wire = bytearray(raw)
    struct.pack_into("<II", wire, 4 + 4, 9, 1999999999)  # the first transform's stamp: 9 s + 1.999999999 s
    wire = bytes(wire)
    decoded = TFMessage().deserialize(wire)
    assert (decoded.transforms[0].header.stamp.secs, decoded.transforms[0].header.stamp.nsecs) == (9, 1999999999)
    ours, reference = tf2_py.BufferCore(rospy.Duration(10)), tf2_py.BufferCore(rospy.Duration(10))
    scratch = TransformStamped()
    assert set_transforms_from_bytes(ours.set_transform, wire, "pub", scratch) == 3
    for ts in decoded.transforms:
        reference.set_transform(ts, "pub")
    assert ours.all_frames_as_yaml() == reference.all_frames_as_yaml()
    for when in (rospy.Time(10, 999999999), rospy.Time(10, 500000000), rospy.Time(0)):
        a = ours.lookup_transform_core("odom", "base_link", when)
        b = reference.lookup_transform_core("odom", "base_link", when)
        assert (a.transform, a.header.stamp) == (b.transform, b.header.stamp)


def test_a_truncated_message_raises_after_feeding_the_whole_transforms_before_it():
    _, raw = _tf_message()
    fed = []
    with pytest.raises((IndexError, struct.error)):
        set_transforms_from_bytes(lambda ts, who: fed.append(ts.child_frame_id), raw[:-30], "pub", TransformStamped())
    assert fed == ["base_link", "base_link"]


class _FakeSubscriber:
    """rospy.Subscriber's part that _RosSubscription uses; a construction
    can be held until the test lets it finish."""

    made = []
    hold = None  # a threading.Event the next construction waits for

    def __init__(self, topic, data_class, callback, queue_size=None):
        self.impl = type("Impl", (), {"connections": [], "add_connection": None, "callbacks": []})()
        self.unregistered = False
        hold, _FakeSubscriber.hold = _FakeSubscriber.hold, None
        if hold is not None:
            _FakeSubscriber.entered.set()
            hold.wait(10.0)
        _FakeSubscriber.made.append(self)

    def unregister(self):
        self.unregistered = True


def test_unregister_during_a_reopen_unregisters_the_new_subscriber(monkeypatch):
    """advertise() reopens a subscription as a filtering one (another
    thread); an unregister() while that new rospy.Subscriber is being made
    must not leave it registered."""

    monkeypatch.setattr(rospy, "Subscriber", _FakeSubscriber)
    _FakeSubscriber.made = []
    shared = ros_host._Shared(None, 10.0)
    sub = ros_host._RosSubscription(shared, "/footprint", "geometry_msgs/Polygon", lambda msg: None, 1)
    sub.open(filtered=False)
    release = threading.Event()
    _FakeSubscriber.hold, _FakeSubscriber.entered = release, threading.Event()
    reopen = threading.Thread(target=sub.open, args=(True,))
    reopen.start()
    assert _FakeSubscriber.entered.wait(10.0)
    closer = threading.Thread(target=sub.unregister)
    closer.start()
    closer.join(0.3)  # it waits for the reopen (without the lock it is done by now)
    release.set()
    reopen.join(10.0)
    closer.join(10.0)
    assert len(_FakeSubscriber.made) == 2
    assert all(made.unregistered for made in _FakeSubscriber.made)
    sub.open(filtered=True)  # after unregister(): makes nothing
    assert len(_FakeSubscriber.made) == 2


def test_lookup_pose_2d_is_the_pose_of_lookup_transform_bit_for_bit():
    """RosHost.lookup_pose_2d reads tf2's message fields directly; it gives
    exactly what Host.lookup_pose_2d derives from lookup_transform's
    Transform, and raises the same exceptions."""
    from costmap_2d_py import host as host_mod

    rng = np.random.default_rng(11)
    buffer = tf2_ros.Buffer(rospy.Duration(100.0), debug=False)
    host = RosHost("/costmap_node", tf_buffer=buffer)
    for k in range(60):
        ts = TransformStamped()
        ts.header.frame_id, ts.child_frame_id = "odom", "base_link"
        ts.header.stamp = rospy.Time(10 + k, 0)
        ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = rng.normal(size=3) * 5
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        (ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z,
         ts.transform.rotation.w) = q
        buffer.set_transform(ts, "test")
    for stamp in list(np.linspace(10.0, 69.0, 97)) + [0.0]:
        expected = host_mod.Host.lookup_pose_2d(host, "odom", "base_link", float(stamp))
        assert host.lookup_pose_2d("odom", "base_link", float(stamp)) == expected
    for args, error in ((("odom", "nowhere", 20.0), host_mod.LookupException),
                        (("odom", "base_link", 80.0), host_mod.ExtrapolationException)):
        with pytest.raises(error):
            host.lookup_pose_2d(*args)


def _transform(parent, child, secs):
    transform = TransformStamped()
    transform.header.stamp = rospy.Time(secs, 0)
    transform.header.frame_id = parent
    transform.child_frame_id = child
    transform.transform.rotation.w = 1.0
    return transform


def test_the_counting_buffer_counts_every_change_once_it_is_in():
    from costmap_2d_py.ros.ros_host import CountingBuffer

    buffer = CountingBuffer(rospy.Duration(10.0), debug=False)
    seen = []
    original = tf2_ros.Buffer.set_transform

    def spy(self, transform, authority):
        seen.append(self.generation)  # the count moves after the transform is in, not before
        return original(self, transform, authority)

    assert buffer.generation == 0
    tf2_ros.Buffer.set_transform, saved = spy, tf2_ros.Buffer.set_transform
    try:
        buffer.set_transform(_transform("odom", "base_link", 10), "test")
    finally:
        tf2_ros.Buffer.set_transform = saved
    assert seen == [0] and buffer.generation == 1
    buffer.set_transform_static(_transform("base_link", "laser", 0), "test")
    assert buffer.generation == 2 and buffer.can_transform_core("odom", "laser", rospy.Time(10, 0))[0]
    buffer.clear()
    assert buffer.generation == 3 and not buffer.can_transform_core("odom", "base_link", rospy.Time(10, 0))[0]

    # two feeding threads (/tf and /tf_static) lose no count
    def feed(k):
        for i in range(500):
            buffer.set_transform(_transform("odom", "base_%d" % k, 10 + i), "test")

    threads = [threading.Thread(target=feed, args=(k,)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert buffer.generation == 3 + 4 * 500


def test_transform_generation_only_for_the_buffer_the_host_made():
    from costmap_2d_py.ros.ros_host import CountingBuffer

    handed_in = RosHost(tf_buffer=tf2_ros.Buffer(rospy.Duration(10.0), debug=False))
    assert handed_in.transform_generation() is None  # its owner feeds it unseen
    counted = RosHost(tf_buffer=CountingBuffer(rospy.Duration(10.0), debug=False))
    counted._shared.tf_buffer.set_transform(_transform("odom", "base_link", 10), "test")
    assert counted.transform_generation() == 1


def test_a_tf_message_counts_once_after_all_its_transforms_are_in(monkeypatch):
    from costmap_2d_py.ros.ros_host import CountingBuffer, WireTransformListener

    monkeypatch.setattr(rospy.rostime, "_rostime_initialized", True)
    monkeypatch.setattr(rospy.rostime, "_rostime_current", rospy.Time(11, 0))

    buffer = CountingBuffer(rospy.Duration(10.0), debug=False)
    listener = WireTransformListener.__new__(WireTransformListener)  # no subscriptions: fed by hand
    listener.buffer = buffer
    listener._host = None
    listener.last_update = rospy.Time(0)
    listener.last_update_lock = threading.Lock()
    listener._scratch = {False: (threading.Lock(), TransformStamped()), True: (threading.Lock(), TransformStamped())}
    message = TFMessage([_transform("odom", "base_link", 10), _transform("base_link", "laser", 10)])
    out = io.BytesIO()
    message.serialize(out)
    raw = rospy.AnyMsg()
    raw._buff = out.getvalue()
    raw._connection_header = {"type": "tf2_msgs/TFMessage", "callerid": "/test"}
    seen = []
    original = buffer._changed
    buffer._changed = lambda: (seen.append(buffer.can_transform_core("odom", "laser", rospy.Time(10, 0))[0]),
                               original())
    listener._feeders = ros_host._feeders(buffer)  # made as __init__ makes them, with the spy in place
    listener._feed(raw, False)
    assert seen == [True] and buffer.generation == 1  # once, with both transforms in
    raw._buff = raw._buff[:-20]  # truncated: the first transform is kept, and counted
    listener._feed(raw, False)
    assert buffer.generation == 2


def test_a_burst_of_tf_messages_is_fed_as_its_messages_would_be(monkeypatch):
    """A RawBatch (lean_receive: what one receive of /tf brought) feeds every
    message's transforms in order, counts the change once after the last,
    and drops a malformed message alone, keeping those around it."""
    from costmap_2d_py.ros import lean_receive
    from costmap_2d_py.ros.ros_host import CountingBuffer, WireTransformListener

    monkeypatch.setattr(rospy.rostime, "_rostime_initialized", True)
    monkeypatch.setattr(rospy.rostime, "_rostime_current", rospy.Time(12, 0))
    buffer = CountingBuffer(rospy.Duration(10.0), debug=False)
    listener = WireTransformListener.__new__(WireTransformListener)  # no subscriptions: fed by hand
    listener.buffer = buffer
    drops = []
    listener._host = types.SimpleNamespace(warn_throttle=lambda period, text, key=None: drops.append(text))
    listener.last_update = rospy.Time(0)
    listener.last_update_lock = threading.Lock()
    listener._scratch = {False: (threading.Lock(), TransformStamped()), True: (threading.Lock(), TransformStamped())}
    listener._feeders = ros_host._feeders(buffer)
    bodies = []
    for secs in (10, 11):
        out = io.BytesIO()
        TFMessage([_transform("odom", "base_link", secs), _transform("base_link", "laser", secs)]).serialize(out)
        bodies.append(out.getvalue())
    out = io.BytesIO()
    TFMessage([_transform("odom", "base_link", 12)]).serialize(out)
    bodies.insert(1, out.getvalue()[:-20])  # a malformed message between the two
    batch = lean_receive.RawBatch(bodies)
    batch._connection_header = {"type": "tf2_msgs/TFMessage", "callerid": "/test"}
    listener._feed(batch, False)
    assert buffer.generation == 1
    assert len(drops) == 1 and "malformed TFMessage from /test" in drops[0]
    for secs in (10, 11):
        assert buffer.can_transform_core("odom", "laser", rospy.Time(secs, 0))[0]
    assert buffer.lookup_transform_core("odom", "base_link", rospy.Time(0)).header.stamp == rospy.Time(11, 0)


def _laser_scan_raw(secs, frame="laser"):
    from sensor_msgs.msg import LaserScan

    scan = LaserScan()
    scan.header.stamp = rospy.Time(secs, 0)
    scan.header.frame_id = frame
    scan.angle_min, scan.angle_max, scan.angle_increment = -0.5, 0.5, 0.5
    scan.range_min, scan.range_max = 0.1, 5.0
    scan.ranges = [1.0, 2.0, 3.0]
    buffer = io.BytesIO()
    scan.serialize(buffer)
    raw = rospy.AnyMsg()
    raw._buff = buffer.getvalue()
    raw._connection_header = {"type": LaserScan._type, "md5sum": LaserScan._md5sum, "callerid": "/laser"}
    return raw


def test_a_sensor_message_waits_for_the_loop_sees_its_arrival_time_and_is_kept_at_unregister(monkeypatch):
    """While a drainer is open (an update loop runs) a raw sensor message
    waits: its callback runs at the drain, where host.now() is the time it
    came; one still waiting when its subscription ends is delivered first;
    with no drainer it is delivered at once."""
    from costmap_2d_py.ros import deferred

    monkeypatch.setattr(rospy, "Subscriber", _FakeSubscriber)
    deliveries = deferred.Deliveries()
    monkeypatch.setattr(ros_host, "_DELIVERIES", deliveries)
    clock = [rospy.Time(100, 0)]
    monkeypatch.setattr(rospy.Time, "now", staticmethod(lambda: clock[0]))
    host = RosHost("/costmap_node", tf_buffer=tf2_ros.Buffer(rospy.Duration(10.0), debug=False))
    got = []
    sub = ros_host._RosSubscription(ros_host._Shared(None, 10.0), "/scan", "sensor_msgs/LaserScan",
                                    lambda msg: got.append((msg.header.stamp.secs, list(msg.ranges), host.now())), 1)
    sub.open(filtered=False)
    sub._deliver_wire(_laser_scan_raw(7))
    assert [(s, r) for s, r, _ in got] == [(7, [1.0, 2.0, 3.0])] and got[0][2] == 100.0  # no loop: at once
    loop = host.deferred_deliveries()  # what Costmap2DROS's update loop opens
    clock[0] = rospy.Time(101, 0)
    sub._deliver_wire(_laser_scan_raw(8))
    clock[0] = rospy.Time(102, 500000000)
    sub._deliver_wire(_laser_scan_raw(9))
    assert len(got) == 1 and deliveries.pending() == 2
    clock[0] = rospy.Time(103, 0)
    loop.drain()
    assert [(s, t) for s, _, t in got[1:]] == [(8, 101.0), (9, 102.5)]
    assert host.now() == 103.0  # outside a delivery: the clock
    sub._deliver_wire(_laser_scan_raw(10))
    sub.unregister()
    assert [s for s, _, _ in got] == [7, 8, 9, 10]
    loop.close()
