"""maps: occupancy-grid payload decoding and validation."""

import numpy as np
import pytest

from costmap_2d_py import maps
from costmap_2d_py.maps import (
    MapDataError,
    grid_data_to_array,
    validate_grid_info,
    validate_update_window,
)


def test_data_becomes_height_by_width_int8_rows_from_the_origin():
    grid = grid_data_to_array([0, 1, 2, 3, 4, -1], 3, 2)
    assert grid.dtype == np.int8 and grid.shape == (2, 3)
    assert grid.tolist() == [[0, 1, 2], [3, 4, -1]]


def test_int8_array_is_used_without_copying():
    data = np.arange(6, dtype=np.int8)
    grid = grid_data_to_array(data, 2, 3)
    assert np.shares_memory(grid, data)


def test_uint8_array_and_bytes_are_raw_bytes():
    assert grid_data_to_array(np.array([255, 128, 0], dtype=np.uint8), 3, 1).tolist() == [[-1, -128, 0]]
    assert grid_data_to_array(b"\xff\x64", 2, 1).tolist() == [[-1, 100]]
    assert grid_data_to_array(bytearray(b"\x00"), 1, 1).tolist() == [[0]]


def test_wider_integer_array_in_range_is_narrowed():
    assert grid_data_to_array(np.array([-128, 127], dtype=np.int64), 2, 1).tolist() == [[-128, 127]]


@pytest.mark.parametrize(
    "data, width, height, field, value",
    [
        ([0, 0, 0], 2, 2, "len(data)", 3),
        (np.zeros(5, dtype=np.int8), 2, 2, "len(data)", 5),
        (b"\x00" * 7, 2, 2, "len(data)", 7),
        ([0, 128], 2, 1, "data", "holding 128"),
        ([-129, 0], 2, 1, "data", "holding -129"),
        (np.array([0.5, 1.0]), 2, 1, "data", "an array of dtype float64"),
        ([0.5, 1.0], 2, 1, "data", "a sequence of float64"),
        (None, 1, 1, "data", "a NoneType"),
    ],
)
def test_bad_data_names_the_field_and_value(data, width, height, field, value):
    with pytest.raises(MapDataError) as caught:
        grid_data_to_array(data, width, height)
    assert caught.value.field == field
    assert caught.value.value == value


def test_empty_grid():
    assert grid_data_to_array([], 0, 0).shape == (0, 0)
    assert grid_data_to_array((), 0, 5).shape == (5, 0)


def test_grid_info_is_normalised():
    assert validate_grid_info(np.uint32(4), 3, np.float32(0.05), 1, -2.5) == (4, 3, float(np.float32(0.05)), 1.0, -2.5)


@pytest.mark.parametrize(
    "args, field",
    [
        ((4, 3, 0.0, 0, 0), "info.resolution"),
        ((4, 3, -1.0, 0, 0), "info.resolution"),
        ((4, 3, float("nan"), 0, 0), "info.resolution"),
        ((4, 3, float("inf"), 0, 0), "info.resolution"),
        ((4, 3, "a", 0, 0), "info.resolution"),
        ((-4, 3, 0.05, 0, 0), "info.width"),
        ((4, 2.5, 0.05, 0, 0), "info.height"),
        ((4, True, 0.05, 0, 0), "info.height"),
        ((4, 3, 0.05, float("inf"), 0), "info.origin.position.x"),
        ((4, 3, 0.05, 0, float("nan")), "info.origin.position.y"),
    ],
)
def test_bad_grid_info(args, field):
    with pytest.raises(MapDataError) as caught:
        validate_grid_info(*args)
    assert caught.value.field == field


def test_cell_limit():
    assert validate_grid_info(5, 2, 0.1, 0, 0, max_cells=10)[:2] == (5, 2)
    with pytest.raises(MapDataError) as caught:
        validate_grid_info(11, 1, 0.1, 0, 0, max_cells=10)
    assert str(caught.value) == (
        "info.width*info.height is 11*1=11 (above the limit of 10 cells (parameter max_map_cells))"
    )


def test_update_window_must_fit_the_map():
    assert validate_update_window(1, 2, 3, 1, 4, 3) == (1, 2, 3, 1)
    assert validate_update_window(0, 0, 0, 0, 0, 0) == (0, 0, 0, 0)
    with pytest.raises(MapDataError) as caught:
        validate_update_window(2, 0, 3, 1, 4, 3)
    assert str(caught.value) == "x+width is 2+3=5 (must be at most the map width 4)"
    with pytest.raises(MapDataError) as caught:
        validate_update_window(0, 3, 1, 1, 4, 3)
    assert str(caught.value) == "y+height is 3+1=4 (must be at most the map height 3)"
    with pytest.raises(MapDataError) as caught:
        validate_update_window(0, -1, 1, 1, 4, 3)
    assert caught.value.field == "y"


def test_cost_data_keeps_all_256_values_and_views_bytes():
    raw = bytes(range(256))
    costs = maps.cost_data_to_array(raw, 16, 16)
    assert costs.dtype == np.uint8 and costs.shape == (16, 16) and costs[15, 15] == 255
    assert np.shares_memory(costs, np.frombuffer(raw, np.uint8))
    as_int8 = np.frombuffer(raw, np.int8)
    assert np.shares_memory(maps.cost_data_to_array(as_int8, 256, 1), as_int8)
    assert maps.cost_data_to_array([0, 128, 255], 3, 1).tolist() == [[0, 128, 255]]
    assert maps.cost_data_to_array([], 0, 0).shape == (0, 0)


@pytest.mark.parametrize("data, field, value", [
    ([0, 256], "data", "holding 256"), ([-1, 0], "data", "holding -1"), ([0, 1, 2], "len(data)", 3),
    ([0.5, 1.0], "data", "a sequence of float64"), (b"\x00", "len(data)", 1),
])
def test_bad_cost_data_names_the_field_and_value(data, field, value):
    with pytest.raises(maps.MapDataError) as caught:
        maps.cost_data_to_array(data, 2, 1)
    assert (caught.value.field, caught.value.value) == (field, value)


def test_raw_cost_field_names_in_errors():
    with pytest.raises(maps.MapDataError) as caught:
        maps.validate_grid_info(3, 3, -1.0, 0.0, 0.0, fields=maps.COSTMAP_FIELDS)
    assert caught.value.field == "metadata.resolution"
    with pytest.raises(maps.MapDataError) as caught:
        maps.validate_update_window(2, 0, 3, 1, 4, 4, fields=maps.COSTMAP_UPDATE_FIELDS)
    assert caught.value.field == "x+size_x" and caught.value.value == "2+3=5"
