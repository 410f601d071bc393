"""range_sensor_layer 0.5.0's cone update written out in plain Python, for the tests to compare against.

Nothing from the package is imported: these are the formulas of
range_sensor_layer.cpp (noetic, 0.5.0) as the tests read them:

  gamma(theta)  = 0 if |theta| > max_angle else 1 - (theta / max_angle)^2
  delta(phi)    = 1 - (1 + tanh(2 (phi - phi_v))) / 2
  sensor_model  = (1 - l) / 2                                          for 0 <= phi < r - 2 d r
                  l / 2 ((phi - (r - 2 d r)) / (d r))^2 + (1 - l) / 2  for phi < r - d r
                  l ((1 - J^2 / 2) - 1/2) + 1/2, J = (r - phi) / (d r) for phi < r + d r
                  1/2                                                  beyond
  with l = delta(phi) gamma(theta), d = the cell size;
  update_cell   p' = s p / (s p + (1 - s)(1 - p)), p = cost / 254, cost' = (uchar)(p' 254);
  updateCostmap the target cell gets 233 first; every cell of the box of the origin and
                the cone sides at 1.2 r is updated (clear: s = 0 everywhere in it);
  updateCosts   prob > (uchar)(0.8 * 254) -> 254, prob < (uchar)(0.2 * 254) -> 0.

Used by test_range_sensor.py, test_range_sensor_layer.py and the range_sensor_layer rostest.
"""

import math

PHI_V = 1.2
LETHAL = 254
TARGET_COST = 233


def ref_gamma(theta, max_angle):
    if abs(theta) > max_angle:
        return 0.0
    return 1.0 - (theta / max_angle) * (theta / max_angle)


def ref_delta(phi, phi_v=PHI_V):
    return 1.0 - (1.0 + math.tanh(2.0 * (phi - phi_v))) / 2.0


def ref_sensor_model(r, phi, theta, max_angle, res, phi_v=PHI_V):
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


def ref_cell_cost(prior_cost, res, origin, ox, oy, axis, r, mx, my, max_angle, clear=False):
    """The cost of cell (mx, my) after one update_cell of a reading whose axis is `axis`."""
    wx = origin[0] + (mx + 0.5) * res
    wy = origin[1] + (my + 0.5) * res
    dx, dy = wx - ox, wy - oy
    theta = ref_normalize(math.atan2(dy, dx) - axis)
    phi = math.sqrt(dx * dx + dy * dy)
    sensor = 0.0 if clear else ref_sensor_model(r, phi, theta, max_angle, res)
    return ref_bayes_cost(prior_cost, sensor)


def ref_cone(grid, res, origin, ox, oy, tx, ty, r, max_angle, clear=False):
    """One reading from (ox, oy) hitting (tx, ty) at range r, applied to `grid` (a list of rows
    of costs, or a 2-D numpy array, indexed [my][mx]) in place, with inflate_cone = 1 and a
    sensor whose box lies on the grid."""
    height, width = len(grid), len(grid[0])
    axis = math.atan2(ty - oy, tx - ox)
    d = math.hypot(tx - ox, ty - oy)

    def cell(x, y):
        return int((x - origin[0]) / res), int((y - origin[1]) / res)

    hit = cell(tx, ty)
    if 0 <= hit[0] < width and 0 <= hit[1] < height:
        grid[hit[1]][hit[0]] = TARGET_COST
    corners = [cell(ox, oy)] + [cell(ox + math.cos(axis + s * max_angle) * d * 1.2,
                                     oy + math.sin(axis + s * max_angle) * d * 1.2) for s in (-1, 1)]
    x0 = max(0, min(c[0] for c in corners))
    x1 = min(width - 1, max(c[0] for c in corners))
    y0 = max(0, min(c[1] for c in corners))
    y1 = min(height - 1, max(c[1] for c in corners))
    for mx in range(x0, x1 + 1):
        for my in range(y0, y1 + 1):
            grid[my][mx] = ref_cell_cost(int(grid[my][mx]), res, origin, ox, oy, axis, r, mx, my, max_angle, clear)
    return (x0, y0, x1, y1)


def ref_master_cost(prob, mark=0.8, clear=0.2):
    """updateCosts on an unknown master cell: LETHAL above mark, FREE below clear, else unknown (None)."""
    if prob == 255:
        return None
    if prob > int(mark * LETHAL):
        return LETHAL
    if prob < int(clear * LETHAL):
        return 0
    return None
