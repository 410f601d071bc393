"""Tests of ros/markers.py: marked voxels -> cube centres, and the packed Marker serialisation
(costmap_2d_markers.cpp's output, message classes only, no master)."""

import io
from types import SimpleNamespace

import genpy
import numpy as np
import pytest
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from costmap_2d_py.ros import markers


def serialize(msg):
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()


def columns():
    """3 x 2 columns of 4 voxels: (1, 0) marked at z 0 and unknown at z 2,
    (2, 1) marked at z 3, (0, 1) all unknown, the rest free."""
    data = np.zeros(6, dtype=np.uint32)
    data[0 * 3 + 1] = (1 << 0) | (1 << 16) | (1 << 2)
    data[1 * 3 + 2] = (1 << 3) | (1 << 19)
    data[1 * 3 + 0] = 0xFFFF
    return data


def test_marked_voxel_centres():
    pts = markers.marked_voxel_centres(columns(), 3, 2, 4, (1.0, -2.0, 0.5), (0.1, 0.2, 0.25))
    np.testing.assert_allclose(pts, [[1.15, -1.9, 0.625], [1.25, -1.7, 1.375]])
    assert markers.marked_voxel_centres(np.zeros(6, dtype=np.uint32), 3, 2, 4, (0, 0, 0), (1, 1, 1)).shape == (0, 3)


def test_marked_voxel_centres_order_is_y_then_x_then_z():
    data = np.zeros(4, dtype=np.uint32)
    data[:] = (1 << 0) | (1 << 16) | (1 << 1) | (1 << 17)  # every column marked at z 0 and 1
    pts = markers.marked_voxel_centres(data, 2, 2, 2, (0, 0, 0), (1, 1, 1))
    assert pts.tolist() == [[0.5, 0.5, 0.5], [0.5, 0.5, 1.5], [1.5, 0.5, 0.5], [1.5, 0.5, 1.5],
                            [0.5, 1.5, 0.5], [0.5, 1.5, 1.5], [1.5, 1.5, 0.5], [1.5, 1.5, 1.5]]


def test_marked_voxel_centres_checks_sizes():
    with pytest.raises(ValueError, match="columns"):
        markers.marked_voxel_centres(columns(), 2, 2, 4, (0, 0, 0), (1, 1, 1))
    with pytest.raises(ValueError, match="size_z"):
        markers.marked_voxel_centres(columns(), 3, 2, 17, (0, 0, 0), (1, 1, 1))


def _Grid():
    """A costmap_2d_py/VoxelGrid-like message."""
    return SimpleNamespace(header=SimpleNamespace(frame_id="odom", stamp=genpy.Time(12, 345)), data=columns(),
                           origin=SimpleNamespace(x=1.0, y=-2.0, z=0.5),
                           resolutions=SimpleNamespace(x=0.1, y=0.2, z=0.25), size_x=3, size_y=2, size_z=4)


def test_make_marker_like_costmap_2d_markers():
    m = markers.make_marker(_Grid(), "/local/voxel_grid")
    assert isinstance(m, Marker)
    assert (m.header.frame_id, m.header.stamp, m.ns, m.id) == ("odom", genpy.Time(12, 345), "/local/voxel_grid", 0)
    assert (m.type, m.action) == (Marker.CUBE_LIST, Marker.ADD)
    assert (m.scale.x, m.scale.y, m.scale.z) == (0.1, 0.2, 0.25)
    assert (m.color.r, m.color.g, m.color.b, m.color.a) == (1.0, 0.0, 0.0, 1.0)
    assert m.pose.orientation.w == 1.0
    assert m.points_xyz.shape == (2, 3)


def test_packed_marker_serialises_as_genpy_does():
    packed = markers.make_marker(_Grid(), "/local/voxel_grid")
    plain = Marker()
    for slot in Marker.__slots__:
        setattr(plain, slot, getattr(packed, slot))
    plain.points = [Point(*p) for p in packed.points_xyz.tolist()]
    assert serialize(packed) == serialize(plain)
    back = Marker()
    back.deserialize(serialize(packed))
    assert [(p.x, p.y, p.z) for p in back.points] == [tuple(p) for p in packed.points_xyz.tolist()]
    assert back.ns == "/local/voxel_grid" and back.type == Marker.CUBE_LIST


def test_packed_marker_array_serialises_as_genpy_does():
    marker_class = markers._marker_class()
    packed = markers.make_marker(_Grid(), "ns", marker_class)
    array = markers._marker_array_class(marker_class)()
    array.markers = [packed, packed]
    plain = Marker()
    for slot in Marker.__slots__:
        setattr(plain, slot, getattr(packed, slot))
    plain.points = [Point(*p) for p in packed.points_xyz.tolist()]
    assert serialize(array) == serialize(MarkerArray(markers=[plain, plain]))
