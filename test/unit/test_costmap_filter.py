"""CostmapFilter: parameters, the info -> mask subscription chain, mask decoding and Nav2's value conversions."""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from costmap_2d_py.cost_values import LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.filters.costmap_filter import (
    KEEPOUT_FILTER,
    FilterMask,
    decode_filter_mask,
    mask_to_costs,
    world_to_mask,
)
from costmap_2d_py.filters.keepout_filter import KeepoutFilter
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.layered_costmap import LayeredCostmap
from costmap_2d_py.maps import MapDataError
from filter_test_helpers import INFO_TOPIC, PRIVATE, info_message, make_filter, mask_message, publish_maps


def test_mask_values_become_costs_as_nav2s_costmap2d_of_an_occupancy_grid():
    values = np.arange(-1, 101, dtype=np.int8)
    costs = mask_to_costs(values)
    assert costs[0] == NO_INFORMATION
    assert costs[1] == 0
    assert costs[-1] == LETHAL_OBSTACLE
    # std::round of v * 254 / 100: halves go away from zero (25 -> 63.5 -> 64, 75 -> 190.5 -> 191)
    assert costs[1 + 25] == 64
    assert costs[1 + 75] == 191
    assert costs[1 + 50] == 127
    expected = [int(np.floor(v * 254.0 / 100.0 + 0.5)) for v in range(101)]
    assert costs[1:].tolist() == expected


@pytest.mark.parametrize("value", [-2, 101, 127, -128])
def test_mask_values_outside_minus_one_to_100_are_refused(value):
    with pytest.raises(MapDataError) as error:
        mask_to_costs(np.array([0, value], dtype=np.int8))
    assert error.value.field == "data" and error.value.value == value


def test_world_to_mask_follows_worldToMask():
    mask = FilterMask("map", 3, 2, 0.5, 1.0, -1.0, np.zeros((2, 3), dtype=np.int8))
    assert world_to_mask(mask, 1.0, -1.0) == (0, 0)
    assert world_to_mask(mask, 2.49, -0.01) == (2, 1)
    assert world_to_mask(mask, 2.5, 0.0) is None
    assert world_to_mask(mask, 0.999, 0.0) is None
    assert world_to_mask(mask, 1.2, -1.01) is None
    assert world_to_mask(mask, float("nan"), 0.0) is None


def test_decode_filter_mask_keeps_geometry_and_rows():
    msg = mask_message(np.array([[1, 2, 3], [4, 5, 6]]), resolution=0.25, origin=(2.0, -3.0), frame="odom")
    mask = decode_filter_mask(msg)
    assert (mask.frame_id, mask.size_x, mask.size_y, mask.resolution, mask.origin_x, mask.origin_y) == \
        ("odom", 3, 2, 0.25, 2.0, -3.0)
    assert mask.data[1, 0] == 4
    msg.info.width = 4
    with pytest.raises(MapDataError):
        decode_filter_mask(msg)


def test_filter_info_topic_is_required():
    node = InMemoryHost("/")
    layered = LayeredCostmap("map", False, False)
    layer = KeepoutFilter()
    with pytest.raises(RuntimeError):
        layer.initialize(layered, "costmap/filter", node.child(PRIVATE), node)
    assert any("filter_info_topic" in text for text in node.messages("error"))


def test_defaults_and_subscriptions():
    node, _, layer = make_filter(KeepoutFilter, params={"transform_tolerance": 0.1})
    assert layer.enabled and layer.transform_tolerance == 0.1 and layer.filter_info_topic == INFO_TOPIC
    assert 'KeepoutFilter: Subscribing to "/costmap_filter_info" topic for filter info...' in node.messages("info")
    assert not layer.is_active() and not layer.is_current()
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0), mask_message(np.zeros((2, 2))))
    assert 'KeepoutFilter: Subscribing to "/mask" topic for filter mask...' in node.messages("info")
    assert "KeepoutFilter: Received filter mask from /mask topic." in node.messages("info")
    assert layer.is_active()


def test_a_new_info_message_moves_the_mask_subscription():
    node, _, layer = make_filter(KeepoutFilter)
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0), mask_message(np.zeros((2, 2))))
    node.publish(INFO_TOPIC, info_message(KEEPOUT_FILTER, 0.0, 1.0, mask_topic="/other_mask"), latch=True)
    assert layer.mask_topic == "/other_mask"
    node.publish("/mask", mask_message(np.full((2, 2), 100)))
    assert layer.mask_costs.max() == 0  # the old topic is no longer heard
    node.publish("/other_mask", mask_message(np.full((2, 2), 100)))
    assert layer.mask_costs.min() == LETHAL_OBSTACLE


def test_unreadable_info_is_dropped_with_one_line():
    node, _, layer = make_filter(KeepoutFilter)
    node.publish(INFO_TOPIC, NS(type=0, base=0.0))
    node.publish(INFO_TOPIC, NS(type=0, base=0.0))
    lines = [t for t in node.messages("warn") if "dropping a message from /costmap_filter_info" in t]
    assert len(lines) == 1
    assert layer.mask_topic == ""


def test_reset_resubscribes_and_is_not_current():
    node, layered, layer = make_filter(KeepoutFilter)
    layered.resize_map(2, 2, 1.0, 0.0, 0.0)
    publish_maps(node, info_message(KEEPOUT_FILTER, 0.0, 1.0), mask_message(np.zeros((2, 2))))
    layer.update_costs(layered.get_costmap(), 0, 0, 2, 2)
    assert layer.is_current()
    layer.reset()
    assert not layer.is_current()
    assert layer.is_active()
