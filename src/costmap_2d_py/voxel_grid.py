"""The column-bit voxel grid (voxel_grid::VoxelGrid): one uint32 per (x, y)
column, one pair of bits per z voxel, at most 16 voxels high.

Bit z of a column is set while voxel z is unknown or marked, bit z + 16 while
it is marked (see kernels/voxel.py for the encoding). The methods validate
their arguments and leave the per-voxel work to the kernels.
"""

import enum
import sys

import numpy as np

from .kernels import voxel as _k

MAX_SIZE_Z = 16
UINT_MAX = _k.UINT_MAX
_NO_MAP = np.empty(0, dtype=np.uint8)


class VoxelStatus(enum.IntEnum):
    FREE = 0
    UNKNOWN = 1
    MARKED = 2


FREE = VoxelStatus.FREE
UNKNOWN = VoxelStatus.UNKNOWN
MARKED = VoxelStatus.MARKED


def _as_integer(value, what):
    """`value` as an int when it is one exactly (no bool, no fraction)."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError("%s must be an integer, got %r" % (what, value))
    try:
        as_int = int(value)
    except (TypeError, ValueError):
        raise TypeError("%s must be an integer, got %r" % (what, value)) from None
    if as_int != value:
        raise ValueError("%s must be an integer, got %r" % (what, value))
    return as_int


def _as_uint(value, what):
    # The reference takes unsigned ints; a negative or fractional value is a
    # caller's mistake, not something to round.
    try:
        as_int = _as_integer(value, what)
    except ValueError:
        as_int = None
    if as_int is None or as_int < 0 or as_int > UINT_MAX:
        raise ValueError("%s must be an integer in [0, %d], got %r" % (what, UINT_MAX, value))
    return as_int


def _as_index(value, what):
    # Voxel indices: any integer; negative ones are simply outside the grid
    # (in C they would wrap to huge unsigned values).
    return _as_integer(value, what)


def _as_cost(value, what):
    cost = _as_uint(value, what)
    if cost > 255:
        raise ValueError("%s must be in [0, 255], got %r" % (what, value))
    return cost


def get_voxel(x, y, z, size_x, size_y, size_z, data):
    """Status of voxel (x, y, z) in a bare column array (the reference's
    static getVoxel), e.g. the `data` of a received VoxelGrid message.

    data: flat uint32 array of size_x * size_y columns.
    """
    data = np.ascontiguousarray(data, dtype=np.uint32).reshape(-1)
    size_x, size_y, size_z = int(size_x), int(size_y), int(size_z)
    if data.shape[0] < size_x * size_y:
        raise ValueError("data holds %d columns, %d x %d needed" % (data.shape[0], size_x, size_y))
    return VoxelStatus(_k.get_voxel(data, size_x, size_y, size_z,
                                    _as_index(x, "x"), _as_index(y, "y"), _as_index(z, "z")))


def num_bits(n):
    """Number of bits set in the unsigned integer `n`."""
    return int(_k.num_bits(_as_uint(n, "n")))


def bits_below_threshold(n, bit_threshold):
    """True when `n` has at most `bit_threshold` bits set."""
    return bool(_k.bits_below_threshold(_as_uint(n, "n"), _as_uint(bit_threshold, "bit_threshold")))


class VoxelGrid:
    """A size_x x size_y x size_z grid of voxels, each FREE, UNKNOWN or MARKED;
    it starts all UNKNOWN. Coordinates are cells; lines take fractional cell
    coordinates (the voxel containing a point is its truncation)."""

    def __init__(self, size_x, size_y, size_z):
        self._size_x = 0
        self._size_y = 0
        self._size_z = 0
        self._data = np.empty(0, dtype=np.uint32)
        self._costmap = None
        self._allocate(size_x, size_y, size_z)

    def _allocate(self, size_x, size_y, size_z):
        size_x = _as_uint(size_x, "size_x")
        size_y = _as_uint(size_y, "size_y")
        size_z = _as_uint(size_z, "size_z")
        if size_z > MAX_SIZE_Z:
            # The reference says so and carries on with 16.
            print("Error, this implementation can only support up to 16 z values (%d)" % size_z, file=sys.stderr)
            size_z = MAX_SIZE_Z
        self._size_x, self._size_y, self._size_z = size_x, size_y, size_z
        self._data = np.full(size_x * size_y, _k.UNKNOWN_COLUMN, dtype=np.uint32)

    # -- size and storage --------------------------------------------------
    def resize(self, size_x, size_y, size_z):
        """Change the size; every voxel becomes UNKNOWN (also when the size is unchanged)."""
        if (size_x, size_y, size_z) == (self._size_x, self._size_y, self._size_z):
            self.reset()
            return
        self._allocate(size_x, size_y, size_z)

    def reset(self):
        """Make every voxel UNKNOWN."""
        _k.fill_unknown(self._data)

    def get_data(self):
        """The column array itself: flat uint32, index y * size_x + x (writable)."""
        return self._data

    def size_x(self):
        return self._size_x

    def size_y(self):
        return self._size_y

    def size_z(self):
        return self._size_z

    # -- single voxels -----------------------------------------------------
    def _xyz(self, x, y, z):
        return _as_index(x, "x"), _as_index(y, "y"), _as_index(z, "z")

    def mark_voxel(self, x, y, z):
        """Mark voxel (x, y, z); ignored outside the grid."""
        x, y, z = self._xyz(x, y, z)
        _k.mark_voxel(self._data, self._size_x, self._size_y, self._size_z, x, y, z)

    def mark_voxel_in_map(self, x, y, z, marked_threshold):
        """Mark voxel (x, y, z); True when its column now holds more than
        `marked_threshold` marked voxels. False outside the grid."""
        x, y, z = self._xyz(x, y, z)
        return bool(_k.mark_voxel_in_map(self._data, self._size_x, self._size_y, self._size_z, x, y, z,
                                         _as_uint(marked_threshold, "marked_threshold")))

    def clear_voxel(self, x, y, z):
        """Make voxel (x, y, z) FREE; ignored outside the grid."""
        x, y, z = self._xyz(x, y, z)
        _k.clear_voxel(self._data, self._size_x, self._size_y, self._size_z, x, y, z)

    def clear_voxel_column(self, index):
        """Make every voxel of column `index` (y * size_x + x) FREE."""
        index = _as_index(index, "index")
        if not 0 <= index < self._data.shape[0]:
            raise IndexError("column index %d outside [0, %d)" % (index, self._data.shape[0]))
        self._data[index] = 0

    def clear_voxel_in_map(self, x, y, z, map_2d=None):
        """Make voxel (x, y, z) FREE; when its column keeps at most one unknown
        and at most one marked voxel, its cell in `map_2d` becomes 0.

        map_2d: the flat uint8 costmap (size_x * size_y); by default the map
        given to the last clear_voxel_line_in_map, as in the reference.
        """
        if map_2d is None:
            map_2d = self._costmap
        if map_2d is None:
            raise ValueError("clear_voxel_in_map needs a costmap: none given and none remembered")
        map_2d = self._check_map(map_2d)
        x, y, z = self._xyz(x, y, z)
        _k.clear_voxel_in_map(self._data, map_2d, self._size_x, self._size_y, self._size_z, x, y, z)

    def get_voxel(self, x, y, z):
        """FREE, UNKNOWN or MARKED; UNKNOWN outside the grid."""
        x, y, z = self._xyz(x, y, z)
        return VoxelStatus(_k.get_voxel(self._data, self._size_x, self._size_y, self._size_z, x, y, z))

    def get_voxel_column(self, x, y, unknown_threshold=0, marked_threshold=0):
        """MARKED when column (x, y) has more than `marked_threshold` marked
        voxels, else UNKNOWN when more than `unknown_threshold` unknown ones,
        else FREE; UNKNOWN outside the grid."""
        return VoxelStatus(_k.get_voxel_column(
            self._data, self._size_x, self._size_y, _as_index(x, "x"), _as_index(y, "y"),
            _as_uint(unknown_threshold, "unknown_threshold"), _as_uint(marked_threshold, "marked_threshold")))

    bits_below_threshold = staticmethod(bits_below_threshold)
    num_bits = staticmethod(num_bits)

    # -- lines ---------------------------------------------------------------
    def _line(self, x0, y0, z0, x1, y1, z1):
        coords = tuple(float(v) for v in (x0, y0, z0, x1, y1, z1))
        if not _k.line_in_grid(self._size_x, self._size_y, self._size_z, *coords):
            return None
        return coords

    def _check_map(self, map_2d):
        if not isinstance(map_2d, np.ndarray) or map_2d.dtype != np.uint8:
            raise TypeError("map_2d must be a uint8 numpy array")
        flat = map_2d.reshape(-1)
        if flat.shape[0] != self._size_x * self._size_y:
            raise ValueError("map_2d holds %d cells, the grid %d x %d" % (flat.shape[0], self._size_x, self._size_y))
        if flat.size and not np.shares_memory(flat, map_2d):
            raise ValueError("map_2d must be contiguous so that it can be updated in place")
        return flat

    def mark_voxel_line(self, x0, y0, z0, x1, y1, z1, max_length=UINT_MAX):
        """Mark the voxels on the line between two points (fractional cells),
        both included, at most `max_length` cells along the line. Ignored when
        an endpoint is outside the grid."""
        coords = self._line(x0, y0, z0, x1, y1, z1)
        if coords is None:
            return
        _k.raytrace_line(self._data, _NO_MAP, self._size_x, *coords, _as_uint(max_length, "max_length"),
                         _k.ACTION_MARK, 0, 0, 0, 0)

    def clear_voxel_line(self, x0, y0, z0, x1, y1, z1, max_length=UINT_MAX):
        """Make the voxels on the line FREE (see mark_voxel_line)."""
        coords = self._line(x0, y0, z0, x1, y1, z1)
        if coords is None:
            return
        _k.raytrace_line(self._data, _NO_MAP, self._size_x, *coords, _as_uint(max_length, "max_length"),
                         _k.ACTION_CLEAR, 0, 0, 0, 0)

    def clear_voxel_line_in_map(self, x0, y0, z0, x1, y1, z1, map_2d, unknown_threshold, mark_threshold,
                                free_cost=0, unknown_cost=255, max_length=UINT_MAX):
        """Make the voxels on the line FREE and update `map_2d` (flat or 2D
        uint8, size_x * size_y cells, changed in place) for each column the
        line crosses: a column with at most `mark_threshold` marked voxels gets
        `free_cost` when it has at most `unknown_threshold` unknown voxels,
        else `unknown_cost`; other columns keep their cost. With map_2d None
        this is clear_voxel_line."""
        if map_2d is None:
            self._costmap = None
            self.clear_voxel_line(x0, y0, z0, x1, y1, z1, max_length)
            return
        flat = self._check_map(map_2d)
        self._costmap = map_2d
        coords = self._line(x0, y0, z0, x1, y1, z1)
        if coords is None:
            return
        _k.raytrace_line(self._data, flat, self._size_x, *coords, _as_uint(max_length, "max_length"),
                         _k.ACTION_CLEAR_IN_MAP, _as_uint(unknown_threshold, "unknown_threshold"),
                         _as_uint(mark_threshold, "mark_threshold"), _as_cost(free_cost, "free_cost"),
                         _as_cost(unknown_cost, "unknown_cost"))

    # -- whole-grid views ------------------------------------------------------
    def voxel_statuses(self):
        """Every voxel's status at once: uint8 array of shape
        (size_z, size_y, size_x) holding FREE / UNKNOWN / MARKED."""
        cols = self._data.reshape(self._size_y, self._size_x)
        z = np.arange(self._size_z, dtype=np.uint32).reshape(-1, 1, 1)
        seen = (cols[np.newaxis] >> z) & 1
        marked = (cols[np.newaxis] >> (z + 16)) & 1
        return (seen + marked).astype(np.uint8)

    def column_statuses(self, unknown_threshold=0, marked_threshold=0):
        """get_voxel_column for every column: uint8 array (size_y, size_x)."""
        unknown_threshold = _as_uint(unknown_threshold, "unknown_threshold")
        marked_threshold = _as_uint(marked_threshold, "marked_threshold")
        cols = self._data.reshape(self._size_y, self._size_x)
        marked_bits = cols >> 16
        unknown_bits = marked_bits ^ (cols & 0xFFFF)
        marked_count = _popcount16(marked_bits)
        unknown_count = _popcount16(unknown_bits)
        out = np.full(cols.shape, FREE, dtype=np.uint8)
        out[unknown_count > unknown_threshold] = UNKNOWN
        out[marked_count > marked_threshold] = MARKED
        return out

    # -- printing ------------------------------------------------------------
    def voxel_grid_string(self):
        """The text of print_voxel_grid: one block per z layer, '#' per marked voxel."""
        statuses = self.voxel_statuses()
        lines = []
        for z in range(self._size_z):
            lines.append("Layer z = %d:" % z)
            lines.extend(_rows(statuses[z] == MARKED))
        return "".join(line + "\n" for line in lines)

    def column_grid_string(self):
        """The text of print_column_grid: '#' per column with any marked voxel."""
        lines = ["Column view:"] + _rows(self.column_statuses(16, 0) == MARKED)
        return "".join(line + "\n" for line in lines)

    def print_voxel_grid(self, file=None):
        print(self.voxel_grid_string(), end="", file=file if file is not None else sys.stdout)

    def print_column_grid(self, file=None):
        print(self.column_grid_string(), end="", file=file if file is not None else sys.stdout)


def _popcount16(values):
    # Bits set in each value of a uint32 array whose values fit in 16 bits.
    v = values.astype(np.uint32)
    counts = np.zeros(v.shape, dtype=np.uint32)
    for bit in range(16):
        counts += (v >> bit) & 1
    return counts


def _rows(mask):
    chars = np.where(mask, "#", " ")
    return ["".join(row) + "|" for row in chars]
