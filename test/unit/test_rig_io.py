"""Tests of ros/rig_io.py: the messages the rig builds from arrays (map_server's OccupancyGrid, the depth
camera's PointCloud2, transforms), message classes only, no master."""

import io
import math

import genpy
import numpy as np
import pytest
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import PointCloud2, PointField

from costmap_2d_py.map_io import MapGrid
from costmap_2d_py.ros import rig_io
from costmap_2d_py.ros.rig_io import grid_message

# genpy's generated serialize_numpy calls ndarray.tostring(), deprecated in numpy 1.24
pytestmark = pytest.mark.filterwarnings("ignore:tostring:DeprecationWarning")


def test_grid_message_is_map_servers_occupancy_grid():
    data = np.array([[0, 100, -1], [50, 0, 0]], dtype=np.int8)
    grid = MapGrid(data, 0.05, -10.0, -7.5, math.pi / 2, frame="world")
    msg = grid_message(grid, genpy.Time(5, 6))
    buff = io.BytesIO()
    msg.serialize(buff)
    plain = OccupancyGrid()
    plain.deserialize(buff.getvalue())
    assert plain.header.frame_id == "world"
    assert plain.header.stamp == genpy.Time(5, 6) and plain.info.map_load_time == genpy.Time(5, 6)
    assert (plain.info.width, plain.info.height) == (3, 2)
    assert abs(plain.info.resolution - 0.05) < 1e-7
    assert (plain.info.origin.position.x, plain.info.origin.position.y, plain.info.origin.position.z) == (
        -10.0, -7.5, 0.0)
    q = plain.info.origin.orientation
    assert (q.x, q.y) == (0.0, 0.0)
    assert abs(q.z - math.sqrt(0.5)) < 1e-12 and abs(q.w - math.sqrt(0.5)) < 1e-12
    # row 0 of the grid first, as map_server
    assert list(plain.data) == [0, 100, -1, 50, 0, 0]


def test_cloud_message_layout():
    pts = np.arange(2 * 3 * 3, dtype=np.float32).reshape(2, 3, 3)
    pts[1, 2] = np.nan
    msg = rig_io.cloud_message(pts, "camera_depth_optical_frame", 0)
    assert (msg.height, msg.width, msg.point_step, msg.row_step) == (2, 3, 16, 48)
    assert [(f.name, f.offset, f.datatype, f.count) for f in msg.fields] == [
        ("x", 0, PointField.FLOAT32, 1), ("y", 4, PointField.FLOAT32, 1), ("z", 8, PointField.FLOAT32, 1)]
    assert msg.is_dense is False and msg.is_bigendian is False
    assert isinstance(msg, PointCloud2) and len(msg.data) == 2 * 3 * 16
    back = np.frombuffer(msg.data, dtype="<f4").reshape(2, 3, 4)[:, :, :3]
    np.testing.assert_array_equal(back, pts)


def test_transform_stamped_from_arrays():
    t = rig_io.transform_stamped("map", "odom", 3 * 10 ** 9 + 7, (0.3, -0.2, 0.0), (0.0, 0.0, 0.6, 0.8))
    assert (t.header.frame_id, t.child_frame_id) == ("map", "odom")
    assert t.header.stamp == genpy.Time(3, 7)
    assert (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) == (0.3, -0.2, 0.0)
    assert (t.transform.rotation.z, t.transform.rotation.w) == (0.6, 0.8)
