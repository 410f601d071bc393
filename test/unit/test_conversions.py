"""Tests of ros/conversions.py: numpy <-> message conversions and the zero-copy
numpy_msg serialization (these tests import message classes, no master needed)."""

import io
import math
import struct
import time

import genpy
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid

from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.maps import MapDataError
from costmap_2d_py.ros import conversions
from costmap_2d_py.ros.publisher import Costmap2DPublisher, translate_costs

# genpy's generated serialize_numpy calls ndarray.tostring(), deprecated in numpy 1.24
pytestmark = pytest.mark.filterwarnings("ignore:tostring:DeprecationWarning")

COSTMAP_2D_VOXEL_GRID_MD5 = "48a040827e1322073d78ece5a497029c"  # costmap_2d/VoxelGrid's


def serialize(msg):
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()


def deserialize(cls, data):
    msg = cls()
    msg.deserialize(data)
    return msg


# -- stamps ------------------------------------------------------------------------


@pytest.mark.parametrize("seconds, expected", [
    (0.0, (0, 0)), (1014.6, (1014, 600000000)), (1000.2, (1000, 200000000)),
    (1.9999999999, (2, 0)), (5, (5, 0)), (1.5e-9, (0, 2)),
])
def test_to_time(seconds, expected):
    stamp = conversions.to_time(seconds)
    assert isinstance(stamp, genpy.Time) and (stamp.secs, stamp.nsecs) == expected


def test_to_time_keeps_time_objects_and_refuses_bad_values():
    stamp = conversions.to_time(genpy.Time(3, 7))
    assert (stamp.secs, stamp.nsecs) == (3, 7)
    assert conversions.to_sec(genpy.Time(3, 500000000)) == 3.5
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError):
            conversions.to_time(bad)


# -- occupancy grids --------------------------------------------------------------


def test_array_to_occupancy_grid_is_zero_copy():
    data = np.arange(12, dtype=np.int8).reshape(3, 4)
    msg = conversions.array_to_occupancy_grid(data, 0.05, -1.5, 2.25, "map", 12.5)
    assert isinstance(msg, OccupancyGrid)
    assert (msg.header.frame_id, msg.header.stamp.secs, msg.header.stamp.nsecs) == ("map", 12, 500000000)
    assert (msg.info.width, msg.info.height, msg.info.resolution) == (4, 3, 0.05)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == (-1.5, 2.25)
    assert msg.info.origin.orientation.w == 1.0
    assert msg.data.dtype == np.int8 and np.shares_memory(msg.data, data)
    with pytest.raises(ValueError):
        conversions.array_to_occupancy_grid(data.reshape(-1), 0.05, 0, 0)


def test_occupancy_grid_to_array_from_both_kinds_of_message():
    data = (np.arange(20) % 101 - 1).astype(np.int8).reshape(4, 5)
    wire = serialize(conversions.array_to_occupancy_grid(data, 0.1, 0.0, 0.0, "map", 1.0))
    plain = deserialize(OccupancyGrid, wire)
    fast = deserialize(conversions.NumpyOccupancyGrid, wire)
    assert isinstance(plain.data, tuple)
    np.testing.assert_array_equal(conversions.occupancy_grid_to_array(plain), data)
    array = conversions.occupancy_grid_to_array(fast)
    np.testing.assert_array_equal(array, data)
    assert array.dtype == np.int8 and np.shares_memory(array, fast.data)
    plain.info.width = 6
    with pytest.raises(MapDataError):
        conversions.occupancy_grid_to_array(plain)


def test_numpy_msg_round_trip_of_a_4000_by_4000_grid(capsys):
    """The publisher's grid through to_message, serialized and read back, both
    with numpy_msg and with the plain genpy class; prints the times."""
    size = 4000
    host = InMemoryHost("/costmap_node/costmap", now=1014.6)
    costmap = Costmap2D(size, size, 0.05, -100.0, -100.0)
    rng = np.random.default_rng(7)
    costmap.costmap[:] = rng.integers(0, 256, size=(size, size), dtype=np.uint8)
    host.subscribe("costmap", "nav_msgs/OccupancyGrid", lambda m: None)
    publisher = Costmap2DPublisher(host, costmap, "map", "costmap", convert=conversions.to_message)
    assert publisher.publish_costmap() == "full"
    msg = host.publication("costmap").messages[0]
    assert isinstance(msg, conversions.NumpyOccupancyGrid)

    t0 = time.perf_counter()
    wire = serialize(msg)
    t_numpy = time.perf_counter() - t0
    assert len(wire) == size * size + 99

    back = deserialize(conversions.NumpyOccupancyGrid, wire)
    assert back.header.frame_id == "map"
    assert (back.header.stamp.secs, back.header.stamp.nsecs) == (1014, 600000000)
    assert back.info.resolution == msg.info.resolution == float(np.float32(0.05))
    assert (back.info.width, back.info.height) == (size, size)
    assert back.info.origin.position.x == msg.info.origin.position.x == (-100.0 + 0.025) - 0.025
    assert back.info.origin.orientation.w == 1.0
    np.testing.assert_array_equal(back.data, translate_costs(costmap.costmap).reshape(-1))

    # the same bytes as genpy's element-by-element path
    plain = OccupancyGrid(header=msg.header, info=msg.info)
    plain.data = msg.data.tolist()
    t0 = time.perf_counter()
    plain_wire = serialize(plain)
    t_plain = time.perf_counter() - t0
    assert plain_wire == wire
    with capsys.disabled():
        print("\n4000x4000 OccupancyGrid serialize: numpy_msg %.3f s, plain genpy (data as list) %.3f s"
              % (t_numpy, t_plain))


def test_update_messages():
    window = np.array([[0, 99, 100], [-1, 1, 98]], dtype=np.int8)
    msg = conversions.occupancy_grid_update(3, 4, window, "odom", 7.25)
    assert isinstance(msg, OccupancyGridUpdate)
    assert (msg.x, msg.y, msg.width, msg.height) == (3, 4, 3, 2)
    assert np.shares_memory(msg.data, window)
    back = deserialize(conversions.NumpyOccupancyGridUpdate, serialize(msg))
    x, y, array = conversions.occupancy_grid_update_to_array(back)
    assert (x, y) == (3, 4)
    np.testing.assert_array_equal(array, window)
    plain = deserialize(OccupancyGridUpdate, serialize(msg))
    assert plain.data == (0, 99, 100, -1, 1, 98)
    assert (plain.header.frame_id, plain.header.stamp.secs, plain.header.stamp.nsecs) == ("odom", 7, 250000000)


def test_publisher_update_through_to_message():
    host = InMemoryHost("/n/costmap", now=3.0)
    costmap = Costmap2D(6, 5, 0.1, 0.0, 0.0)
    costmap.costmap[2:4, 1:4] = 254
    host.subscribe("costmap", "nav_msgs/OccupancyGrid", lambda m: None)
    publisher = Costmap2DPublisher(host, costmap, "odom", "costmap", convert=conversions.to_message)
    publisher.publish_costmap()
    publisher.update_bounds(1, 4, 2, 4)
    publisher.publish_costmap()
    update = host.publication("costmap_updates").messages[0]
    assert isinstance(update, conversions.NumpyOccupancyGridUpdate)
    plain = deserialize(OccupancyGridUpdate, serialize(update))
    assert (plain.x, plain.y, plain.width, plain.height) == (1, 2, 3, 2)
    assert plain.data == (100,) * 6 and plain.header.frame_id == "odom"


def test_to_message_dispatch():
    real = OccupancyGrid()
    assert conversions.to_message("nav_msgs/OccupancyGrid", real) is real
    with pytest.raises(ValueError) as info:
        conversions.to_message("sensor_msgs/Image", object())
    assert "map_msgs/OccupancyGridUpdate" in str(info.value)


# -- polygons and poses -----------------------------------------------------------


def test_polygon_stamped_from_a_footprint():
    footprint = np.array([[-0.325, -0.325], [-0.325, 0.325], [0.325, 0.325], [0.46, 0.0], [0.325, -0.325]])
    msg = conversions.polygon_stamped(footprint, "map", 1000.2)
    assert msg.header.frame_id == "map" and (msg.header.stamp.secs, msg.header.stamp.nsecs) == (1000, 200000000)
    assert [(p.x, p.y, p.z) for p in msg.polygon.points] == [(x, y, 0.0) for x, y in footprint.tolist()]
    back = deserialize(type(msg), serialize(msg))
    # Point32 is float32 on the wire
    np.testing.assert_array_equal(conversions.polygon_to_array(back), footprint.astype(np.float32).astype(np.float64))
    np.testing.assert_array_equal(conversions.polygon_to_array(msg.polygon), footprint)


def test_point32_list_shapes():
    points = conversions.points_to_point32_list([[1.0, 2.0, 3.0]])
    assert [(p.x, p.y, p.z) for p in points] == [(1.0, 2.0, 3.0)]
    assert conversions.points_to_point32_list(np.zeros((0, 2))) == []
    assert conversions.point32_list_to_array([]).shape == (0, 2)
    with pytest.raises(ValueError):
        conversions.points_to_point32_list([1.0, 2.0])


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, math.pi / 2, 3.0, -3.0])
def test_pose_stamped_to_xy_yaw(yaw):
    msg = PoseStamped()
    msg.pose.position.x, msg.pose.position.y = 1.5, -2.0
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    x, y, got = conversions.pose_stamped_to_xy_yaw(msg)
    assert (x, y) == (1.5, -2.0)
    assert got == pytest.approx(yaw, abs=1e-15)
    # tf2::getYaw normalizes: a scaled quaternion has the same yaw
    msg.pose.orientation.z *= 3.0
    msg.pose.orientation.w *= 3.0
    assert conversions.pose_stamped_to_xy_yaw(msg.pose)[2] == pytest.approx(yaw, abs=1e-15)


def test_yaw_gimbal_lock_branches():
    s = math.sqrt(0.5)
    # pitch +90 deg: sarg = 1, tf2 takes 2 * atan2(y, x)
    assert conversions.quaternion_to_yaw(0.0, s, 0.0, s) == 2 * math.atan2(s, 0.0) == math.pi
    # pitch -90 deg: sarg = -1, tf2 takes -2 * atan2(y, x)
    assert conversions.quaternion_to_yaw(0.0, -s, 0.0, s) == -2 * math.atan2(-s, 0.0) == math.pi


# -- voxel grids --------------------------------------------------------------------


def test_voxel_grid_class_matches_costmap_2d():
    cls = conversions.voxel_grid_class()
    assert cls._type == "costmap_2d_py/VoxelGrid"
    assert cls._md5sum == COSTMAP_2D_VOXEL_GRID_MD5
    assert cls.__slots__ == ["header", "data", "origin", "resolutions", "size_x", "size_y", "size_z"]


def test_voxel_grid_generated_from_the_msg_file():
    cls = conversions._generate_message_class("VoxelGrid")
    assert cls._md5sum == COSTMAP_2D_VOXEL_GRID_MD5
    assert "MSG: geometry_msgs/Point32" in cls._full_text


def test_raw_cost_classes_generated_from_the_msg_files():
    costmap = conversions._generate_message_class("Costmap")
    assert costmap._type == "costmap_2d_py/Costmap"
    assert costmap.__slots__ == ["header", "metadata", "data"]
    assert "MSG: costmap_2d_py/CostmapMetaData" in costmap._full_text
    update = conversions.package_message_class("CostmapUpdate")
    assert update.__slots__ == ["header", "x", "y", "size_x", "size_y", "data"]


def test_raw_costs_decode_from_the_message_bytes():
    msg = conversions.package_message_class("Costmap")()
    msg.metadata.size_x, msg.metadata.size_y, msg.metadata.resolution = 3, 2, 0.25
    msg.metadata.origin.position.x, msg.metadata.origin.position.y = -1.0, 2.0
    msg.data = bytes([0, 1, 252, 253, 254, 255])
    back = deserialize(type(msg), serialize(msg))
    geometry, costs = conversions.costmap_to_array(back)
    assert geometry == (3, 2, 0.25, -1.0, 2.0)
    assert costs.dtype == np.uint8 and costs.tolist() == [[0, 1, 252], [253, 254, 255]]
    assert np.shares_memory(costs, np.frombuffer(back.data, np.uint8))
    back.metadata.origin.position.x = float("nan")
    with pytest.raises(MapDataError, match="metadata.origin.position.x"):
        conversions.costmap_to_array(back)
    update = conversions.package_message_class("CostmapUpdate")(x=4, y=5, size_x=2, size_y=1, data=b"\x07\x08")
    x, y, window = conversions.costmap_update_to_array(deserialize(type(update), serialize(update)))
    assert (x, y, window.tolist()) == (4, 5, [[7, 8]])
    update.size_x = 3
    with pytest.raises(MapDataError, match="len\\(data\\) is 2"):
        conversions.costmap_update_to_array(update)


def test_voxel_grid_message_round_trip():
    columns = np.array([[0, 1, 2], [2 ** 31, 2 ** 32 - 1, 7]], dtype=np.uint32)
    msg = conversions.voxel_grid_message({
        "frame_id": "odom", "stamp": 1000.4, "data": columns, "origin": (-2.5, -2.5, 0.0),
        "resolutions": (0.05, 0.05, 0.2), "size_x": 3, "size_y": 2, "size_z": 10,
    })
    assert msg.data.dtype == np.uint32 and np.shares_memory(msg.data, columns)
    back = deserialize(conversions.voxel_grid_class(), serialize(msg))
    assert back.header.frame_id == "odom" and (back.header.stamp.secs, back.header.stamp.nsecs) == (1000, 400000000)
    assert back.data.tolist() == [0, 1, 2, 2 ** 31, 2 ** 32 - 1, 7]
    assert (back.origin.x, back.origin.y, back.origin.z) == (-2.5, -2.5, 0.0)
    assert (back.resolutions.x, back.resolutions.y, back.resolutions.z) == (0.05, 0.05, 0.2)
    assert (back.size_x, back.size_y, back.size_z) == (3, 2, 10)


def test_voxel_grid_message_header_form_and_size_check():
    voxel = {"header": {"frame_id": "base", "stamp": genpy.Time(5, 6)}, "data": np.zeros(4, np.uint32),
             "origin": {"x": 1.0, "y": 2.0, "z": 3.0}, "resolutions": [0.1, 0.1, 0.1],
             "size_x": 2, "size_y": 2, "size_z": 16}
    msg = conversions.voxel_grid_message(voxel)
    assert (msg.header.frame_id, msg.header.stamp.secs, msg.header.stamp.nsecs) == ("base", 5, 6)
    assert (msg.origin.x, msg.origin.y, msg.origin.z) == (1.0, 2.0, 3.0)
    assert conversions.to_message("costmap_2d_py/VoxelGrid", voxel).size_z == 16
    voxel["size_x"] = 3
    with pytest.raises(ValueError):
        conversions.voxel_grid_message(voxel)


def test_point_cloud_light_message_serializes_like_genpy():
    """The voxel layer's clearing_endpoints: an (N, 3) float32 block gives the
    same bytes as genpy's per-point serialization, and reads back."""
    import io

    from geometry_msgs.msg import Point32 as P32
    from sensor_msgs.msg import PointCloud

    points = np.array([[1.5, -2.25, 0.1], [0.0, 3.0, -1.0], [1e-3, 2e3, 7.0]], dtype=np.float32)
    light = {"header": {"frame_id": "odom", "stamp": 12.5, "seq": 0}, "points": points, "channels": []}
    msg = conversions.to_message("sensor_msgs/PointCloud", light)
    packed = io.BytesIO()
    msg.serialize(packed)

    plain = PointCloud()
    plain.header.frame_id = "odom"
    plain.header.stamp.secs, plain.header.stamp.nsecs = 12, 500000000
    plain.points = [P32(*p) for p in points.tolist()]
    expected = io.BytesIO()
    plain.serialize(expected)
    assert packed.getvalue() == expected.getvalue()

    back = PointCloud()
    back.deserialize(packed.getvalue())
    assert [(p.x, p.y, p.z) for p in back.points] == [tuple(p) for p in points.tolist()]
    assert back.header.frame_id == "odom" and back.channels == []


def test_polygon_stamped_bytes_are_genpy_serialization():
    import io

    from costmap_2d_py.ros import conversions

    points = [(0.25, 0.2), (-0.25, 0.2), (-0.25, -0.2), (0.1234567, -7.5)]
    msg = conversions.polygon_stamped(points, "odom", 1000.2)
    msg.header.seq = 41
    buff = io.BytesIO()
    msg.serialize(buff)
    assert conversions.polygon_stamped_bytes(41, points, "odom", 1000.2) == buff.getvalue()
    assert conversions.polygon_stamped_bytes(1, [], "", 0.0) == b"\x01\0\0\0" + b"\0" * 16


# -- exact costs -----------------------------------------------------------------


def _raw_light():
    from costmap_2d_py.ros.publisher import make_costmap_raw

    data = (np.arange(12) * 23 % 256).astype(np.uint8)
    return make_costmap_raw("odom", 12.5, "master", 3.25, 12.0, float(np.float32(0.05)), 4, 3, -1.5, 2.25, data)


def test_costmap_raw_message_bytes_are_genpys_and_read_back_exactly():
    import io

    Costmap = conversions.package_message_class("Costmap")

    light = _raw_light()
    msg = conversions.to_message("costmap_2d_py/Costmap", light)
    packed = io.BytesIO()
    msg.serialize(packed)
    # the same message with bytes data, serialized by genpy itself
    plain = Costmap()
    plain.header = conversions.make_header("odom", 12.5)
    meta = plain.metadata
    meta.map_load_time, meta.update_time = genpy.Time(3, 250000000), genpy.Time(12, 0)
    meta.layer, meta.resolution, meta.size_x, meta.size_y = "master", float(np.float32(0.05)), 4, 3
    meta.origin.position.x, meta.origin.position.y, meta.origin.orientation.w = -1.5, 2.25, 1.0
    plain.data = light.data.tobytes()
    reference = io.BytesIO()
    plain.serialize(reference)
    assert packed.getvalue() == reference.getvalue()
    # the tail: uint32 length then the 12 costs
    assert packed.getvalue()[-16:] == struct.pack("<I", 12) + light.data.tobytes()
    back = Costmap().deserialize(packed.getvalue())
    assert conversions.costmap_to_array(back)[1].tolist() == light.data.reshape(3, 4).tolist()
    assert (back.metadata.layer, back.metadata.size_x, back.metadata.size_y) == ("master", 4, 3)
    assert back.metadata.map_load_time == genpy.Time(3, 250000000) and back.header.stamp == genpy.Time(12, 500000000)


def test_costmap_update_message_bytes_and_size_check():
    import io

    CostmapUpdate = conversions.package_message_class("CostmapUpdate")
    from costmap_2d_py.ros.publisher import make_costmap_update

    data = np.array([0, 1, 253, 254, 255, 7], dtype=np.uint8)
    msg = conversions.to_message("costmap_2d_py/CostmapUpdate", make_costmap_update("map", 1.0, 5, 6, 3, 2, data))
    packed = io.BytesIO()
    msg.serialize(packed)
    plain = CostmapUpdate(header=conversions.make_header("map", 1.0), x=5, y=6, size_x=3, size_y=2,
                          data=data.tobytes())
    reference = io.BytesIO()
    plain.serialize(reference)
    assert packed.getvalue() == reference.getvalue()
    x, y, window = conversions.costmap_update_to_array(CostmapUpdate().deserialize(packed.getvalue()))
    assert (x, y, window.tolist()) == (5, 6, [[0, 1, 253], [254, 255, 7]])
    with pytest.raises(ValueError):
        conversions.to_message("costmap_2d_py/CostmapUpdate", make_costmap_update("map", 1.0, 0, 0, 4, 2, data))


def test_raw_cost_messages_generated_from_the_msg_files_match_the_built_ones():
    # the built classes' md5 sums are what genmsg computes from msg/*.msg
    import subprocess

    for name in ("Costmap", "CostmapUpdate"):
        generated = conversions._generate_message_class(name)
        built = subprocess.run(["rosmsg", "md5", "costmap_2d_py/" + name], capture_output=True, text=True)
        assert built.returncode == 0, built.stderr
        assert generated._md5sum == built.stdout.strip()


def test_time_from_ns_is_exact():
    assert conversions.time_from_ns(1000 * 10 ** 9 + 1) == genpy.Time(1000, 1)
    assert conversions.time_from_ns(999999999) == genpy.Time(0, 999999999)
    # no float on the way: a stamp beyond float64's nanosecond precision stays exact
    t = conversions.time_from_ns(1766000000123456789)
    assert (t.secs, t.nsecs) == (1766000000, 123456789) and t.to_nsec() == 1766000000123456789


def _serialized(msg, seq):
    msg.header.seq = seq
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()


def test_light_grid_and_update_bytes_are_the_messages_genpy_serialization():
    from costmap_2d_py.ros import publisher

    rng = np.random.default_rng(9)
    for width, height in ((1, 1), (7, 3), (120, 120), (0, 0)):
        data = rng.integers(-1, 101, width * height).astype(np.int8)
        stamp = float(rng.uniform(0.0, 2e9))
        grid = publisher.make_occupancy_grid("odom", stamp, float(np.float32(0.05)), width, height,
                                             -3.025, 4.5 + 1e-9, data)
        expected = _serialized(conversions.grid_to_message(grid), 77)
        assert conversions.LIGHT_PACKERS["nav_msgs/OccupancyGrid"](77, grid) == expected
        x, y = int(rng.integers(0, 50)), int(rng.integers(0, 50))
        update = publisher.make_occupancy_grid_update("map", stamp, x, y, width, height, data)
        expected = _serialized(conversions.update_to_message(update), 78)
        assert conversions.LIGHT_PACKERS["map_msgs/OccupancyGridUpdate"](78, update) == expected
    # a grid whose data does not fill it is refused, as the message conversion refuses it
    bad = publisher.make_occupancy_grid("odom", 1.0, 0.05, 4, 4, 0.0, 0.0, np.zeros(15, dtype=np.int8))
    with pytest.raises(ValueError):
        conversions.LIGHT_PACKERS["nav_msgs/OccupancyGrid"](1, bad)


def test_light_footprint_bytes_from_its_point32_array_or_its_points():
    from types import SimpleNamespace

    xyz32 = np.array([[0.25, 0.2, 0.0], [-0.25, 0.2, 0.0], [0.1234567, -7.5, 0.0]], dtype=np.float32)
    points = [SimpleNamespace(x=float(px), y=float(py), z=0.0) for px, py, _ in xyz32.tolist()]
    header = SimpleNamespace(seq=0, stamp=1000.2, frame_id="odom")
    expected = _serialized(conversions.polygon_stamped(xyz32.tolist(), "odom", 1000.2), 5)
    with_array = SimpleNamespace(header=header, polygon=SimpleNamespace(points=points, xyz32=xyz32))
    without = SimpleNamespace(header=header, polygon=SimpleNamespace(points=points))
    assert conversions.footprint_bytes(5, with_array) == expected
    assert conversions.footprint_bytes(5, without) == expected


def test_light_voxel_grid_bytes_are_the_messages_genpy_serialization():
    rng = np.random.default_rng(4)
    light = {
        "header": {"frame_id": "odom", "stamp": 1000.4},
        "data": rng.integers(0, 2 ** 32, 100 * 80, dtype=np.uint64).astype(np.uint32),
        "origin": {"x": -2.5, "y": 1.25, "z": 0.0},
        "resolutions": {"x": 0.05, "y": 0.05, "z": 0.2},
        "size_x": 100, "size_y": 80, "size_z": 10,
    }
    expected = _serialized(conversions.voxel_grid_message(light), 12)
    assert conversions.LIGHT_PACKERS["costmap_2d_py/VoxelGrid"](12, light) == expected
    light["size_x"] = 99
    with pytest.raises(ValueError):
        conversions.LIGHT_PACKERS["costmap_2d_py/VoxelGrid"](1, light)


def test_a_large_grid_is_packed_in_one_buffer_with_the_same_bytes():
    from costmap_2d_py.ros import publisher

    side = 1100  # 1.2 MB: over the one-copy threshold
    data = (np.arange(side * side) % 101).astype(np.int8)
    grid = publisher.make_occupancy_grid("map", 12.5, 0.05, side, side, -1.0, 2.0, data)
    packed = conversions.LIGHT_PACKERS["nav_msgs/OccupancyGrid"](3, grid)
    assert isinstance(packed, bytearray)
    assert bytes(packed) == _serialized(conversions.grid_to_message(grid), 3)
    update = publisher.make_occupancy_grid_update("map", 12.5, 0, 0, side, side, data)
    assert bytes(conversions.LIGHT_PACKERS["map_msgs/OccupancyGridUpdate"](4, update)) == _serialized(
        conversions.update_to_message(update), 4)


def test_every_packer_frames_its_bytes_after_their_length_as_tcpros_sends_them():
    import struct
    from types import SimpleNamespace

    from costmap_2d_py.ros import publisher

    small = (np.arange(7 * 3) % 101).astype(np.int8)
    large = (np.arange(1100 * 1100) % 101).astype(np.int8)  # over the one-copy threshold
    xyz32 = np.array([[0.25, 0.2, 0.0], [-0.25, 0.2, 0.0], [0.1234567, -7.5, 0.0]], dtype=np.float32)
    cases = [
        ("nav_msgs/OccupancyGrid", publisher.make_occupancy_grid("odom", 3.5, 0.05, 7, 3, -1.0, 2.0, small)),
        ("nav_msgs/OccupancyGrid", publisher.make_occupancy_grid("map", 3.5, 0.05, 1100, 1100, -1.0, 2.0, large)),
        ("map_msgs/OccupancyGridUpdate", publisher.make_occupancy_grid_update("map", 3.5, 2, 5, 7, 3, small)),
        ("map_msgs/OccupancyGridUpdate", publisher.make_occupancy_grid_update("map", 3.5, 0, 0, 1100, 1100, large)),
        ("geometry_msgs/PolygonStamped", SimpleNamespace(header=SimpleNamespace(seq=0, stamp=1000.2, frame_id="odom"),
                                                         polygon=SimpleNamespace(points=[], xyz32=xyz32))),
        ("costmap_2d_py/VoxelGrid", {
            "header": {"frame_id": "odom", "stamp": 1000.4},
            "data": (np.arange(600 * 500, dtype=np.uint64) * 2654435761 % 2 ** 32).astype(np.uint32),
            "origin": {"x": -2.5, "y": 1.25, "z": 0.0}, "resolutions": {"x": 0.05, "y": 0.05, "z": 0.2},
            "size_x": 600, "size_y": 500, "size_z": 10}),
    ]
    assert {type_name for type_name, _ in cases} == set(conversions.LIGHT_PACKERS)
    for type_name, light in cases:
        pack = conversions.LIGHT_PACKERS[type_name]
        plain = bytes(pack(9, light))
        framed = bytes(pack(9, light, framed=True))
        assert framed == struct.pack("<I", len(plain)) + plain, type_name


def test_a_publishers_grid_update_is_framed_in_its_own_buffer_without_a_copy():
    import struct

    from costmap_2d_py.ros import publisher
    from costmap_2d_py.ros.publisher import COST_TRANSLATION_TABLE

    rng = np.random.default_rng(8)
    costs = rng.integers(0, 256, (1200, 1300), dtype=np.uint8)  # a 1.2 MB window: over the one-copy threshold
    pack = conversions.LIGHT_PACKERS["map_msgs/OccupancyGridUpdate"]
    for frame_id in ("map", "a/much/longer/frame_id_\u00e9"):
        data = publisher.translate_grid_window(costs, 30, 20, 1250, 1100, publisher.frame_headroom(frame_id))
        assert np.array_equal(data.reshape(1100, 1250), np.take(COST_TRANSLATION_TABLE, costs[20:1120, 30:1280]))
        update = publisher.make_occupancy_grid_update(frame_id, 12.5, 30, 20, 1250, 1100, data)
        plain = _serialized(conversions.update_to_message(update), 4)
        update.spare_headroom = True
        framed = pack(4, update, framed=True)
        assert bytes(framed) == struct.pack("<I", len(plain)) + plain
        assert np.shares_memory(np.frombuffer(framed, dtype=np.uint8), data)  # the values were not copied
        # a second publish of the same update numbers it anew, the values untouched
        again = pack(5, update, framed=True)
        assert bytes(again) == struct.pack("<I", len(plain)) + _serialized(conversions.update_to_message(update), 5)
        assert bytes(pack(4, update)) == plain  # unframed: the usual copy


@pytest.mark.parametrize("width, height, in_place", [(400, 400, True), (256, 256, True), (255, 256, False),
                                                     (60, 60, False)])
def test_a_grid_update_from_64_kb_on_is_framed_in_place_and_a_smaller_one_copied(width, height, in_place):
    """A static map's whole-map update every cycle (400 x 400: 160 KB) goes
    out without its values copied; below 64 KB the values are copied, the
    bytes the same either way."""
    import struct

    from costmap_2d_py.ros import publisher

    costs = np.random.default_rng(width).integers(0, 256, (height + 3, width + 2), dtype=np.uint8)
    data = publisher.translate_grid_window(costs, 1, 2, width, height, publisher.frame_headroom("map"))
    update = publisher.make_occupancy_grid_update("map", 7.25, 1, 2, width, height, data)
    plain = _serialized(conversions.update_to_message(update), 3)
    update.spare_headroom = True
    framed = conversions.LIGHT_PACKERS["map_msgs/OccupancyGridUpdate"](3, update, framed=True)
    assert bytes(framed) == struct.pack("<I", len(plain)) + plain
    assert np.shares_memory(np.frombuffer(framed, dtype=np.uint8), data) == in_place


def test_bytes_before_an_update_are_never_written_unless_said_spare():
    import struct

    from costmap_2d_py.ros import publisher

    buffer = np.full(200 + 1100 * 1100, 77, dtype=np.uint8)
    data = buffer[200:].view(np.int8)  # laid out as a publisher's update, but nobody said the room is free
    data[:] = 5
    update = publisher.make_occupancy_grid_update("map", 3.5, 0, 0, 1100, 1100, data)
    framed = conversions.LIGHT_PACKERS["map_msgs/OccupancyGridUpdate"](9, update, framed=True)
    assert not np.shares_memory(np.frombuffer(framed, dtype=np.uint8), data)
    assert np.all(buffer[:200] == 77)
    plain = _serialized(conversions.update_to_message(update), 9)
    assert bytes(framed) == struct.pack("<I", len(plain)) + plain
    # said spare, but the data does not end its buffer (or has no room): copied as well
    short = buffer[200:-10].view(np.int8)
    update = publisher.make_occupancy_grid_update("map", 3.5, 0, 0, 1100, 1100 - 1, short[:1100 * 1099])
    update.spare_headroom = True
    framed = conversions.LIGHT_PACKERS["map_msgs/OccupancyGridUpdate"](9, update, framed=True)
    assert not np.shares_memory(np.frombuffer(framed, dtype=np.uint8), buffer) and np.all(buffer[:200] == 77)


def test_a_publishers_full_grid_is_framed_in_its_own_buffer_without_a_copy():
    import struct

    from costmap_2d_py.costmap_2d import Costmap2D
    from costmap_2d_py.host import InMemoryHost
    from costmap_2d_py.ros import publisher

    costmap = Costmap2D(1100, 1000, 0.05, -2.0, 3.0)
    costmap.costmap[:] = np.random.default_rng(9).integers(0, 256, (1000, 1100), dtype=np.uint8)
    grid = publisher.Costmap2DPublisher(InMemoryHost("/n"), costmap, "a_frame_id", "costmap").prepare_grid()
    assert grid.spare_headroom is True
    plain = _serialized(conversions.grid_to_message(grid), 6)
    framed = conversions.LIGHT_PACKERS["nav_msgs/OccupancyGrid"](6, grid, framed=True)
    assert bytes(framed) == struct.pack("<I", len(plain)) + plain
    assert np.shares_memory(np.frombuffer(framed, dtype=np.uint8), grid.data)
