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
in Python: the centres come out of numpy here, and ros/markers_io.py writes
the marker's point array into the serialised message in one piece
(PackedMarker), not as geometry_msgs/Point objects; it is also the node's
topics.
"""

import sys

import numpy as np

from costmap_2d_py.tools.voxel_cloud import voxel_statuses
from costmap_2d_py.voxel_grid import MARKED

# costmap_2d_markers' colour of a MARKED voxel (r, g, b, a)
MARKED_COLOR = (1.0, 0.0, 0.0, 1.0)


def marked_voxel_centres(data, size_x, size_y, size_z, origin, resolutions):
    """Centres of the MARKED voxels of a VoxelGrid's columns.

    data: uint32 (size_x * size_y,) columns, index y * size_x + x;
    origin (x, y, z) and resolutions (x, y, z) in metres. Returns (M, 3)
    float64 in the order costmap_2d_markers emits them (y, then x, then z).
    """
    size_x = int(size_x)
    statuses = voxel_statuses(data, size_x, size_y, size_z)
    index, z_index = np.nonzero(statuses == int(MARKED))  # row-major: column index, then z
    x_index = index % size_x
    y_index = index // size_x
    ox, oy, oz = (float(v) for v in origin)
    rx, ry, rz = (float(v) for v in resolutions)
    return np.stack([ox + (x_index + 0.5) * rx, oy + (y_index + 0.5) * ry, oz + (z_index + 0.5) * rz], axis=1)


def cube_list(voxels):
    """A voxel grid as arrays ({"data", "size" (x, y, z), "origin", "resolutions"},
    see ros.markers_io.voxel_grid_arrays) -> (centres (M, 3), cube scale (3,),
    colour (r, g, b, a)): costmap_2d_markers' CUBE_LIST of the marked voxels."""
    size_x, size_y, size_z = voxels["size"]
    centres = marked_voxel_centres(voxels["data"], size_x, size_y, size_z, voxels["origin"], voxels["resolutions"])
    return centres, tuple(float(v) for v in voxels["resolutions"]), MARKED_COLOR


def main(argv=None):
    from ..ros.markers_io import VoxelMarkerNode

    return VoxelMarkerNode("costmap_2d_markers", list(sys.argv if argv is None else argv)).run(cube_list)


if __name__ == "__main__":
    sys.exit(main())
