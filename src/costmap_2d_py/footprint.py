"""Robot footprints: parsing, padding, radii and transforms (costmap_2d footprint.cpp).

A footprint is a float64 numpy array of shape (N, 2): x, y in metres in the
robot's base frame, vertices in order, the polygon implicitly closed.

Values read from a footprint *string* pass through single precision (the
reference parses them as float), so "[[0.1, 0.1], ...]" gives
0.10000000149011612, exactly as costmap_2d does. Trigonometry uses libm
(Python's math module) rather than numpy's vectorised sin/cos, which may
differ in the last bit on SIMD builds.
"""

import math
import sys

import numpy as np

from costmap_2d_py.array_parser import parse_vvf
from costmap_2d_py.kernels import polygon as _polygon_kernels

_DBL_MAX = sys.float_info.max
_CIRCLE_POINTS = 16

# the reference's runtime_error texts
_ERR_LIST_OF_LISTS = (
    "The footprint must be specified as list of lists on the parameter server with at least "
    "3 points eg: [[x1, y1], [x2, y2], ..., [xn, yn]]"
)
_ERR_POINT_FORM = (
    "The footprint must be specified as list of lists on the parameter server eg: "
    "[[x1, y1], [x2, y2], ..., [xn, yn]], but this spec is not of that form"
)
_ERR_NUMBERS = "Values in the footprint specification must be numbers"


def _empty():
    return np.zeros((0, 2), dtype=np.float64)


def as_footprint(points):
    """Any (N, 2+) sequence/array of points -> (N, 2) float64 copy (z dropped)."""
    arr = np.array(points, dtype=np.float64)
    if arr.size == 0:
        return _empty()
    if arr.ndim != 2 or arr.shape[1] < 2:
        raise ValueError("a footprint must be an (N, 2) array of x, y; got shape %s" % (arr.shape,))
    return np.ascontiguousarray(arr[:, :2])


def _emit(log, level, text):
    if log is not None:
        log(level, text)


# --------------------------------------------------------------------------
# Geometry


def distance_to_line(px, py, x0, y0, x1, y1):
    """Distance from the point(s) (px, py) to the segment(s) (x0, y0)-(x1, y1),
    metres, element-wise over numpy arrays (costmap_math's distanceToLine, in
    its order of operations and with libm's hypot). A zero-length segment
    gives NaN (0 / 0), as in the reference."""
    with np.errstate(divide="ignore", invalid="ignore"):
        a = px - x0
        b = py - y0
        c = x1 - x0
        d = y1 - y0
        dot = a * c + b * d
        len_sq = c * c + d * d
        param = np.true_divide(dot, len_sq)
        xx = np.where(param < 0, x0, np.where(param > 1, x1, x0 + param * c))
        yy = np.where(param < 0, y0, np.where(param > 1, y1, y0 + param * d))
        return np.hypot(px - xx, py - yy)


def calculate_min_and_max_distances(footprint):
    """(min_dist, max_dist) from the robot centre to the footprint, metres.

    Both the vertices and the edges (closing edge included) count. With two
    points or fewer the reference leaves (DBL_MAX, 0.0); so does this.
    NaN distances (a zero-length edge) are skipped, as std::min/std::max skip
    them when the NaN is the second argument.
    """
    pts = as_footprint(footprint)
    if pts.shape[0] <= 2:
        return _DBL_MAX, 0.0
    x0 = pts[:, 0]
    y0 = pts[:, 1]
    vertex_dist = np.hypot(x0 - 0.0, y0 - 0.0)
    edge_dist = distance_to_line(0.0, 0.0, x0, y0, np.roll(x0, -1), np.roll(y0, -1))
    both = np.concatenate([vertex_dist, edge_dist])
    min_dist = float(np.fmin.reduce(both, initial=_DBL_MAX))
    max_dist = float(np.fmax.reduce(both, initial=0.0))
    return min_dist, max_dist


def _xyz(point):
    if hasattr(point, "x"):
        return float(point.x), float(point.y), float(getattr(point, "z", 0.0))
    values = [float(v) for v in point]
    if len(values) == 2:
        values.append(0.0)
    return values[0], values[1], values[2]


def to_point32(point):
    """A point (x, y[, z]) or object with .x/.y/.z -> (x, y, z) rounded to float32."""
    x, y, z = _xyz(point)
    return tuple(float(v) for v in np.array([x, y, z], dtype=np.float32))


def to_point(point32):
    """A Point32-like point -> (x, y, z) Python floats (doubles)."""
    return _xyz(point32)


def to_polygon(footprint):
    """(N, 2) footprint -> list of (x, y, 0.0) tuples in float32 precision,
    as a geometry_msgs/Polygon would hold them."""
    pts = as_footprint(footprint).astype(np.float32).astype(np.float64)
    xyz = np.zeros((pts.shape[0], 3), dtype=np.float64)
    xyz[:, :2] = pts
    return [tuple(row) for row in xyz.tolist()]


def to_point_vector(polygon):
    """A polygon (object with .points, or a sequence of points) -> (N, 2) float64."""
    points = getattr(polygon, "points", polygon)
    if len(points) and hasattr(points[0], "x"):
        # message boundary: a genpy Polygon is a list of Point32 objects
        return as_footprint([(p.x, p.y) for p in points])
    return as_footprint(points)


def _footprint_points(footprint):
    # a (N, 2) float64 array (what the costmap keeps) is used as it is; anything else is converted
    if isinstance(footprint, np.ndarray) and footprint.dtype == np.float64 and footprint.ndim == 2 \
            and footprint.shape[1] == 2:
        return footprint
    return as_footprint(footprint)


def place_footprint(x, y, theta, footprint):
    """Place the footprint at pose (x, y, theta): (a new (N, 2) float64, its
    bounds (min_x, min_y, max_x, max_y)), in one kernel pass."""
    points = _footprint_points(footprint)
    return _polygon_kernels.place_polygon(float(x), float(y), math.cos(theta), math.sin(theta), points)


def transform_footprint(x, y, theta, footprint):
    """Place the footprint at pose (x, y, theta): returns a new (N, 2) float64."""
    return place_footprint(x, y, theta, footprint)[0]


def transform_footprint_polygon(x, y, theta, footprint):
    """The PolygonStamped variant: the same points stored as float32, (N, 2).

    Like the reference, the polygon is not closed (the first point is not
    repeated at the end).
    """
    return transform_footprint_xyz32(x, y, theta, footprint)[:, :2]


def transform_footprint_xyz32(x, y, theta, footprint):
    """The footprint at pose (x, y, theta) as geometry_msgs/Point32 stores it:
    (N, 3) float32, z = 0 (its bytes are the polygon's on the wire)."""
    return _polygon_kernels.place_polygon_xyz32(float(x), float(y), math.cos(theta), math.sin(theta),
                                                _footprint_points(footprint))


def pad_footprint(footprint, padding):
    """Move every coordinate `padding` metres away from the axes (sign0 rule:
    a coordinate that is exactly 0 stays 0). Returns a new (N, 2) array; the
    input is not modified."""
    pts = as_footprint(footprint)
    direction = np.where(pts < 0.0, -1.0, np.where(pts > 0.0, 1.0, 0.0))
    return pts + direction * padding


def make_footprint_from_radius(radius):
    """A 16-point circle of `radius` metres, starting on +x, counter-clockwise."""
    # 16 fixed angles, computed with libm to match the C++ bit for bit
    angles = [i * 2 * math.pi / _CIRCLE_POINTS for i in range(_CIRCLE_POINTS)]
    return np.array([(math.cos(a) * radius, math.sin(a) * radius) for a in angles], dtype=np.float64)


# --------------------------------------------------------------------------
# Parsing


def _footprint_from_string(text, log):
    """(ok, points): points is what the reference's output vector holds,
    including the points accepted before a bad one."""
    vvf, error = parse_vvf(text)
    if error != "":
        _emit(log, "error", "Error parsing footprint parameter: '%s'" % error)
        _emit(log, "error", "  Footprint string was '%s'." % text)
        return False, _empty()
    if len(vvf) < 3:
        _emit(log, "error",
              "You must specify at least three points for the robot footprint, reverting to previous footprint.")
        return False, _empty()
    accepted = []
    for point in vvf:  # one list per point, already parsed: this only checks lengths
        if len(point) != 2:
            _emit(log, "error",
                  "Points in the footprint specification must be pairs of numbers.  "
                  "Found a point with %d numbers." % len(point))
            return False, as_footprint(accepted) if accepted else _empty()
        accepted.append(point)
    return True, as_footprint(accepted)


def make_footprint_from_string(text, log=None):
    """Parse "[[x1, y1], [x2, y2], ...]" -> (N, 2) float64, or None on error.

    `log(level, text)`, when given, receives the reference's error lines.
    """
    ok, points = _footprint_from_string(text, log)
    return points if ok else None


def _is_number(value):
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _xmlrpc_text(value):
    if isinstance(value, str):
        return value
    return str(value)


def _number_from_xmlrpc(value, full_param_name, log):
    if not _is_number(value):
        _emit(log, "fatal", "Values in the footprint specification (param %s) must be numbers. Found value %s."
              % (full_param_name, _xmlrpc_text(value)))
        raise ValueError(_ERR_NUMBERS)
    return float(value)


def make_footprint_from_xmlrpc(value, full_param_name, log=None):
    """A parameter-server list of [x, y] lists -> (N, 2) float64.

    Raises ValueError with the reference's runtime_error text when the value
    is not a list of at least 3 points, a point is not a pair, or a
    coordinate is not a number; `log("fatal", ...)` gets the ROS_FATAL line.
    """
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        _emit(log, "fatal", "The footprint must be specified as list of lists on the parameter server, "
              "%s was specified as %s" % (full_param_name, _xmlrpc_text(value)))
        raise ValueError(_ERR_LIST_OF_LISTS)
    coords = []
    for point in value:  # parameter-server values: a handful of Python lists
        if not isinstance(point, (list, tuple)) or len(point) != 2:
            _emit(log, "fatal", "The footprint (parameter %s) must be specified as list of lists on the "
                  "parameter server eg: [[x1, y1], [x2, y2], ..., [xn, yn]], but this spec is not of that form."
                  % full_param_name)
            raise ValueError(_ERR_POINT_FORM)
        coords.append((_number_from_xmlrpc(point[0], full_param_name, log),
                       _number_from_xmlrpc(point[1], full_param_name, log)))
    return as_footprint(coords)


# --------------------------------------------------------------------------
# Parameters


def _format_double(value):
    # std::ostream's default for a double: %g with 6 significant digits
    return "%g" % value


def footprint_to_string(footprint):
    """(N, 2) footprint -> "[[x1,y1],[x2,y2],...]" as the reference writes it."""
    pts = as_footprint(footprint)
    if pts.shape[0] == 0:
        return "]"
    body = ",".join("[%s,%s]" % (_format_double(px), _format_double(py)) for px, py in pts.tolist())
    return "[" + body + "]"


def write_footprint_to_param(host, footprint):
    """Store the footprint string in the host's relative "footprint" parameter,
    so dynamic_reconfigure sees it; returns the string."""
    text = footprint_to_string(footprint)
    host.set_param("footprint", text)
    return text


def make_footprint_from_params(host):
    """The footprint a node's parameters describe, with the reference's precedence.

    1. "footprint", found with search_param: a string (not "" nor "[]") is
       parsed; a list is read point by point (a bad list raises ValueError).
       Either way the result is written back to the relative "footprint"
       parameter and returned.
    2. Else "robot_radius", found with search_param (1.234 when it is not a
       number): a 16-point circle, and the radius is set as the relative
       "robot_radius" parameter.
    3. Else an empty (0, 2) array; the caller falls back to its defaults.

    As in the reference, when a footprint string fails part-way and no
    robot_radius is found, the points accepted before the bad one are returned.
    """
    log = host.log
    points = _empty()
    full_param_name = host.search_param("footprint")
    if full_param_name is not None:
        value = host.get_param(full_param_name, None)
        if isinstance(value, str) and value != "" and value != "[]":
            ok, points = _footprint_from_string(value, log)
            if ok:
                write_footprint_to_param(host, points)
                return points
        elif isinstance(value, (list, tuple)):
            points = make_footprint_from_xmlrpc(value, full_param_name, log)
            write_footprint_to_param(host, points)
            return points

    full_radius_param_name = host.search_param("robot_radius")
    if full_radius_param_name is not None:
        value = host.get_param(full_radius_param_name, None)
        robot_radius = float(value) if _is_number(value) else 1.234
        points = make_footprint_from_radius(robot_radius)
        host.set_param("robot_radius", robot_radius)
    return points
