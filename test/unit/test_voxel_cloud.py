"""tools.voxel_cloud: costmap_2d_cloud's points and colours, against its loops and formulas written out plainly."""

import struct

import numpy as np
import pytest

from costmap_2d_py.tools.voxel_cloud import rgb_value, voxel_clouds, voxel_statuses
from costmap_2d_py.voxel_grid import FREE, MARKED, UNKNOWN


def reference_clouds(data, size_x, size_y, size_z, origin, resolutions):
    """costmap_2d_cloud.cpp's voxelCallback: for y, for x, for z: getVoxel,
    then mapToWorld3D (the centre, in double), kept as float32 Point32."""
    marked, unknown = [], []
    for y in range(size_y):
        for x in range(size_x):
            for z in range(size_z):
                full_mask = ((1 << z) << 16) | (1 << z)
                bits = bin(int(data[y * size_x + x]) & full_mask).count("1")
                status = FREE if bits < 1 else (UNKNOWN if bits < 2 else MARKED)
                centre = (origin[0] + (x + 0.5) * resolutions[0], origin[1] + (y + 0.5) * resolutions[1],
                          origin[2] + (z + 0.5) * resolutions[2])
                if status == UNKNOWN:
                    unknown.append(centre)
                elif status == MARKED:
                    marked.append(centre)
    return (np.array(marked, dtype=np.float32).reshape(-1, 3), np.array(unknown, dtype=np.float32).reshape(-1, 3))


def random_grid(seed, size_x, size_y, size_z):
    rng = np.random.default_rng(seed)
    low = rng.integers(0, 1 << size_z, size_x * size_y, dtype=np.uint32)
    high = rng.integers(0, 1 << size_z, size_x * size_y, dtype=np.uint32) & low  # marked needs both bits
    unknown_extra = rng.integers(0, 1 << size_z, size_x * size_y, dtype=np.uint32) & ~low
    return (high << np.uint32(16)) | low | (unknown_extra << np.uint32(16)) if size_z < 16 else low


@pytest.mark.parametrize("size_x, size_y, size_z, seed", [(7, 5, 10, 1), (1, 1, 16, 2), (12, 3, 3, 3), (4, 6, 0, 4)])
def test_points_match_costmap_2d_cloud(size_x, size_y, size_z, seed):
    data = random_grid(seed, size_x, size_y, size_z)
    origin = tuple(float(np.float32(v)) for v in (-1.3, 2.05, 0.1))
    resolutions = tuple(float(np.float32(v)) for v in (0.05, 0.05, 0.2))
    marked, unknown = voxel_clouds(data, size_x, size_y, size_z, origin, resolutions)
    ref_marked, ref_unknown = reference_clouds(data, size_x, size_y, size_z, origin, resolutions)
    assert marked.dtype == np.float32 and unknown.dtype == np.float32
    np.testing.assert_array_equal(marked, ref_marked)
    np.testing.assert_array_equal(unknown, ref_unknown)


def test_a_hand_made_column():
    # column (1, 0): z 0 marked (bits 0 and 16), z 1 unknown (bit 1 only), z 2
    # unknown (bit 18 only), z 3 free; column (0, 0) all free
    data = np.array([0, (1 << 0) | (1 << 16) | (1 << 1) | (1 << 18)], dtype=np.uint32)
    statuses = voxel_statuses(data, 2, 1, 4)
    assert statuses.tolist() == [[FREE] * 4, [MARKED, UNKNOWN, UNKNOWN, FREE]]
    marked, unknown = voxel_clouds(data, 2, 1, 4, (0.0, 0.0, 0.0), (1.0, 1.0, 0.5))
    assert marked.tolist() == [[1.5, 0.5, 0.25]]
    assert unknown.tolist() == [[1.5, 0.5, 0.75], [1.5, 0.5, 1.25]]


def test_colours_are_the_packed_table_entries_as_float_bits():
    # marked: r = 1.0 * 255 -> 0xFF0000; unknown: b = 1.0 * 255 -> 0x0000FF
    assert struct.pack("<f", rgb_value(int(MARKED))) == struct.pack("<I", 0xFF0000)
    assert struct.pack("<f", rgb_value(int(UNKNOWN))) == struct.pack("<I", 0x0000FF)
    assert struct.pack("<f", rgb_value(int(FREE))) == struct.pack("<I", 0)


@pytest.mark.parametrize("data, size, message", [
    (np.zeros(5, dtype=np.uint32), (2, 2, 4), "5 columns"),
    (np.zeros(4, dtype=np.uint32), (2, 2, 17), "size_z"),
])
def test_bad_sizes_are_refused(data, size, message):
    with pytest.raises(ValueError, match=message):
        voxel_clouds(data, *size, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
