"""StaticLayer: value interpretation, map and update handling, both update passes.

The reference's static_tests.cpp is commented out; these tests follow
costmap_2d/plugins/static_layer.cpp (noetic) rule by rule.
"""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from costmap_2d_py.host import InMemoryHost, StaticTransforms
from costmap_2d_py.layer import CostmapLayer
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.layers.static_layer import StaticLayer, interpretation_table

PRIVATE = "/costmap_node/costmap/static_layer"


# -- helpers -----------------------------------------------------------------------
def make_map(width, height, data, resolution=0.05, origin=(0.0, 0.0), frame="map"):
    return NS(
        header=NS(frame_id=frame, stamp=0.0, seq=0),
        info=NS(
            width=width,
            height=height,
            resolution=resolution,
            origin=NS(position=NS(x=origin[0], y=origin[1], z=0.0), orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0)),
        ),
        data=data,
    )


def make_update(x, y, width, height, data):
    return NS(header=NS(frame_id="map", stamp=0.0), x=x, y=y, width=width, height=height, data=data)


def make_layer(params=None, rolling=False, track_unknown=True, global_frame="map", node=None, transforms=None):
    """A StaticLayer in a LayeredCostmap, on an in-memory host rooted at '/'."""
    if node is None:
        node = InMemoryHost("/", transforms=transforms)
    for key, value in (params or {}).items():
        node.set_param(PRIVATE + "/" + key, value)
    layered = LayeredCostmap(global_frame, rolling, track_unknown)
    layer = StaticLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/static_layer", node.child(PRIVATE), node)
    return node, layered, layer


def infos(node):
    return node.messages("info")


def errors(node):
    return node.messages("error")


def costs_for(values, **params):
    """Publish a 1-row map holding `values`; return the layer's costs."""
    node, _, layer = make_layer(params)
    node.publish("/map", make_map(len(values), 1, list(values)))
    return layer.costmap[0].tolist()


# -- interpretValue ------------------------------------------------------------------
RAW = [0, 1, 50, 98, 99, 100, 101, 127, -128, -100, -2, -1]


def test_trinary_default_table():
    # 100 and every byte above it (101..127, and negatives read as 128..254)
    # are lethal; -1 (255) is the unknown value.
    assert costs_for(RAW) == [0, 0, 0, 0, 0, 254, 254, 254, 254, 254, 254, 255]


def test_untracked_unknown_becomes_free():
    assert costs_for(RAW, track_unknown_space=False) == [0, 0, 0, 0, 0, 254, 254, 254, 254, 254, 254, 0]


def test_scaled_costs_truncate_value_over_threshold_times_254():
    # 1/100*254 = 2.54 -> 2; 50 -> 127; 98 -> 248.92 -> 248; 99 -> 251.46 -> 251
    assert costs_for(RAW, trinary_costmap=False) == [0, 2, 127, 248, 251, 254, 254, 254, 254, 254, 254, 255]
    assert costs_for(RAW, trinary_costmap=False, track_unknown_space=False)[-1] == 0


def test_scaled_costs_with_a_lower_threshold():
    # threshold 70: 35 -> 127, 69 -> 250.37 -> 250, 70 lethal, 7 -> 25.4 -> 25
    assert costs_for([7, 35, 69, 70, 71, -1], trinary_costmap=False, lethal_cost_threshold=70) == [
        25, 127, 250, 254, 254, 255,
    ]


def test_lethal_threshold_is_clamped_to_0_100():
    # 150 -> 100: 99 is still free, 100 lethal.
    assert costs_for([99, 100, 127], lethal_cost_threshold=150) == [0, 254, 254]
    # -5 -> 0: every known byte is lethal, with no division by zero in scaled mode.
    assert costs_for([0, 1, 99, -1], lethal_cost_threshold=-5, trinary_costmap=False) == [254, 254, 254, 255]


def test_unknown_cost_value_is_an_unsigned_char():
    # The member is unsigned char: the int parameter -1 becomes 255, so it
    # matches the byte of an occupancy value -1; 255 is the same value.
    assert costs_for([-1, 0], unknown_cost_value=255) == [255, 0]
    # 0 as the unknown value: 0 becomes unknown and -1 (255 >= 100) lethal.
    assert costs_for([0, -1, 50], unknown_cost_value=0) == [255, 254, 0]
    # 356 wraps to 100: the unknown test comes before the lethal one.
    assert costs_for([100, -1], unknown_cost_value=356) == [255, 254]
    assert costs_for([100, -1], unknown_cost_value=356, track_unknown_space=False) == [0, 254]


def test_interpretation_table_covers_every_byte():
    table = interpretation_table(True, 255, 100, False)
    assert table.dtype == np.uint8 and table.shape == (256,)
    expected = [int(v / 100.0 * 254.0) for v in range(100)] + [254] * 155 + [255]
    assert table.tolist() == expected


def test_double_threshold_parameter_is_rounded_like_roscpp():
    # 69.5 -> fmod 0.5 is not < 0.5 -> ceil -> 70
    assert costs_for([69, 70], lethal_cost_threshold=69.5) == [0, 254]
    # a string is not an int: the default 100 is used
    assert costs_for([99, 100], lethal_cost_threshold="50") == [0, 254]


# -- map arrival ---------------------------------------------------------------------
def test_not_current_until_the_first_map_then_logs_like_the_reference():
    node, layered, layer = make_layer()
    assert infos(node) == ["Requesting the map..."]
    assert not layer.is_current()
    assert not layered.is_current()
    node.publish("/map", make_map(4, 3, [0] * 12, resolution=0.05, origin=(1.0, 2.0)))
    assert layer.is_current() and layered.is_current()
    assert infos(node) == [
        "Requesting the map...",
        "Resizing costmap to 4 X 3 at 0.050000 m/pix",
        "Received a 4 X 3 map at 0.050000 m/pix",
    ]
    assert node.messages("debug") == ["Received a 4 X 3 map at 0.050000 m/pix"]


def test_latched_map_arrives_during_initialize():
    node = InMemoryHost("/")
    pub = node.advertise("/map", "nav_msgs/OccupancyGrid", latch=True)
    pub.publish(make_map(2, 2, [0, 100, -1, 0]))
    node, layered, layer = make_layer(node=node)
    assert layer.is_current()
    assert layer.costmap.tolist() == [[0, 254], [255, 0]]


def test_map_resizes_the_master_when_not_rolling():
    node, layered, layer = make_layer()
    node.publish("/map", make_map(5, 3, [0] * 15, resolution=0.1, origin=(-1.5, 2.25), frame="world"))
    master = layered.get_costmap()
    assert (master.size_x, master.size_y, master.resolution, master.origin_x, master.origin_y) == (5, 3, 0.1, -1.5, 2.25)
    assert (layer.size_x, layer.size_y, layer.resolution, layer.origin_x, layer.origin_y) == (5, 3, 0.1, -1.5, 2.25)
    assert layered.is_size_locked()
    assert layer.map_frame == "world"
    assert (layer.changed_x, layer.changed_y, layer.changed_width, layer.changed_height) == (0, 0, 5, 3)
    assert layer.has_updated_data


def test_same_geometry_does_not_resize_and_a_new_origin_does_even_when_locked():
    node, layered, layer = make_layer()
    node.publish("/map", make_map(3, 2, [0] * 6, resolution=0.5))
    n = len(infos(node))
    node.publish("/map", make_map(3, 2, [100] * 6, resolution=0.5))
    assert infos(node)[n:] == []
    assert layer.costmap.tolist() == [[254] * 3] * 2
    # noetic tests only the geometry, not isSizeLocked(): a locked costmap is resized again.
    assert layered.is_size_locked()
    node.publish("/map", make_map(3, 2, [0] * 6, resolution=0.5, origin=(0.5, 0.0)))
    assert infos(node)[n:] == ["Resizing costmap to 3 X 2 at 0.500000 m/pix"]
    assert layered.get_costmap().origin_x == 0.5


def test_rolling_costmap_resizes_only_the_layer():
    node, layered, layer = make_layer(rolling=True)
    layered.resize_map(10, 10, 0.1, 0.0, 0.0)
    node.publish("/map", make_map(4, 2, [0] * 8, resolution=0.05, origin=(3.0, 4.0)))
    assert "Resizing static layer to 4 X 2 at 0.050000 m/pix" in infos(node)
    master = layered.get_costmap()
    assert (master.size_x, master.size_y, master.resolution) == (10, 10, 0.1)
    assert (layer.size_x, layer.size_y, layer.resolution, layer.origin_x, layer.origin_y) == (4, 2, 0.05, 3.0, 4.0)
    # a master resize leaves the rolling layer's own map alone
    layered.resize_map(20, 20, 0.1, 0.0, 0.0)
    assert (layer.size_x, layer.size_y) == (4, 2)


def test_map_data_as_numpy_or_bytes_gives_the_same_costs():
    raw = [0, 100, -1, 50, 127, -128]
    expected = [[0, 254, 255], [0, 254, 254]]
    for data in (raw, tuple(raw), np.array(raw, dtype=np.int8), np.array(raw, dtype=np.int8).tobytes()):
        node, _, layer = make_layer()
        node.publish("/map", make_map(3, 2, data))
        assert layer.costmap.tolist() == expected


def test_map_topic_resolves_in_the_node_namespace():
    node = InMemoryHost("/")
    robot = node.child("robot1")
    layered = LayeredCostmap("map", False, True)
    layer = StaticLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/static_layer", robot.child("costmap_node/costmap/static_layer"), robot)
    assert node.publish("/map", make_map(1, 1, [100])) == 0
    assert node.publish("/robot1/map", make_map(1, 1, [100])) == 1
    assert layer.map_topic == "/robot1/map"


def test_first_map_only_unsubscribes_after_the_first_map():
    node, layered, layer = make_layer({"first_map_only": True})
    node.publish("/map", make_map(2, 1, [0, 0]))
    assert "Shutting down the map subscriber. first_map_only flag is on" in infos(node)
    assert node.publish("/map", make_map(2, 1, [100, 100])) == 0
    assert layer.costmap.tolist() == [[0, 0]]
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    assert not layer.has_updated_data
    layer.reset()
    assert layer.has_updated_data
    assert node.publish("/map", make_map(2, 1, [100, 100])) == 0


def test_reset_reinitialises_without_resubscribing():
    node, layered, layer = make_layer()
    node.publish("/map", make_map(2, 1, [0, 0]))
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    n = len(infos(node))
    layer.reset()
    assert infos(node)[n:] == []  # no "Requesting the map..." again
    assert layer.has_updated_data and layer.is_current()
    assert node.publish("/map", make_map(2, 1, [100, 0])) == 1
    assert layer.costmap.tolist() == [[254, 0]]


def test_deactivate_unsubscribes_and_activate_keeps_the_old_topic_like_roscpp():
    # roscpp's Subscriber::getTopic() still names the topic after shutdown(),
    # so onInitialize (from activate) sees an unchanged topic and does not
    # subscribe again; the map held is kept and re-sent.
    node, layered, layer = make_layer()
    node.publish("/map", make_map(2, 1, [0, 100]))
    layer.deactivate()
    assert node.publish("/map", make_map(2, 1, [0, 0])) == 0
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    layer.activate()
    assert layer.has_updated_data
    assert node.publish("/map", make_map(2, 1, [0, 0])) == 0
    assert layer.costmap.tolist() == [[0, 254]]


def test_enabled_parameter_and_reconfigure():
    node, layered, layer = make_layer({"enabled": False})
    assert not layer.is_enabled()
    node.publish("/map", make_map(3, 2, [0] * 6))
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    layer.changed_x, layer.changed_width = 1, 1
    layer.reconfigure({"enabled": True})
    assert layer.is_enabled() and layer.has_updated_data
    assert (layer.changed_x, layer.changed_y, layer.changed_width, layer.changed_height) == (0, 0, 3, 2)
    layer.has_updated_data = False
    layer.reconfigure({"enabled": True})  # no change, no effect
    assert not layer.has_updated_data


# -- malformed maps --------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes, field_text",
    [
        ({"data": [0] * 5}, "len(data) is 5 (must be width*height = 6)"),
        ({"resolution": 0.0}, "info.resolution is 0.0"),
        ({"resolution": -0.05}, "info.resolution is -0.05"),
        ({"resolution": float("nan")}, "info.resolution is nan"),
        ({"origin": (float("nan"), 0.0)}, "info.origin.position.x is nan"),
        ({"data": [0, 0, 0, 0, 0, 300]}, "data is holding 300"),
    ],
)
def test_malformed_map_is_dropped_and_the_old_map_kept(changes, field_text):
    node, layered, layer = make_layer()
    node.publish("/map", make_map(2, 1, [100, -1], resolution=0.5))
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    kwargs = dict(width=3, height=2, data=[0] * 6, resolution=0.05, origin=(0.0, 0.0))
    kwargs.update(changes)
    node.publish("/map", make_map(**kwargs))
    assert len(errors(node)) == 1
    text = errors(node)[0]
    assert text.startswith("StaticLayer costmap/static_layer: dropping the map on /map: ")
    assert field_text in text
    assert text.endswith("; keeping the map it already has")
    assert layer.costmap.tolist() == [[254, 255]]
    assert (layered.get_costmap().size_x, layered.get_costmap().resolution) == (2, 0.5)
    assert not layer.has_updated_data


def test_map_above_the_cell_limit_is_dropped():
    node, layered, layer = make_layer({"max_map_cells": 10})
    node.publish("/map", make_map(4, 3, [0] * 12))
    assert errors(node) == [
        "StaticLayer costmap/static_layer: dropping the map on /map: info.width*info.height is 4*3=12 "
        "(above the limit of 10 cells (parameter max_map_cells)); keeping the map it already has"
    ]
    assert not layer.is_current()
    node.publish("/map", make_map(5, 2, [0] * 10))
    assert layer.is_current() and layer.size_x == 5


def test_bad_map_log_is_throttled_per_layer():
    node, _, layer = make_layer()
    node.publish("/map", make_map(2, 1, [0]))
    node.publish("/map", make_map(2, 1, [0]))
    assert len(errors(node)) == 1
    node.advance(1.0)
    node.publish("/map", make_map(2, 1, [0]))
    assert len(errors(node)) == 2


# -- updates ---------------------------------------------------------------------------
def test_update_rewrites_its_window_and_bounds():
    node, layered, layer = make_layer({"subscribe_to_updates": True}, track_unknown=True)
    node.publish("/map", make_map(4, 3, [0] * 12, resolution=0.5, origin=(1.0, -2.0)))
    assert infos(node)[-1] == "Subscribing to updates"
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    node.publish("/map_updates", make_update(1, 1, 2, 2, [100, -1, 50, 101]))
    assert layer.costmap.tolist() == [[0, 0, 0, 0], [0, 254, 255, 0], [0, 0, 254, 0]]
    assert layer.has_updated_data
    # mapToWorld(1, 1) and mapToWorld(1 + 2, 1 + 2): cell centres, the far one past the window
    bounds = layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    assert bounds == (1.0 + 1.5 * 0.5, -2.0 + 1.5 * 0.5, 1.0 + 3.5 * 0.5, -2.0 + 3.5 * 0.5)
    assert layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30) == (1e30, 1e30, -1e30, -1e30)


def test_updates_are_not_subscribed_by_default():
    node, _, layer = make_layer()
    node.publish("/map", make_map(2, 1, [0, 0]))
    assert node.publish("/map_updates", make_update(0, 0, 1, 1, [100])) == 0


@pytest.mark.parametrize(
    "update, field_text",
    [
        ((3, 0, 2, 1, [0, 0]), "x+width is 3+2=5 (must be at most the map width 4)"),
        ((0, 2, 1, 2, [0, 0]), "y+height is 2+2=4 (must be at most the map height 3)"),
        ((-1, 0, 1, 1, [0]), "x is -1 (must be a non-negative integer)"),
        ((0, 0, 2, 2, [0, 0, 0]), "len(data) is 3 (must be width*height = 4)"),
    ],
)
def test_out_of_map_update_is_refused(update, field_text):
    node, _, layer = make_layer({"subscribe_to_updates": True})
    node.publish("/map", make_map(4, 3, [0] * 12))
    layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    node.publish("/map_updates", make_update(*update))
    assert errors(node) == [
        "StaticLayer costmap/static_layer: dropping the update on /map_updates: %s; "
        "keeping the map it already has" % field_text
    ]
    assert layer.costmap.tolist() == [[0] * 4] * 3
    assert not layer.has_updated_data
    assert (layer.changed_x, layer.changed_y, layer.changed_width, layer.changed_height) == (0, 0, 4, 3)


# -- the two passes, not rolling ------------------------------------------------------
def test_update_map_copies_the_map_once():
    node, layered, layer = make_layer()
    node.publish("/map", make_map(3, 2, [0, 100, -1, 50, -1, 0], resolution=1.0))
    layered.update_map(0.0, 0.0, 0.0)
    assert layered.get_costmap().costmap.tolist() == [[0, 254, 255], [0, 255, 0]]
    assert layered.get_updated_bounds() == (0, 3, 0, 2)
    # bounds from mapToWorld(0, 0) and mapToWorld(3, 2)
    assert layered.get_bounds() == (0.5, 0.5, 3.5, 2.5)
    layered.update_map(0.0, 0.0, 0.0)
    assert layered.get_bounds() == (1e30, 1e30, -1e30, -1e30)
    assert layered.get_updated_bounds() == (0, 3, 0, 2)


def test_extra_bounds_bring_the_layer_into_the_bounds_pass():
    node, layered, layer = make_layer()
    node.publish("/map", make_map(3, 2, [0] * 6, resolution=1.0))
    layered.update_map(0.0, 0.0, 0.0)
    layer.add_extra_bounds(-4.0, -5.0, 1.0, 1.0)
    layer.changed_x, layer.changed_width = 1, 1  # what an update would leave
    bounds = layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30)
    assert bounds == (-4.0, -5.0, 2.5, 2.5)
    assert not layer.has_extra_bounds


class FixedLayer(CostmapLayer):
    """A layer holding fixed costs, written with updateWithTrueOverwrite."""

    def __init__(self, costs):
        super().__init__()
        self.fixed = np.asarray(costs, dtype=np.uint8)
        self.enabled = True
        self.current = True

    def match_size(self):
        super().match_size()
        self.costmap[:, :] = self.fixed

    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        return -1e9, -1e9, 1e9, 1e9

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        self.update_with_true_overwrite(master_grid, min_i, min_j, max_i, max_j)


def _merged(use_maximum):
    other = FixedLayer([[10, 200, 255, 60]])
    node = InMemoryHost("/")
    node.set_param(PRIVATE + "/use_maximum", use_maximum)
    layered = LayeredCostmap("map", False, True)
    layered.add_plugin(other)
    other.layered_costmap = layered
    layer = StaticLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/static_layer", node.child(PRIVATE), node)
    node.publish("/map", make_map(4, 1, [100, 0, 0, -1], resolution=1.0))
    layered.update_map(0.0, 0.0, 0.0)
    return layered.get_costmap().costmap.tolist()


def test_overwrite_replaces_the_lower_layers_unknown_included():
    assert _merged(False) == [[254, 0, 0, 255]]


def test_use_maximum_keeps_the_larger_and_skips_unknown():
    assert _merged(True) == [[254, 200, 0, 60]]


def test_disabled_layer_writes_nothing():
    node, layered, layer = make_layer({"enabled": False}, track_unknown=False)
    node.publish("/map", make_map(2, 1, [100, 100], resolution=1.0))
    layered.update_map(0.0, 0.0, 0.0)
    assert layered.get_costmap().costmap.tolist() == [[0, 0]]


# -- rolling window ----------------------------------------------------------------------
def _slow_rolling(master_before, master_geometry, static, transform, use_maximum, window):
    """Per-cell transcription of the reference's rolling updateCosts."""
    ox, oy, res = master_geometry
    s_ox, s_oy, s_res, s_costs = static
    out = [row[:] for row in master_before]
    rot, trans = transform.rotation, transform.translation
    min_i, min_j, max_i, max_j = window
    for i in range(min_i, max_i):
        for j in range(min_j, max_j):
            wx = ox + (i + 0.5) * res
            wy = oy + (j + 0.5) * res
            px = float(rot[0, 0]) * wx + float(rot[0, 1]) * wy + float(rot[0, 2]) * 0.0 + float(trans[0])
            py = float(rot[1, 0]) * wx + float(rot[1, 1]) * wy + float(rot[1, 2]) * 0.0 + float(trans[1])
            if px < s_ox or py < s_oy:
                continue
            mx = int((px - s_ox) / s_res)
            my = int((py - s_oy) / s_res)
            if mx < len(s_costs[0]) and my < len(s_costs):
                value = s_costs[my][mx]
                out[j][i] = max(value, out[j][i]) if use_maximum else value
    return out


@pytest.mark.parametrize("use_maximum", [False, True])
def test_rolling_window_samples_the_map_through_the_transform(use_maximum):
    transforms = StaticTransforms()
    transforms.set("map", "odom", (0.37, -0.21, 0.0), yaw=0.4)
    node = InMemoryHost("/", transforms=transforms)
    node.set_param(PRIVATE + "/use_maximum", use_maximum)
    layered = LayeredCostmap("odom", True, True)
    rng = np.random.default_rng(7)
    below = FixedLayer(rng.integers(0, 254, size=(24, 30)))
    below.layered_costmap = layered
    layered.add_plugin(below)
    layer = StaticLayer()
    layered.add_plugin(layer)
    layer.initialize(layered, "costmap/static_layer", node.child(PRIVATE), node)
    layered.resize_map(30, 24, 0.1, 0.0, 0.0)
    raw = rng.choice([0, 0, 0, 100, -1, 30], size=40 * 36).astype(np.int8)
    node.publish("/map", make_map(40, 36, raw, resolution=0.07, origin=(-0.6, -0.3)))

    layered.update_map(1.13, 0.58, 0.0)
    master = layered.get_costmap()
    assert layered.get_updated_bounds() == (0, 30, 0, 24)

    tf = node.lookup_transform("map", "odom", 0.0)
    expected = _slow_rolling(
        below.fixed.tolist(), (master.origin_x, master.origin_y, master.resolution),
        (layer.origin_x, layer.origin_y, layer.resolution, layer.costmap.tolist()),
        tf, use_maximum, (0, 0, 30, 24),
    )
    assert master.costmap.tolist() == expected
    # the map covers part of the window only: copied and untouched cells both exist
    copied = np.array(expected) != below.fixed
    assert copied.any() and not copied.all()


def test_rolling_use_maximum_lets_unknown_win():
    transforms = StaticTransforms()
    transforms.set("map", "odom", (0.0, 0.0, 0.0))
    node, layered, layer = make_layer({"use_maximum": True}, rolling=True, track_unknown=False,
                                      global_frame="odom", transforms=transforms)
    layered.resize_map(2, 1, 1.0, 0.0, 0.0)
    node.publish("/map", make_map(2, 1, [-1, 0], resolution=1.0))
    layered.update_map(1.0, 0.5, 0.0)  # origin stays at (0, 0)
    assert layered.get_costmap().costmap.tolist() == [[255, 0]]


def test_rolling_window_transform_failure_logs_and_writes_nothing():
    node, layered, layer = make_layer(rolling=True, global_frame="odom")
    layered.resize_map(4, 4, 1.0, 0.0, 0.0)
    node.publish("/map", make_map(4, 4, [100] * 16, resolution=1.0, frame="map"))
    layered.update_map(2.0, 2.0, 0.0)
    assert errors(node) == ['"map" passed to lookupTransform argument does not exist.']
    assert layered.get_costmap().costmap.tolist() == [[255] * 4] * 4


def test_rolling_bounds_are_sent_every_cycle():
    transforms = StaticTransforms()
    transforms.set("map", "odom", (0.0, 0.0, 0.0))
    node, layered, layer = make_layer(rolling=True, global_frame="odom", transforms=transforms)
    layered.resize_map(4, 4, 1.0, 0.0, 0.0)
    node.publish("/map", make_map(2, 2, [0] * 4, resolution=0.5, origin=(1.0, 1.0)))
    for _ in range(2):
        assert layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30) == (1.25, 1.25, 2.25, 2.25)


def test_no_map_no_bounds_no_costs():
    node, layered, layer = make_layer(track_unknown=False)
    layered.resize_map(2, 2, 1.0, 0.0, 0.0)
    assert layer.update_bounds(0, 0, 0, 1e30, 1e30, -1e30, -1e30) == (1e30, 1e30, -1e30, -1e30)
    layer.costmap[:, :] = 77
    layer.update_costs(layered.get_costmap(), 0, 0, 2, 2)
    assert layered.get_costmap().costmap.tolist() == [[0, 0], [0, 0]]


# -- Nav2's footprint_clearing_enabled -------------------------------------------------
SQUARE = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]


def lethal_map_layer(params):
    node, layered, layer = make_layer(params)
    layered.set_footprint(SQUARE)
    node.publish("/map", make_map(10, 10, [100] * 100, resolution=1.0))
    return node, layered, layer


def test_footprint_clearing_is_off_by_default():
    _, layered, layer = lethal_map_layer({})
    assert layer.footprint_clearing_enabled is False
    layered.update_map(5.5, 5.5, 0.0)
    assert np.all(layered.get_costmap().costmap == 254)


def test_footprint_clearing_frees_the_footprint_cells_in_the_layer_and_the_master():
    _, layered, layer = lethal_map_layer({"footprint_clearing_enabled": True})
    layered.update_map(5.5, 5.5, 0.0)
    # the footprint's corners (4.5, 4.5) .. (6.5, 6.5) lie in cells 4 .. 6: a 3 x 3 block
    expected = np.full((10, 10), 254, dtype=np.uint8)
    expected[4:7, 4:7] = 0
    np.testing.assert_array_equal(layered.get_costmap().costmap, expected)
    # cleared in the static layer's own costs, not only in the master grid
    np.testing.assert_array_equal(layer.costmap, expected)
    np.testing.assert_array_equal(layer.transformed_footprint, [[6.5, 6.5], [4.5, 6.5], [4.5, 4.5], [6.5, 4.5]])


def test_footprint_clearing_grows_the_bounds_only_when_the_bounds_pass_runs():
    _, layered, layer = lethal_map_layer({"footprint_clearing_enabled": True})
    # a new map: the pass runs (the map's window from the centre of cell 0); it
    # already holds the footprint
    assert layer.update_bounds(5.5, 5.5, 0.0, 20.0, 20.0, 21.0, 21.0) == (0.5, 0.5, 21.0, 21.0)
    # no new data: the early return leaves the bounds and the last footprint alone
    assert layer.update_bounds(2.5, 2.5, 0.0, 20.0, 20.0, 21.0, 21.0) == (20.0, 20.0, 21.0, 21.0)
    assert float(layer.transformed_footprint[:, 0].min()) == 4.5


def test_footprint_clearing_with_a_rotated_robot():
    _, layered, layer = lethal_map_layer({"footprint_clearing_enabled": True})
    layered.update_map(5.0, 5.0, np.pi / 4)
    # the square turned 45 degrees: corners (5, 6.41), (3.59, 5), (5, 3.59), (6.41, 5),
    # i.e. cells (5, 6), (3, 5), (5, 3), (6, 5); their Bresenham outline and the
    # columns between it: x 3: y 5; x 4: y 4..5; x 5: y 3..6; x 6: y 4..5
    costs = layered.get_costmap().costmap
    freed = sorted((int(x), int(y)) for y, x in np.argwhere(costs == 0))
    assert freed == [(3, 5), (4, 4), (4, 5), (5, 3), (5, 4), (5, 5), (5, 6), (6, 4), (6, 5)]
