"""Tests of ros/footprint_subscriber.py: the costmap's footprint topic taken back into the robot frame, no master."""

import math
from types import SimpleNamespace as Msg

import numpy as np

from costmap_2d_py.footprint import transform_footprint
from costmap_2d_py.host import InMemoryHost, StaticTransforms
from costmap_2d_py.ros.footprint_subscriber import FootprintSubscriber

TOPIC = "/costmap_node/costmap/footprint"
ROBOT = np.array([[0.3, 0.2], [-0.25, 0.2], [-0.25, -0.2], [0.3, -0.2]])


def polygon_stamped(points, frame_id="map", stamp=4.0):
    return Msg(header=Msg(frame_id=frame_id, stamp=stamp),
               polygon=Msg(points=[Msg(x=float(x), y=float(y), z=0.0) for x, y in points]))


def test_footprint_back_in_the_robot_frame():
    transforms = StaticTransforms()
    transforms.set("map", "base_link", (1.5, -2.0, 0.0), yaw=0.7)
    host = InMemoryHost("/client", transforms=transforms)
    sub = FootprintSubscriber(TOPIC, "base_link", host=host)
    assert sub.get_footprint_raw() is None and sub.get_footprint_in_robot_frame() is None
    placed = transform_footprint(1.5, -2.0, 0.7, ROBOT)
    host.publish(TOPIC, polygon_stamped(placed))
    raw, header = sub.get_footprint_raw()
    assert np.array_equal(raw, placed) and header.frame_id == "map" and header.stamp_ns == 4 * 10 ** 9
    points, header = sub.get_footprint_in_robot_frame()
    assert header.frame_id == "base_link"
    # Nav2's two steps: translate by (-x, -y), then rotate by -yaw
    c, s = math.cos(-0.7), math.sin(-0.7)
    want = [((px - 1.5) * c - (py + 2.0) * s, (px - 1.5) * s + (py + 2.0) * c) for px, py in placed]
    assert np.allclose(points, want, rtol=0, atol=1e-15)
    assert np.allclose(points, ROBOT, rtol=0, atol=1e-12)


def test_no_transform_no_footprint():
    host = InMemoryHost("/client")
    sub = FootprintSubscriber(TOPIC, "base_link", host=host)
    host.publish(TOPIC, polygon_stamped(ROBOT, frame_id="odom"))
    assert sub.get_footprint_raw() is not None
    assert sub.get_footprint_in_robot_frame() is None


def test_malformed_polygon_is_dropped_and_the_last_good_one_kept():
    host = InMemoryHost("/client")
    sub = FootprintSubscriber(TOPIC, "base_link", host=host)
    host.publish(TOPIC, polygon_stamped(ROBOT))
    host.publish(TOPIC, Msg(header=Msg(frame_id="map", stamp=5.0), polygon=Msg(points=[Msg(x="a", y=0.0)])))
    raw, header = sub.get_footprint_raw()
    assert np.array_equal(raw, ROBOT) and header.stamp_ns == 4 * 10 ** 9
    assert len(host.messages("warn")) == 1 and TOPIC in host.messages("warn")[0]
