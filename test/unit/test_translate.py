"""kernels/translate.py: the cost -> occupancy lookup, against numpy's take on the published table."""

import numpy as np
import pytest

from costmap_2d_py.kernels.translate import translate_window
from costmap_2d_py.ros.publisher import COST_TRANSLATION_TABLE, translate_costs, translate_grid_window


def _grid(shape, seed=0):
    return np.random.default_rng(seed).integers(0, 256, shape, dtype=np.uint8)


def test_every_cost_value():
    costs = np.arange(256, dtype=np.uint8)
    out = np.full(256, 7, dtype=np.int8)
    translate_window(costs, 256, 0, 1, 256, COST_TRANSLATION_TABLE, out)
    assert out.tolist() == COST_TRANSLATION_TABLE.tolist()
    assert out[0] == 0 and out[253] == 99 and out[254] == 100 and out[255] == -1


def test_window_of_a_grid():
    grid = _grid((300, 410), 1)
    y0, x0, h, w = 17, 33, 243, 368  # what the publisher's update sends
    out = np.full(h * w, 7, dtype=np.int8)
    before = grid.copy()
    translate_window(grid.reshape(-1), 410, y0 * 410 + x0, h, w, COST_TRANSLATION_TABLE, out)
    assert np.array_equal(out.reshape(h, w), np.take(COST_TRANSLATION_TABLE, grid[y0:y0 + h, x0:x0 + w]))
    assert np.array_equal(grid, before)  # read only


@pytest.mark.parametrize("x0, y0, width, height", [(0, 0, 410, 300), (33, 17, 368, 243), (409, 299, 1, 1),
                                                   (0, 5, 410, 7), (12, 40, 0, 9), (12, 40, 9, 0)])
def test_translate_grid_window(x0, y0, width, height):
    grid = _grid((300, 410), 4)
    out = translate_grid_window(grid, x0, y0, width, height)
    assert out.dtype == np.int8 and out.shape == (width * height,)
    expected = np.take(COST_TRANSLATION_TABLE, grid[y0:y0 + height, x0:x0 + width]).reshape(-1)
    assert np.array_equal(out, expected)
    # a new array each time (a queued message keeps its data)
    again = translate_grid_window(grid, x0, y0, width, height)
    assert again is not out and not np.shares_memory(again, out)


def test_read_only_grids_share_the_signature():
    grid = _grid((20, 30), 6)
    view = grid.view()
    view.flags.writeable = False
    assert np.array_equal(translate_costs(view), translate_costs(grid))
    assert np.array_equal(translate_grid_window(view, 2, 3, 10, 5), translate_grid_window(grid, 2, 3, 10, 5))
    assert len(translate_window.signatures) == 1
