"""RangeSensorLayer against range_sensor_layer 0.5.0's range_sensor_layer.cpp: parameters, the
input sensor types, clear_on_max_reading, bounds, the cost rule, no_readings_timeout and
is_current, reset, decay, and bad input (NaN, out of range, unknown frame)."""

import math
import os
from types import SimpleNamespace as NS

import numpy as np
import pytest

from costmap_2d_py.cost_values import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.layers.range_sensor_layer import DBL_MAX, DBL_MIN, RangeSensorLayer

from costmap_test_helpers import TestNode

NODE = "range_tests"
LAYER = "sonar"
RES = 0.05
SIZE = 80  # 4 m x 4 m, origin (0, 0)
FOV = np.float32(0.5)
MIN_RANGE = np.float32(0.02)
MAX_RANGE = np.float32(3.0)


def make_layer(params=None, track_unknown=True, sensor_xy_yaw=(0.5, 2.0, 0.0), now=100.0):
    node = TestNode(NODE)
    node.root.set_time(now)
    for key, value in (params or {}).items():
        node.set_param("/%s/%s/%s" % (NODE, LAYER, key), value)
    x, y, yaw = sensor_xy_yaw
    node.root.transforms.set("map", "sonar_link", (x, y, 0.2), yaw=yaw)
    layers = LayeredCostmap("map", False, track_unknown)
    layers.resize_map(SIZE, SIZE, RES, 0.0, 0.0)
    layer = RangeSensorLayer()
    layers.add_plugin(layer)
    layer.initialize(layers, "costmap/" + LAYER, node.layer_host(LAYER), node.root)
    return node, layers, layer


def range_msg(range_m, frame="sonar_link", stamp=100.0, min_range=MIN_RANGE, max_range=MAX_RANGE, fov=FOV):
    return NS(header=NS(frame_id=frame, stamp=stamp, seq=0), radiation_type=0, field_of_view=float(fov),
              min_range=float(min_range), max_range=float(max_range), range=float(range_m))


EMPTY = (1e30, 1e30, -1e30, -1e30)  # LayeredCostmap's starting bounds


def messages(node, level):
    return [text for lvl, text in node.root.logs if lvl == level]


# -- start-up ------------------------------------------------------------------------------
def test_defaults_and_start_up_logs():
    node, layers, layer = make_layer()
    assert layer.topics == ["/sonar"]
    assert layer.input_sensor_type == "ALL"
    assert (layer.phi_v, layer.inflate_cone, layer.no_readings_timeout) == (1.2, 1.0, 0.0)
    assert (layer.clear_threshold, layer.mark_threshold, layer.clear_on_max_reading) == (0.2, 0.8, False)
    assert (layer.use_decay, layer.pixel_decay, layer.transform_tolerance) == (False, 10.0, 0.3)
    assert layer.enabled
    # the start-up reconfigure turns enabled from false to true: not current until a cost pass
    assert layer.current is False
    assert layer.default_value == 127
    assert np.all(layer.costmap == 127) and layer.costmap.shape == (SIZE, SIZE)
    assert layer.global_frame == "map"
    info = messages(node, "info")
    assert "costmap/sonar: ALL as input_sensor_type given" in info
    assert "RangeSensorLayer: subscribed to topic /sonar" in info


@pytest.mark.parametrize("ns, topics, expected", [
    ("/sonar", ["front", "rear"], ["/sonar/front", "/sonar/rear"]),
    ("/sonar/", ["front"], ["/sonar/front"]),
    ("", ["/a", "b"], ["/a", "/%s/%s/b" % (NODE, LAYER)]),
    ("ring", ["left"], ["/%s/%s/ring/left" % (NODE, LAYER)]),  # relative to the layer's namespace
])
def test_topic_names(ns, topics, expected):
    node, _, layer = make_layer({"ns": ns, "topics": topics})
    assert layer.topics == expected
    for topic in expected:
        assert "RangeSensorLayer: subscribed to topic %s" % topic in messages(node, "info")


def test_topic_list_errors():
    node, layers, layer = make_layer({"topics": ["front", 7, "rear"], "ns": "/s"})
    assert layer.topics == ["/s/front", "/s/rear"]
    assert "Invalid topic names list: element 1 is not a string, so it will be ignored" in messages(node, "warn")

    node, _, layer = make_layer({"topics": []})
    assert layer.topics == []
    assert "Empty topic names list: range sensor layer will have no effect on costmap" in messages(node, "warn")
    assert layer.enabled

    node, layers, layer = make_layer({"topics": "/sonar"})
    assert "Invalid topic names list: it must be a non-empty list of strings" in messages(node, "error")
    # the reference returns before its reconfigure server exists: the layer stays disabled
    assert layer.topics == [] and not layer.enabled
    layer.reconfigure({"enabled": True})
    assert not layer.enabled
    assert layers.update_map(0, 0, 0) is None and np.all(layers.get_costmap().costmap == NO_INFORMATION)


@pytest.mark.parametrize("name, kind", [("variable", "VARIABLE"), ("Fixed", "FIXED"), ("all", "ALL")])
def test_input_sensor_type_is_case_insensitive(name, kind):
    node, _, layer = make_layer({"input_sensor_type": name})
    assert layer.input_sensor_type == kind
    assert "costmap/sonar: %s as input_sensor_type given" % kind in messages(node, "info")


def test_invalid_input_sensor_type_is_an_error_and_works_as_all():
    node, _, layer = make_layer({"input_sensor_type": "sonar"})
    assert "costmap/sonar: Invalid input sensor type: SONAR" in messages(node, "error")
    assert layer.input_sensor_type == "ALL"


def test_reconfigure_parameters_and_limits():
    node, _, layer = make_layer({"phi": 2, "inflate_cone": 1.5, "no_readings_timeout": -2.0,
                                 "clear_threshold": -0.5, "mark_threshold": 7.0, "clear_on_max_reading": True,
                                 "transform_tolerance_": 0.1, "pixel_decay": 3, "use_decay": True})
    assert layer.phi_v == 2.0 and isinstance(layer.phi_v, float)
    assert (layer.inflate_cone, layer.no_readings_timeout) == (1.0, 0.0)
    assert (layer.clear_threshold, layer.mark_threshold) == (0.0, 1.0)
    assert layer.clear_on_max_reading is True
    assert (layer.transform_tolerance, layer.pixel_decay, layer.use_decay) == (0.1, 3.0, True)
    layer.current = True
    layer.reconfigure({"phi": 0.5, "enabled": True})
    assert layer.phi_v == 0.5 and layer.current is True  # enabled unchanged: still current
    layer.reconfigure({"enabled": False})
    assert not layer.enabled and layer.current is False


# -- bounds --------------------------------------------------------------------------------
def cone_bounds(x, y, yaw, r, fov=FOV):
    half = float(fov / np.float32(2))
    xs = [x, x + math.cos(yaw) * r]
    ys = [y, y + math.sin(yaw) * r]
    for side in (-half, half):
        xs.append(x + math.cos(yaw + side) * r * 1.2)
        ys.append(y + math.sin(yaw + side) * r * 1.2)
    return min(xs), min(ys), max(xs), max(ys)


def test_bounds_first_pass_whole_map_then_dbl_min():
    node, layers, layer = make_layer()
    assert layer.update_bounds(0, 0, 0, *EMPTY) == (-DBL_MAX, -DBL_MAX, DBL_MAX, DBL_MAX)
    # 0.5.0 restarts max at numeric_limits<double>::min(), the smallest positive double
    assert layer.update_bounds(0, 0, 0, *EMPTY) == (1e30, 1e30, DBL_MIN, DBL_MIN)
    assert DBL_MIN == 2.2250738585072014e-308


def test_bounds_of_a_reading():
    node, layers, layer = make_layer(sensor_xy_yaw=(0.5, 2.0, 0.3))
    layer.update_bounds(0, 0, 0, *EMPTY)
    node.root.publish("/sonar", range_msg(1.5))
    assert layer.buffered_readings == 0  # buffered, not applied, until the bounds pass
    bounds = layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 1
    x, y = 0.5, 2.0
    # the transform puts the reading's point at (x + cos(yaw) r, y + sin(yaw) r) within rounding
    want = cone_bounds(x, y, 0.3, float(np.float32(1.5)))
    assert bounds == pytest.approx(want, abs=1e-12)


def test_bounds_below_zero_still_reach_dbl_min():
    # a reading whose cone lies at negative x and y on a map reaching there
    node = TestNode(NODE)
    node.root.transforms.set("map", "sonar_link", (-1.0, -1.0, 0.0), yaw=math.pi * 1.25)
    layers = LayeredCostmap("map", False, True)
    layers.resize_map(SIZE, SIZE, RES, -4.0, -4.0)
    layer = RangeSensorLayer()
    layers.add_plugin(layer)
    layer.initialize(layers, "costmap/" + LAYER, node.layer_host(LAYER), node.root)
    layer.update_bounds(0, 0, 0, *EMPTY)
    node.root.publish("/sonar", range_msg(1.0))
    min_x, min_y, max_x, max_y = layer.update_bounds(0, 0, 0, *EMPTY)
    assert (max_x, max_y) == (DBL_MIN, DBL_MIN)
    assert min_x == pytest.approx(cone_bounds(-1.0, -1.0, math.pi * 1.25, 1.0)[0], abs=1e-12)


# -- processing and the cost pass -----------------------------------------------------------
def cycle(layers):
    layers.update_map(0.0, 0.0, 0.0)
    return layers.get_costmap().costmap


def test_repeated_readings_mark_and_clear_the_master():
    node, layers, layer = make_layer()
    cycle(layers)
    assert layer.current is True  # the cost pass made it current
    for _ in range(6):
        node.root.publish("/sonar", range_msg(1.0))
        master = cycle(layers)
    hit = (int(2.0 / RES), int((0.5 + float(np.float32(1.0))) / RES))  # (row, column) of the target
    assert layer.costmap[hit] > 203 and master[hit] == LETHAL_OBSTACLE
    free_cell = (int(2.0 / RES), int(1.0 / RES))
    assert layer.costmap[free_cell] < 50 and master[free_cell] == FREE_SPACE
    # probabilities between the thresholds leave the master's unknown alone
    between = (layer.costmap >= 50) & (layer.costmap <= 203)
    assert np.all(master[between] == NO_INFORMATION)
    assert np.count_nonzero(master == LETHAL_OBSTACLE) == np.count_nonzero(layer.costmap > 203)


def test_cost_pass_never_lowers_a_master_cost():
    node, layers, layer = make_layer()
    layer.costmap[:] = 10  # free probability everywhere
    master = layers.get_costmap()
    master.costmap[:] = 77
    layer.update_costs(master, 0, 0, SIZE, SIZE)
    assert np.all(master.costmap == 77)
    master.costmap[:] = NO_INFORMATION
    layer.update_costs(master, 0, 0, 10, 5)
    assert np.all(master.costmap[:5, :10] == FREE_SPACE) and np.all(master.costmap[5:, :] == NO_INFORMATION)


def test_variable_readings_outside_the_range_are_ignored():
    node, layers, layer = make_layer({"input_sensor_type": "VARIABLE"})
    cycle(layers)
    for value in (0.01, 3.5, float("inf"), float("-inf")):
        node.root.publish("/sonar", range_msg(value))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0 and np.all(layer.costmap == 127)
    warn = messages(node, "warn")
    low = "topic /sonar: range = %r" % float(np.float32(0.01))  # the message's float32
    assert any(low in t and "outside [min_range, max_range]" in t for t in warn)
    assert any("topic /sonar: range = inf: no echo" in t for t in messages(node, "info"))


def test_fixed_sensor():
    node, layers, layer = make_layer({"input_sensor_type": "FIXED"})
    cycle(layers)
    node.root.publish("/sonar", range_msg(0.4, min_range=0.5, max_range=0.5))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0 and np.all(layer.costmap == 127)
    assert ("Fixed distance ranger (min_range == max_range) in frame sonar_link sent invalid value. Only -Inf "
            "(== object detected) and Inf (== no object detected) are valid.") in messages(node, "error")
    assert any("topic /sonar: range = %r" % float(np.float32(0.4)) in t for t in messages(node, "warn"))

    node.root.publish("/sonar", range_msg(float("inf"), min_range=0.5, max_range=0.5))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0  # +inf without clear_on_max_reading: nothing

    node.root.publish("/sonar", range_msg(float("-inf"), min_range=0.5, max_range=0.5))
    bounds = layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 1
    # an object at min_range: the target cell at 0.5 m
    assert layer.costmap[int(2.0 / RES), int(1.0 / RES)] > 127
    assert bounds == pytest.approx(cone_bounds(0.5, 2.0, 0.0, 0.5), abs=1e-12)


def test_all_chooses_fixed_or_variable_per_message():
    node, layers, layer = make_layer({"input_sensor_type": "ALL"})
    cycle(layers)
    node.root.publish("/sonar", range_msg(float("-inf"), min_range=0.5, max_range=0.5))  # fixed: processed
    node.root.publish("/sonar", range_msg(float("-inf")))  # variable: below min_range, ignored
    node.root.publish("/sonar", range_msg(1.0))  # variable: processed
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 2

    node, layers, layer = make_layer({"input_sensor_type": "VARIABLE"})
    cycle(layers)
    node.root.publish("/sonar", range_msg(float("-inf"), min_range=0.5, max_range=0.5))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0


def test_clear_on_max_reading():
    row = int(2.0 / RES)
    for flag in (False, True):
        node, layers, layer = make_layer({"clear_on_max_reading": flag})
        cycle(layers)
        node.root.publish("/sonar", range_msg(MAX_RANGE))
        layer.update_bounds(0, 0, 0, *EMPTY)
        assert layer.buffered_readings == 1
        target_col = int((0.5 + 3.0) / RES)
        if flag:
            # sensor value 0 in the whole box: every cell there becomes free, the target too
            assert layer.costmap[row, target_col] == 0 and layer.costmap[row, 20] == 0
        else:
            assert layer.costmap[row, target_col] > 127 and 0 < layer.costmap[row, 20] < 127

    node, layers, layer = make_layer({"clear_on_max_reading": True, "input_sensor_type": "FIXED"})
    cycle(layers)
    node.root.publish("/sonar", range_msg(float("inf"), min_range=0.5, max_range=0.5))
    bounds = layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 1
    assert layer.costmap[row, int(1.0 / RES)] == 0  # cleared out to min_range's cone
    assert bounds == pytest.approx(cone_bounds(0.5, 2.0, 0.0, 0.5), abs=1e-12)


# -- no_readings_timeout and is_current -------------------------------------------------------
def test_no_readings_timeout():
    node, layers, layer = make_layer({"no_readings_timeout": 1.0}, now=100.0)
    node.root.set_time(100.5)
    cycle(layers)
    assert layer.is_current()
    node.root.set_time(101.2)
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.is_current() is False
    assert messages(node, "warn") == [
        "No range readings received for 1.20 seconds, while expected at least every 1.00 seconds."]
    layer.update_costs(layers.get_costmap(), 0, 0, SIZE, SIZE)
    assert layer.is_current()  # every cost pass makes it current again

    node.root.publish("/sonar", range_msg(1.0, stamp=101.2))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.is_current()  # a reading this pass: no check
    assert layer.last_reading_time_ns == 101200000000
    node.root.set_time(102.0)
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.is_current()  # buffered_readings is only reset by the cost pass
    layer.update_costs(layers.get_costmap(), 0, 0, SIZE, SIZE)
    node.root.set_time(102.3)
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.is_current() is False  # 1.1 s since the reading


def test_no_timeout_when_zero():
    node, layers, layer = make_layer(now=100.0)
    cycle(layers)
    node.root.set_time(1000.0)
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.is_current() and messages(node, "warn") == []


# -- bad input -------------------------------------------------------------------------------
def test_nan_reading():
    node, layers, layer = make_layer()
    cycle(layers)
    before = layer.costmap.copy()
    node.root.publish("/sonar", range_msg(1.0))
    node.root.publish("/sonar", range_msg(float("nan")))
    bounds = layer.update_bounds(0, 0, 0, *EMPTY)
    # processed as the reference does: counted, no cell changed by the NaN reading, and the
    # bounds gathered before it became NaN, which std::min / std::max then leave out
    assert layer.buffered_readings == 2
    assert bounds == EMPTY
    assert np.count_nonzero(layer.costmap != before) > 0  # the first reading's cells stay changed
    warn = messages(node, "warn")
    assert any(t.startswith("RangeSensorLayer costmap/sonar: topic /sonar: range = nan: ") for t in warn)


def test_unknown_frame_is_dropped_with_a_line_naming_the_topic():
    node, layers, layer = make_layer()
    cycle(layers)
    node.root.publish("/sonar", range_msg(1.0, frame="nowhere", stamp=100.25))
    node.root.publish("/sonar", range_msg(1.0, frame="nowhere", stamp=100.25))
    bounds = layer.update_bounds(0, 0, 0, *EMPTY)
    assert bounds == (1e30, 1e30, DBL_MIN, DBL_MIN)
    assert layer.buffered_readings == 0 and np.all(layer.costmap == 127)
    assert messages(node, "error") == ["Range sensor layer can't transform from map to nowhere at 100.250000"]
    ours = [t for t in messages(node, "warn") if "topic /sonar: header.frame_id = 'nowhere'" in t]
    assert len(ours) == 1  # throttled


def test_malformed_message_is_dropped():
    node, layers, layer = make_layer()
    node.root.publish("/sonar", NS(header=NS(frame_id="sonar_link", stamp=1.0), field_of_view=0.5, min_range=0.1,
                                   max_range=2.0))
    node.root.publish("/sonar", NS(header=NS(frame_id="sonar_link", stamp=1.0), field_of_view="wide",
                                   min_range=0.1, max_range=2.0, range=1.0))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0
    warn = messages(node, "warn")
    assert any("topic /sonar: range = missing" in t for t in warn)
    assert any("topic /sonar: field_of_view = 'wide'" in t for t in warn)


# -- life cycle -------------------------------------------------------------------------------
def test_reset_and_deactivate():
    node, layers, layer = make_layer()
    cycle(layers)
    node.root.publish("/sonar", range_msg(1.0))
    cycle(layers)
    assert np.any(layer.costmap != 127)
    node.root.publish("/sonar", range_msg(1.0))
    layer.current = False
    layer.reset()
    assert np.all(layer.costmap == 127) and layer.current
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0  # the waiting reading was forgotten
    node.root.publish("/sonar", range_msg(1.0))
    layer.deactivate()
    layer.activate()
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert layer.buffered_readings == 0


def test_disabled_layer_keeps_readings_for_later():
    node, layers, layer = make_layer()
    cycle(layers)
    layer.reconfigure({"enabled": False})
    node.root.publish("/sonar", range_msg(1.0))
    master = cycle(layers)
    assert np.all(layer.costmap == 127) and np.all(master == NO_INFORMATION)
    layer.reconfigure({"enabled": True})
    cycle(layers)
    assert layer.buffered_readings == 0 and np.any(layer.costmap != 127)


def test_decay_frees_old_marks():
    node, layers, layer = make_layer({"use_decay": True, "pixel_decay": 1.0}, now=100.0)
    cycle(layers)
    for _ in range(6):
        node.root.publish("/sonar", range_msg(1.0))
    layer.update_bounds(0, 0, 0, *EMPTY)
    hot = layer.costmap > 203
    marked = int(np.count_nonzero(hot))
    assert marked > 0 and np.count_nonzero(~np.isnan(layer.marked_time)) == marked
    # a later reading elsewhere: the marks older than pixel_decay become free
    node.root.transforms.set("map", "sonar_link", (0.5, 0.5, 0.2), yaw=0.0)
    node.root.set_time(101.5)
    node.root.publish("/sonar", range_msg(0.5))  # marks are stamped with the previous reading's time
    node.root.set_time(103.0)
    node.root.publish("/sonar", range_msg(0.5))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert np.all(layer.costmap[hot] == FREE_SPACE)
    assert np.count_nonzero(~np.isnan(layer.marked_time)) == np.count_nonzero(layer.costmap > 203)


def test_rolling_window_moves_the_layer_grid():
    node = TestNode(NODE)
    node.root.transforms.set("map", "sonar_link", (0.5, 2.0, 0.2), yaw=0.0)
    layers = LayeredCostmap("map", True, True)
    layers.resize_map(SIZE, SIZE, RES, 0.0, 0.0)
    layer = RangeSensorLayer()
    layers.add_plugin(layer)
    layer.initialize(layers, "costmap/" + LAYER, node.layer_host(LAYER), node.root)
    half_x, half_y = layer.get_size_in_meters_x() / 2, layer.get_size_in_meters_y() / 2
    robot_x = half_x + 1.0
    layer.update_bounds(robot_x, half_y, 0.0, *EMPTY)
    shift = int((robot_x - half_x) / RES)  # whole cells, truncated
    assert shift in (19, 20)
    assert layer.origin_x == shift * RES and layer.origin_y == 0.0
    assert np.all(layer.costmap[:, -shift:] == 127)  # uncovered cells take the default 0.5


# -- RangeSensorLayer.cfg ---------------------------------------------------------------------------
# range_sensor_layer 0.5.0's cfg/RangeSensorLayer.cfg: name, type, default, min, max
REFERENCE_CFG = (
    ("enabled", "bool", True, False, True),
    ("phi", "double", 1.2, -math.inf, math.inf),
    ("inflate_cone", "double", 1.0, 0.0, 1.0),
    ("no_readings_timeout", "double", 0.0, 0.0, math.inf),
    ("clear_threshold", "double", 0.2, 0.0, 1.0),
    ("mark_threshold", "double", 0.8, 0.0, 1.0),
    ("clear_on_max_reading", "bool", False, False, True),
)


def cfg_file_fields(path):
    """The gen.add(...) calls of a dynamic_reconfigure .cfg file, read with ast (nothing is run):
    (name, type, default, min, max), with the generator's unbounded limits filled in."""
    import ast

    kinds = {"bool_t": "bool", "double_t": "double", "int_t": "int", "str_t": "str"}
    unbounded = {"bool": (False, True), "double": (-math.inf, math.inf)}
    def constant(node):
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -constant(node.operand)
        assert isinstance(node, ast.Constant), ast.dump(node)
        return node.value

    fields = []
    for node in ast.walk(ast.parse(open(path).read())):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "add":
            args = node.args
            kind = kinds[args[1].id]
            values = [constant(a) for a in args[4:7]]
            default = values[0]
            low = values[1] if len(values) > 1 else unbounded[kind][0]
            high = values[2] if len(values) > 2 else unbounded[kind][1]
            fields.append((constant(args[0]), kind, default, low, high))
    return tuple(fields)


def test_cfg_file_is_the_references():
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert cfg_file_fields(os.path.join(repo, "cfg", "RangeSensorLayer.cfg")) == REFERENCE_CFG
    from costmap_2d_py.ros import reconfigure

    assert reconfigure.layer_config_name(RangeSensorLayer()) == "RangeSensorLayer"


def test_layer_fields_are_the_cfgs():
    from costmap_2d_py.layers.range_sensor_layer import CONFIG_FIELDS

    bounded = {"bool": (False, True), "double": (-math.inf, math.inf)}
    ours = tuple((name, kind, default, bounded[kind][0] if low is None else low,
                  bounded[kind][1] if high is None else high) for name, kind, default, low, high in CONFIG_FIELDS)
    assert ours == REFERENCE_CFG
    node, _, layer = make_layer()
    assert layer.read_reconfigure_params() == {f[0]: f[2] for f in REFERENCE_CFG}


# -- locks ---------------------------------------------------------------------------------------------
def test_reconfigure_waits_for_the_update_cycle():
    """A reconfigure takes the master grid's mutex (held by LayeredCostmap.update_map for both
    passes), so a new threshold cannot land between the bounds and the cost pass."""
    import threading

    node, layers, layer = make_layer()
    started, done = threading.Event(), threading.Event()

    def request():
        started.set()
        layer.reconfigure({"mark_threshold": 0.5})
        done.set()

    with layers.get_costmap().get_mutex():  # as during update_map
        worker = threading.Thread(target=request)
        worker.start()
        started.wait()
        assert not done.wait(0.2)
        assert layer.mark_threshold == 0.8
    worker.join()
    assert done.is_set() and layer.mark_threshold == 0.5


def test_readings_arriving_during_a_bounds_pass_wait_for_the_next():
    node, layers, layer = make_layer()
    cycle(layers)
    seen = []
    original = layer.process_variable_range_msg

    def processing(topic, reading):
        # a message that arrives while the buffer is being applied
        if not seen:
            node.root.publish("/sonar", range_msg(1.0))
        seen.append(reading)
        original(topic, reading)

    layer._process = processing
    node.root.publish("/sonar", range_msg(1.0))
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert len(seen) == 1 and layer.buffered_readings == 1
    layer.update_bounds(0, 0, 0, *EMPTY)
    assert len(seen) == 2 and layer.buffered_readings == 2


def test_start_up_compiles_what_the_readings_use(monkeypatch):
    """warm_up_kernels (run by on_initialize) passes the argument types (as numba types them)
    that the layer's own calls pass, so a reading, the cost pass and decay need no new
    compilation after start-up."""
    import numba

    from costmap_2d_py.kernels import range_sensor as kernels
    from costmap_2d_py.layers import range_sensor_layer

    calls = {}

    def recording(name):
        original = getattr(kernels, name)

        def call(*args):
            calls.setdefault(name, []).append(tuple(numba.typeof(a) for a in args))
            return original(*args)
        return call

    for name in ("update_cone", "update_costs_thresholded", "remove_outdated"):
        monkeypatch.setattr(kernels, name, recording(name))
    range_sensor_layer.warm_up_kernels()
    warm = {name: set(types) for name, types in calls.items()}
    assert set(warm) == {"update_cone", "update_costs_thresholded", "remove_outdated"}
    calls.clear()
    node, layers, layer = make_layer({"use_decay": True, "clear_on_max_reading": True})
    calls.clear()  # leave out on_initialize's own warm-up
    cycle(layers)
    node.root.publish("/sonar", range_msg(1.0))
    node.root.publish("/sonar", range_msg(MAX_RANGE))  # a clearing reading
    cycle(layers)
    assert layer.buffered_readings == 0 and np.any(layer.costmap != 127)
    assert set(calls) == set(warm)
    for name, types in calls.items():
        assert set(types) <= warm[name], name
