"""Range sensor layer kernels: the probabilistic cone update of one reading and the thresholded merge into the master.

The arithmetic follows range_sensor_layer 0.5.0 (DLu/navigation_layers,
noetic) operation for operation, in float64 as its C++ does (the message's
float32 fields are promoted by the caller), so cells and bounds come out bit
for bit:

- the sensor model is sensor_model / delta / gamma of the reference: a
  cone of half-angle max_angle, a tanh fall-off with distance around phi_v
  and a ramp of width resolution * r around the measured range r; squares
  are products (GCC turns pow(x, 2) into x * x);
- a cell's new probability is the Bayes update of its prior (cost / 254)
  with the sensor value; probability -> cost is the C++ unsigned char cast
  of p * 254, which on x86-64 truncates through a 32-bit integer (a NaN
  gives 0);
- world -> map casts are the C++ (int) casts (x86: NaN, infinities and
  out-of-range values give INT_MIN); bounds grow as CostmapLayer::touch
  does (std::min / std::max, with their NaN behaviour);
- the cell loop runs over the box of the sensor origin and the two cone
  corners at 1.2 times the reading, clamped as the reference clamps it
  (its upper ends are compared as unsigned ints), and with inflate_cone < 1
  keeps only the cells whose 32-bit edge functions pass the float
  threshold -inflate_cone * area.

Compiled with error_model="numpy": a zero divisor gives the IEEE inf / NaN
the C++ gets instead of raising.
"""

import math

import numba
import numpy as np

from costmap_2d_py import cost_values
from costmap_2d_py.kernels.obstacle import _touch, _world_to_map
from costmap_2d_py.kernels.raytrace import _signed32

_LETHAL = cost_values.LETHAL_OBSTACLE
_FREE = cost_values.FREE_SPACE
_NO_INFORMATION = cost_values.NO_INFORMATION
# the cost the reference writes into the target cell before the cone update
TARGET_CELL_COST = 233
# the cone corners lie this many times the reading away from the sensor
CONE_LENGTH_FACTOR = 1.2
_INT_MIN = -2147483648
_TWO_POW_31 = 2147483648.0
_TWO_POW_32 = 4294967296


@numba.njit(cache=True, nogil=True)
def c_int(value):
    """C++ (int) of a double on x86-64: truncation, INT_MIN when it overflows."""
    if not (value > -_TWO_POW_31 - 1.0 and value < _TWO_POW_31):
        return _INT_MIN
    return int(value)


@numba.njit(cache=True, nogil=True)
def to_prob(cost):
    """A cell's cost as a probability: cost / LETHAL_OBSTACLE."""
    return float(cost) / _LETHAL


@numba.njit(cache=True, nogil=True)
def to_cost(probability):
    """static_cast<unsigned char>(p * LETHAL_OBSTACLE) as GCC on x86-64
    computes it: truncate to a 32-bit int (INT_MIN on overflow or NaN),
    keep the low byte."""
    return c_int(probability * _LETHAL) & 0xFF


@numba.njit(cache=True, nogil=True)
def normalize_angle(angle):
    """angles::normalize_angle (angles 1.16): into (-pi, pi]."""
    result = np.fmod(angle + math.pi, 2.0 * math.pi)
    if result <= 0.0:
        return result + math.pi
    return result - math.pi


@numba.njit(cache=True, nogil=True, error_model="numpy")
def gamma(theta, max_angle):
    """Angular weight: 1 - (theta / max_angle)^2 inside the cone, 0 outside."""
    if math.fabs(theta) > max_angle:
        return 0.0
    ratio = theta / max_angle
    return 1.0 - ratio * ratio


@numba.njit(cache=True, nogil=True)
def delta(phi, phi_v):
    """Distance weight: 1 - (1 + tanh(2 (phi - phi_v))) / 2."""
    return 1.0 - (1.0 + math.tanh(2.0 * (phi - phi_v))) / 2.0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sensor_model(r, phi, theta, max_angle, phi_v, resolution):
    """The probability a reading of r metres gives a cell phi metres from
    the sensor at theta radians off its axis (resolution: the ramp width
    per metre of range, the layer's cell size)."""
    lbda = delta(phi, phi_v) * gamma(theta, max_angle)
    width = resolution
    if phi >= 0.0 and phi < r - 2.0 * width * r:
        return (1.0 - lbda) * 0.5
    elif phi < r - width * r:
        ramp = (phi - (r - 2.0 * width * r)) / (width * r)
        return lbda * 0.5 * (ramp * ramp) + (1.0 - lbda) * 0.5
    elif phi < r + width * r:
        j = (r - phi) / (width * r)
        return lbda * ((1.0 - 0.5 * (j * j)) - 0.5) + 0.5
    return 0.5


@numba.njit(cache=True, nogil=True)
def _orient2d(ax, ay, bx, by, cx, cy):
    """(B - A) x (C - A) in wrapping 32-bit int arithmetic."""
    left = _signed32(_signed32(bx - ax) * _signed32(cy - ay))
    right = _signed32(_signed32(by - ay) * _signed32(cx - ax))
    return _signed32(left - right)


@numba.njit(cache=True, nogil=True)
def _triangle_area(x1, y1, x2, y2, x3, y3):
    """The reference's float area(): |twice the area| / 2, 32-bit int sums."""
    a = _signed32(x1 * _signed32(y2 - y3))
    b = _signed32(x2 * _signed32(y3 - y1))
    c = _signed32(x3 * _signed32(y1 - y2))
    twice = _signed32(_signed32(a + b) + c)
    return np.float32(math.fabs(twice / 2.0))


@numba.njit(cache=True, nogil=True)
def _loop_end(upper, size):
    """Last index of `for (unsigned x = lo; x <= (unsigned) upper; x++)` that
    can pass worldToMap: a negative upper end wraps to a huge unsigned one, so
    the reference visits every cell up to the map's edge (slowly; for -1 it
    never stops, as x <= UINT_MAX always holds)."""
    end = upper if upper >= 0 else upper + _TWO_POW_32
    return min(end, size - 1)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _update_cell(grid, size_x, size_y, origin_x, origin_y, resolution, ox, oy, ot, r, wx, wy,
                 clear, max_angle, phi_v, use_decay, marked_time, reading_time, mark_cost, clear_cost):
    ok, mx, my = _world_to_map(wx, wy, origin_x, origin_y, resolution, size_x, size_y)
    if not ok:
        return
    dx = wx - ox
    dy = wy - oy
    theta = normalize_angle(math.atan2(dy, dx) - ot)
    phi = math.sqrt(dx * dx + dy * dy)
    sensor = 0.0
    if not clear:
        sensor = sensor_model(r, phi, theta, max_angle, phi_v, resolution)
    index = my * size_x + mx
    prior = to_prob(grid[index])
    prob_occ = sensor * prior
    prob_not = (1.0 - sensor) * (1.0 - prior)
    cost = to_cost(prob_occ / (prob_occ + prob_not))
    grid[index] = cost
    if use_decay:
        if cost > mark_cost:
            marked_time[index] = reading_time
        elif cost < clear_cost:
            marked_time[index] = np.nan


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cone_side(ox, oy, direction, d, origin_x, origin_y, resolution):
    """The end of one side of the cone (world) and its cell (worldToMapNoBounds)."""
    wx = ox + math.cos(direction) * d * CONE_LENGTH_FACTOR
    wy = oy + math.sin(direction) * d * CONE_LENGTH_FACTOR
    return wx, wy, c_int((wx - origin_x) / resolution), c_int((wy - origin_y) / resolution)


@numba.njit(cache=True, nogil=True)
def _grow_box(bx0, by0, bx1, by1, x, y):
    return min(bx0, x), min(by0, y), max(bx1, x), max(by1, y)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def update_cone(grid, size_x, size_y, origin_x, origin_y, resolution, ox, oy, tx, ty, r, max_angle,
                phi_v, inflate_cone, clear, use_decay, marked_time, reading_time, mark_cost, clear_cost,
                min_x, min_y, max_x, max_y):
    """Apply one reading to the layer's grid; returns the grown bounds.

    grid: the layer's uint8 grid, flat (size_y * size_x), updated in place.
    (ox, oy): the sensor origin, (tx, ty): the point r metres along its
    axis, both in the global frame (metres). max_angle: half the field of
    view (rad). clear: every cell of the cone gets sensor value 0 (a
    clearing reading). use_decay: cells whose cost rises above mark_cost get
    reading_time in marked_time (float64, one per cell, NaN = unmarked),
    cells below clear_cost lose theirs.
    (min_x, min_y, max_x, max_y): the layer's bounds so far (metres).
    """
    dx = tx - ox
    dy = ty - oy
    theta = math.atan2(dy, dx)
    d = math.sqrt(dx * dx + dy * dy)

    # the box of cells looked at holds the origin ...
    cell_ox = c_int((ox - origin_x) / resolution)
    cell_oy = c_int((oy - origin_y) / resolution)
    bx0 = bx1 = cell_ox
    by0 = by1 = cell_oy
    min_x, min_y, max_x, max_y = _touch(ox, oy, min_x, min_y, max_x, max_y)

    # ... the target cell, marked first ...
    ok, target_mx, target_my = _world_to_map(tx, ty, origin_x, origin_y, resolution, size_x, size_y)
    if ok:
        grid[target_my * size_x + target_mx] = TARGET_CELL_COST
        min_x, min_y, max_x, max_y = _touch(tx, ty, min_x, min_y, max_x, max_y)

    # ... and the two sides of the cone, 1.2 times the reading long
    wx, wy, cell_ax, cell_ay = _cone_side(ox, oy, theta - max_angle, d, origin_x, origin_y, resolution)
    bx0, by0, bx1, by1 = _grow_box(bx0, by0, bx1, by1, cell_ax, cell_ay)
    min_x, min_y, max_x, max_y = _touch(wx, wy, min_x, min_y, max_x, max_y)
    wx, wy, cell_bx, cell_by = _cone_side(ox, oy, theta + max_angle, d, origin_x, origin_y, resolution)
    bx0, by0, bx1, by1 = _grow_box(bx0, by0, bx1, by1, cell_bx, cell_by)
    min_x, min_y, max_x, max_y = _touch(wx, wy, min_x, min_y, max_x, max_y)

    bx0 = max(0, bx0)
    by0 = max(0, by0)
    bx1 = min(size_x, bx1)
    by1 = min(size_y, by1)
    x_end = _loop_end(bx1, size_x)
    y_end = _loop_end(by1, size_y)

    threshold = np.float32(0.0)
    if inflate_cone < 1.0:
        threshold = np.float32(-inflate_cone * np.float64(
            _triangle_area(cell_ax, cell_ay, cell_bx, cell_by, cell_ox, cell_oy)))
    for x in range(bx0, x_end + 1):
        for y in range(by0, y_end + 1):
            if inflate_cone < 1.0:
                w0 = _orient2d(cell_ax, cell_ay, cell_bx, cell_by, x, y)
                w1 = _orient2d(cell_bx, cell_by, cell_ox, cell_oy, x, y)
                w2 = _orient2d(cell_ox, cell_oy, cell_ax, cell_ay, x, y)
                if not (np.float32(w0) >= threshold and np.float32(w1) >= threshold
                        and np.float32(w2) >= threshold):
                    continue
            cx = origin_x + (x + 0.5) * resolution
            cy = origin_y + (y + 0.5) * resolution
            _update_cell(grid, size_x, size_y, origin_x, origin_y, resolution, ox, oy, theta, r, cx, cy,
                         clear, max_angle, phi_v, use_decay, marked_time, reading_time, mark_cost, clear_cost)
    return min_x, min_y, max_x, max_y


@numba.njit(cache=True, nogil=True)
def remove_outdated(grid, marked_time, removal_time):
    """use_decay: every marked cell whose mark is older than removal_time
    becomes FREE_SPACE and unmarked; returns how many."""
    count = 0
    for index in range(grid.shape[0]):
        if marked_time[index] < removal_time:
            marked_time[index] = np.nan
            grid[index] = _FREE
            count += 1
    return count


@numba.njit(cache=True, nogil=True)
def update_costs_thresholded(master, layer, span, min_i, min_j, max_i, max_j, mark_cost, clear_cost):
    """The layer's probabilities into the master grid over the window
    [min_i, max_i) x [min_j, max_j): above mark_cost -> LETHAL_OBSTACLE,
    below clear_cost -> FREE_SPACE, anything else (and NO_INFORMATION)
    leaves the master alone; a value is written only over an unknown or a
    lower master cost."""
    for j in range(min_j, max_j):
        it = j * span + min_i
        for _ in range(min_i, max_i):
            prob = layer[it]
            if prob != _NO_INFORMATION:
                current = -1
                if prob > mark_cost:
                    current = _LETHAL
                elif prob < clear_cost:
                    current = _FREE
                if current >= 0:
                    old = master[it]
                    if old == _NO_INFORMATION or old < current:
                        master[it] = current
            it += 1
