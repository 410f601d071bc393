"""kernels/translate.py: the cost -> occupancy lookup, against numpy's take on the published table."""

import numpy as np
import pytest

from costmap_2d_py.kernels.translate import translate_rows
from costmap_2d_py.ros.publisher import COST_TRANSLATION_TABLE, translate_costs


def _grid(shape, seed=0):
    return np.random.default_rng(seed).integers(0, 256, shape, dtype=np.uint8)


def test_every_cost_value():
    costs = np.arange(256, dtype=np.uint8).reshape(8, 32)
    out = np.full((8, 32), 7, dtype=np.int8)
    translate_rows(costs, COST_TRANSLATION_TABLE, out)
    assert out.ravel().tolist() == COST_TRANSLATION_TABLE.tolist()
    assert out[0, 0] == 0 and out[7, 29] == 99 and out[7, 30] == 100 and out[7, 31] == -1


def test_strided_window_of_a_grid():
    grid = _grid((300, 410), 1)
    window = grid[17:260, 33:401]  # what the publisher's update sends
    assert not window.flags.c_contiguous
    out = np.empty(window.shape, dtype=np.int8)
    translate_rows(window, COST_TRANSLATION_TABLE, out)
    assert np.array_equal(out, np.take(COST_TRANSLATION_TABLE, window))
    # only the window is written
    before = grid.copy()
    translate_rows(window, COST_TRANSLATION_TABLE, out)
    assert np.array_equal(grid, before)


@pytest.mark.parametrize("shape", [(0,), (1,), (5000,), (0, 7), (3, 0), (4, 5, 6), ()])
def test_translate_costs_any_shape(shape):
    costs = _grid(shape, 2)
    out = translate_costs(costs)
    assert out.dtype == np.int8 and out.shape == costs.shape
    assert np.array_equal(out, np.take(COST_TRANSLATION_TABLE, costs))


def test_translate_costs_transposed_and_sliced_inputs():
    grid = _grid((64, 48), 3)
    for costs in (grid.T, grid[::3, ::-2], grid[5:6, :]):
        out = translate_costs(costs)
        assert out.flags.c_contiguous and out.shape == costs.shape
        assert np.array_equal(out, np.take(COST_TRANSLATION_TABLE, costs))
    # a new array each time (a queued message keeps its data)
    a = translate_costs(grid)
    b = translate_costs(grid)
    assert a is not b and not np.shares_memory(a, b)
