"""layer: the CostmapLayer combination rules, bounds helpers and clear_area (costmap_layer.cpp)."""

import numpy as np
import pytest

from costmap_2d_py.cost_values import INSCRIBED_INFLATED_OBSTACLE, NO_INFORMATION
from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.layer import CostmapLayer, Layer
from costmap_2d_py.layered_costmap import LayeredCostmap

U = NO_INFORMATION


def grids(master_rows, layer_rows, enabled=True):
    master = Costmap2D()
    master.resize_map(len(master_rows[0]), len(master_rows), 1.0, 0.0, 0.0)
    master.costmap[:, :] = master_rows
    layer = CostmapLayer()
    layer.resize_map(len(layer_rows[0]), len(layer_rows), 1.0, 0.0, 0.0)
    layer.costmap[:, :] = layer_rows
    layer.enabled = enabled
    return master, layer


# one row of pairs (master, layer) exercising every branch
MASTER = [[0, 10, 200, U, U, 100, 200, 252, 251, 0]]
LAYER = [[5, 10, 100, 7, U, U, 60, 1, 1, 0]]


def test_update_with_max():
    master, layer = grids(MASTER, LAYER)
    layer.update_with_max(master, 0, 0, 10, 1)
    # larger wins; an unknown master cell takes any known value; an unknown
    # layer cell leaves the master alone
    assert master.costmap.tolist() == [[5, 10, 200, 7, U, 100, 200, 252, 251, 0]]


def test_update_with_overwrite():
    master, layer = grids(MASTER, LAYER)
    layer.update_with_overwrite(master, 0, 0, 10, 1)
    assert master.costmap.tolist() == [[5, 10, 100, 7, U, 100, 60, 1, 1, 0]]


def test_update_with_true_overwrite_copies_unknown_too():
    master, layer = grids(MASTER, LAYER)
    layer.update_with_true_overwrite(master, 0, 0, 10, 1)
    assert master.costmap.tolist() == LAYER


def test_update_with_addition_saturates_below_inscribed():
    master, layer = grids(MASTER, LAYER)
    layer.update_with_addition(master, 0, 0, 10, 1)
    # 200+100=300 -> 252; 200+60=260 -> 252; 252+1=253 -> 252; 251+1=252 stays 252;
    # unknown master takes the layer value; unknown layer cells are skipped
    assert INSCRIBED_INFLATED_OBSTACLE - 1 == 252
    assert master.costmap.tolist() == [[5, 20, 252, 7, U, 100, 252, 252, 252, 0]]


def test_addition_just_below_saturation():
    master, layer = grids([[150, 126]], [[102, 126]])
    layer.update_with_addition(master, 0, 0, 2, 1)
    assert master.costmap.tolist() == [[252, 252]]
    master, layer = grids([[150, 125]], [[101, 126]])
    layer.update_with_addition(master, 0, 0, 2, 1)
    assert master.costmap.tolist() == [[251, 251]]


@pytest.mark.parametrize(
    "method", ["update_with_max", "update_with_overwrite", "update_with_true_overwrite", "update_with_addition"]
)
def test_rules_touch_only_the_window(method):
    master_rows = [[1] * 5 for _ in range(4)]
    layer_rows = [[9] * 5 for _ in range(4)]
    master, layer = grids(master_rows, layer_rows)
    getattr(layer, method)(master, 1, 2, 4, 3)
    expected = np.ones((4, 5), dtype=int)
    expected[2, 1:4] = 9 if method != "update_with_addition" else 10
    assert master.costmap.tolist() == expected.tolist()


@pytest.mark.parametrize(
    "method", ["update_with_max", "update_with_overwrite", "update_with_true_overwrite", "update_with_addition"]
)
def test_disabled_layer_changes_nothing(method):
    master, layer = grids(MASTER, LAYER, enabled=False)
    getattr(layer, method)(master, 0, 0, 10, 1)
    assert master.costmap.tolist() == MASTER


def test_touch_grows_the_bounds():
    assert CostmapLayer.touch(1.0, -2.0, 0.0, 0.0, 0.5, 0.5) == (0.0, -2.0, 1.0, 0.5)
    assert CostmapLayer.touch(0.2, 0.2, 0.0, 0.0, 0.5, 0.5) == (0.0, 0.0, 0.5, 0.5)
    assert CostmapLayer.touch(3.0, 4.0, 1e30, 1e30, -1e30, -1e30) == (3.0, 4.0, 3.0, 4.0)


def test_extra_bounds_are_used_once():
    layer = CostmapLayer()
    assert (layer.extra_min_x, layer.extra_min_y, layer.extra_max_x, layer.extra_max_y) == (1e6, 1e6, -1e6, -1e6)
    assert layer.use_extra_bounds(0.0, 0.0, 1.0, 1.0) == (0.0, 0.0, 1.0, 1.0)
    layer.add_extra_bounds(-1.0, 0.5, 0.5, 2.0)
    layer.add_extra_bounds(0.0, -3.0, 4.0, 1.0)
    assert layer.has_extra_bounds
    assert (layer.extra_min_x, layer.extra_min_y, layer.extra_max_x, layer.extra_max_y) == (-1.0, -3.0, 4.0, 2.0)
    assert layer.use_extra_bounds(0.0, 0.0, 1.0, 1.0) == (-1.0, -3.0, 4.0, 2.0)
    assert not layer.has_extra_bounds
    assert (layer.extra_min_x, layer.extra_min_y, layer.extra_max_x, layer.extra_max_y) == (1e6, 1e6, -1e6, -1e6)
    assert layer.use_extra_bounds(0.0, 0.0, 1.0, 1.0) == (0.0, 0.0, 1.0, 1.0)


def test_extra_bounds_never_shrink_the_bounds():
    layer = CostmapLayer()
    layer.add_extra_bounds(0.4, 0.4, 0.6, 0.6)
    assert layer.use_extra_bounds(0.0, 0.0, 1.0, 1.0) == (0.0, 0.0, 1.0, 1.0)


def test_clear_area_clears_outside_the_open_window():
    # The reference skips a cell when (inside != invert_area): without
    # invert_area it clears everything but the cells strictly inside
    # (start, end), as clear_costmap_recovery relies on.
    layer = CostmapLayer()
    layer.resize_map(5, 4, 1.0, 0.0, 0.0)
    layer.costmap[:, :] = 7
    layer.clear_area(0, 0, 3, 3)
    expected = np.full((4, 5), U)
    expected[1:3, 1:3] = 7
    assert layer.costmap.tolist() == expected.tolist()


def test_clear_area_inverted_clears_strictly_inside():
    layer = CostmapLayer()
    layer.resize_map(5, 4, 1.0, 0.0, 0.0)
    layer.costmap[:, :] = 7
    layer.clear_area(0, 0, 3, 3, invert_area=True)
    expected = np.full((4, 5), 7)
    expected[1:3, 1:3] = U
    assert layer.costmap.tolist() == expected.tolist()


def test_clear_area_with_negative_start_and_end_past_the_grid():
    layer = CostmapLayer()
    layer.resize_map(3, 3, 1.0, 0.0, 0.0)
    layer.costmap[:, :] = 7
    layer.clear_area(-1, 1, 10, 10, invert_area=True)
    assert layer.costmap.tolist() == [[7, 7, 7], [7, 7, 7], [U, U, U]]
    layer.costmap[:, :] = 7
    layer.clear_area(-1, 1, 10, 10)
    assert layer.costmap.tolist() == [[U, U, U], [U, U, U], [7, 7, 7]]


def test_match_size_follows_the_master():
    layered = LayeredCostmap("map", False, True)
    layer = CostmapLayer()
    layer.layered_costmap = layered
    layered.add_plugin(layer)
    layered.resize_map(6, 3, 0.25, -1.0, 2.0)
    assert (layer.size_x, layer.size_y, layer.resolution, layer.origin_x, layer.origin_y) == (6, 3, 0.25, -1.0, 2.0)
    assert layer.costmap.shape == (3, 6)


def test_layer_defaults():
    layer = Layer()
    assert not layer.is_current() and not layer.is_enabled()
    assert layer.update_bounds(0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0) == (1.0, 2.0, 3.0, 4.0)
    assert CostmapLayer().is_discretized()


def _filled(size_x, size_y, value=7, resolution=1.0, origin=(0.0, 0.0)):
    layer = CostmapLayer()
    layer.resize_map(size_x, size_y, resolution, origin[0], origin[1])
    layer.costmap[:, :] = value
    layer.current = True
    return layer


def test_layer_is_not_clearable_by_default_and_short_name_drops_the_costmap():
    layer = CostmapLayer()
    layer.name = "local_costmap/obstacle_layer"
    assert not layer.is_clearable()
    assert layer.get_short_name() == "obstacle_layer"


def test_clear_window_inside_clears_the_half_open_window_only():
    # Nav2's clearArea (invert false): cells start <= c < end, nothing else
    layer = _filled(6, 5)
    assert layer.clear_window(1, 2, 4, 4, inside=True) == (1, 2, 4, 4)
    expected = np.full((5, 6), 7)
    expected[2:4, 1:4] = U
    assert layer.costmap.tolist() == expected.tolist()
    assert not layer.current


def test_clear_window_outside_keeps_the_half_open_window_only():
    layer = _filled(6, 5)
    layer.clear_window(1, 2, 4, 4, inside=False)
    expected = np.full((5, 6), U)
    expected[2:4, 1:4] = 7
    assert layer.costmap.tolist() == expected.tolist()


def test_clear_window_clamps_into_the_grid_and_an_empty_window_keeps_nothing_outside():
    layer = _filled(4, 3)
    assert layer.clear_window(-5, -1, 99, 2, inside=True) == (0, 0, 4, 2)
    assert layer.costmap.tolist() == [[U] * 4, [U] * 4, [7] * 4]
    layer = _filled(4, 3)
    layer.clear_window(2, 2, 2, 3, inside=False)  # zero-width window: every cell is outside
    assert (layer.costmap == U).all()


def test_clear_region_around_uses_the_enforced_bounds_corners_and_asks_for_the_whole_map():
    # 0.5 m cells from (-1, -1): the square of side 1.2 around (0.3, 0.4)
    # runs from (-0.3, -0.2) to (0.9, 1.0): cells floor((v + 1) / 0.5)
    layer = _filled(10, 8, resolution=0.5, origin=(-1.0, -1.0))
    window = layer.clear_region_around(0.3, 0.4, 1.2, inside=True)
    x0, y0 = int((-0.3 + 1.0) // 0.5), int((-0.2 + 1.0) // 0.5)
    x1, y1 = int((0.9 + 1.0) // 0.5), int((1.0 + 1.0) // 0.5)
    assert window == (x0, y0, x1, y1) == (1, 1, 3, 4)
    expected = np.full((8, 10), 7)
    expected[y0:y1, x0:x1] = U
    assert layer.costmap.tolist() == expected.tolist()
    assert layer.has_extra_bounds
    assert (layer.extra_min_x, layer.extra_min_y) == (-1.0, -1.0)
    assert (layer.extra_max_x, layer.extra_max_y) == (-1.0 + 9.5 * 0.5, -1.0 + 7.5 * 0.5)


def test_clear_region_around_past_the_map_edge_keeps_the_last_column():
    # the far corner is clamped to the last cell, and the window excludes it (Nav2)
    layer = _filled(5, 5)
    assert layer.clear_region_around(4.0, 4.0, 10.0, inside=True) == (0, 0, 4, 4)
    assert (layer.costmap[:4, :4] == U).all()
    assert (layer.costmap[4, :] == 7).all() and (layer.costmap[:, 4] == 7).all()
