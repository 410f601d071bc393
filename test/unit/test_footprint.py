"""Tests of footprint.py (costmap_2d footprint.cpp).

The TEST(Costmap2DROS, ...) cases of footprint_tests.cpp run a Costmap2DROS
per parameter namespace of footprint_tests.launch and check
getRobotFootprint(). Here the launch file's parameters are rebuilt in an
InMemoryHost, and `robot_footprint` replays the footprint steps Costmap2DROS
takes on them (makeFootprintFromParams, then the first dynamic_reconfigure
callback re-reading "footprint" / "robot_radius" with the Costmap2D.cfg
defaults, then padding by footprint_padding), asserting the same values.
"""

import math
import sys

import numpy as np
import pytest

from costmap_2d_py import footprint as fp
from costmap_2d_py.host import InMemoryHost


def f32(value):
    return float(np.float32(value))


# The <param>/<rosparam> entries of footprint_tests.launch, private to the test node.
FOOTPRINT_TESTS_LAUNCH = {
    "footprint_test": {
        "unpadded": {"string": {"footprint_padding": 0}, "footprint": "[[1, 1], [-1, 1], [-1, -1]]"},
        "padded": {"string": {"footprint_padding": 0.5}, "footprint": "[[1, 1], [-1, 1], [-1, -1]]"},
        "radius": {"sub": {"footprint_padding": 0}, "robot_radius": 10},
        "xmlrpc": {"footprint_padding": 0,
                   "footprint": [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]]},
        "xmlrpc_fail": {"footprint_padding": 0,
                        "footprint": [[0.1, 0.1], [-0.1, 0.1, 77.0], [-0.1, -0.1], [0.1, -0.1]]},
        "same_level": {"footprint_padding": 0, "footprint": "[[1, 2], [3, 4], [5, 6]]"},
        "empty": {"empty": 0},
    }
}

# Costmap2D.cfg defaults used by the first reconfigure callback
CFG_FOOTPRINT = "[]"
CFG_ROBOT_RADIUS = 0.46
CFG_FOOTPRINT_PADDING = 0.01


def costmap_host(name):
    return InMemoryHost("/footprint_test/" + name, params=FOOTPRINT_TESTS_LAUNCH)


def robot_footprint(host):
    """The padded footprint Costmap2DROS(name) would report for this host."""
    unpadded = fp.make_footprint_from_params(host)
    padding = host.get_param("footprint_padding", CFG_FOOTPRINT_PADDING)
    config_footprint = host.get_param("footprint", CFG_FOOTPRINT)
    config_radius = host.get_param("robot_radius", CFG_ROBOT_RADIUS)
    if config_footprint != "" and config_footprint != "[]":
        parsed = fp.make_footprint_from_string(config_footprint, log=host.log)
        if parsed is not None:
            unpadded = parsed
    else:
        unpadded = fp.make_footprint_from_radius(config_radius)
    return fp.pad_footprint(unpadded, padding)


# --------------------------------------------------------------------------
# footprint_tests.cpp


def test_footprint_tests_unpadded_footprint_from_string_param():
    footprint = robot_footprint(costmap_host("unpadded/string"))
    assert footprint.shape == (3, 2)
    assert footprint.tolist() == [[f32(1.0), f32(1.0)], [f32(-1.0), f32(1.0)], [f32(-1.0), f32(-1.0)]]


def test_footprint_tests_padded_footprint_from_string_param():
    footprint = robot_footprint(costmap_host("padded/string"))
    assert footprint.shape == (3, 2)
    assert footprint.tolist() == [[f32(1.5), f32(1.5)], [f32(-1.5), f32(1.5)], [f32(-1.5), f32(-1.5)]]


def test_footprint_tests_radius_param():
    host = costmap_host("radius/sub")
    footprint = robot_footprint(host)
    # a circular robot gets a 16-point footprint
    assert footprint.shape == (16, 2)
    assert footprint[0, 0] == f32(10.0)
    assert footprint[0, 1] == f32(0.0)
    # the 4th point is 90 degrees round from the first
    assert abs(footprint[4, 0] - 0.0) <= 0.0001
    assert abs(footprint[4, 1] - 10.0) <= 0.0001
    # makeFootprintFromParams copies the radius found above into the node's namespace
    assert host.get_param("robot_radius") == 10.0


def test_footprint_tests_footprint_from_xmlrpc_param():
    host = costmap_host("xmlrpc")
    footprint = robot_footprint(host)
    assert footprint.shape == (4, 2)
    # the list became the string "[[0.1,0.1],...]", read back through floats
    assert footprint.tolist() == [[f32(0.1), f32(0.1)], [f32(-0.1), f32(0.1)],
                                  [f32(-0.1), f32(-0.1)], [f32(0.1), f32(-0.1)]]
    assert host.get_param("footprint") == "[[0.1,0.1],[-0.1,0.1],[-0.1,-0.1],[0.1,-0.1]]"


def test_footprint_tests_footprint_from_same_level_param():
    footprint = robot_footprint(costmap_host("same_level"))
    assert footprint.shape == (3, 2)
    assert footprint.tolist() == [[f32(1.0), f32(2.0)], [f32(3.0), f32(4.0)], [f32(5.0), f32(6.0)]]


def test_footprint_tests_footprint_from_xmlrpc_param_failure():
    host = costmap_host("xmlrpc_fail")
    with pytest.raises(ValueError):
        robot_footprint(host)
    assert host.messages("fatal") == [
        "The footprint (parameter /footprint_test/xmlrpc_fail/footprint) must be specified as list of lists on "
        "the parameter server eg: [[x1, y1], [x2, y2], ..., [xn, yn]], but this spec is not of that form."]


def test_footprint_tests_footprint_empty():
    host = costmap_host("empty")
    assert fp.make_footprint_from_params(host).shape == (0, 2)
    footprint = robot_footprint(host)
    # neither footprint nor radius: the 0.46 m default radius plus 0.01 m padding
    assert footprint.shape == (16, 2)
    assert abs(footprint[0, 0] - 0.47) <= 0.0001
    assert abs(footprint[0, 1] - 0.0) <= 0.0001


# --------------------------------------------------------------------------
# parameters


def test_make_footprint_from_params_precedence():
    # a footprint string beats a robot_radius
    host = InMemoryHost("/node", params={"node": {"footprint": "[[1, 0], [0, 1], [-1, 0]]", "robot_radius": 2.0}})
    assert fp.make_footprint_from_params(host).tolist() == [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
    # "" and "[]" do not count as footprints
    for empty in ("", "[]"):
        host = InMemoryHost("/node", params={"node": {"footprint": empty, "robot_radius": 2.0}})
        assert fp.make_footprint_from_params(host).shape == (16, 2)
    # a radius that is not a number falls back to 1.234
    host = InMemoryHost("/node", params={"robot_radius": "big"})
    points = fp.make_footprint_from_params(host)
    assert points[0, 0] == 1.234
    assert host.get_param("/node/robot_radius") == 1.234
    # an empty list is a list: too short, so it raises
    host = InMemoryHost("/node", params={"node": {"footprint": []}})
    with pytest.raises(ValueError):
        fp.make_footprint_from_params(host)


def test_make_footprint_from_params_bad_string():
    # a bad string is logged, then robot_radius is used
    host = InMemoryHost("/node", params={"node": {"footprint": "[[1, 0], [0, 1]]", "robot_radius": 0.5}})
    points = fp.make_footprint_from_params(host)
    assert points.shape == (16, 2) and points[0, 0] == 0.5
    assert host.messages("error") == [
        "You must specify at least three points for the robot footprint, reverting to previous footprint."]
    # with no robot_radius either, the points accepted before the bad one are returned, as in the C++
    host = InMemoryHost("/node", params={"node": {"footprint": "[[1, 0], [0, 1], [5], [2, 2]]"}})
    assert fp.make_footprint_from_params(host).tolist() == [[1.0, 0.0], [0.0, 1.0]]
    assert host.get_param("footprint") == "[[1, 0], [0, 1], [5], [2, 2]]"


def test_write_footprint_to_param_formats_like_ostream():
    host = InMemoryHost("/robot")
    text = fp.write_footprint_to_param(host, [[0.25, 0.2], [-0.25, 0.2]])
    assert text == "[[0.25,0.2],[-0.25,0.2]]"
    assert host.get_param("/robot/footprint") == "[[0.25,0.2],[-0.25,0.2]]"
    assert fp.footprint_to_string([[1.0 / 3.0, 1e-5], [123456789.0, -0.0], [f32(0.1), 2.0]]) == \
        "[[0.333333,1e-05],[1.23457e+08,-0],[0.1,2]]"
    assert fp.footprint_to_string(np.zeros((0, 2))) == "]"


def test_make_footprint_from_string_errors():
    logged = []
    log = lambda level, text: logged.append((level, text))  # noqa: E731
    assert fp.make_footprint_from_string("[[1, 2], [3, 4]", log=log) is None
    assert logged == [("error", "Error parsing footprint parameter: 'Unterminated vector string.'"),
                      ("error", "  Footprint string was '[[1, 2], [3, 4]'.")]
    logged.clear()
    assert fp.make_footprint_from_string("[[1, 2], [3, 4], [5, 6, 7]]", log=log) is None
    assert logged == [("error", "Points in the footprint specification must be pairs of numbers.  "
                                "Found a point with 3 numbers.")]
    assert fp.make_footprint_from_string("[[1, 2], [3, 4], [5, 6]]").dtype == np.float64


def test_make_footprint_from_xmlrpc():
    points = fp.make_footprint_from_xmlrpc([[1, 2], [3.5, 4], [5, -6]], "/f")
    assert points.tolist() == [[1.0, 2.0], [3.5, 4.0], [5.0, -6.0]]
    with pytest.raises(ValueError, match="with at least 3 points"):
        fp.make_footprint_from_xmlrpc([[1, 2], [3, 4]], "/f")
    with pytest.raises(ValueError, match="with at least 3 points"):
        fp.make_footprint_from_xmlrpc("[[1, 2], [3, 4], [5, 6]]", "/f")
    with pytest.raises(ValueError, match="but this spec is not of that form"):
        fp.make_footprint_from_xmlrpc([[1, 2], [3, 4], 5], "/f")
    logged = []
    with pytest.raises(ValueError, match="^Values in the footprint specification must be numbers$"):
        fp.make_footprint_from_xmlrpc([[1, 2], [3, "x"], [5, 6]], "/f", log=lambda l, t: logged.append((l, t)))
    assert logged == [("fatal", "Values in the footprint specification (param /f) must be numbers. Found value x.")]
    with pytest.raises(ValueError):
        fp.make_footprint_from_xmlrpc([[1, 2], [3, True], [5, 6]], "/f")


# --------------------------------------------------------------------------
# geometry


def test_distance_to_line():
    # foot of the perpendicular inside the segment
    assert fp.distance_to_line(0.5, 2.0, 0.0, 0.0, 1.0, 0.0) == 2.0
    # beyond either end: distance to that end
    assert fp.distance_to_line(-3.0, 4.0, 0.0, 0.0, 1.0, 0.0) == 5.0
    assert fp.distance_to_line(4.0, 4.0, 0.0, 0.0, 1.0, 0.0) == 5.0
    # a zero-length segment divides 0 by 0, like the C++
    assert math.isnan(fp.distance_to_line(1.0, 1.0, 2.0, 2.0, 2.0, 2.0))
    # diagonal segment, point at the origin
    assert fp.distance_to_line(0.0, 0.0, 1.0, -1.0, 1.0, 1.0) == 1.0
    # element-wise over arrays, each the libm hypot of the scalar formula
    rng = np.random.default_rng(4)
    px, py, x0, y0, x1, y1 = rng.normal(size=(6, 500)) * 100
    d = fp.distance_to_line(px, py, x0, y0, x1, y1)
    for k in range(500):
        c, e = x1[k] - x0[k], y1[k] - y0[k]
        t = ((px[k] - x0[k]) * c + (py[k] - y0[k]) * e) / (c * c + e * e)
        fx, fy = (x0[k], y0[k]) if t < 0 else (x1[k], y1[k]) if t > 1 else (x0[k] + t * c, y0[k] + t * e)
        assert d[k] == float(np.hypot(px[k] - fx, py[k] - fy))


def test_calculate_min_and_max_distances():
    # a 2 x 1 rectangle around the centre: nearest edge 0.5, farthest vertex hypot(1, 0.5)
    rectangle = [[1.0, 0.5], [-1.0, 0.5], [-1.0, -0.5], [1.0, -0.5]]
    assert fp.calculate_min_and_max_distances(rectangle) == (0.5, float(np.hypot(1.0, 0.5)))
    # the closing edge counts: only the last -> first edge passes near the centre
    triangle = [[-1.0, 0.1], [0.0, 3.0], [1.0, 0.1]]
    min_dist, max_dist = fp.calculate_min_and_max_distances(triangle)
    assert min_dist == pytest.approx(0.1, abs=1e-15)
    assert max_dist == 3.0
    # two points or fewer: the untouched initial values
    assert fp.calculate_min_and_max_distances([[1.0, 1.0], [2.0, 2.0]]) == (sys.float_info.max, 0.0)
    # a repeated vertex gives a NaN edge distance, which std::min/std::max skip
    repeated = [[1.0, 0.5], [1.0, 0.5], [-1.0, 0.5], [-1.0, -0.5], [1.0, -0.5]]
    assert fp.calculate_min_and_max_distances(repeated) == (0.5, float(np.hypot(1.0, 0.5)))


def test_pad_footprint_uses_sign0():
    footprint = np.array([[1.0, 0.0], [-2.0, 3.0], [0.0, -1.0]])
    padded = fp.pad_footprint(footprint, 0.25)
    assert padded.tolist() == [[1.25, 0.0], [-2.25, 3.25], [0.0, -1.25]]
    # sign0: a negative zero is zero and stays where it is
    assert fp.pad_footprint(np.array([[-0.0, 1.0], [2.0, -0.0], [-1.0, -1.0]]), 0.5).tolist() == [
        [0.0, 1.5], [2.5, 0.0], [-1.5, -1.5]]
    # the input is left as it was
    assert footprint.tolist() == [[1.0, 0.0], [-2.0, 3.0], [0.0, -1.0]]


def test_make_footprint_from_radius():
    points = fp.make_footprint_from_radius(0.5)
    assert points.shape == (16, 2) and points.dtype == np.float64
    for i in range(16):
        angle = i * 2 * math.pi / 16
        assert points[i, 0] == math.cos(angle) * 0.5
        assert points[i, 1] == math.sin(angle) * 0.5
    assert points[0].tolist() == [0.5, 0.0]


def test_transform_footprint():
    footprint = np.array([[1.0, 0.5], [-1.0, 0.5], [-1.0, -0.5]])
    out = fp.transform_footprint(2.0, -1.0, math.pi / 2, footprint)
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    for (x, y), (ox, oy) in zip(footprint, out):
        assert ox == 2.0 + (x * c - y * s)
        assert oy == -1.0 + (x * s + y * c)
    assert np.allclose(out, [[1.5, 0.0], [1.5, -2.0], [2.5, -2.0]])
    stamped = fp.transform_footprint_polygon(2.0, -1.0, math.pi / 2, footprint)
    # Point32 precision, and not closed
    assert stamped.dtype == np.float32 and stamped.shape == (3, 2)
    assert np.array_equal(stamped, out.astype(np.float32))


def test_point_and_polygon_conversions():
    assert fp.to_point32((0.1, 0.2)) == (f32(0.1), f32(0.2), 0.0)
    assert fp.to_point((1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)

    class Point:
        def __init__(self, x, y, z=0.0):
            self.x, self.y, self.z = x, y, z

    class Polygon:
        points = [Point(f32(0.1), 1.0), Point(2.0, 3.0)]

    assert fp.to_point32(Point(0.3, 0.0, 1.0)) == (f32(0.3), 0.0, 1.0)
    assert fp.to_polygon([[0.1, 1.0], [2.0, 3.0]]) == [(f32(0.1), 1.0, 0.0), (2.0, 3.0, 0.0)]
    assert fp.to_point_vector(Polygon()).tolist() == [[f32(0.1), 1.0], [2.0, 3.0]]
    assert fp.to_point_vector([(1.0, 2.0, 5.0)]).tolist() == [[1.0, 2.0]]


def test_place_footprint_is_bit_identical_to_the_reference_formula_and_bounds_it():
    rng = np.random.default_rng(3)
    for n in (1, 3, 4, 16, 40):
        points = rng.uniform(-1.0, 1.0, size=(n, 2))
        x, y, theta = rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0), rng.uniform(-4.0, 4.0)
        c, s = math.cos(theta), math.sin(theta)
        expected = np.column_stack([x + (points[:, 0] * c - points[:, 1] * s),
                                    y + (points[:, 0] * s + points[:, 1] * c)])
        placed, low_x, low_y, high_x, high_y = fp.place_footprint(x, y, theta, points)
        assert placed.dtype == np.float64 and np.array_equal(placed, expected)
        assert (low_x, low_y, high_x, high_y) == (expected[:, 0].min(), expected[:, 1].min(),
                                                  expected[:, 0].max(), expected[:, 1].max())
        assert np.array_equal(fp.transform_footprint(x, y, theta, points.tolist()), expected)
        xyz32 = fp.transform_footprint_xyz32(x, y, theta, points)
        assert xyz32.dtype == np.float32 and xyz32.shape == (n, 3)
        assert np.array_equal(xyz32[:, :2], expected.astype(np.float32)) and not xyz32[:, 2].any()
        assert np.array_equal(fp.transform_footprint_polygon(x, y, theta, points), expected.astype(np.float32))
    empty, *bounds = fp.place_footprint(1.0, 2.0, 0.3, np.zeros((0, 2)))
    assert empty.shape == (0, 2) and bounds == [math.inf, math.inf, -math.inf, -math.inf]
