"""Tests of tools/markers.py: marked voxels -> cube centres, scale and colour (costmap_2d_markers.cpp's
output, as arrays; no ROS)."""

import numpy as np
import pytest

from costmap_2d_py.tools import markers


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


def test_cube_list_is_costmap_2d_markers_cubes():
    voxels = {"data": columns(), "size": (3, 2, 4), "origin": (1.0, -2.0, 0.5), "resolutions": (0.1, 0.2, 0.25)}
    points, scale, color = markers.cube_list(voxels)
    np.testing.assert_allclose(points, [[1.15, -1.9, 0.625], [1.25, -1.7, 1.375]])
    assert scale == (0.1, 0.2, 0.25)
    assert color == (1.0, 0.0, 0.0, 1.0)
