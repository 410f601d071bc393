"""Tests of ros/publisher.py: the cost translation table, the full-grid vs update
decision, update windows and grid info, against costmap_2d's Costmap2DPublisher."""

import numpy as np
import pytest

from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.ros import publisher as pub_mod
from costmap_2d_py.ros.publisher import COST_TRANSLATION_TABLE, Costmap2DPublisher, translate_costs

NS = "/costmap_node/costmap"


# -- the translation table -------------------------------------------------------


def reference_table_value(cost):
    if cost == 0:
        return 0
    if cost == 253:
        return 99
    if cost == 254:
        return 100
    if cost == 255:
        return -1
    return 1 + (97 * (cost - 1)) // 251  # C integer division of non-negative ints


def test_table_value_by_value():
    assert COST_TRANSLATION_TABLE.dtype == np.int8 and COST_TRANSLATION_TABLE.shape == (256,)
    for cost in range(256):
        assert int(COST_TRANSLATION_TABLE[cost]) == reference_table_value(cost), cost


def test_table_spot_values():
    spots = {0: 0, 1: 1, 2: 1, 3: 1, 4: 2, 127: 49, 128: 50, 251: 97, 252: 98, 253: 99, 254: 100, 255: -1}
    assert {c: int(COST_TRANSLATION_TABLE[c]) for c in spots} == spots
    regular = COST_TRANSLATION_TABLE[1:253].astype(int)
    assert regular.min() == 1 and regular.max() == 98 and np.all(np.diff(regular) >= 0)
    assert not COST_TRANSLATION_TABLE.flags.writeable


def test_translate_costs_whole_array():
    costs = np.arange(256, dtype=np.uint8).reshape(16, 16)
    out = translate_costs(costs)
    assert out.dtype == np.int8 and out.shape == (16, 16)
    assert out.tolist() == [[reference_table_value(16 * r + c) for c in range(16)] for r in range(16)]
    out[0, 0] = 5  # a new array, not a view of the table
    assert COST_TRANSLATION_TABLE[0] == 0
    with pytest.raises(TypeError):
        translate_costs(costs.astype(np.int16))


# -- publishing ------------------------------------------------------------------


class Topics:
    """Collects what arrives on the two topics of an InMemoryHost."""

    def __init__(self, host, full=True, updates=True):
        self.full, self.updates = [], []
        if full:
            host.subscribe("costmap", "nav_msgs/OccupancyGrid", self.full.append)
        if updates:
            host.subscribe("costmap_updates", "map_msgs/OccupancyGridUpdate", self.updates.append)


def make(size_x=10, size_y=8, resolution=0.05, origin_x=-1.0, origin_y=2.0, always_full=False, now=100.0,
         subscribe=True, convert=None):
    host = InMemoryHost(NS, now=now)
    costmap = Costmap2D(size_x, size_y, resolution, origin_x, origin_y)
    costmap.costmap[:] = (np.arange(size_x * size_y) % 256).astype(np.uint8).reshape(size_y, size_x)
    topics = Topics(host) if subscribe else None
    publisher = Costmap2DPublisher(host, costmap, "map", "costmap", always_full, convert=convert)
    return host, costmap, publisher, topics


def test_advertised_topics_are_not_latched():
    host, _, _, _ = make()
    full = host.publication("costmap")
    updates = host.publication("costmap_updates")
    assert (full.topic, full.type_name, full.latch) == (NS + "/costmap", "nav_msgs/OccupancyGrid", False)
    assert (updates.topic, updates.type_name, updates.latch) == (
        NS + "/costmap_updates", "map_msgs/OccupancyGridUpdate", False)


def test_initial_window_is_empty():
    _, _, publisher, _ = make()
    assert publisher.get_window() == (10, 0, 8, 0)


def test_first_publish_is_the_full_grid_with_its_info():
    host, costmap, publisher, topics = make()
    assert publisher.publish_costmap() == "full"
    assert len(topics.full) == 1 and topics.updates == []
    grid = topics.full[0]
    assert grid.header.frame_id == "map" and grid.header.stamp == 100.0
    assert grid.info.resolution == 0.05000000074505806  # float32(0.05)
    assert (grid.info.width, grid.info.height) == (10, 8)
    assert grid.info.origin.position.x == -1.0 and grid.info.origin.position.y == 2.0
    assert grid.info.origin.position.z == 0.0
    q = grid.info.origin.orientation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    assert grid.data.dtype == np.int8 and grid.data.shape == (80,)
    assert grid.data.tolist() == [reference_table_value(i % 256) for i in range(80)]
    assert publisher.get_window() == (10, 0, 8, 0)


def test_origin_is_computed_in_double_from_the_cell_centre():
    # (0.1 + 0.5 * 0.1) - 0.1 / 2 is 0.10000000000000002 in IEEE double, not 0.1
    host, costmap, publisher, topics = make(resolution=0.1, origin_x=0.1, origin_y=-3.0)
    publisher.publish_costmap()
    info = topics.full[0].info
    assert info.origin.position.x == 0.10000000000000002
    assert info.origin.position.y == -3.0
    assert info.resolution == float(np.float32(0.1))


def test_update_window_contents():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    costmap.costmap[1:3, 2:5] = np.array([[0, 1, 252], [253, 254, 255]], dtype=np.uint8)
    host.advance(0.5)
    publisher.update_bounds(2, 5, 1, 3)
    assert publisher.get_window() == (2, 5, 1, 3)
    assert publisher.publish_costmap() == "update"
    assert len(topics.full) == 1 and len(topics.updates) == 1
    update = topics.updates[0]
    assert update.header.frame_id == "map" and update.header.stamp == 100.5
    assert (update.x, update.y, update.width, update.height) == (2, 1, 3, 2)
    assert update.data.dtype == np.int8
    assert update.data.tolist() == [0, 1, 98, 99, 100, -1]  # row-major from (x0, y0)
    assert publisher.get_window() == (10, 0, 8, 0)


def test_windows_accumulate_until_published():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    publisher.update_bounds(2, 4, 1, 2)
    publisher.update_bounds(6, 8, 5, 7)
    assert publisher.get_window() == (2, 8, 1, 7)
    publisher.publish_costmap()
    update = topics.updates[-1]
    assert (update.x, update.y, update.width, update.height) == (2, 1, 6, 6)
    expected = translate_costs(costmap.costmap[1:7, 2:8]).reshape(-1)
    np.testing.assert_array_equal(update.data, expected)


def test_empty_window_publishes_nothing():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    assert publisher.publish_costmap() is None
    # x0 < xn is the only test: an empty row range still goes out
    publisher.update_bounds(3, 4, 5, 5)
    assert publisher.publish_costmap() == "update"
    update = topics.updates[-1]
    assert (update.x, update.y, update.width, update.height) == (3, 5, 1, 0) and update.data.size == 0
    # xn == x0: nothing
    publisher.update_bounds(4, 4, 0, 8)
    assert publisher.publish_costmap() is None
    assert (len(topics.full), len(topics.updates)) == (1, 1)


def test_no_subscriber_means_no_work_and_the_window_is_kept():
    host, costmap, publisher, _ = make(subscribe=False)
    publisher.update_bounds(1, 3, 2, 4)
    assert publisher.publish_costmap() is None
    assert host.publication("costmap").messages == [] and host.publication("costmap_updates").messages == []
    assert publisher.get_window() == (1, 3, 2, 4)
    # a subscriber of the updates alone does not count: the reference asks the full topic
    topics = Topics(host, full=False)
    assert publisher.publish_costmap() is None and topics.updates == []
    Topics(host, updates=False)
    assert publisher.publish_costmap() == "full"  # nothing sent yet: the full grid first
    assert publisher.get_window() == (10, 0, 8, 0)


@pytest.mark.parametrize("change", ["resolution", "size_x", "size_y", "origin_x", "origin_y"])
def test_geometry_change_sends_the_full_grid(change):
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    args = dict(size_x=10, size_y=8, resolution=0.05, origin_x=-1.0, origin_y=2.0)
    args[change] = {"resolution": 0.1, "size_x": 12, "size_y": 6, "origin_x": -0.95, "origin_y": 2.05}[change]
    costmap.resize_map(**args)
    publisher.update_bounds(0, 2, 0, 2)
    assert publisher.publish_costmap() == "full"
    grid = topics.full[-1]
    assert (grid.info.width, grid.info.height) == (args["size_x"], args["size_y"])
    assert grid.info.resolution == float(np.float32(args["resolution"]))
    assert grid.data.size == args["size_x"] * args["size_y"]
    assert topics.updates == []
    # the new geometry is remembered: the next change goes out as an update
    publisher.update_bounds(0, 2, 0, 2)
    assert publisher.publish_costmap() == "update"


def test_resolution_is_compared_as_float32():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    # a change below float32 precision is no change for the message's float32 field
    costmap.resize_map(10, 8, 0.05 + 1e-12, -1.0, 2.0)
    publisher.update_bounds(0, 1, 0, 1)
    assert publisher.publish_costmap() == "update"
    costmap.resize_map(10, 8, 0.05 + 1e-7, -1.0, 2.0)
    publisher.update_bounds(0, 1, 0, 1)
    assert publisher.publish_costmap() == "full"


def test_update_origin_sends_the_full_grid():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    costmap.update_origin(-0.9, 2.0)  # a rolling window moving by two cells
    assert publisher.publish_costmap() == "full"
    assert topics.full[-1].info.origin.position.x == costmap.origin_x + 0.5 * 0.05 - 0.05 / 2


def test_always_send_full_costmap():
    host, costmap, publisher, topics = make(always_full=True)
    for _ in range(3):
        publisher.update_bounds(1, 2, 1, 2)
        assert publisher.publish_costmap() == "full"
    assert publisher.publish_costmap() == "full"  # even with nothing changed
    assert (len(topics.full), len(topics.updates)) == (4, 0)


def test_grid_data_is_a_snapshot():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    costmap.costmap[:] = 254
    assert topics.full[0].data[0] == 0


def test_new_subscriber_gets_the_full_grid():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    peer = []
    host.advance(1.0)
    message = publisher.on_new_subscription(peer.append)
    assert peer == [message]
    assert message.header.stamp == 101.0 and message.info.width == 10
    np.testing.assert_array_equal(message.data, translate_costs(costmap.costmap).reshape(-1))
    assert len(topics.full) == 1  # only the new peer got it


def test_new_subscription_sets_the_compared_geometry():
    """As in the reference, the grid prepared for a new subscriber is the one
    the next publish compares against: after it, a resize is not re-sent in full."""
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    costmap.resize_map(12, 8, 0.05, -1.0, 2.0)
    publisher.on_new_subscription()
    publisher.update_bounds(0, 12, 0, 8)
    assert publisher.publish_costmap() == "update"


def test_convert_hook_gets_the_type_names():
    seen = []

    def convert(type_name, message):
        seen.append(type_name)
        return ("wire", type_name, message)

    host, costmap, publisher, topics = make(convert=convert)
    publisher.publish_costmap()
    publisher.update_bounds(0, 1, 0, 1)
    publisher.publish_costmap()
    assert seen == [pub_mod.OCCUPANCY_GRID, pub_mod.OCCUPANCY_GRID_UPDATE]
    assert topics.full[0][:2] == ("wire", "nav_msgs/OccupancyGrid")
    assert topics.updates[0][:2] == ("wire", "map_msgs/OccupancyGridUpdate")


def test_window_beyond_the_grid_is_clipped():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    publisher.update_bounds(8, 15, 6, 11)
    publisher.publish_costmap()
    update = topics.updates[-1]
    assert (update.x, update.y, update.width, update.height) == (8, 6, 2, 2)
    assert update.data.size == 4
    # the values end a buffer whose first bytes are free for a transport's
    # header (TCPROS length, header, window, array length: 40 + frame id)
    assert update.spare_headroom is True
    base = update.data.base
    assert base.dtype == np.uint8 and base.nbytes == update.data.nbytes + pub_mod.frame_headroom("map")
    assert pub_mod.frame_headroom("map") >= 40 + len("map")
    assert np.shares_memory(base[-update.data.size:], update.data)


# -- exact costs (costmap_raw, costmap_raw_updates) --------------------------------


class RawTopics:
    def __init__(self, host, full=True, updates=True):
        self.full, self.updates = [], []
        if full:
            host.subscribe("costmap_raw", "costmap_2d_py/Costmap", self.full.append)
        if updates:
            host.subscribe("costmap_raw_updates", "costmap_2d_py/CostmapUpdate", self.updates.append)


def test_raw_topics_are_advertised_with_their_types():
    host, _, _, _ = make()
    raw, updates = host.publication("costmap_raw"), host.publication("costmap_raw_updates")
    assert (raw.topic, raw.type_name) == (NS + "/costmap_raw", "costmap_2d_py/Costmap")
    assert (updates.topic, updates.type_name) == (NS + "/costmap_raw_updates", "costmap_2d_py/CostmapUpdate")


def test_raw_full_grid_has_the_exact_costs_and_nav2s_metadata():
    host, costmap, publisher, _ = make(subscribe=False, now=100.0)
    raw = RawTopics(host)
    publisher.note_update(99.5)
    assert publisher.publish_costmap() == "full"
    assert raw.updates == [] and host.publication("costmap").messages == []  # no OccupancyGrid subscriber
    msg = raw.full[0]
    assert msg.header.frame_id == "map" and msg.header.stamp == 100.0
    meta = msg.metadata
    assert (meta.layer, meta.size_x, meta.size_y) == ("master", 10, 8)
    assert meta.resolution == float(np.float32(0.05))
    assert (meta.map_load_time, meta.update_time) == (100.0, 99.5)
    # the corner of cell (0, 0): the cell centre less half a cell, as the OccupancyGrid's origin
    assert (meta.origin.position.x, meta.origin.position.y) == (-1.0 + 0.025 - 0.025, 2.0 + 0.025 - 0.025)
    assert meta.origin.orientation.w == 1.0
    assert msg.data.dtype == np.uint8
    assert msg.data.tolist() == [i % 256 for i in range(80)]
    costmap.costmap[0, 0] = 77  # a copy, not a view of the live grid
    assert msg.data[0] == 0


def test_raw_updates_go_exactly_when_and_where_the_occupancy_updates_go():
    host, costmap, publisher, topics = make(now=100.0)
    raw = RawTopics(host)
    publisher.publish_costmap()
    host.advance(1.0)
    costmap.costmap[3:5, 2:7] = 254
    publisher.update_bounds(2, 7, 3, 5)
    publisher.update_bounds(1, 3, 4, 6)  # two cycles' windows add up
    assert publisher.publish_costmap() == "update"
    grid_update, raw_update = topics.updates[-1], raw.updates[-1]
    assert (raw_update.x, raw_update.y, raw_update.size_x, raw_update.size_y) == (1, 3, 6, 3)
    assert (grid_update.x, grid_update.y, grid_update.width, grid_update.height) == (1, 3, 6, 3)
    assert raw_update.data.tolist() == costmap.costmap[3:6, 1:7].reshape(-1).tolist()
    assert grid_update.data.tolist() == translate_costs(costmap.costmap[3:6, 1:7]).reshape(-1).tolist()
    assert raw_update.header.stamp == 101.0
    assert publisher.publish_costmap() is None  # the window was emptied for both
    assert (len(topics.updates), len(raw.updates), len(raw.full)) == (1, 1, 1)


def test_raw_follows_always_send_full_costmap_and_map_load_time_only_moves_with_the_geometry():
    host, costmap, publisher, _ = make(subscribe=False, always_full=True, now=10.0)
    raw = RawTopics(host)
    publisher.publish_costmap()
    host.advance(1.0)
    publisher.update_bounds(0, 1, 0, 1)
    assert publisher.publish_costmap() == "full"
    assert raw.updates == [] and [m.metadata.map_load_time for m in raw.full] == [10.0, 10.0]
    host.advance(1.0)
    costmap.update_origin(-0.9, 2.0)
    publisher.publish_costmap()
    assert raw.full[-1].metadata.map_load_time == 12.0


def test_raw_updates_alone_are_built_while_only_they_have_subscribers():
    host, costmap, publisher, _ = make(subscribe=False)
    raw = RawTopics(host, full=False)
    assert publisher.publish_costmap() is None  # the full grid is due: nobody takes it
    publisher.update_bounds(0, 2, 0, 2)
    assert publisher.publish_costmap() == "update"
    assert len(raw.updates) == 1 and host.publication("costmap_updates").messages == []


def test_a_new_raw_subscriber_gets_the_current_grid_and_the_occupancy_side_is_unchanged():
    host, costmap, publisher, topics = make()
    publisher.publish_costmap()
    costmap.update_origin(-0.9, 2.0)
    message = publisher.on_new_raw_subscription()
    assert message.data.tolist() == costmap.costmap.reshape(-1).tolist()
    assert message.metadata.origin.position.x == costmap.origin_x
    # the OccupancyGrid's subscribers still get the new geometry as a full grid
    assert publisher.publish_costmap() == "full"
    sent = []
    assert publisher.on_new_raw_subscription(sent.append) is sent[0]
    empty_host, empty, empty_publisher, _ = make(size_x=0, size_y=0)
    assert empty_publisher.on_new_raw_subscription() is None
