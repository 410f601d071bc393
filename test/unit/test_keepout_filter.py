"""KeepoutFilter: Nav2's keepout_filter_test.cpp scenarios, cell for cell, and the mask's frame / resolution handling."""

import numpy as np
import pytest

from costmap_2d_py.cost_values import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.filters.costmap_filter import KEEPOUT_FILTER
from costmap_2d_py.filters.keepout_filter import KeepoutFilter
from costmap_2d_py.host import StaticTransforms
from filter_test_helpers import INFO_TOPIC, info_message, make_filter, mask_message, publish_maps

POSE = (0.0, 0.0, 0.0)


def scenario(master_value, mask_value, mask_frame="map", global_frame="map", transforms=None, base=0.0,
             multiplier=1.0):
    """Nav2's createMaps + publishMaps + createKeepoutFilter: a 10 x 10 master
    grid (1 m cells, origin 0) and a 3 x 3 mask of `mask_value` at (3, 3)."""
    master = Costmap2D(10, 10, 1.0, 0.0, 0.0, master_value)
    node, _, keepout = make_filter(KeepoutFilter, global_frame, transforms=transforms)
    publish_maps(node, info_message(KEEPOUT_FILTER, base, multiplier),
                 mask_message(np.full((3, 3), mask_value), origin=(3.0, 3.0), frame=mask_frame))
    assert keepout.is_active()
    return node, master, keepout


def expected_grid(free_value, keepout_value, keepout_cells):
    grid = np.full((10, 10), free_value, dtype=np.uint8)
    for x, y in keepout_cells:
        grid[y, x] = keepout_value
    return grid


def standard_scenario(master, keepout, free_value, keepout_value):
    """Nav2's testStandardScenario: windows inside, on the edges, at the corner and outside the mask."""
    cells = []
    keepout.process(master, 2, 2, 5, 5, POSE)
    cells += [(3, 3), (3, 4), (4, 3), (4, 4)]
    np.testing.assert_array_equal(master.costmap, expected_grid(free_value, keepout_value, cells))
    keepout.process(master, 3, 6, 5, 7, POSE)
    keepout.process(master, 6, 3, 7, 5, POSE)
    np.testing.assert_array_equal(master.costmap, expected_grid(free_value, keepout_value, cells))
    keepout.process(master, 5, 5, 6, 6, POSE)
    cells += [(5, 5)]
    np.testing.assert_array_equal(master.costmap, expected_grid(free_value, keepout_value, cells))
    for window in ((0, 0, 2, 2), (0, 7, 2, 9), (7, 0, 9, 2), (7, 7, 9, 9)):
        keepout.process(master, *window, POSE)
    np.testing.assert_array_equal(master.costmap, expected_grid(free_value, keepout_value, cells))


def test_free_master_lethal_keepout():
    _, master, keepout = scenario(FREE_SPACE, 100)
    standard_scenario(master, keepout, FREE_SPACE, LETHAL_OBSTACLE)


def test_unknown_master_non_lethal_keepout():
    # mask value 50 -> (254 - 0) / 2 = 127 over NO_INFORMATION
    _, master, keepout = scenario(NO_INFORMATION, 50)
    standard_scenario(master, keepout, NO_INFORMATION, 127)


@pytest.mark.parametrize("mask_value", [0, -1])
def test_free_or_unknown_keepout_changes_nothing(mask_value):
    _, master, keepout = scenario(FREE_SPACE, mask_value)
    keepout.process(master, 0, 0, 10, 10, POSE)
    np.testing.assert_array_equal(master.costmap, expected_grid(FREE_SPACE, LETHAL_OBSTACLE, []))


def test_info_republished_with_wrong_base_and_multiplier_still_works():
    node, master, keepout = scenario(FREE_SPACE, 100)
    node.publish(INFO_TOPIC, info_message(KEEPOUT_FILTER, 0.1, 0.2), latch=True)
    assert any("should be set to their default values" in text for text in node.messages("error"))
    assert any("Updating old filter info" in text for text in node.messages("warn"))
    assert keepout.is_active()
    standard_scenario(master, keepout, FREE_SPACE, LETHAL_OBSTACLE)


def test_mask_republished():
    node, master, keepout = scenario(FREE_SPACE, 100)
    node.publish("/mask", mask_message(np.full((3, 3), 100), origin=(3.0, 3.0)), latch=True)
    assert any("Updating old filter mask" in text for text in node.messages("warn"))
    standard_scenario(master, keepout, FREE_SPACE, LETHAL_OBSTACLE)


def test_different_frames():
    transforms = StaticTransforms()
    transforms.set("map", "odom", (1.0, 1.0, 0.0))
    _, master, keepout = scenario(FREE_SPACE, 100, mask_frame="map", global_frame="odom", transforms=transforms)
    keepout.process(master, 2, 2, 5, 5, POSE)
    cells = [(x, y) for x in (2, 3, 4) for y in (2, 3, 4)]
    np.testing.assert_array_equal(master.costmap, expected_grid(FREE_SPACE, LETHAL_OBSTACLE, cells))


def test_missing_transform_changes_nothing_and_logs():
    node, master, keepout = scenario(FREE_SPACE, 100, mask_frame="elsewhere")
    keepout.process(master, 0, 0, 10, 10, POSE)
    assert int(np.count_nonzero(master.costmap)) == 0
    assert any("Failed to get costmap frame (map) transformation to mask frame (elsewhere)" in text
               for text in node.messages("error"))


def test_no_mask_yet_warns_and_changes_nothing():
    node, _, keepout = make_filter(KeepoutFilter)
    master = Costmap2D(4, 4, 1.0, 0.0, 0.0)
    keepout.process(master, 0, 0, 4, 4, POSE)
    assert not keepout.is_active()
    assert "KeepoutFilter: Filter mask was not received" in node.messages("warn")
    assert int(np.count_nonzero(master.costmap)) == 0


def test_mask_of_another_resolution_is_sampled_at_master_cell_centres():
    # a 0.25 m master grid under a 1 m mask whose cell (1, 0) is occupied:
    # master cells whose centres fall in x [1, 2), y [0, 1) take the mask's
    # cost -- but, in the same frame, Nav2 first cuts the window to start at
    # the master cell holding the centre of the mask's first cell (0.5 m:
    # cell 2) and end at the one holding the mask's far corner plus half a
    # mask cell, so master rows and columns 0 and 1 are never looked at
    node, _, keepout = make_filter(KeepoutFilter)
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0),
                 mask_message(np.array([[0, 100, 0], [0, 0, 0]]), resolution=1.0))
    master = Costmap2D(12, 8, 0.25, 0.0, 0.0)
    keepout.process(master, 0, 0, 12, 8, POSE)
    centres_x = (np.arange(12) + 0.5) * 0.25
    centres_y = (np.arange(8) + 0.5) * 0.25
    inside = (centres_y[:, None] < 1.0) & (centres_x[None, :] >= 1.0) & (centres_x[None, :] < 2.0)
    first_cell = int(0.5 / 0.25)
    inside[:first_cell, :] = False
    inside[:, :first_cell] = False
    np.testing.assert_array_equal(master.costmap, np.where(inside, LETHAL_OBSTACLE, FREE_SPACE))
    assert int(np.count_nonzero(inside)) == 8
    # in another frame (identity transform) the whole window is sampled
    transforms = StaticTransforms()
    transforms.set("odom", "map", (0.0, 0.0, 0.0))
    node, _, keepout = make_filter(KeepoutFilter, "odom", transforms=transforms)
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0),
                 mask_message(np.array([[0, 100, 0], [0, 0, 0]]), resolution=1.0, frame="map"))
    master = Costmap2D(12, 8, 0.25, 0.0, 0.0)
    keepout.process(master, 0, 0, 12, 8, POSE)
    assert int(np.count_nonzero(master.costmap == LETHAL_OBSTACLE)) == 16


def test_keepout_through_a_rotated_transform():
    # mask frame "map", costmap frame "odom" rotated by +90 degrees about map's
    # origin: odom (x, y) is map (-y, x); a mask at map origin (-3, 0), 3 x 3, all occupied
    transforms = StaticTransforms()
    transforms.set("map", "odom", (0.0, 0.0, 0.0), yaw=np.pi / 2)
    node, _, keepout = make_filter(KeepoutFilter, "odom", transforms=transforms)
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0),
                 mask_message(np.full((3, 3), 100), origin=(-3.0, 0.0), frame="map"))
    master = Costmap2D(5, 5, 1.0, 0.0, 0.0)
    keepout.process(master, 0, 0, 5, 5, POSE)
    # odom cell (i, j) centre (i + .5, j + .5) -> map (-(j + .5), i + .5): on the mask
    # when -3 <= -(j + .5) < 0 and 0 <= i + .5 < 3, i.e. j in 0..2 and i in 0..2
    expected = np.zeros((5, 5), dtype=np.uint8)
    expected[0:3, 0:3] = LETHAL_OBSTACLE
    np.testing.assert_array_equal(master.costmap, expected)


def test_bad_mask_is_dropped_and_the_old_one_kept():
    node, master, keepout = scenario(FREE_SPACE, 100)
    node.publish("/mask", mask_message(np.full((3, 3), 120), origin=(3.0, 3.0)), latch=True)
    assert any("dropping a message from /mask: data = 120" in text for text in node.messages("warn"))
    standard_scenario(master, keepout, FREE_SPACE, LETHAL_OBSTACLE)


def test_disabled_filter_does_nothing():
    node, layered, keepout = make_filter(KeepoutFilter, params={"enabled": False})
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0), mask_message(np.full((3, 3), 100)))
    master = Costmap2D(3, 3, 1.0, 0.0, 0.0)
    keepout.update_costs(master, 0, 0, 3, 3)
    assert int(np.count_nonzero(master.costmap)) == 0
    assert not keepout.is_current()


def test_in_a_layered_costmap():
    node, layered, keepout = make_filter(KeepoutFilter)
    layered.resize_map(10, 10, 1.0, 0.0, 0.0)
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0),
                 mask_message(np.full((3, 3), 100), origin=(3.0, 3.0)))
    # the filter grows no bounds: give the window with a layer that does
    assert keepout.update_bounds(1.0, 2.0, 0.5, 0.0, 0.0, 9.9, 9.9) == (0.0, 0.0, 9.9, 9.9)
    assert keepout.latest_pose == (1.0, 2.0, 0.5)
    keepout.update_costs(layered.get_costmap(), 0, 0, 10, 10)
    assert keepout.is_current()
    costs = layered.get_costmap().costmap
    assert int(np.count_nonzero(costs == LETHAL_OBSTACLE)) == 9
    assert np.all(costs[3:6, 3:6] == LETHAL_OBSTACLE)


def test_a_new_mask_grows_the_bounds_once_by_its_size_in_master_cells():
    node, layered, keepout = make_filter(KeepoutFilter)
    layered.resize_map(40, 40, 0.5, -2.0, 1.0)
    far = (5.0, 5.0, 5.0, 5.0)
    assert keepout.update_bounds(0.0, 0.0, 0.0, *far) == far  # no mask yet
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0),
                 mask_message(np.full((3, 6), 100), resolution=1.0, origin=(7.0, 7.0)))
    # master cell (0, 0) centre (-1.75, 1.25) to master cell (6, 3) centre (1.25, 2.75)
    assert keepout.update_bounds(0.0, 0.0, 0.0, *far) == (-1.75, 1.25, 5.0, 5.0)
    assert keepout.update_bounds(0.0, 0.0, 0.0, *far) == far  # once
    node.publish("/mask", mask_message(np.full((2, 2), 100)))
    assert keepout.update_bounds(0.0, 0.0, 0.0, -9.0, -9.0, -8.0, -8.0) == (-9.0, -9.0, -0.75, 2.25)
