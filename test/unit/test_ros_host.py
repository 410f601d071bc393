"""ros_host: the tf path from the bytes of a TFMessage (no master needed)."""

import io
import struct

import pytest

rospy = pytest.importorskip("rospy")
tf2_py = pytest.importorskip("tf2_py")

import genpy  # noqa: E402
from geometry_msgs.msg import TransformStamped  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

from costmap_2d_py.ros.ros_host import set_transforms_from_bytes  # noqa: E402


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


def test_a_truncated_message_raises_after_feeding_the_whole_transforms_before_it():
    _, raw = _tf_message()
    fed = []
    with pytest.raises((IndexError, struct.error)):
        set_transforms_from_bytes(lambda ts, who: fed.append(ts.child_frame_id), raw[:-30], "pub", TransformStamped())
    assert fed == ["base_link", "base_link"]
