"""Voxel grid -> RViz cubes (`rosrun costmap_2d_py costmap_markers`): costmap_2d's costmap_2d_markers, in numpy.

    rosrun costmap_2d_py costmap_markers voxel_grid:=/costmap_node/local_costmap/voxel_layer/voxel_grid

As costmap_2d_markers: subscribes to `voxel_grid` (costmap_2d_py/VoxelGrid,
the same fields as costmap_2d/VoxelGrid) and publishes, for every grid
received, one visualization_msgs/Marker of type CUBE_LIST on
`visualization_marker`: one cube per MARKED voxel at the voxel's centre
(origin + (index + 0.5) * resolution), cubes the size of a voxel, red,
opaque, frame and stamp of the grid, namespace the resolved name of the
voxel_grid topic, id 0 (converted only while someone subscribes). The same marker also goes out inside a
visualization_msgs/MarkerArray on `visualization_marker_array` (RViz's
MarkerArray display). An empty grid is logged as an error and skipped.

A voxel is MARKED when both of its bits in its column are set (bit z and
bit z + 16 of the uint32, voxel_grid's encoding). Nothing loops over voxels
in Python: the centres come out of numpy, and the marker's point array is
written into the serialised message in one piece (_PackedMarker), not as
geometry_msgs/Point objects.
"""

import io
import struct
import sys
import time

import numpy as np

# costmap_2d_markers' colour of a MARKED voxel (r, g, b, a)
MARKED_COLOR = (1.0, 0.0, 0.0, 1.0)


def marked_voxel_centres(data, size_x, size_y, size_z, origin, resolutions):
    """Centres of the MARKED voxels of a VoxelGrid's columns.

    data: uint32 (size_x * size_y,) columns, index y * size_x + x;
    origin (x, y, z) and resolutions (x, y, z) in metres. Returns (M, 3)
    float64 in the order costmap_2d_markers emits them (y, then x, then z).
    """
    size_x, size_y, size_z = int(size_x), int(size_y), int(size_z)
    columns = np.asarray(data, dtype=np.uint32).reshape(-1)
    if columns.shape[0] != size_x * size_y:
        raise ValueError("voxel grid data has %d columns, size_x * size_y = %d" % (columns.shape[0], size_x * size_y))
    if not 0 <= size_z <= 16:
        raise ValueError("size_z must be in [0, 16], got %d" % size_z)
    z = np.arange(size_z, dtype=np.uint32)
    low = (columns[:, None] >> z[None, :]) & np.uint32(1)
    high = (columns[:, None] >> (z[None, :] + np.uint32(16))) & np.uint32(1)
    index, z_index = np.nonzero((low & high).astype(bool))  # row-major: column index, then z
    x_index = index % size_x
    y_index = index // size_x
    ox, oy, oz = (float(v) for v in origin)
    rx, ry, rz = (float(v) for v in resolutions)
    return np.stack([ox + (x_index + 0.5) * rx, oy + (y_index + 0.5) * ry, oz + (z_index + 0.5) * rz], axis=1)


def _marker_class():
    from visualization_msgs.msg import Marker

    class _PackedMarker(Marker):
        """A Marker whose `points` are given as an (M, 3) float64 array
        (`points_xyz`) and written as one block, the layout genpy writes
        for geometry_msgs/Point[] (uint32 count, then x, y, z doubles)."""

        __slots__ = ["points_xyz"]

        def __init__(self, *args, **kwds):
            super().__init__(*args, **kwds)
            self.points_xyz = np.zeros((0, 3))

        def serialize(self, buff):
            # serialise with no points, then put the block where the empty list went
            head = io.BytesIO()
            Marker.serialize(self, head)
            raw = head.getvalue()
            offset = _points_offset(self)
            pts = np.ascontiguousarray(self.points_xyz, dtype="<f8")
            buff.write(raw[:offset])
            buff.write(struct.pack("<I", pts.shape[0]))
            buff.write(pts.tobytes())
            buff.write(raw[offset + 4:])

    return _PackedMarker


def _points_offset(marker):
    """Byte offset of the points count in a serialised Marker with no points."""
    frame = marker.header.frame_id.encode("utf-8")
    ns = marker.ns.encode("utf-8")
    # header (seq, stamp, frame_id), ns, id, type, action, pose (7 doubles),
    # scale (3 doubles), color (4 floats), lifetime, frame_locked
    return 4 + 8 + 4 + len(frame) + 4 + len(ns) + 4 + 4 + 4 + 56 + 24 + 16 + 8 + 1


def make_marker(grid, namespace, marker_class=None):
    """A VoxelGrid message (data uint32 array or sequence, header, origin,
    resolutions, size_x/y/z) -> the CUBE_LIST Marker of its marked voxels."""
    from visualization_msgs.msg import Marker

    cls = marker_class or _marker_class()
    m = cls()
    m.header.frame_id = grid.header.frame_id
    m.header.stamp = grid.header.stamp
    m.ns = namespace
    m.id = 0
    m.type = Marker.CUBE_LIST
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = grid.resolutions.x, grid.resolutions.y, grid.resolutions.z
    m.color.r, m.color.g, m.color.b, m.color.a = MARKED_COLOR
    m.points_xyz = marked_voxel_centres(grid.data, grid.size_x, grid.size_y, grid.size_z,
                                        (grid.origin.x, grid.origin.y, grid.origin.z),
                                        (grid.resolutions.x, grid.resolutions.y, grid.resolutions.z))
    return m


def _marker_array_class(marker_class):
    from visualization_msgs.msg import MarkerArray

    class _PackedMarkerArray(MarkerArray):
        """A MarkerArray of _PackedMarkers (serialised one after another)."""

        def serialize(self, buff):
            buff.write(struct.pack("<I", len(self.markers)))
            for marker in self.markers:
                marker.serialize(buff)

    return _PackedMarkerArray


def main(argv=None):
    argv = list(sys.argv if argv is None else argv)
    import rospy
    from visualization_msgs.msg import Marker, MarkerArray

    from .conversions import voxel_grid_class

    rospy.init_node("costmap_2d_markers", argv=argv)
    marker_class = _marker_class()
    array_class = _marker_array_class(marker_class)
    namespace = rospy.resolve_name("voxel_grid")
    marker_pub = rospy.Publisher("visualization_marker", Marker, queue_size=1)
    array_pub = rospy.Publisher("visualization_marker_array", MarkerArray, queue_size=1)

    def on_grid(grid):
        if len(grid.data) == 0:
            rospy.logerr("Received empty voxel grid")
            return
        to_marker, to_array = marker_pub.get_num_connections() > 0, array_pub.get_num_connections() > 0
        if not (to_marker or to_array):
            return  # nobody is looking: spare the conversion
        start = time.perf_counter()
        try:
            marker = make_marker(grid, namespace, marker_class)
        except ValueError as exc:
            rospy.logerr_throttle(5.0, "costmap_markers: dropping a voxel grid on %s: %s" % (namespace, exc))
            return
        if to_marker:
            marker_pub.publish(marker)
        if to_array:
            array = array_class()
            array.markers = [marker]
            array_pub.publish(array)
        rospy.logdebug("Published %d markers in %f seconds" % (marker.points_xyz.shape[0],
                                                              time.perf_counter() - start))

    rospy.Subscriber("voxel_grid", voxel_grid_class(), on_grid, queue_size=1)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
