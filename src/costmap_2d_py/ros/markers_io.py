"""The voxel-marker node's ROS side: a VoxelGrid as arrays in, a CUBE_LIST Marker (and MarkerArray) built from a point array out.

tools/markers.py computes the cubes; this module decodes the grid, packs
the marker and runs the node (`rosrun costmap_2d_py costmap_markers`).
"""

import io
import struct
import time

import numpy as np
import rospy
from visualization_msgs.msg import Marker, MarkerArray

from .conversions import voxel_grid_class


def _points_offset(marker):
    """Byte offset of the points count in a serialised Marker with no points."""
    frame = marker.header.frame_id.encode("utf-8")
    ns = marker.ns.encode("utf-8")
    # header (seq, stamp, frame_id), ns, id, type, action, pose (7 doubles),
    # scale (3 doubles), color (4 floats), lifetime, frame_locked
    return 4 + 8 + 4 + len(frame) + 4 + len(ns) + 4 + 4 + 4 + 56 + 24 + 16 + 8 + 1


class PackedMarker(Marker):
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


class PackedMarkerArray(MarkerArray):
    """A MarkerArray of PackedMarkers (serialised one after another)."""

    def serialize(self, buff):
        buff.write(struct.pack("<I", len(self.markers)))
        for marker in self.markers:
            marker.serialize(buff)


def voxel_grid_arrays(grid):
    """A VoxelGrid message (costmap_2d_py's or costmap_2d's) -> {"data" uint32
    columns, "size" (x, y, z), "origin" (3,), "resolutions" (3,)}."""
    return {
        "data": np.asarray(grid.data, dtype=np.uint32).reshape(-1),
        "size": (int(grid.size_x), int(grid.size_y), int(grid.size_z)),
        "origin": (grid.origin.x, grid.origin.y, grid.origin.z),
        "resolutions": (grid.resolutions.x, grid.resolutions.y, grid.resolutions.z),
    }


def cube_list_marker(frame_id, stamp, namespace, scale, color, points):
    """A CUBE_LIST PackedMarker, id 0, identity pose: cubes of `scale`
    (x, y, z metres) and `color` (r, g, b, a) at `points` ((M, 3) metres)."""
    m = PackedMarker()
    m.header.frame_id = frame_id
    m.header.stamp = stamp
    m.ns = namespace
    m.id = 0
    m.type = Marker.CUBE_LIST
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    m.color.r, m.color.g, m.color.b, m.color.a = color
    m.points_xyz = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return m


class VoxelMarkerNode:
    """Subscribes to `voxel_grid`, publishes `visualization_marker` and
    `visualization_marker_array` (converting only while someone listens)."""

    def __init__(self, name, argv):
        rospy.init_node(name, argv=argv)
        self.namespace = rospy.resolve_name("voxel_grid")
        self.marker_pub = rospy.Publisher("visualization_marker", Marker, queue_size=1)
        self.array_pub = rospy.Publisher("visualization_marker_array", MarkerArray, queue_size=1)

    def run(self, cubes):
        """cubes(voxel arrays) -> (points, scale, color), for every grid; spins."""
        def on_grid(grid):
            if len(grid.data) == 0:
                rospy.logerr("Received empty voxel grid")
                return
            to_marker = self.marker_pub.get_num_connections() > 0
            to_array = self.array_pub.get_num_connections() > 0
            if not (to_marker or to_array):
                return  # nobody is looking: spare the conversion
            start = time.perf_counter()
            try:
                points, scale, color = cubes(voxel_grid_arrays(grid))
            except ValueError as exc:
                rospy.logerr_throttle(5.0, "costmap_markers: dropping a voxel grid on %s: %s"
                                      % (self.namespace, exc))
                return
            marker = cube_list_marker(grid.header.frame_id, grid.header.stamp, self.namespace, scale, color, points)
            if to_marker:
                self.marker_pub.publish(marker)
            if to_array:
                self.array_pub.publish(PackedMarkerArray(markers=[marker]))
            rospy.logdebug("Published %d markers in %f seconds" % (marker.points_xyz.shape[0],
                                                                  time.perf_counter() - start))

        self._sub = rospy.Subscriber("voxel_grid", voxel_grid_class(), on_grid, queue_size=1)
        rospy.spin()
        return 0
