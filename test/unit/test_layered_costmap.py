"""layered_costmap: the two-pass update_map, bounds, window reset, plugins' state (layered_costmap.cpp)."""

import numpy as np

from costmap_2d_py.cost_values import FREE_SPACE, NO_INFORMATION
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.layer import Layer
from costmap_2d_py.layered_costmap import LayeredCostmap

EMPTY = (1e30, 1e30, -1e30, -1e30)


class Recorder(Layer):
    """A layer that logs its calls, sets the bounds it is told to and writes
    one value over the window it gets."""

    def __init__(self, name, events, bounds=None, cost=None, current=True, enabled=True):
        super().__init__()
        self.name = name
        self.events = events
        self.bounds = bounds
        self.cost = cost
        self.current = current
        self.enabled = enabled
        self.sizes_matched = 0
        self.footprints_seen = 0

    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        self.events.append(("bounds", self.name, (robot_x, robot_y, robot_yaw), (min_x, min_y, max_x, max_y)))
        if self.bounds is None:
            return min_x, min_y, max_x, max_y
        return self.bounds(min_x, min_y, max_x, max_y)

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        self.events.append(("costs", self.name, (min_i, min_j, max_i, max_j)))
        if self.cost is not None:
            master_grid.costmap[min_j:max_j, min_i:max_i] = self.cost

    def match_size(self):
        self.sizes_matched += 1

    def on_footprint_changed(self):
        self.footprints_seen += 1


def grow_to(box):
    def grow(min_x, min_y, max_x, max_y):
        return min(min_x, box[0]), min(min_y, box[1]), max(max_x, box[2]), max(max_y, box[3])
    return grow


def layered(size=(10, 10), resolution=1.0, origin=(0.0, 0.0), rolling=False, track_unknown=True):
    costmap = LayeredCostmap("map", rolling, track_unknown)
    costmap.resize_map(size[0], size[1], resolution, origin[0], origin[1])
    return costmap


def test_initial_state_is_the_references():
    costmap = LayeredCostmap("odom", True, True)
    assert costmap.get_global_frame_id() == "odom"
    assert costmap.is_rolling()
    assert costmap.is_track_unknown()
    assert not LayeredCostmap("map", False, False).is_track_unknown()
    assert not costmap.is_initialized() and not costmap.is_size_locked()
    assert costmap.get_bounds() == (0.0, 0.0, 0.0, 0.0)
    assert costmap.get_updated_bounds() == (0, 0, 0, 0)
    assert (costmap.get_inscribed_radius(), costmap.get_circumscribed_radius()) == (0.1, 1.0)
    assert costmap.get_costmap().get_default_value() == NO_INFORMATION
    assert LayeredCostmap("map", False, False).get_costmap().get_default_value() == FREE_SPACE


def test_two_passes_in_plugin_order():
    events = []
    costmap = layered()
    first = Recorder("a", events, grow_to((1.0, 2.0, 3.0, 4.0)))
    second = Recorder("b", events, grow_to((0.5, 3.0, 3.5, 6.0)))
    costmap.add_plugin(first)
    costmap.add_plugin(second)
    costmap.update_map(1.5, 2.5, 0.25)
    assert events == [
        ("bounds", "a", (1.5, 2.5, 0.25), EMPTY),
        ("bounds", "b", (1.5, 2.5, 0.25), (1.0, 2.0, 3.0, 4.0)),
        ("costs", "a", (0, 2, 4, 7)),
        ("costs", "b", (0, 2, 4, 7)),
    ]
    assert costmap.get_bounds() == (0.5, 2.0, 3.5, 6.0)
    assert costmap.get_updated_bounds() == (0, 4, 2, 7)
    assert costmap.get_plugins() == [first, second]


def test_bounds_are_clamped_to_the_grid():
    events = []
    costmap = layered(size=(10, 8), resolution=0.5, origin=(-1.0, 1.0))
    costmap.add_plugin(Recorder("a", events, grow_to((-50.0, 2.2, 1.1, 1e9))))
    costmap.update_map(0.0, 0.0, 0.0)
    # x0: below the origin -> 0; y0: (2.2 - 1) / 0.5 = 2.4 -> 2;
    # xn: (1.1 + 1) / 0.5 = 4.2 -> 4, + 1; yn: past the top -> 7, + 1
    assert events[-1] == ("costs", "a", (0, 2, 5, 8))


def test_window_is_reset_to_the_default_then_written():
    for track_unknown, default in ((True, NO_INFORMATION), (False, FREE_SPACE)):
        events = []
        costmap = layered(size=(4, 3), track_unknown=track_unknown)
        grid = costmap.get_costmap()
        grid.costmap[:, :] = 77
        costmap.add_plugin(Recorder("a", events, grow_to((1.0, 1.0, 2.5, 1.5))))
        costmap.update_map(0.0, 0.0, 0.0)
        expected = np.full((3, 4), 77)
        expected[1:2, 1:3] = default
        assert grid.costmap.tolist() == expected.tolist()
        # a later plugin writes over the reset window
        costmap.add_plugin(Recorder("b", events, cost=9))
        costmap.update_map(0.0, 0.0, 0.0)
        expected[1:2, 1:3] = 9
        assert grid.costmap.tolist() == expected.tolist()


def test_disabled_layers_take_part_in_neither_pass():
    events = []
    costmap = layered()
    costmap.add_plugin(Recorder("off", events, grow_to((0.0, 0.0, 9.0, 9.0)), cost=5, enabled=False))
    costmap.add_plugin(Recorder("on", events, grow_to((1.0, 1.0, 2.0, 2.0))))
    costmap.update_map(0.0, 0.0, 0.0)
    assert [e[:2] for e in events] == [("bounds", "on"), ("costs", "on")]
    assert events[-1][2] == (1, 1, 3, 3)
    assert not (costmap.get_costmap().costmap == 5).any()


def test_is_current_counts_enabled_plugins_only():
    events = []
    costmap = layered()
    assert costmap.is_current()  # no plugins
    stale = Recorder("stale", events, current=False, enabled=False)
    fresh = Recorder("fresh", events, current=True)
    costmap.add_plugin(stale)
    costmap.add_plugin(fresh)
    assert costmap.is_current()
    stale.enabled = True
    assert not costmap.is_current()
    stale.current = True
    fresh.current = False
    assert not costmap.is_current()


def test_resize_map_locks_and_tells_the_plugins():
    events = []
    costmap = LayeredCostmap("map", False, True)
    plugin = Recorder("a", events)
    costmap.add_plugin(plugin)
    costmap.resize_map(5, 6, 0.2, 1.0, -1.0, True)
    grid = costmap.get_costmap()
    assert (grid.size_x, grid.size_y, grid.resolution, grid.origin_x, grid.origin_y) == (5, 6, 0.2, 1.0, -1.0)
    assert (grid.costmap == NO_INFORMATION).all()
    assert costmap.is_size_locked() and plugin.sizes_matched == 1
    costmap.resize_map(5, 6, 0.2, 1.0, -1.0)
    assert not costmap.is_size_locked() and plugin.sizes_matched == 2
    # resizing does not make the costmap initialised; a written window does
    assert not costmap.is_initialized()
    plugin.bounds = grow_to((1.5, 0.0, 2.0, 0.5))
    costmap.update_map(0.0, 0.0, 0.0)
    assert costmap.is_initialized()


def test_footprint_sets_the_radii_and_tells_the_plugins():
    events = []
    costmap = layered()
    plugin = Recorder("a", events)
    costmap.add_plugin(plugin)
    square = [[0.5, 0.5], [0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5]]
    costmap.set_footprint(square)
    assert costmap.get_footprint().tolist() == square
    assert costmap.get_inscribed_radius() == 0.5
    assert costmap.get_circumscribed_radius() == np.hypot(0.5, 0.5)
    assert plugin.footprints_seen == 1
    costmap.set_footprint([[0.4, 0.0], [-0.2, 0.4], [-0.2, -0.4]])
    # nearest: the edge x = -0.2; farthest: the vertices at (-0.2, +-0.4)
    assert costmap.get_inscribed_radius() == 0.2
    assert costmap.get_circumscribed_radius() == np.hypot(-0.2, 0.4)
    assert plugin.footprints_seen == 2


def test_keeps_the_previous_window_after_an_empty_update():
    events = []
    costmap = layered()
    plugin = Recorder("a", events, grow_to((2.0, 3.0, 4.0, 5.0)))
    costmap.add_plugin(plugin)
    costmap.update_map(0.0, 0.0, 0.0)
    assert costmap.get_updated_bounds() == (2, 5, 3, 6)
    grid = costmap.get_costmap()
    grid.costmap[:, :] = 42
    plugin.bounds = None
    del events[:]
    costmap.update_map(0.0, 0.0, 0.0)
    # nothing grew: x0 = 9 > xn = 1, so no reset and no cost pass, and the
    # window of the last real update is still reported (the node republishes it)
    assert [e[0] for e in events] == ["bounds"]
    assert costmap.get_bounds() == EMPTY
    assert costmap.get_updated_bounds() == (2, 5, 3, 6)
    assert (grid.costmap == 42).all()


def test_no_plugins_no_bounds_pass():
    costmap = layered(size=(4, 4), resolution=0.5, rolling=True)
    costmap.update_map(5.0, 6.0, 0.0)
    # the rolling origin still moves: robot - size_in_meters / 2, snapped to cells
    assert (costmap.get_costmap().origin_x, costmap.get_costmap().origin_y) == (4.0, 5.0)
    assert costmap.get_bounds() == (0.0, 0.0, 0.0, 0.0)
    assert not costmap.is_initialized()


def test_rolling_window_moves_before_the_bounds_pass():
    events = []
    costmap = layered(size=(10, 10), resolution=0.5, rolling=True)
    seen = []

    class Peek(Recorder):
        def update_bounds(self, *args):
            seen.append((costmap.get_costmap().origin_x, costmap.get_costmap().origin_y))
            return super().update_bounds(*args)

    costmap.add_plugin(Peek("a", events))
    costmap.update_map(3.3, 2.0, 0.0)
    # size in metres is (10 - 1 + 0.5) * 0.5 = 4.75: new origin (0.925, -0.375),
    # moved by whole cells: int(1.85) = 1 and int(-0.75) = 0
    assert seen == [(0.5, 0.0)]


def test_illegal_bounds_change_is_warned_once_a_second():
    host = InMemoryHost("/")
    costmap = layered()
    costmap.set_logger(host.log, host.now)
    events = []
    costmap.add_plugin(Recorder("costmap/grow", events, grow_to((1.0, 1.0, 2.0, 2.0))))
    costmap.add_plugin(Recorder("costmap/shrink", events, lambda a, b, c, d: (1.5, 1.0, 2.0, 2.0)))
    costmap.update_map(0.0, 0.0, 0.0)
    text = (
        "Illegal bounds change, was [tl: (1.000000, 1.000000), br: (2.000000, 2.000000)], but is now "
        "[tl: (1.500000, 1.000000), br: (2.000000, 2.000000)]. The offending layer is costmap/shrink"
    )
    assert host.messages("warn") == [text]
    # the shrunk bounds are used all the same
    assert costmap.get_bounds() == (1.5, 1.0, 2.0, 2.0)
    costmap.update_map(0.0, 0.0, 0.0)
    host.advance(0.5)
    costmap.update_map(0.0, 0.0, 0.0)
    assert host.messages("warn") == [text]
    host.advance(0.5)
    costmap.update_map(0.0, 0.0, 0.0)
    assert host.messages("warn") == [text, text]


def test_growing_bounds_is_not_warned():
    host = InMemoryHost("/")
    costmap = layered()
    costmap.set_logger(host.log, host.now)
    costmap.add_plugin(Recorder("a", [], grow_to((1.0, 1.0, 2.0, 2.0))))
    costmap.add_plugin(Recorder("b", []))
    costmap.update_map(0.0, 0.0, 0.0)
    assert host.messages("warn") == []


# -- clearing -------------------------------------------------------------------

from costmap_2d_py.layer import CostmapLayer  # noqa: E402


class GridLayer(CostmapLayer):
    """A layer with its own grid, filled with `value`; reset() records itself."""

    def __init__(self, name, value, clearable):
        super().__init__()
        self.name = name
        self.value = value
        self.clearable = clearable
        self.resets = 0
        self.enabled = True
        self.current = True

    def is_clearable(self):
        return self.clearable

    def match_size(self):
        super().match_size()
        self.costmap[:, :] = self.value

    def reset(self):
        self.resets += 1


def clearing_setup():
    costmap = LayeredCostmap("map", False, False)
    obstacle = GridLayer("costmap/obstacle_layer", 254, True)
    static = GridLayer("costmap/static_layer", 100, False)
    plain = Recorder("costmap/inflation_layer", [])
    for plugin in (static, obstacle, plain):
        costmap.add_plugin(plugin)
        plugin.layered_costmap = costmap
    costmap.resize_map(8, 6, 0.5, 0.0, 0.0)
    costmap.costmap.costmap[:, :] = 9
    return costmap, static, obstacle, plain


def test_clear_region_clears_only_clearable_layers_by_default():
    costmap, static, obstacle, plain = clearing_setup()
    cleared = costmap.clear_region(2.0, 1.5, 1.0, inside=True)
    # square (1.5, 1.0)-(2.5, 2.0): cells x [3, 5), y [2, 4)
    assert [(p.get_short_name(), w) for p, w in cleared] == [("obstacle_layer", (3, 2, 5, 4))]
    expected = np.full((6, 8), 254)
    expected[2:4, 3:5] = NO_INFORMATION
    assert obstacle.costmap.tolist() == expected.tolist()
    assert (static.costmap == 100).all()
    assert (costmap.costmap.costmap == 9).all()  # the master follows at the next cycle


def test_clear_region_outside_and_with_named_layers():
    costmap, static, obstacle, plain = clearing_setup()
    cleared = costmap.clear_region(2.0, 1.5, 1.0, inside=False, names=["static_layer"])
    assert [p for p, _ in cleared] == [static]
    expected = np.full((6, 8), NO_INFORMATION)
    expected[2:4, 3:5] = 100
    assert static.costmap.tolist() == expected.tolist()
    assert (obstacle.costmap == 254).all()


def test_clear_region_refuses_bad_values_and_changes_nothing():
    costmap, static, obstacle, plain = clearing_setup()
    for kwargs, text in (({"reset_distance": float("nan")}, "reset_distance"),
                         ({"reset_distance": float("inf")}, "reset_distance"),
                         ({"reset_distance": -1.0}, "negative"),
                         ({"reset_distance": 1.0, "names": ["obstacle_layer", "nope"]}, "'nope'"),
                         ({"reset_distance": 1.0, "names": ["inflation_layer"]}, "no grid")):
        try:
            costmap.clear_region(2.0, 1.5, inside=True, **kwargs)
        except ValueError as exc:
            assert text in str(exc)
        else:
            raise AssertionError("accepted %r" % (kwargs,))
    assert (obstacle.costmap == 254).all() and (static.costmap == 100).all()
    assert not obstacle.has_extra_bounds


def test_reset_layers_all_and_named():
    costmap, static, obstacle, plain = clearing_setup()
    assert costmap.reset_layers() == [static, obstacle, plain]
    assert (costmap.costmap.costmap == FREE_SPACE).all()
    assert (static.resets, obstacle.resets) == (1, 1)
    costmap.costmap.costmap[:, :] = 9
    assert costmap.reset_layers(["obstacle_layer", "costmap/obstacle_layer"]) == [obstacle]
    assert (static.resets, obstacle.resets) == (1, 2)
    assert (costmap.costmap.costmap == 9).all()
    assert obstacle.has_extra_bounds and not static.has_extra_bounds
    try:
        costmap.reset_layers(["voxel_layer"])
    except ValueError as exc:
        assert "voxel_layer" in str(exc) and "static_layer, obstacle_layer, inflation_layer" in str(exc)
    else:
        raise AssertionError("an unknown layer was accepted")
    assert obstacle.resets == 2
