"""kernels/range_sensor.py against range_sensor_layer 0.5.0's formulas, written out here in plain Python.

The reference (range_sensor_layer.cpp, noetic, 0.5.0):
  gamma(theta)  = 0 if |theta| > max_angle else 1 - (theta / max_angle)^2
  delta(phi)    = 1 - (1 + tanh(2 (phi - phi_v))) / 2
  sensor_model  = (1 - l) / 2                                   for 0 <= phi < r - 2 d r
                  l / 2 ((phi - (r - 2 d r)) / (d r))^2 + (1 - l) / 2  for phi < r - d r
                  l ((1 - J^2 / 2) - 1/2) + 1/2, J = (r - phi) / (d r)  for phi < r + d r
                  1/2                                            beyond
  with l = delta(phi) gamma(theta), d = the cell size;
  update_cell   p' = s p / (s p + (1 - s)(1 - p)), p = cost / 254, cost' = (uchar)(p' 254);
  updateCostmap the target cell gets 233 first; the box of the origin and
                the cone sides at 1.2 r is updated (clear: s = 0 everywhere in it);
  updateCosts   prob > (uchar)(0.8 * 254) -> 254, prob < (uchar)(0.2 * 254) -> 0.
"""

import math

import numpy as np
import pytest

from costmap_2d_py.kernels import range_sensor as rs

RES = 0.05
PHI_V = 1.2
FOV = 0.5
MAX_ANGLE = FOV / 2


# -- the reference's formulas, independently -----------------------------------------------
def ref_gamma(theta, max_angle=MAX_ANGLE):
    if abs(theta) > max_angle:
        return 0.0
    return 1.0 - (theta / max_angle) * (theta / max_angle)


def ref_delta(phi, phi_v=PHI_V):
    return 1.0 - (1.0 + math.tanh(2.0 * (phi - phi_v))) / 2.0


def ref_sensor_model(r, phi, theta, max_angle=MAX_ANGLE, phi_v=PHI_V, res=RES):
    lam = ref_delta(phi, phi_v) * ref_gamma(theta, max_angle)
    if 0.0 <= phi < r - 2.0 * res * r:
        return (1.0 - lam) * 0.5
    if phi < r - res * r:
        u = (phi - (r - 2.0 * res * r)) / (res * r)
        return lam * 0.5 * (u * u) + (1.0 - lam) * 0.5
    if phi < r + res * r:
        j = (r - phi) / (res * r)
        return lam * ((1.0 - 0.5 * (j * j)) - 0.5) + 0.5
    return 0.5


def ref_bayes_cost(prior_cost, sensor):
    p = prior_cost / 254.0
    occ = sensor * p
    free = (1.0 - sensor) * (1.0 - p)
    return int(occ / (occ + free) * 254.0)


def ref_normalize(angle):
    a = math.fmod(angle + math.pi, 2.0 * math.pi)
    return a + math.pi if a <= 0.0 else a - math.pi


def ref_cell_update(grid, res, ox, oy, axis, r, mx, my, clear=False):
    """The expected cost of cell (mx, my) after one update_cell of the reference."""
    wx = (mx + 0.5) * res
    wy = (my + 0.5) * res
    dx, dy = wx - ox, wy - oy
    theta = ref_normalize(math.atan2(dy, dx) - axis)
    phi = math.sqrt(dx * dx + dy * dy)
    sensor = 0.0 if clear else ref_sensor_model(r, phi, theta)
    return ref_bayes_cost(int(grid[my, mx]), sensor)


# -- scalar functions ---------------------------------------------------------------------
def test_gamma_values():
    assert rs.gamma(0.0, MAX_ANGLE) == 1.0
    assert rs.gamma(MAX_ANGLE, MAX_ANGLE) == 0.0  # the edge is still inside: 1 - 1
    assert rs.gamma(-MAX_ANGLE / 2, MAX_ANGLE) == 0.75
    assert rs.gamma(MAX_ANGLE * 1.0001, MAX_ANGLE) == 0.0
    for theta in (0.01, -0.1, 0.2, 0.249):
        assert rs.gamma(theta, MAX_ANGLE) == ref_gamma(theta)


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
        assert got == ref_sensor_model(r, phi, theta), (r, phi, theta)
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
    prior = before.copy()
    prior[int(ty / RES), int(tx / RES)] = 233
    corners = [(ox, oy)] + [(ox + math.cos(axis + s * MAX_ANGLE) * r * 1.2, oy + math.sin(axis + s * MAX_ANGLE) * r * 1.2)
                            for s in (-1, 1)]
    x0 = max(0, min(int(x / RES) for x, _ in corners))
    x1 = min(SIZE - 1, max(int(x / RES) for x, _ in corners))
    y0 = max(0, min(int(y / RES) for _, y in corners))
    y1 = min(SIZE - 1, max(int(y / RES) for _, y in corners))
    expected = before.copy()
    for mx in range(x0, x1 + 1):
        for my in range(y0, y1 + 1):
            expected[my, mx] = ref_cell_update(prior, RES, ox, oy, math.atan2(ty - oy, tx - ox), r, mx, my)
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
