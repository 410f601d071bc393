"""Voxel grid -> the marked and unknown voxel clouds of costmap_2d's costmap_2d_cloud, in numpy.

`rosrun costmap_2d_py costmap_2d_cloud` (this module's main, with its ROS
side in ros/voxel_cloud_io.py) publishes what this module computes, for every costmap_2d_py/VoxelGrid on
`voxel_grid`: the centres of its MARKED voxels on `voxel_marked_cloud` and
of its UNKNOWN voxels on `voxel_unknown_cloud` (sensor_msgs/PointCloud),
each point with one "rgb" channel value, as costmap_2d_cloud.cpp does:

* a voxel's status comes from its two bits in its column (bit z and bit
  z + 16 of the uint32): both set MARKED, one set UNKNOWN, none FREE
  (voxel_grid's getVoxel);
* the point is the voxel's centre, origin + (index + 0.5) * resolution on
  each axis in double, stored as float32 (geometry_msgs/Point32);
* points go out in the tool's loop order: y, then x, then z;
* the colour is costmap_2d_cloud's table for the status (marked red
  (1, 0, 0), unknown blue (0, 0, 1)), each component * 255 truncated,
  packed 0x00RRGGBB, and that uint32's bits read as the float32 value.

Nothing loops over voxels in Python.
"""

import sys

import numpy as np

from costmap_2d_py.voxel_grid import MARKED, UNKNOWN

# costmap_2d_cloud's g_colors_r / g_colors_g / g_colors_b, indexed by status (FREE, UNKNOWN, MARKED)
COLORS_R = (0.0, 0.0, 1.0)
COLORS_G = (0.0, 0.0, 0.0)
COLORS_B = (0.0, 1.0, 0.0)

MAX_SIZE_Z = 16


def rgb_value(status):
    """The float32 "rgb" channel value of a status: the packed colour's bits."""
    red = int(COLORS_R[status] * 255.0)
    green = int(COLORS_G[status] * 255.0)
    blue = int(COLORS_B[status] * 255.0)
    packed = np.array([(red << 16) | (green << 8) | blue], dtype=np.uint32)
    return packed.view(np.float32)[0]


def voxel_statuses(data, size_x, size_y, size_z):
    """The status of every voxel of a VoxelGrid's columns.

    data: uint32 (size_x * size_y,) columns, index y * size_x + x.
    Returns (size_y * size_x, size_z) uint8 of FREE / UNKNOWN / MARKED.
    Raises ValueError for a size that does not match or size_z > 16.
    """
    size_x, size_y, size_z = int(size_x), int(size_y), int(size_z)
    columns = np.asarray(data, dtype=np.uint32).reshape(-1)
    if columns.shape[0] != size_x * size_y:
        raise ValueError("voxel grid data has %d columns, size_x * size_y = %d" % (columns.shape[0], size_x * size_y))
    if not 0 <= size_z <= MAX_SIZE_Z:
        raise ValueError("size_z must be in [0, %d], got %d" % (MAX_SIZE_Z, size_z))
    z = np.arange(size_z, dtype=np.uint32)
    low = (columns[:, None] >> z[None, :]) & np.uint32(1)
    high = (columns[:, None] >> (z[None, :] + np.uint32(16))) & np.uint32(1)
    # bits set: 0 FREE, 1 UNKNOWN, 2 MARKED -- the enum's values themselves
    return (low + high).astype(np.uint8)


def _centres(index, z_index, size_x, origin, resolutions):
    ox, oy, oz = (float(v) for v in origin)
    rx, ry, rz = (float(v) for v in resolutions)
    x_index = index % size_x
    y_index = index // size_x
    points = np.empty((index.shape[0], 3), dtype=np.float32)
    points[:, 0] = ox + (x_index + 0.5) * rx
    points[:, 1] = oy + (y_index + 0.5) * ry
    points[:, 2] = oz + (z_index + 0.5) * rz
    return points


def voxel_clouds(data, size_x, size_y, size_z, origin, resolutions):
    """(marked, unknown): the centres of the MARKED and of the UNKNOWN voxels,
    each (N, 3) float32 in costmap_2d_cloud's order (y, x, z).

    origin: (x, y, z) metres of the corner of voxel (0, 0, 0); resolutions:
    (x, y, z) metres per voxel (the message's float32 values).
    """
    statuses = voxel_statuses(data, size_x, size_y, size_z)
    clouds = []
    for status in (MARKED, UNKNOWN):
        index, z_index = np.nonzero(statuses == int(status))  # row-major: column (y, x), then z
        clouds.append(_centres(index, z_index, int(size_x), origin, resolutions))
    return clouds[0], clouds[1]


def clouds(voxels):
    """A voxel grid as arrays ({"data", "size" (x, y, z), "origin", "resolutions"},
    see ros.markers_io.voxel_grid_arrays) -> ((marked points, rgb value),
    (unknown points, rgb value)): costmap_2d_cloud's two clouds."""
    marked, unknown = voxel_clouds(voxels["data"], *voxels["size"], voxels["origin"], voxels["resolutions"])
    return (marked, rgb_value(int(MARKED))), (unknown, rgb_value(int(UNKNOWN)))


def main(argv=None):
    from ..ros.voxel_cloud_io import VoxelCloudNode

    return VoxelCloudNode("costmap_2d_cloud", list(sys.argv if argv is None else argv)).run(clouds)


if __name__ == "__main__":
    sys.exit(main())
