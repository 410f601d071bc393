"""Messages <-> numpy for the ROS shell: occupancy grids and updates, exact costs, footprints, voxel grids, poses.

The one place where ROS message classes meet numpy arrays (ros_numpy's
idea). Grids and voxel data use rospy.numpy_msg classes: their array fields
are numpy arrays, serialized with one buffer write instead of genpy's
element-by-element struct packing (seconds for a 4000 x 4000 grid), and
deserialized with np.frombuffer (a read-only view of the received bytes).

Stamps: float seconds (the host clock) or anything with secs/nsecs.
"""

import io
import math
import os
import struct

import genpy
import numpy as np
from geometry_msgs.msg import Point32, PolygonStamped
from map_msgs.msg import OccupancyGridUpdate
from nav_msgs.msg import OccupancyGrid
from rospy.numpy_msg import numpy_msg
from sensor_msgs.msg import PointCloud
from std_msgs.msg import Header

from .. import footprint as footprint_mod
from .. import maps
from ..host import Transform, quaternion_to_yaw
from ..sensor_data import stamp_to_sec

NumpyOccupancyGrid = numpy_msg(OccupancyGrid)
NumpyOccupancyGridUpdate = numpy_msg(OccupancyGridUpdate)

_NS_PER_S = 1000000000


# --------------------------------------------------------------------------
# Stamps and headers


def to_time(stamp):
    """Float seconds (rounded to the nearest nanosecond) or a Time-like -> genpy.Time."""
    if hasattr(stamp, "secs") and hasattr(stamp, "nsecs"):
        return genpy.Time(int(stamp.secs), int(stamp.nsecs))
    seconds = float(stamp)
    if not math.isfinite(seconds) or seconds < 0.0:
        raise ValueError("a message stamp must be finite and >= 0 seconds, got %r" % (stamp,))
    whole = math.floor(seconds)
    nsecs = int(round((seconds - whole) * _NS_PER_S))
    if nsecs == _NS_PER_S:
        whole, nsecs = whole + 1, 0
    return genpy.Time(int(whole), nsecs)


def time_from_ns(t_ns):
    """int nanoseconds -> genpy.Time, exactly."""
    t_ns = int(t_ns)
    return genpy.Time(t_ns // _NS_PER_S, t_ns % _NS_PER_S)


def to_sec(stamp):
    """A Time-like or float seconds -> float seconds."""
    if hasattr(stamp, "secs") and hasattr(stamp, "nsecs"):
        return stamp.secs + stamp.nsecs * 1e-9
    return float(stamp)


def make_header(frame_id, stamp, seq=0):
    return Header(seq=seq, stamp=to_time(stamp), frame_id=frame_id)


def _header_from(light):
    header = light.header
    return make_header(header.frame_id, header.stamp, getattr(header, "seq", 0))


# --------------------------------------------------------------------------
# Occupancy grids


def _int8_flat(data, size, what):
    flat = np.ascontiguousarray(data, dtype=np.int8).reshape(-1)
    if flat.size != size:
        raise ValueError("%s: %d values for a %d-cell grid" % (what, flat.size, size))
    return flat


def array_to_occupancy_grid(data, resolution, origin_x, origin_y, frame_id="", stamp=0.0, origin_z=0.0):
    """An occupancy array -> numpy_msg(nav_msgs/OccupancyGrid).

    data: (height, width) int8, row 0 at the origin (not copied when it is
    already a C-contiguous int8 array); resolution: metres per cell; origin:
    the world position (metres) of the corner of cell (0, 0); orientation
    is the identity.
    """
    data = np.asarray(data)
    if data.ndim != 2:
        raise ValueError("array_to_occupancy_grid takes a (height, width) array, got shape %s" % (data.shape,))
    height, width = data.shape
    msg = NumpyOccupancyGrid()
    msg.header = make_header(frame_id, stamp)
    msg.info.resolution = float(resolution)
    msg.info.width = int(width)
    msg.info.height = int(height)
    msg.info.origin.position.x = float(origin_x)
    msg.info.origin.position.y = float(origin_y)
    msg.info.origin.position.z = float(origin_z)
    msg.info.origin.orientation.w = 1.0
    msg.data = _int8_flat(data, width * height, "data")
    return msg


def occupancy_grid_to_array(msg):
    """nav_msgs/OccupancyGrid (numpy_msg or plain) -> (height, width) int8,
    a view of the message's data when it is already int8 (maps.MapDataError
    when the size does not match)."""
    return maps.grid_data_to_array(msg.data, msg.info.width, msg.info.height)


def _copy_pose(target, source):
    """A light pose's position and orientation into a geometry_msgs/Pose."""
    for part in ("position", "orientation"):
        into, values = getattr(target, part), getattr(source, part)
        for axis in ("x", "y", "z", "w") if part == "orientation" else ("x", "y", "z"):
            setattr(into, axis, getattr(values, axis))


def grid_to_message(grid):
    """A publisher light OccupancyGrid (publisher.make_occupancy_grid) -> numpy_msg(OccupancyGrid)."""
    info = grid.info
    msg = NumpyOccupancyGrid()
    msg.header = _header_from(grid)
    msg.info.map_load_time = to_time(info.map_load_time)
    msg.info.resolution = info.resolution
    msg.info.width = int(info.width)
    msg.info.height = int(info.height)
    _copy_pose(msg.info.origin, info.origin)
    msg.data = _int8_flat(grid.data, msg.info.width * msg.info.height, "OccupancyGrid.data")
    return msg


def occupancy_grid_update(x, y, data, frame_id="", stamp=0.0):
    """The window (height, width) int8 `data` whose first cell is (x, y) ->
    numpy_msg(map_msgs/OccupancyGridUpdate)."""
    data = np.asarray(data)
    if data.ndim != 2:
        raise ValueError("occupancy_grid_update takes a (height, width) array, got shape %s" % (data.shape,))
    height, width = data.shape
    msg = NumpyOccupancyGridUpdate()
    msg.header = make_header(frame_id, stamp)
    msg.x, msg.y = int(x), int(y)
    msg.width, msg.height = int(width), int(height)
    msg.data = _int8_flat(data, width * height, "data")
    return msg


def update_to_message(update):
    """A publisher light update (publisher.make_occupancy_grid_update) -> numpy_msg(OccupancyGridUpdate)."""
    msg = NumpyOccupancyGridUpdate()
    msg.header = _header_from(update)
    msg.x, msg.y = int(update.x), int(update.y)
    msg.width, msg.height = int(update.width), int(update.height)
    msg.data = _int8_flat(update.data, msg.width * msg.height, "OccupancyGridUpdate.data")
    return msg


_GRID_INFO = struct.Struct("<IIfII7d")
_GRID_WINDOW = struct.Struct("<iiII")


_HEADER_FIXED = struct.Struct("<III")
_U32 = struct.Struct("<I")


def _header_bytes(seq, frame_id, stamp):
    """A std_msgs/Header serialized: seq, the stamp (to_time), the frame id."""
    time = to_time(stamp)
    frame = frame_id.encode("utf-8")
    return b"".join((_HEADER_FIXED.pack(seq, time.secs, time.nsecs), _U32.pack(len(frame)), frame))


_ONE_COPY_BYTES = 1 << 20
# from this size on, writing the frame's head into the spare room before
# the values (no copy of them at all) costs less than two copies of them
_IN_PLACE_BYTES = 1 << 16


def _frame_in_headroom(head, data):
    """The frame `head` + data's bytes without copying data, when data is the
    end of a buffer (its numpy base: flat uint8, C-contiguous) with room
    for `head` just before it: head is written into that room and a
    memoryview of head and data returned. None when data is not laid out
    so. Only for a message whose maker says that room is spare (the
    publisher's grids and updates: publisher.translate_grid_window)."""
    base = data.base
    if (not isinstance(base, np.ndarray) or base.dtype != np.uint8 or base.ndim != 1
            or not base.flags.c_contiguous or not data.flags.c_contiguous):
        return None
    start = data.__array_interface__["data"][0] - base.__array_interface__["data"][0]
    begin = start - len(head)
    if begin < 0 or start + data.nbytes != base.nbytes:
        return None
    base[begin:start] = np.frombuffer(head, dtype=np.uint8)
    return memoryview(base)[begin:]


def _prefix_and_array(prefix, data, framed=False, tail=b"", count=None, spare_headroom=False):
    """prefix, then data as an array prefixed with its length (`count`
    elements, default data.size; a polygon counts its points), then tail; framed: all
    of it after its own length, as TCPROS sends a message (then the
    publisher sends these bytes as they are). A large array is copied once,
    into one buffer (a 4000 x 4000 grid is 16 MB: every copy counts), or not
    at all when spare_headroom says the bytes before it in its buffer are
    free for the rest of the frame (see _frame_in_headroom); a small one
    goes the way that costs fewer Python steps."""
    size = len(prefix) + 4 + data.nbytes + len(tail)
    lead = _U32.pack(size) if framed else b""
    length = _U32.pack(data.size if count is None else count)
    if framed and spare_headroom and not tail and data.nbytes >= _IN_PLACE_BYTES:
        frame = _frame_in_headroom(lead + prefix + length, data)
        if frame is not None:
            return frame
    if data.nbytes < _ONE_COPY_BYTES:
        return b"".join((lead, prefix, length, data.tobytes(), tail))
    start = len(lead) + len(prefix)
    out = bytearray(len(lead) + size)
    out[:start + 4] = lead + prefix + length
    end = start + 4 + data.nbytes
    np.frombuffer(out, dtype=data.dtype, count=data.size, offset=start + 4)[:] = data.reshape(-1)
    out[end:] = tail
    return out


def grid_bytes(seq, grid, framed=False):
    """A publisher light OccupancyGrid serialized as nav_msgs/OccupancyGrid,
    header.seq = `seq`: grid_to_message's bytes, packed at once (no message
    object, the data copied once); framed: after their length (see
    _prefix_and_array), as every packer here takes it."""
    info = grid.info
    load = to_time(info.map_load_time)
    width, height = int(info.width), int(info.height)
    data = _int8_flat(grid.data, width * height, "OccupancyGrid.data")
    position, orientation = info.origin.position, info.origin.orientation
    return _prefix_and_array(
        _header_bytes(seq, grid.header.frame_id, grid.header.stamp)
        + _GRID_INFO.pack(load.secs, load.nsecs, info.resolution, width, height, position.x, position.y, position.z,
                          orientation.x, orientation.y, orientation.z, orientation.w), data, framed,
        spare_headroom=getattr(grid, "spare_headroom", False))


def grid_update_bytes(seq, update, framed=False):
    """A publisher light update serialized as map_msgs/OccupancyGridUpdate
    (update_to_message's bytes), header.seq = `seq`."""
    width, height = int(update.width), int(update.height)
    data = _int8_flat(update.data, width * height, "OccupancyGridUpdate.data")
    return _prefix_and_array(
        _header_bytes(seq, update.header.frame_id, update.header.stamp) + _GRID_WINDOW.pack(int(update.x), int(update.y), width, height),
        data, framed, spare_headroom=getattr(update, "spare_headroom", False))


def light_polygon_points(light):
    """A light PolygonStamped's vertices: its polygon.xyz32 array (the
    costmap's footprint carries one), else (x, y, z) of polygon.points."""
    points = getattr(light.polygon, "xyz32", None)
    if points is None:
        points = [(p.x, p.y, getattr(p, "z", 0.0)) for p in light.polygon.points]
    return points


def footprint_bytes(seq, light, framed=False):
    """A light PolygonStamped (the costmap's footprint) serialized, header.seq = `seq`."""
    return polygon_stamped_bytes(seq, light_polygon_points(light), light.header.frame_id, light.header.stamp,
                                 framed)


def occupancy_grid_update_to_array(msg):
    """map_msgs/OccupancyGridUpdate -> (x, y, (height, width) int8 window)."""
    return int(msg.x), int(msg.y), maps.grid_data_to_array(msg.data, msg.width, msg.height)


# --------------------------------------------------------------------------
# Points, polygons, footprints


def _points_array(points):
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise ValueError("points must be an (N, 2) or (N, 3) array, got shape %s" % (points.shape,))
    if points.shape[1] == 2:
        points = np.hstack([points, np.zeros((points.shape[0], 1))])
    return points


def points_to_point32_list(points):
    """(N, 2) or (N, 3) metres -> [geometry_msgs/Point32] (z = 0 for (N, 2))."""
    # Point32 objects are built one by one: genpy has no array form of them,
    # and a footprint has a handful of vertices.
    return [Point32(x, y, z) for x, y, z in _points_array(points).tolist()]


def point32_list_to_array(points):
    """[Point32-like] (or a Polygon's .points) -> (N, 2) float64 x, y (z dropped,
    as costmap_2d's toPointVector keeps it only in 3D points the 2D code ignores)."""
    return footprint_mod.to_point_vector(points)


def polygon_to_array(polygon):
    """geometry_msgs/Polygon (or PolygonStamped) -> (N, 2) float64 footprint."""
    return footprint_mod.to_point_vector(getattr(polygon, "polygon", polygon))


def polygon_stamped(points, frame_id="", stamp=0.0):
    """A polygon / footprint, (N, 2) or (N, 3) metres -> geometry_msgs/PolygonStamped."""
    msg = PolygonStamped()
    msg.header = make_header(frame_id, stamp)
    msg.polygon.points = points_to_point32_list(points)
    return msg


footprint_to_polygon_stamped = polygon_stamped


def polygon_stamped_bytes(seq, points, frame_id="", stamp=0.0, framed=False):
    """polygon_stamped(points, frame_id, stamp) serialized, header.seq = `seq`:
    the same bytes as genpy's, packed at once (no Point32 object per vertex);
    framed: after their length (see _prefix_and_array)."""
    if isinstance(points, np.ndarray) and points.dtype == np.float32 and points.ndim == 2 and points.shape[1] == 3:
        vertices = np.ascontiguousarray(points, dtype="<f4")  # already Point32's layout (the footprint's)
    else:
        vertices = np.ascontiguousarray(_points_array(points) if len(points) else np.zeros((0, 3)), dtype="<f4")
    return _prefix_and_array(_header_bytes(seq, frame_id, stamp), vertices, framed, count=vertices.shape[0])


# --------------------------------------------------------------------------
# Poses


def pose_stamped_to_xy_yaw(msg):
    """geometry_msgs/PoseStamped (or Pose) -> (x, y, yaw): metres, radians (tf2::getYaw)."""
    pose = getattr(msg, "pose", msg)
    q = pose.orientation
    return pose.position.x, pose.position.y, quaternion_to_yaw(q.x, q.y, q.z, q.w)


# --------------------------------------------------------------------------
# Voxel grids


def _msg_dir_candidates():
    here = os.path.dirname(os.path.abspath(__file__))
    yield os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(here))), "msg")
    try:
        import rospkg

        yield os.path.join(rospkg.RosPack().get_path("costmap_2d_py"), "msg")
    except Exception:  # rospkg missing or package unknown
        pass


_voxel_grid_class = None


def voxel_grid_class():
    """The costmap_2d_py/VoxelGrid message class, as numpy_msg.

    The generated module (costmap_2d_py.msg) exists once the package is
    built; before that (a source checkout used offline) the class is
    generated at run time from msg/VoxelGrid.msg with genpy, which gives the
    same definition and md5sum.
    """
    global _voxel_grid_class
    if _voxel_grid_class is None:
        _voxel_grid_class = numpy_msg(package_message_class("VoxelGrid"))
    return _voxel_grid_class


def package_message_class(name):
    """This package's message class `name` ("VoxelGrid", "Costmap", ...):
    the generated one (costmap_2d_py.msg) once the package is built; before
    that (a source checkout used offline) one generated at run time from
    msg/<name>.msg with genpy, the same definition and md5sum."""
    try:
        from costmap_2d_py import msg as package_msgs

        return getattr(package_msgs, name)
    except (ImportError, AttributeError):
        return _generate_message_class(name)


def _generate_message_class(name):
    import genmsg
    import genmsg.msg_loader
    import genpy.dynamic

    for msg_dir in _msg_dir_candidates():
        path = os.path.join(msg_dir, name + ".msg")
        if os.path.isfile(path):
            break
    else:
        raise ImportError("costmap_2d_py.msg is not built and msg/%s.msg was not found" % name)
    context = genmsg.MsgContext.create_default()
    search_path = {"costmap_2d_py": [os.path.dirname(path)]}
    for package in ("std_msgs", "geometry_msgs"):
        # the installed .msg files live in <prefix>/share/<package>/msg
        for base in _share_dirs(package):
            if os.path.isdir(base):
                search_path[package] = [base]
                break
    type_name = "costmap_2d_py/" + name
    spec = genmsg.msg_loader.load_msg_by_type(context, type_name, search_path)
    genmsg.msg_loader.load_depends(context, spec, search_path)
    full_text = genmsg.compute_full_text(context, spec)
    return genpy.dynamic.generate_dynamic(type_name, full_text)[type_name]


def _share_dirs(package):
    try:
        import rospkg

        yield os.path.join(rospkg.RosPack().get_path(package), "msg")
    except Exception:
        pass
    yield os.path.join("/usr/share", package, "msg")
    yield os.path.join("/opt/ros/noetic/share", package, "msg")


def _field(source, key, default=None):
    if isinstance(source, dict):
        return source.get(key, default)
    return getattr(source, key, default)


def _xyz(value, what):
    if value is None:
        return 0.0, 0.0, 0.0
    if isinstance(value, dict):
        return float(value["x"]), float(value["y"]), float(value["z"])
    if hasattr(value, "x"):
        return float(value.x), float(value.y), float(value.z)
    triple = tuple(float(v) for v in value)
    if len(triple) != 3:
        raise ValueError("%s must have x, y, z, got %r" % (what, value))
    return triple


def voxel_grid_message(voxel_grid):
    """A voxel grid description -> costmap_2d_py/VoxelGrid (numpy_msg).

    voxel_grid: a dict (or object) with
      frame_id, stamp        (or header.frame_id / header.stamp)
      data                   uint32 (size_x * size_y,) or (size_y, size_x): one bit per z cell
      origin                 (x, y, z) metres, the corner of voxel (0, 0, 0)
      resolutions            (x, y, z) metres per voxel
      size_x, size_y, size_z cells
    """
    header, data, origin, resolutions, sizes = _voxel_grid_fields(voxel_grid)
    msg = voxel_grid_class()()
    msg.header = header
    msg.data = data
    msg.origin.x, msg.origin.y, msg.origin.z = origin
    msg.resolutions.x, msg.resolutions.y, msg.resolutions.z = resolutions
    msg.size_x, msg.size_y, msg.size_z = sizes
    return msg


def _voxel_grid_fields(voxel_grid):
    """(header, data (uint32, flat), origin, resolutions, (size_x, size_y, size_z)) of a voxel grid description."""
    header = _field(voxel_grid, "header")
    frame_id = _field(header, "frame_id") if header is not None else _field(voxel_grid, "frame_id", "")
    stamp = _field(header, "stamp") if header is not None else _field(voxel_grid, "stamp", 0.0)
    size_x, size_y, size_z = (int(_field(voxel_grid, k)) for k in ("size_x", "size_y", "size_z"))
    data = np.ascontiguousarray(_field(voxel_grid, "data"), dtype=np.uint32).reshape(-1)
    if data.size != size_x * size_y:
        raise ValueError("VoxelGrid.data: %d columns for a %d x %d grid" % (data.size, size_x, size_y))
    return (make_header(frame_id or "", stamp if stamp is not None else 0.0), data,
            _xyz(_field(voxel_grid, "origin"), "origin"), _xyz(_field(voxel_grid, "resolutions"), "resolutions"),
            (size_x, size_y, size_z))


_VOXEL_TAIL = struct.Struct("<3f3d3I")


def voxel_grid_bytes(seq, voxel_grid, framed=False):
    """A voxel grid description serialized as costmap_2d_py/VoxelGrid
    (voxel_grid_message's bytes), header.seq = `seq`."""
    header, data, origin, resolutions, sizes = _voxel_grid_fields(voxel_grid)
    return _prefix_and_array(_header_bytes(seq, header.frame_id, header.stamp), data.astype("<u4", copy=False),
                             framed, _VOXEL_TAIL.pack(*origin, *resolutions, *sizes))


class _PackedPointCloud(PointCloud):
    """sensor_msgs/PointCloud whose points are an (N, 3) float32 array and
    whose channels are (name, (N,) float32 values) pairs, each serialized as
    one block (genpy would build a Point32 object per point)."""

    __slots__ = ("packed_points", "packed_channels")

    def __init__(self, *args, **kwds):
        super().__init__(*args, **kwds)
        self.packed_points = np.zeros((0, 3), dtype=np.float32)
        self.packed_channels = []

    def serialize(self, buff):
        head = io.BytesIO()
        points, channels = self.points, self.channels
        self.points, self.channels = [], []
        try:
            PointCloud.serialize(self, head)
        finally:
            self.points, self.channels = points, channels
        # header, then uint32 0 (points) and uint32 0 (channels): keep the header
        buff.write(head.getvalue()[:-8])
        cloud = np.ascontiguousarray(self.packed_points, dtype="<f4")
        buff.write(struct.pack("<I", cloud.shape[0]))
        buff.write(cloud.tobytes())
        buff.write(struct.pack("<I", len(self.packed_channels)))
        for name, values in self.packed_channels:
            encoded = name.encode("utf-8")
            block = np.ascontiguousarray(values, dtype="<f4")
            buff.write(struct.pack("<I", len(encoded)))
            buff.write(encoded)
            buff.write(struct.pack("<I", block.shape[0]))
            buff.write(block.tobytes())


def point_cloud_message(light):
    """{header {frame_id, stamp}, points (N, 3) float32, channels [{name,
    values (N,) float32}, ...]} -> sensor_msgs/PointCloud (the voxel layer's
    clearing_endpoints, costmap_2d_cloud's voxel clouds)."""
    header = _field(light, "header")
    points = np.asarray(_field(light, "points"), dtype=np.float32).reshape(-1, 3)
    channels = []
    for channel in _field(light, "channels") or ():
        values = np.asarray(_field(channel, "values"), dtype=np.float32).reshape(-1)
        if values.shape[0] != points.shape[0]:
            raise ValueError("PointCloud channel %r has %d values for %d points"
                             % (_field(channel, "name"), values.shape[0], points.shape[0]))
        channels.append((str(_field(channel, "name")), values))
    msg = _PackedPointCloud()
    msg.header = make_header(_field(header, "frame_id", ""), _field(header, "stamp", 0.0))
    msg.packed_points = points
    msg.packed_channels = channels
    return msg


# --------------------------------------------------------------------------
# Exact costs (costmap_2d_py/Costmap, costmap_2d_py/CostmapUpdate)


def _with_packed_costs(base):
    """A subclass of the generated message class `base` (whose last field is
    uint8[] data) that writes a numpy `data` with one buffer write: genpy
    would want bytes, i.e. one more copy of the grid."""

    class PackedCosts(base):
        __slots__ = ()

        def serialize(self, buff):
            data = self.data
            if isinstance(data, (bytes, bytearray)):
                return base.serialize(self, buff)
            head = io.BytesIO()
            self.data = b""
            try:
                base.serialize(self, head)
            finally:
                self.data = data
            # everything but the empty data's uint32 length, then the costs
            buff.write(head.getbuffer()[:-4])
            flat = np.ascontiguousarray(data, dtype=np.uint8).reshape(-1)
            buff.write(struct.pack("<I", flat.size))
            buff.write(memoryview(flat))

        def serialize_numpy(self, buff, numpy):
            self.serialize(buff)

    PackedCosts.__name__ = "Packed" + base.__name__
    return PackedCosts


_packed_classes = {}


def packed_costs_class(type_name):
    """costmap_2d_py/Costmap or costmap_2d_py/CostmapUpdate, with numpy data
    written in one block."""
    cls = _packed_classes.get(type_name)
    if cls is None:
        cls = _packed_classes[type_name] = _with_packed_costs(package_message_class(type_name.split("/")[1]))
    return cls


def _uint8_flat(data, size, what):
    flat = np.ascontiguousarray(data, dtype=np.uint8).reshape(-1)
    if flat.size != size:
        raise ValueError("%s: %d costs for %d cells" % (what, flat.size, size))
    return flat


def costmap_raw_message(light):
    """A publisher light Costmap (publisher.make_costmap_raw) -> costmap_2d_py/Costmap."""
    meta = light.metadata
    msg = packed_costs_class("costmap_2d_py/Costmap")()
    msg.header = _header_from(light)
    msg.metadata.map_load_time = to_time(meta.map_load_time)
    msg.metadata.update_time = to_time(meta.update_time)
    msg.metadata.layer = meta.layer
    msg.metadata.resolution = meta.resolution
    msg.metadata.size_x, msg.metadata.size_y = int(meta.size_x), int(meta.size_y)
    _copy_pose(msg.metadata.origin, meta.origin)
    msg.data = _uint8_flat(light.data, msg.metadata.size_x * msg.metadata.size_y, "Costmap.data")
    return msg


def costmap_update_message(light):
    """A publisher light CostmapUpdate (publisher.make_costmap_update) -> costmap_2d_py/CostmapUpdate."""
    msg = packed_costs_class("costmap_2d_py/CostmapUpdate")()
    msg.header = _header_from(light)
    msg.x, msg.y = int(light.x), int(light.y)
    msg.size_x, msg.size_y = int(light.size_x), int(light.size_y)
    msg.data = _uint8_flat(light.data, msg.size_x * msg.size_y, "CostmapUpdate.data")
    return msg


def costmap_to_array(msg):
    """costmap_2d_py/Costmap (genpy, numpy_msg or light) -> (geometry, costs).

    geometry: (size_x, size_y, resolution, origin_x, origin_y), validated
    (maps.MapDataError names the field at fault); costs: (size_y, size_x)
    uint8, a view of the message's bytes.
    """
    meta = msg.metadata
    position = meta.origin.position
    geometry = maps.validate_grid_info(meta.size_x, meta.size_y, meta.resolution, position.x, position.y,
                                       fields=maps.COSTMAP_FIELDS)
    return geometry, maps.cost_data_to_array(msg.data, geometry[0], geometry[1])


def costmap_update_to_array(msg):
    """costmap_2d_py/CostmapUpdate -> (x, y, (size_y, size_x) uint8 window, a view of the bytes)."""
    # the window is only checked for its form here: whether it fits is the mirror's question
    x, y, size_x, size_y = maps.validate_update_window(msg.x, msg.y, msg.size_x, msg.size_y, math.inf, math.inf,
                                                       fields=maps.COSTMAP_UPDATE_FIELDS)
    return x, y, maps.cost_data_to_array(msg.data, size_x, size_y)


def bool_message(light):
    """{data: bool} -> std_msgs/Bool."""
    from std_msgs.msg import Bool

    return Bool(data=bool(light.data))


def transform_from_msg(ts):
    """geometry_msgs/TransformStamped -> host.Transform (quaternion kept)."""
    t, q = ts.transform.translation, ts.transform.rotation
    return Transform.from_quaternion(
        (t.x, t.y, t.z), (q.x, q.y, q.z, q.w), stamp_to_sec(ts.header.stamp), ts.header.frame_id, ts.child_frame_id
    )


def speed_limit_message(light):
    """{header {frame_id, stamp}, percentage, speed_limit} (the speed
    filter's light message) -> costmap_2d_py/SpeedLimit."""
    from costmap_2d_py.msg import SpeedLimit

    header = _field(light, "header")
    msg = SpeedLimit()
    msg.header = make_header(_field(header, "frame_id", ""), _field(header, "stamp", 0.0))
    msg.percentage = bool(_field(light, "percentage"))
    msg.speed_limit = float(_field(light, "speed_limit"))
    return msg


# --------------------------------------------------------------------------
# The publisher's light messages -> real ones


_TO_MESSAGE = {
    "nav_msgs/OccupancyGrid": grid_to_message,
    "map_msgs/OccupancyGridUpdate": update_to_message,
    "costmap_2d_py/VoxelGrid": voxel_grid_message,
    "sensor_msgs/PointCloud": point_cloud_message,
    "costmap_2d_py/SpeedLimit": speed_limit_message,
    "costmap_2d_py/Costmap": costmap_raw_message,
    "costmap_2d_py/CostmapUpdate": costmap_update_message,
    "std_msgs/Bool": bool_message,
}


def to_message(type_name, light):
    """Convert a light message of `type_name` to the ROS message (the
    `convert` hook of Costmap2DPublisher); real messages pass through."""
    if isinstance(light, genpy.Message):
        return light
    try:
        converter = _TO_MESSAGE[type_name]
    except KeyError:
        raise ValueError("no conversion to %s (known: %s)" % (type_name, ", ".join(sorted(_TO_MESSAGE)))) from None
    return converter(light)


# Light messages that a publication sends as bytes packed here, by type.
LIGHT_PACKERS = {
    "geometry_msgs/PolygonStamped": footprint_bytes,
    "nav_msgs/OccupancyGrid": grid_bytes,
    "map_msgs/OccupancyGridUpdate": grid_update_bytes,
    "costmap_2d_py/VoxelGrid": voxel_grid_bytes,
}
