"""kernels/range_sensor.py against range_sensor_layer 0.5.0's formulas, written out in plain
Python in range_sensor_reference.py (see its docstring for the formulas)."""

import math

import numpy as np
import pytest

from costmap_2d_py.kernels import range_sensor as rs

from range_sensor_reference import ref_cell_cost, ref_cone, ref_delta, ref_gamma, ref_normalize, ref_sensor_model

RES = 0.05
PHI_V = 1.2
FOV = 0.5
MAX_ANGLE = FOV / 2


def ref_cell_update(grid, res, ox, oy, axis, r, mx, my, clear=False):
    return ref_cell_cost(int(grid[my, mx]), res, (0.0, 0.0), ox, oy, axis, r, mx, my, MAX_ANGLE, clear)


# -- scalar functions ---------------------------------------------------------------------
def test_gamma_values():
    assert rs.gamma(0.0, MAX_ANGLE) == 1.0
    assert rs.gamma(MAX_ANGLE, MAX_ANGLE) == 0.0  # the edge is still inside: 1 - 1
    assert rs.gamma(-MAX_ANGLE / 2, MAX_ANGLE) == 0.75
    assert rs.gamma(MAX_ANGLE * 1.0001, MAX_ANGLE) == 0.0
    for theta in (0.01, -0.1, 0.2, 0.249):
        assert rs.gamma(theta, MAX_ANGLE) == ref_gamma(theta, MAX_ANGLE)


def test_delta_values():
    assert rs.delta(PHI_V, PHI_V) == 0.5  # tanh(0) = 0
    assert rs.delta(0.0, PHI_V) == 1.0 - (1.0 + math.tanh(-2.4)) / 2.0
    assert rs.delta(0.0, PHI_V) == pytest.approx(0.991837, abs=1e-6)
    for phi in (0.3, 1.0, 2.5, 40.0):
        assert rs.delta(phi, PHI_V) == ref_delta(phi)
    assert rs.delta(40.0, PHI_V) == 0.0  # tanh saturates to 1


@pytest.mark.parametrize("r", [0.5, 2.0, 2.9])
@pytest.mark.parametrize("theta", [0.0, 0.1, -0.2, 0.3])
def test_sensor_model_every_region(r, theta):
    # a point in each piece: free zone, the rise, the peak ramp (both sides of r), beyond
    phis = (0.25 * r, r - 1.5 * RES * r, r - 0.5 * RES * r, r, r + 0.5 * RES * r, r + 1.5 * RES * r)
    for phi in phis:
        got = rs.sensor_model(r, phi, theta, MAX_ANGLE, PHI_V, RES)
        assert got == ref_sensor_model(r, phi, theta, MAX_ANGLE, RES), (r, phi, theta)
    # outside the cone the weight is 0: the free zone says 0.5, as does everything past r + d r
    if abs(theta) > MAX_ANGLE:
        for phi in phis:
            assert rs.sensor_model(r, phi, theta, MAX_ANGLE, PHI_V, RES) == 0.5


def test_sensor_model_peak_and_free_values():
    r = 2.0
    lam = 1.0 - (1.0 + math.tanh(2.0 * (r - PHI_V))) / 2.0
    assert rs.sensor_model(r, r, 0.0, MAX_ANGLE, PHI_V, RES) == lam * 0.5 + 0.5  # J = 0
    lam_near = 1.0 - (1.0 + math.tanh(2.0 * (1.0 - PHI_V))) / 2.0
    assert rs.sensor_model(r, 1.0, 0.0, MAX_ANGLE, PHI_V, RES) == (1.0 - lam_near) * 0.5
    assert rs.sensor_model(r, r + RES * r, 0.0, MAX_ANGLE, PHI_V, RES) == 0.5


def test_to_cost_and_to_prob():
    assert rs.to_cost(0.5) == 127  # the layer's default value
    assert rs.to_cost(0.2) == 50  # 50.8 truncated: clear_threshold's default
    assert rs.to_cost(0.8) == 203  # 203.2: mark_threshold's default
    assert rs.to_cost(1.0) == 254
    assert rs.to_cost(0.0) == 0
    assert rs.to_cost(float("nan")) == 0  # x86: cvttsd2si gives 0x80000000, low byte 0
    assert rs.to_prob(127) == 127 / 254.0
    assert rs.to_prob(254) == 1.0


def test_normalize_angle():
    assert rs.normalize_angle(0.0) == 0.0
    assert rs.normalize_angle(math.pi) == math.pi
    assert rs.normalize_angle(-math.pi) == math.pi
    for angle in (1.5 * math.pi, -1.5 * math.pi, 7.0, -7.0, 0.3):
        assert rs.normalize_angle(angle) == ref_normalize(angle)
    assert rs.normalize_angle(1.5 * math.pi) == pytest.approx(-0.5 * math.pi, abs=1e-12)


def test_c_int():
    assert rs.c_int(3.99) == 3
    assert rs.c_int(-3.99) == -3
    assert rs.c_int(float("nan")) == -2147483648
    assert rs.c_int(float("inf")) == -2147483648
    assert rs.c_int(3e9) == -2147483648


# -- one reading ----------------------------------------------------------------------------
SIZE = 60  # 3 m x 3 m at 0.05 m, origin (0, 0)


def fresh_grid(value=127):
    return np.full((SIZE, SIZE), value, dtype=np.uint8)


def run_cone(grid, ox, oy, axis, r, clear=False, inflate_cone=1.0, bounds=None):
    tx, ty = ox + math.cos(axis) * r, oy + math.sin(axis) * r
    bounds = bounds if bounds is not None else (1e300, 1e300, -1e300, -1e300)
    return rs.update_cone(grid.reshape(-1), SIZE, SIZE, 0.0, 0.0, RES, ox, oy, tx, ty, r, MAX_ANGLE, PHI_V,
                          inflate_cone, clear, False, np.zeros(0), 0.0, 203, 50, *bounds)


def test_cone_cells_and_bounds_along_x():
    grid = fresh_grid()
    before = grid.copy()
    ox, oy, r = 0.5, 1.5, 1.0
    bounds = run_cone(grid, ox, oy, 0.0, r)

    # chosen cells, each computed with the formulas above
    target = (int((ox + r) / RES), int(oy / RES))  # (30, 30): 233 first, then updated
    prior = before.copy()
    prior[target[1], target[0]] = 233
    cells = [(20, 30), (25, 30), (29, 30), target, (31, 30), (32, 30), (20, 27), (20, 24), (33, 35)]
    for mx, my in cells:
        want = ref_cell_update(prior, RES, ox, oy, 0.0, r, mx, my)
        assert grid[my, mx] == want, (mx, my, int(grid[my, mx]), want)
    # the free zone near the axis lost probability, the hit cell gained
    assert grid[30, 20] < 127 and grid[30, 30] > 127
    # a cell just beyond the box of origin and cone sides is untouched
    corner_x = ox + math.cos(-MAX_ANGLE) * r * 1.2
    beyond = int(corner_x / RES) + 1
    assert grid[30, beyond] == 127

    # bounds: the origin, the target and both cone sides at 1.2 r
    xs = [ox, ox + r, ox + math.cos(-MAX_ANGLE) * r * 1.2, ox + math.cos(MAX_ANGLE) * r * 1.2]
    ys = [oy, oy, oy + math.sin(-MAX_ANGLE) * r * 1.2, oy + math.sin(MAX_ANGLE) * r * 1.2]
    assert bounds == (min(xs), min(ys), max(xs), max(ys))

    # the changed cells all lie in the box of cells the reference visits
    changed_y, changed_x = np.nonzero(grid != before)
    assert changed_x.min() >= int(ox / RES) and changed_x.max() <= int(corner_x / RES)
    y_lo = int((oy + math.sin(-MAX_ANGLE) * r * 1.2) / RES)
    y_hi = int((oy + math.sin(MAX_ANGLE) * r * 1.2) / RES)
    assert changed_y.min() >= y_lo and changed_y.max() <= y_hi


def test_cone_at_an_angle_matches_every_cell_of_the_box():
    grid = fresh_grid(100)
    grid[10:20, 30:40] = 180
    before = grid.copy()
    ox, oy, axis, r = 0.8, 0.6, 0.7, 1.3
    run_cone(grid, ox, oy, axis, r)
    tx, ty = ox + math.cos(axis) * r, oy + math.sin(axis) * r
    expected = before.copy()
    ref_cone(expected, RES, (0.0, 0.0), ox, oy, tx, ty, r, MAX_ANGLE)
    np.testing.assert_array_equal(grid, expected)


def test_clear_sets_every_cell_of_the_box_free():
    grid = fresh_grid(200)
    ox, oy, r = 0.5, 1.5, 1.0
    run_cone(grid, ox, oy, 0.0, r, clear=True)
    # sensor 0 in the whole box, inside the cone angle or not, the target cell included
    x_hi = int((ox + math.cos(MAX_ANGLE) * r * 1.2) / RES)
    y_lo = int((oy + math.sin(-MAX_ANGLE) * r * 1.2) / RES)
    y_hi = int((oy + math.sin(MAX_ANGLE) * r * 1.2) / RES)
    box = grid[y_lo:y_hi + 1, int(ox / RES):x_hi + 1]
    assert box.size > 0 and np.all(box == 0)
    assert grid[y_lo - 1, 20] == 200 and grid[30, x_hi + 1] == 200


def test_inflate_cone_zero_keeps_to_the_triangle():
    grid = fresh_grid()
    ox, oy, r = 0.525, 1.525, 1.0
    run_cone(grid, ox, oy, 0.0, r, clear=True, inflate_cone=0.0)
    o = (int(ox / RES), int(oy / RES))
    a = (int((ox + math.cos(-MAX_ANGLE) * r * 1.2) / RES), int((oy + math.sin(-MAX_ANGLE) * r * 1.2) / RES))
    b = (int((ox + math.cos(MAX_ANGLE) * r * 1.2) / RES), int((oy + math.sin(MAX_ANGLE) * r * 1.2) / RES))

    def edge(p, q, c):
        return (q[0] - p[0]) * (c[1] - p[1]) - (q[1] - p[1]) * (c[0] - p[0])

    for mx in range(o[0], a[0] + 1):
        for my in range(a[1], b[1] + 1):
            inside = edge(a, b, (mx, my)) >= 0 and edge(b, o, (mx, my)) >= 0 and edge(o, a, (mx, my)) >= 0
            assert (grid[my, mx] == 0) == inside, (mx, my)
    assert grid[a[1], o[0] + 1] == 127  # a corner of the box, outside the triangle


def test_nan_reading_changes_no_cell_and_gives_nan_bounds():
    grid = fresh_grid(90)
    before = grid.copy()
    nan = float("nan")
    bounds = rs.update_cone(grid.reshape(-1), SIZE, SIZE, 0.0, 0.0, RES, 1.0, 1.0, nan, nan, nan, MAX_ANGLE,
                            PHI_V, 1.0, False, False, np.zeros(0), 0.0, 203, 50, 0.2, 0.3, 2.0, 2.1)
    # the origin is touched first; the NaN cone sides then make every bound NaN
    assert all(math.isnan(v) for v in bounds)
    np.testing.assert_array_equal(grid, before)


def test_cone_left_of_the_map_visits_every_column():
    # the box's upper x end is negative: the reference's unsigned loop runs to the map's edge
    grid = fresh_grid(200)
    ox, oy, r = -1.0, 1.5, 0.5
    run_cone(grid, ox, oy, math.pi, r, clear=True)
    y_lo = int((oy + math.sin(math.pi + MAX_ANGLE) * r * 1.2) / RES)
    y_hi = int((oy + math.sin(math.pi - MAX_ANGLE) * r * 1.2) / RES)
    assert np.all(grid[y_lo:y_hi + 1, :] == 0)
    assert np.all(grid[:y_lo, :] == 200) and np.all(grid[y_hi + 1:, :] == 200)


def test_decay_marks_and_removes():
    grid = fresh_grid(200)
    marked = np.full(SIZE * SIZE, np.nan)
    ox, oy, r = 0.5, 1.5, 1.0
    tx, ty = ox + r, oy
    rs.update_cone(grid.reshape(-1), SIZE, SIZE, 0.0, 0.0, RES, ox, oy, tx, ty, r, MAX_ANGLE, PHI_V, 1.0, False,
                   True, marked, 7.0, 203, 50, 0.0, 0.0, 0.0, 0.0)
    flat = grid.reshape(-1)
    assert np.all(marked[flat > 203] == 7.0)
    assert np.all(np.isnan(marked[flat <= 203]))
    hot = int(np.count_nonzero(flat > 203))
    assert hot > 0
    assert rs.remove_outdated(flat, marked, 7.0) == 0  # not older than the removal time
    assert rs.remove_outdated(flat, marked, 7.5) == hot
    assert np.all(np.isnan(marked)) and np.count_nonzero(flat > 203) == 0


def test_update_costs_thresholded():
    layer = np.array([[204, 203, 50, 49, 255, 0]], dtype=np.uint8)
    master = np.array([[100, 100, 100, 100, 100, 255]], dtype=np.uint8)
    rs.update_costs_thresholded(master.reshape(-1), layer.reshape(-1), 6, 0, 0, 6, 1, 203, 50)
    # above mark -> lethal over a lower cost; at mark or clear: untouched; free never lowers a
    # cost, but replaces unknown
    assert master.tolist() == [[254, 100, 100, 100, 100, 0]]
    master = np.array([[255, 255, 255, 7]], dtype=np.uint8)
    layer = np.array([[254, 120, 3, 3]], dtype=np.uint8)
    rs.update_costs_thresholded(master.reshape(-1), layer.reshape(-1), 4, 1, 0, 4, 1, 203, 50)
    assert master.tolist() == [[255, 255, 0, 7]]  # column 0 is outside the window
