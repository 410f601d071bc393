"""Tests of ros/markers_io.py: a VoxelGrid as arrays, and the packed CUBE_LIST Marker / MarkerArray
serialised byte for byte as genpy does (message classes only, no master)."""

import io
from types import SimpleNamespace

import genpy
import numpy as np
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from costmap_2d_py.ros import markers_io
from costmap_2d_py.tools import markers
from test_markers import columns  # the same 3 x 2 x 4 voxel grid


def serialize(msg):
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()


def _Grid():
    """A costmap_2d_py/VoxelGrid-like message."""
    return SimpleNamespace(header=SimpleNamespace(frame_id="odom", stamp=genpy.Time(12, 345)), data=columns(),
                           origin=SimpleNamespace(x=1.0, y=-2.0, z=0.5),
                           resolutions=SimpleNamespace(x=0.1, y=0.2, z=0.25), size_x=3, size_y=2, size_z=4)


def make_marker(grid, namespace):
    points, scale, color = markers.cube_list(markers_io.voxel_grid_arrays(grid))
    return markers_io.cube_list_marker(grid.header.frame_id, grid.header.stamp, namespace, scale, color, points)


def test_voxel_grid_arrays():
    arrays = markers_io.voxel_grid_arrays(_Grid())
    assert arrays["data"].dtype == np.uint32 and arrays["data"].tolist() == columns().tolist()
    assert arrays["size"] == (3, 2, 4)
    assert arrays["origin"] == (1.0, -2.0, 0.5) and arrays["resolutions"] == (0.1, 0.2, 0.25)


def test_make_marker_like_costmap_2d_markers():
    m = make_marker(_Grid(), "/local/voxel_grid")
    assert isinstance(m, Marker)
    assert (m.header.frame_id, m.header.stamp, m.ns, m.id) == ("odom", genpy.Time(12, 345), "/local/voxel_grid", 0)
    assert (m.type, m.action) == (Marker.CUBE_LIST, Marker.ADD)
    assert (m.scale.x, m.scale.y, m.scale.z) == (0.1, 0.2, 0.25)
    assert (m.color.r, m.color.g, m.color.b, m.color.a) == (1.0, 0.0, 0.0, 1.0)
    assert m.pose.orientation.w == 1.0
    assert m.points_xyz.shape == (2, 3)


def test_packed_marker_serialises_as_genpy_does():
    packed = make_marker(_Grid(), "/local/voxel_grid")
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
    packed = make_marker(_Grid(), "ns")
    array = markers_io.PackedMarkerArray()
    array.markers = [packed, packed]
    plain = Marker()
    for slot in Marker.__slots__:
        setattr(plain, slot, getattr(packed, slot))
    plain.points = [Point(*p) for p in packed.points_xyz.tolist()]
    assert serialize(array) == serialize(MarkerArray(markers=[plain, plain]))
