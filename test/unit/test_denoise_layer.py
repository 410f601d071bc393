"""DenoiseLayer: the cases of Nav2's test/unit/denoise_layer_test.cpp, cell for cell, and the layer in a LayeredCostmap.

Pictures are written as in Nav2's tests: one string per row, row 0 first,
'.' FREE_SPACE, 'x' LETHAL_OBSTACLE, 'n' NO_INFORMATION.
"""

import numpy as np
import pytest

from costmap_2d_py.cost_values import FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.kernels.denoise import remove_small_groups
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.layers.denoise_layer import DenoiseLayer

PRIVATE = "/costmap_node/costmap/denoise"
_LEGEND = {".": FREE_SPACE, "x": LETHAL_OBSTACLE, "n": NO_INFORMATION}


def image(*rows):
    return np.array([[_LEGEND[c] for c in row] for row in rows], dtype=np.uint8)


def configured(connectivity, minimal_group_size):
    layer = DenoiseLayer()
    layer.enabled = True
    layer.group_connectivity_type = connectivity
    layer.minimal_group_size = minimal_group_size
    return layer


def denoised(picture, connectivity, minimal_group_size, unknown_is_obstacle=True):
    grid = picture.copy()
    configured(connectivity, minimal_group_size).denoise(grid, 0, 0, grid.shape[1], grid.shape[0],
                                                         unknown_is_obstacle)
    return grid


def make_layer(params=None, track_unknown=False, size=(10, 10)):
    node = InMemoryHost("/")
    for key, value in (params or {}).items():
        node.set_param(PRIVATE + "/" + key, value)
    layered = LayeredCostmap("map", False, track_unknown)
    layered.resize_map(size[0], size[1], 1.0, 0.0, 0.0)
    layer = DenoiseLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/denoise", node.child(PRIVATE), node)
    return node, layered, layer


# -- Nav2's removeSinglePixels cases (minimal_group_size 2) -----------------------
def test_single_cells_4_way():
    out = denoised(image("x.x.", "x..x", ".x..", "xx.x"), 4, 2)
    np.testing.assert_array_equal(out, image("x...", "x...", ".x..", "xx.."))


def test_single_cells_4_way_unknown_is_empty():
    out = denoised(image("x.x.", "xnnx", "nxnn", "xx.x"), 4, 2, unknown_is_obstacle=False)
    np.testing.assert_array_equal(out, image("x...", "xnn.", "nxnn", "xx.."))


def test_single_cells_8_way():
    out = denoised(image("x.x.", "x..x", ".x..", "xx.x"), 8, 2)
    np.testing.assert_array_equal(out, image("x.x.", "x..x", ".x..", "xx.."))


def test_single_cells_in_extremely_small_images():
    np.testing.assert_array_equal(denoised(image("x"), 8, 2), image("."))
    np.testing.assert_array_equal(denoised(image("x.", ".x"), 8, 2), image("x.", ".x"))
    np.testing.assert_array_equal(denoised(image("x.", ".x"), 4, 2), image("..", ".."))


def non_binary_picture():
    """Nav2's non-binary case: 3 x 3 cells of 250 around one NO_INFORMATION
    cell, and what it becomes when unknown counts as an obstacle."""
    picture = np.full((3, 3), 250, dtype=np.uint8)
    picture[1, 1] = NO_INFORMATION
    expected = picture.copy()
    expected[1, 1] = FREE_SPACE
    return picture, expected


def test_single_cells_in_a_non_binary_image():
    picture, expected = non_binary_picture()
    np.testing.assert_array_equal(denoised(picture, 4, 2), expected)


# -- Nav2's removeGroups cases -----------------------------------------------------
GROUPS_IN = (".xx..xx", "..x.x..", "x..x..x", "x......", "...x.xx", "xxx..xx", "....xx.")


def test_groups_4_way():
    out = denoised(image(*GROUPS_IN), 4, 3)
    np.testing.assert_array_equal(
        out, image(".xx....", "..x....", ".......", ".......", ".....xx", "xxx..xx", "....xx."))


def test_groups_4_way_unknown_is_empty():
    picture = image(".xxnnxx", "..xnx..", "x..x..x", "x......", "nnnxnxx", "xxx..xx", "....xx.")
    out = denoised(picture, 4, 3, unknown_is_obstacle=False)
    np.testing.assert_array_equal(
        out, image(".xxnn..", "..xn...", ".......", ".......", "nnn.nxx", "xxx..xx", "....xx."))


def test_groups_8_way():
    out = denoised(image(*GROUPS_IN), 8, 3)
    np.testing.assert_array_equal(
        out, image(".xx..xx", "..x.x..", "...x...", ".......", "...x.xx", "xxx..xx", "....xx."))


def test_groups_in_extremely_small_images():
    np.testing.assert_array_equal(denoised(image("x"), 8, 3), image("."))
    np.testing.assert_array_equal(denoised(image("x.", ".x"), 8, 3), image("..", ".."))


def test_groups_in_a_non_binary_image():
    picture, expected = non_binary_picture()
    grid = picture.copy()
    # removeGroups itself with size 2 (the layer would take the fast path)
    assert remove_small_groups(grid, 0, 0, 3, 3, False, True, 2) == 1
    np.testing.assert_array_equal(grid, expected)


def test_denoise_dispatch():
    np.testing.assert_array_equal(denoised(image("xx.", "...", "..x"), 4, 2), image("xx.", "...", "..."))
    np.testing.assert_array_equal(denoised(image("xx.", "x.x", "..x"), 4, 3), image("xx.", "x..", "..."))
    # minimal_group_size 1: nothing changes
    np.testing.assert_array_equal(denoised(image("x.", ".x"), 4, 1), image("x.", ".x"))
    assert configured(4, 2).denoise(np.zeros((0, 0), dtype=np.uint8), 0, 0, 0, 0, True) == 0


def test_inscribed_cells_are_obstacles_and_lower_costs_are_background():
    picture = np.array([[INSCRIBED_INFLATED_OBSTACLE, 252, 0],
                        [0, 0, 0],
                        [0, 0, LETHAL_OBSTACLE]], dtype=np.uint8)
    out = denoised(picture, 8, 2)
    np.testing.assert_array_equal(out, np.array([[0, 252, 0], [0, 0, 0], [0, 0, 0]], dtype=np.uint8))


# -- the layer ------------------------------------------------------------------------
def test_reset_clearable_and_bounds():
    _, _, layer = make_layer()
    assert layer.is_current()
    layer.reset()
    assert not layer.is_current()
    assert not layer.is_clearable()
    assert layer.update_bounds(0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0) == (1.0, 2.0, 3.0, 4.0)


def test_update_costs_if_disabled():
    layer = DenoiseLayer()
    grid = Costmap2D(1, 1, 1.0, 0.0, 0.0, NO_INFORMATION)
    layer.update_costs(grid, 0, 0, 1, 1)
    assert grid.get_cost(0, 0) == NO_INFORMATION


def test_update_costs_unknown_is_an_obstacle_when_the_default_is_free():
    layer = configured(4, 2)
    grid = Costmap2D(1, 1, 1.0, 0.0, 0.0)
    grid.set_cost(0, 0, NO_INFORMATION)
    layer.update_costs(grid, 0, 0, 1, 1)
    assert grid.get_cost(0, 0) == FREE_SPACE
    assert layer.is_current()


def test_update_costs_unknown_is_background_when_tracked():
    layer = configured(4, 2)
    grid = Costmap2D(1, 1, 1.0, 0.0, 0.0, NO_INFORMATION)
    layer.update_costs(grid, 0, 0, 1, 1)
    assert grid.get_cost(0, 0) == NO_INFORMATION


@pytest.mark.parametrize("params, expected", [
    ({}, (True, 8, 2)),
    ({"minimal_group_size": 5, "group_connectivity_type": 4}, (True, 4, 5)),
    ({"minimal_group_size": -1, "group_connectivity_type": 3}, (True, 8, 1)),
])
def test_initialize_parameters(params, expected):
    node, _, layer = make_layer(params)
    assert (layer.enabled, layer.group_connectivity_type, layer.minimal_group_size) == expected
    warnings = node.messages("warn")
    assert len(warnings) == (2 if params.get("minimal_group_size") == -1 else 0)


def test_only_the_update_window_is_denoised_and_its_edge_is_background():
    _, layered, layer = make_layer()
    grid = layered.get_costmap()
    # a pair of cells across the window's left edge: inside the window the
    # right one is alone, so it goes; the left one is outside and stays
    grid.set_cost(3, 5, LETHAL_OBSTACLE)
    grid.set_cost(4, 5, LETHAL_OBSTACLE)
    grid.set_cost(8, 8, LETHAL_OBSTACLE)
    layer.update_costs(grid, 4, 0, 7, 10)
    assert grid.get_cost(3, 5) == LETHAL_OBSTACLE
    assert grid.get_cost(4, 5) == FREE_SPACE
    assert grid.get_cost(8, 8) == LETHAL_OBSTACLE
    # an empty window changes nothing
    layer.update_costs(grid, 5, 5, 5, 9)
    assert grid.get_cost(8, 8) == LETHAL_OBSTACLE


def test_in_a_layered_costmap_after_another_layer():
    from costmap_2d_py.layer import CostmapLayer

    class Painter(CostmapLayer):
        def on_initialize(self):
            self.enabled = True
            self.current = True
            self.match_size()

        def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
            return -1e9, -1e9, 1e9, 1e9

        def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
            master_grid.costmap[2, 2] = LETHAL_OBSTACLE
            master_grid.costmap[6, 6:9] = LETHAL_OBSTACLE

    node = InMemoryHost("/")
    layered = LayeredCostmap("map", False, False)
    layered.resize_map(10, 10, 1.0, 0.0, 0.0)
    painter = Painter()
    layered.add_plugin(painter)
    painter.initialize(layered, "costmap/painter", node.child("/costmap/painter"), node)
    denoise = DenoiseLayer()
    layered.add_plugin(denoise)
    node.set_param("/costmap/denoise/minimal_group_size", 3)
    denoise.initialize(layered, "costmap/denoise", node.child("/costmap/denoise"), node)
    layered.update_map(0.0, 0.0, 0.0)
    costs = layered.get_costmap().costmap
    assert costs[2, 2] == FREE_SPACE
    assert list(costs[6, 6:9]) == [LETHAL_OBSTACLE] * 3
    assert int(np.count_nonzero(costs == LETHAL_OBSTACLE)) == 3
