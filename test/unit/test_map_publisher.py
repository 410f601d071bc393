"""Tests of ros/map_publisher.py: the OccupancyGrid it publishes for a map_server map (message classes, no master)."""

import io
import math

import genpy
import numpy as np
import pytest
from nav_msgs.msg import OccupancyGrid

from costmap_2d_py.map_io import MapGrid
from costmap_2d_py.ros.map_publisher import grid_message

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
