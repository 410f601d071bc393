"""Occupancy-grid messages <-> numpy: decode and validate map and map-update payloads.

Messages arrive duck-typed (nav_msgs/OccupancyGrid-like objects with
`.info.width/.height/.resolution/.origin`, map_msgs/OccupancyGridUpdate-like
objects with `.x/.y/.width/.height`), and their `.data` as whatever the
transport gave: a tuple of ints (genpy), an int8 numpy array (numpy_msg),
or raw bytes. Nothing here imports a message module.

Every check raises `MapDataError` naming the offending field and value, so
that the caller can log one clear line and drop the message.
"""

import math
import numbers

import numpy as np

DEFAULT_MAX_MAP_CELLS = 100_000_000


class MapDataError(ValueError):
    """A map or map update that cannot be used.

    field: the message field at fault ("info.resolution", "data", ...);
    value: its offending value (or a short description of it);
    reason: what was expected.
    """

    def __init__(self, field, value, reason):
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__("%s is %s (%s)" % (field, value, reason))


def _cell_count(field, value):
    """A uint32 message field as a Python int; MapDataError when it is not one."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise MapDataError(field, repr(value), "must be a non-negative integer")
    value = int(value)
    if value < 0:
        raise MapDataError(field, value, "must be a non-negative integer")
    return value


def _finite(field, value):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise MapDataError(field, repr(value), "must be a finite number") from None
    if not math.isfinite(number):
        raise MapDataError(field, number, "must be a finite number")
    return number


# The message fields validate_grid_info / validate_update_window name in
# their errors: nav_msgs/OccupancyGrid's and map_msgs/OccupancyGridUpdate's,
# and the raw-cost messages' (costmap_2d_py/Costmap, CostmapUpdate).
OCCUPANCY_GRID_FIELDS = ("info.width", "info.height", "info.resolution", "info.origin.position.x",
                         "info.origin.position.y")
COSTMAP_FIELDS = ("metadata.size_x", "metadata.size_y", "metadata.resolution", "metadata.origin.position.x",
                  "metadata.origin.position.y")
OCCUPANCY_GRID_UPDATE_FIELDS = ("x", "y", "width", "height")
COSTMAP_UPDATE_FIELDS = ("x", "y", "size_x", "size_y")


def validate_grid_info(width, height, resolution, origin_x, origin_y, max_cells=DEFAULT_MAX_MAP_CELLS,
                       fields=OCCUPANCY_GRID_FIELDS):
    """Check the geometry of an occupancy grid before any of it is used.

    width, height: cells; resolution: metres per cell; origin: metres;
    fields: the five message field names the errors use.
    Returns (width, height, resolution, origin_x, origin_y) as
    (int, int, float, float, float); raises MapDataError.
    """
    width_field, height_field, resolution_field, origin_x_field, origin_y_field = fields
    width = _cell_count(width_field, width)
    height = _cell_count(height_field, height)
    try:
        res = float(resolution)
    except (TypeError, ValueError):
        raise MapDataError(resolution_field, repr(resolution), "must be a finite number > 0") from None
    if not (math.isfinite(res) and res > 0.0):
        raise MapDataError(resolution_field, res, "must be a finite number > 0")
    origin_x = _finite(origin_x_field, origin_x)
    origin_y = _finite(origin_y_field, origin_y)
    if width * height > max_cells:
        raise MapDataError(
            "%s*%s" % (width_field, height_field), "%d*%d=%d" % (width, height, width * height),
            "above the limit of %d cells (parameter max_map_cells)" % max_cells,
        )
    return width, height, res, origin_x, origin_y


def validate_update_window(x, y, width, height, size_x, size_y, fields=OCCUPANCY_GRID_UPDATE_FIELDS):
    """Check that an update window [x, x+width) x [y, y+height) lies inside a
    size_x x size_y grid (fields: the four message field names the errors
    use). Returns (x, y, width, height) as ints; raises MapDataError."""
    x_field, y_field, width_field, height_field = fields
    x = _cell_count(x_field, x)
    y = _cell_count(y_field, y)
    width = _cell_count(width_field, width)
    height = _cell_count(height_field, height)
    if x + width > size_x:
        raise MapDataError("%s+%s" % (x_field, width_field), "%d+%d=%d" % (x, width, x + width),
                           "must be at most the map width %d" % size_x)
    if y + height > size_y:
        raise MapDataError("%s+%s" % (y_field, height_field), "%d+%d=%d" % (y, height, y + height),
                           "must be at most the map height %d" % size_y)
    return x, y, width, height


def grid_data_to_array(data, width, height, field="data"):
    """Occupancy data (row-major, row 0 at the grid origin) -> (height, width) int8 array.

    `data` may be an integer numpy array (int8 is used without copying;
    uint8 is taken as the same raw bytes), bytes / bytearray / memoryview
    (raw bytes), or a sequence of ints in -128..127. Raises MapDataError
    when the length is not width*height or a value does not fit int8.
    """
    expected = int(width) * int(height)
    if isinstance(data, (bytes, bytearray, memoryview)):
        flat = np.frombuffer(data, dtype=np.int8)
    elif isinstance(data, np.ndarray):
        flat = data.reshape(-1)
        if flat.dtype == np.int8:
            pass
        elif flat.dtype == np.uint8:
            flat = flat.view(np.int8)
        elif flat.dtype.kind in "iu":
            flat = _narrow_to_int8(flat, field)
        else:
            raise MapDataError(field, "an array of dtype %s" % flat.dtype, "must hold int8 values")
    else:
        try:
            count = len(data)
        except TypeError:
            raise MapDataError(field, "a %s" % type(data).__name__, "must be a sequence of int8 values") from None
        if count != expected:
            raise MapDataError("len(%s)" % field, count, "must be width*height = %d" % expected)
        if count == 0:
            flat = np.zeros(0, dtype=np.int8)
        else:
            wide = np.asarray(data)
            if wide.ndim != 1 or wide.dtype.kind not in "iu":
                raise MapDataError(field, "a sequence of %s" % wide.dtype, "must be a sequence of int8 values")
            flat = _narrow_to_int8(wide, field)
    if flat.size != expected:
        raise MapDataError("len(%s)" % field, int(flat.size), "must be width*height = %d" % expected)
    return flat.reshape(int(height), int(width))


def cost_data_to_array(data, size_x, size_y, field="data"):
    """Raw costs (uint8[], row-major, row 0 at the origin) -> (size_y, size_x) uint8 array.

    Bytes, bytearray, memoryview and int8 / uint8 numpy arrays are viewed,
    not copied (genpy hands a uint8[] over as bytes, numpy_msg as a uint8
    array); a sequence of ints must hold values 0..255. Raises MapDataError
    when the length is not size_x*size_y or a value does not fit.
    """
    if isinstance(data, (bytes, bytearray, memoryview)) or (
            isinstance(data, np.ndarray) and data.dtype in (np.int8, np.uint8)):
        return grid_data_to_array(data, size_x, size_y, field).view(np.uint8)
    expected = int(size_x) * int(size_y)
    wide = np.asarray(data)
    if wide.size == 0 and expected == 0:
        return np.zeros((int(size_y), int(size_x)), dtype=np.uint8)
    if wide.ndim != 1 or wide.dtype.kind not in "iu":
        raise MapDataError(field, "a sequence of %s" % wide.dtype, "must be a sequence of uint8 values")
    if wide.size != expected:
        raise MapDataError("len(%s)" % field, int(wide.size), "must be size_x*size_y = %d" % expected)
    low, high = int(wide.min()), int(wide.max())
    if low < 0 or high > 255:
        raise MapDataError(field, "holding %d" % (low if low < 0 else high), "values must be uint8, 0..255")
    return wide.astype(np.uint8).reshape(int(size_y), int(size_x))


def _narrow_to_int8(values, field):
    """A wider integer array -> int8, refusing values outside -128..127."""
    if values.size:
        low, high = int(values.min()), int(values.max())
        if low < -128 or high > 127:
            bad = low if low < -128 else high
            raise MapDataError(field, "holding %d" % bad, "values must be int8, -128..127")
    return values.astype(np.int8)
