"""SpeedFilter: Nav2's speed_filter_test.cpp scenarios, the published numbers exactly."""

import numpy as np
import pytest

from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.filters.costmap_filter import SPEED_FILTER_ABSOLUTE, SPEED_FILTER_PERCENT
from costmap_2d_py.filters.speed_filter import NO_SPEED_LIMIT, SpeedFilter
from costmap_2d_py.host import StaticTransforms
from filter_test_helpers import INFO_TOPIC, MASK_TOPIC, info_message, make_filter, mask_message, publish_maps

WIDTH, HEIGHT = 10, 11
SPEED_LIMIT_TOPIC = "/speed_limit"
TRANSLATION = (1.0, 1.0)


def mask_data(x, y):
    """Nav2's TestMask::makeData: x + (y - 1) * width + 1 for rows y >= 1."""
    return x + (y - 1) * WIDTH + 1


def make_test_mask():
    """Row 0: -1 then zeros; rows 1..10: 1..100."""
    data = np.zeros((HEIGHT, WIDTH), dtype=np.int8)
    data[0, 0] = -1
    for y in range(1, HEIGHT):
        for x in range(WIDTH):
            data[y, x] = mask_data(x, y)
    return data


class Rig:
    """A SpeedFilter, its master grid (14 x 15 cells at -2, -2) and the speed limits it published."""

    def __init__(self, filter_type, base, multiplier, global_frame="map", transforms=None):
        self.node, _, self.filter = make_filter(SpeedFilter, global_frame, {"speed_limit_topic": "speed_limit"},
                                                transforms=transforms)
        self.received = []
        self.node.subscribe(SPEED_LIMIT_TOPIC, "costmap_2d_py/SpeedLimit", self.received.append)
        publish_maps(self.node, info_message(filter_type, base, multiplier), mask_message(make_test_mask()))
        self.master = Costmap2D(WIDTH + 4, HEIGHT + 4, 1.0, -2.0, -2.0)

    def at(self, x, y):
        """Process at pose (x, y); the message published, or None."""
        before = len(self.received)
        self.filter.process(self.master, 0, 0, WIDTH + 4, HEIGHT + 4, (x, y, 0.0))
        assert len(self.received) - before in (0, 1)
        return self.received[-1] if len(self.received) > before else None


def expected_limit(filter_type, base, multiplier, x, y):
    """cost * multiplier + base with the message's float32 base and multiplier, out-of-range -> no limit."""
    limit = mask_data(x, y) * float(np.float32(multiplier)) + float(np.float32(base))
    if filter_type == SPEED_FILTER_PERCENT and not 0.0 <= limit <= 100.0:
        return NO_SPEED_LIMIT
    if filter_type == SPEED_FILTER_ABSOLUTE and limit < 0.0:
        return NO_SPEED_LIMIT
    return limit


def verify(message, filter_type, base, multiplier, x, y):
    assert message is not None
    assert message.percentage == (filter_type == SPEED_FILTER_PERCENT)
    assert message.speed_limit == expected_limit(filter_type, base, multiplier, x, y)
    assert message.header.frame_id == "map" or message.header.frame_id == "odom"


def full_mask(rig, filter_type, base, multiplier, tr_x=0.0, tr_y=0.0):
    """Nav2's testFullMask."""
    assert rig.at(1 - tr_x, -tr_y) is None  # data 0: no limit, as before: nothing sent
    for y in range(1, HEIGHT):
        for x in range(WIDTH):
            verify(rig.at(x - tr_x, y - tr_y), filter_type, base, multiplier, x, y)
    message = rig.at(1 - tr_x, -tr_y)
    assert message is not None and message.speed_limit == NO_SPEED_LIMIT
    assert rig.at(-tr_x, -tr_y) is None  # data -1: an error, nothing sent
    assert rig.received[-1].speed_limit == NO_SPEED_LIMIT
    assert any("Found unknown cell in filter_mask[0, 0]" in text for text in rig.node.messages("error"))
    assert len(rig.received) == (HEIGHT - 1) * WIDTH + 1


def simple_mask(rig, filter_type, base, multiplier):
    """Nav2's testSimpleMask."""
    assert rig.at(1, 0) is None
    x, y = WIDTH // 2 - 1, HEIGHT // 2 - 1
    verify(rig.at(x, y), filter_type, base, multiplier, x, y)
    x, y = WIDTH - 1, HEIGHT - 1
    verify(rig.at(x, y), filter_type, base, multiplier, x, y)
    assert rig.at(1, 0).speed_limit == NO_SPEED_LIMIT
    assert rig.at(0, 0) is None


def incorrect_limits(rig, filter_type, base, multiplier):
    """Nav2's testIncorrectLimits: a correct point, data 1 (< 0), a correct point, data 100 (> 100 %)."""
    for x, y in ((WIDTH // 2 - 1, HEIGHT // 2 - 1), (0, 1), (WIDTH // 2 - 1, HEIGHT // 2 - 1), (WIDTH - 1, HEIGHT - 1)):
        verify(rig.at(x, y), filter_type, base, multiplier, x, y)


def test_percent_speed_limit():
    rig = Rig(SPEED_FILTER_PERCENT, 0.0, 1.0)
    assert rig.filter.is_active()
    full_mask(rig, SPEED_FILTER_PERCENT, 0.0, 1.0)
    # the published values are the mask's: 1 .. 100 percent
    assert [m.speed_limit for m in rig.received[:-1]] == [float(v) for v in range(1, 101)]


def test_incorrect_percent_speed_limit():
    rig = Rig(SPEED_FILTER_PERCENT, -50.0, 2.0)
    incorrect_limits(rig, SPEED_FILTER_PERCENT, -50.0, 2.0)
    assert [m.speed_limit for m in rig.received] == [20.0, 0.0, 20.0, 0.0]


def test_absolute_speed_limit():
    rig = Rig(SPEED_FILTER_ABSOLUTE, 1.23, 4.5)
    full_mask(rig, SPEED_FILTER_ABSOLUTE, 1.23, 4.5)
    assert rig.received[0].speed_limit == 1 * 4.5 + float(np.float32(1.23))


def test_incorrect_absolute_speed_limit():
    rig = Rig(SPEED_FILTER_ABSOLUTE, -50.0, 2.0)
    incorrect_limits(rig, SPEED_FILTER_ABSOLUTE, -50.0, 2.0)
    assert [m.speed_limit for m in rig.received] == [20.0, 0.0, 20.0, 150.0]


def test_out_of_bounds():
    rig = Rig(SPEED_FILTER_PERCENT, 0.0, 1.0)
    x, y = WIDTH // 2 - 1, HEIGHT // 2 - 1
    verify(rig.at(x, y), SPEED_FILTER_PERCENT, 0.0, 1.0, x, y)
    assert rig.at(-2.0, -2.0) is None
    assert rig.at(WIDTH + 1.0, HEIGHT + 1.0) is None
    assert len(rig.received) == 1


def test_info_republished():
    rig = Rig(SPEED_FILTER_ABSOLUTE, 1.23, 4.5)
    rig.node.publish(INFO_TOPIC, info_message(SPEED_FILTER_PERCENT, 0.1, 0.2), latch=True)
    assert rig.filter.is_active()
    simple_mask(rig, SPEED_FILTER_PERCENT, 0.1, 0.2)


def test_mask_republished():
    rig = Rig(SPEED_FILTER_ABSOLUTE, 1.23, 4.5)
    rig.node.publish(MASK_TOPIC, mask_message(make_test_mask()), latch=True)
    simple_mask(rig, SPEED_FILTER_ABSOLUTE, 1.23, 4.5)


def test_incorrect_filter_type():
    rig = Rig(5, 1.23, 4.5)
    assert not rig.filter.is_active()
    assert "SpeedFilter: Mode is not supported" in rig.node.messages("error")
    assert rig.at(1, 1) is None
    assert "SpeedFilter: Filter mask was not received" in rig.node.messages("warn")


def test_different_frame():
    transforms = StaticTransforms()
    transforms.set("map", "odom", (TRANSLATION[0], TRANSLATION[1], 0.0))
    rig = Rig(SPEED_FILTER_PERCENT, 0.0, 1.0, global_frame="odom", transforms=transforms)
    full_mask(rig, SPEED_FILTER_PERCENT, 0.0, 1.0, *TRANSLATION)
    assert rig.received[0].header.frame_id == "odom"


def test_no_transform_publishes_nothing():
    rig = Rig(SPEED_FILTER_PERCENT, 0.0, 1.0, global_frame="elsewhere")
    assert rig.at(4, 4) is None
    assert any("failed to get costmap frame (elsewhere) transformation to mask frame (map)" in text
               for text in rig.node.messages("error"))


def test_message_is_stamped_now_and_goes_through_update_costs():
    rig = Rig(SPEED_FILTER_ABSOLUTE, 0.0, 0.5)
    rig.node.set_time(12.5)
    rig.filter.update_bounds(3.2, 4.7, 0.0, 0.0, 0.0, 1.0, 1.0)
    rig.filter.update_costs(rig.master, 0, 0, 1, 1)
    message = rig.received[-1]
    assert message.header.stamp == 12.5
    assert message.speed_limit == mask_data(3, 4) * 0.5
    assert rig.filter.is_current()
    # the master grid is left alone
    assert int(np.count_nonzero(rig.master.costmap)) == 0


@pytest.mark.parametrize("base, multiplier", [(0.0, 1.0), (1.23, 4.5)])
def test_deactivate_unsubscribes_and_activate_resubscribes(base, multiplier):
    rig = Rig(SPEED_FILTER_ABSOLUTE, base, multiplier)
    rig.filter.deactivate()
    assert rig.filter.speed_limit_pub is None
    rig.filter.activate()
    # the latched info and mask come again
    x, y = 2, 3
    verify(rig.at(x, y), SPEED_FILTER_ABSOLUTE, base, multiplier, x, y)
