"""Tests of ros/costmap_subscriber.py: the mirror built from costmap_raw + costmap_raw_updates, no master.

Messages are real costmap_2d_py/Costmap and CostmapUpdate messages,
serialized and deserialized as rospy hands them over (data as bytes),
delivered through an InMemoryHost. The grid they describe is kept here as a
plain numpy array, and the mirror is compared with it cell by cell.
"""

import io
import threading

import genpy
import numpy as np
import pytest

from costmap_2d_py.collision import CollisionCheckerException
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.ros import conversions
from costmap_2d_py.ros.costmap_subscriber import CostmapChange, CostmapSubscriber
from costmap_2d_py.ros.publisher import make_costmap_raw, make_costmap_update

TOPIC = "/costmap_node/costmap/costmap_raw"
Costmap = conversions.package_message_class("Costmap")
CostmapUpdate = conversions.package_message_class("CostmapUpdate")


def wire(msg):
    """msg as a subscriber receives it: serialized, then deserialized into a new message."""
    buff = io.BytesIO()
    msg.serialize(buff)
    received = {Costmap._type: Costmap, CostmapUpdate._type: CostmapUpdate}[msg._type]()  # the plain classes
    received.deserialize(buff.getvalue())
    return received


def stamp_s(stamp_ns):
    return genpy.Time(stamp_ns // 10 ** 9, stamp_ns % 10 ** 9)


def full_msg(costs, resolution=0.05, origin=(0.0, 0.0), stamp_ns=1, frame_id="map"):
    """A Costmap message of the (size_y, size_x) uint8 `costs`, built as the node builds its own."""
    stamp = stamp_s(stamp_ns)
    return wire(conversions.costmap_raw_message(make_costmap_raw(
        frame_id, stamp, "master", stamp, stamp, float(np.float32(resolution)), costs.shape[1], costs.shape[0],
        origin[0], origin[1], np.ascontiguousarray(costs, dtype=np.uint8).reshape(-1))))


def update_msg(x, y, window, stamp_ns=2, frame_id="map"):
    return wire(conversions.costmap_update_message(make_costmap_update(
        frame_id, stamp_s(stamp_ns), x, y, window.shape[1], window.shape[0],
        np.ascontiguousarray(window, dtype=np.uint8).reshape(-1))))


def make(callback=None):
    host = InMemoryHost("/client")
    return host, CostmapSubscriber(TOPIC, host=host, callback=callback)


def test_full_grid_then_updates_mirror_exactly():
    changes = []
    host, sub = make(changes.append)
    assert not sub.is_costmap_received()
    rng = np.random.default_rng(1)
    grid = rng.integers(0, 256, size=(30, 40), dtype=np.uint8)
    host.publish(TOPIC, full_msg(grid, resolution=0.1, origin=(-1.5, 2.25), stamp_ns=5 * 10 ** 9))
    costmap = sub.get_costmap()
    assert (costmap.size_x, costmap.size_y) == (40, 30)
    assert costmap.resolution == float(np.float32(0.1))
    assert (costmap.origin_x, costmap.origin_y) == (-1.5, 2.25)
    assert np.array_equal(costmap.costmap, grid)
    assert sub.get_frame_id() == "map" and sub.get_stamp_ns() == 5 * 10 ** 9
    assert sub.get_metadata()["layer"] == "master"
    for k in range(50):
        x, y = int(rng.integers(0, 40)), int(rng.integers(0, 30))
        w, h = int(rng.integers(0, 41 - x)), int(rng.integers(0, 31 - y))
        window = rng.integers(0, 256, size=(h, w), dtype=np.uint8)
        grid[y:y + h, x:x + w] = window
        host.publish(TOPIC + "_updates", update_msg(x, y, window, stamp_ns=6 * 10 ** 9 + k))
        assert np.array_equal(sub.get_costmap().costmap, grid), k
    assert changes[0] == CostmapChange("full", 0, 0, 40, 30, 5 * 10 ** 9)
    assert changes[1].kind == "update" and len(changes) == 51
    assert (sub.full_grids, sub.updates, sub.dropped) == (1, 50, 0)


def test_a_full_grid_resets_size_and_origin():
    host, sub = make()
    host.publish(TOPIC, full_msg(np.full((10, 10), 7, np.uint8), stamp_ns=1))
    first = sub.get_costmap()
    moved = np.arange(12 * 8, dtype=np.uint8).reshape(8, 12)
    host.publish(TOPIC, full_msg(moved, resolution=0.2, origin=(3.0, -4.0), stamp_ns=2))
    costmap = sub.get_costmap()
    assert (costmap.size_x, costmap.size_y, costmap.origin_x, costmap.origin_y) == (12, 8, 3.0, -4.0)
    assert costmap.resolution == float(np.float32(0.2))
    assert np.array_equal(costmap.costmap, moved)
    # the earlier snapshot is its own grid, unchanged
    assert first.size_x == 10 and np.all(first.costmap == 7)
    # same geometry, new costs: no resize, every cell replaced
    host.publish(TOPIC, full_msg(moved[::-1].copy(), resolution=0.2, origin=(3.0, -4.0), stamp_ns=3))
    assert np.array_equal(sub.get_costmap().costmap, moved[::-1])


def test_updates_that_do_not_fit_or_come_first_are_dropped_with_a_throttled_warning():
    host, sub = make()
    host.publish(TOPIC + "_updates", update_msg(0, 0, np.ones((2, 2), np.uint8), stamp_ns=1))
    host.publish(TOPIC + "_updates", update_msg(0, 0, np.ones((2, 2), np.uint8), stamp_ns=2))
    assert not sub.is_costmap_received()
    with pytest.raises(CollisionCheckerException):
        sub.get_costmap()
    warnings = host.messages("warn")
    assert len(warnings) == 1 and "no full grid" in warnings[0] and TOPIC in warnings[0]

    grid = np.zeros((10, 20), np.uint8)
    host.publish(TOPIC, full_msg(grid, stamp_ns=10))
    assert np.array_equal(sub.get_costmap().costmap, grid)  # the early updates are older: not written
    for x, y, shape in ((19, 0, (1, 2)), (0, 9, (2, 1)), (15, 5, (6, 6))):
        host.publish(TOPIC + "_updates", update_msg(x, y, np.full(shape, 254, np.uint8), stamp_ns=11))
    assert np.array_equal(sub.get_costmap().costmap, grid)
    assert sub.dropped == 5 and sub.updates == 0
    outside = [w for w in host.messages("warn") if "outside the 20 x 10 grid" in w]
    assert len(outside) == 1 and "x+size_x = 19+2" in outside[0]
    host.advance(5.0)
    host.publish(TOPIC + "_updates", update_msg(0, 9, np.full((2, 1), 254, np.uint8), stamp_ns=12))
    assert len([w for w in host.messages("warn") if "outside" in w]) == 2  # the throttle period is over


def test_malformed_messages_are_dropped():
    host, sub = make()
    host.publish(TOPIC, full_msg(np.full((4, 5), 9, np.uint8)))
    bad = full_msg(np.zeros((4, 5), np.uint8))
    bad.data = bad.data[:-1]
    host.publish(TOPIC, bad)
    bad_res = full_msg(np.zeros((4, 5), np.uint8), resolution=0.0)
    host.publish(TOPIC, bad_res)
    bad_update = update_msg(0, 0, np.zeros((2, 2), np.uint8))
    bad_update.data = b"\x00" * 5
    host.publish(TOPIC + "_updates", bad_update)
    assert np.all(sub.get_costmap().costmap == 9)
    assert sub.dropped == 3 and sub.full_grids == 1
    text = " ".join(host.messages("warn"))
    assert "len(data) is 19" in text and "metadata.resolution is 0.0" in text and "len(data) is 5" in text


def test_updates_delivered_before_their_full_grid_are_written_again():
    host, sub = make()
    host.publish(TOPIC, full_msg(np.zeros((10, 10), np.uint8), stamp_ns=100))
    # published in this order: full grid (stamp 200, new origin), update 210, update 220;
    # delivered: the updates first (they fit the old grid), then the full grid
    regrid = np.full((10, 10), 3, np.uint8)
    first = np.full((2, 3), 100, np.uint8)
    second = np.full((1, 1), 200, np.uint8)
    host.publish(TOPIC + "_updates", update_msg(1, 1, first, stamp_ns=210))
    host.publish(TOPIC + "_updates", update_msg(2, 2, second, stamp_ns=220))
    host.publish(TOPIC, full_msg(regrid, origin=(0.5, 0.0), stamp_ns=200))
    want = regrid.copy()
    want[1:3, 1:4] = 100
    want[2, 2] = 200
    costmap = sub.get_costmap()
    assert costmap.origin_x == 0.5 and np.array_equal(costmap.costmap, want)
    assert sub.get_stamp_ns() == 220
    # an older update kept from before is not written over a newer full grid
    host.publish(TOPIC, full_msg(np.full((10, 10), 4, np.uint8), origin=(0.5, 0.0), stamp_ns=300))
    assert np.all(sub.get_costmap().costmap == 4)


def test_costs_are_decoded_without_a_copy():
    msg = full_msg(np.arange(60, dtype=np.uint8).reshape(6, 10))
    assert isinstance(msg.data, bytes)
    geometry, costs = conversions.costmap_to_array(msg)
    assert geometry == (10, 6, float(np.float32(0.05)), 0.0, 0.0)
    assert costs.base is not None and np.shares_memory(costs, np.frombuffer(msg.data, np.uint8))
    x, y, window = conversions.costmap_update_to_array(update_msg(3, 4, np.full((2, 5), 8, np.uint8)))
    assert (x, y, window.shape, int(window.sum())) == (3, 4, (2, 5), 80)


def test_snapshots_are_shared_until_a_change_and_read_only():
    host, sub = make()
    host.publish(TOPIC, full_msg(np.zeros((5, 5), np.uint8)))
    one, two = sub.get_costmap(), sub.get_costmap()
    assert one is two
    with pytest.raises(ValueError):
        one.costmap[0, 0] = 1
    host.publish(TOPIC + "_updates", update_msg(0, 0, np.full((1, 1), 9, np.uint8)))
    three = sub.get_costmap()
    assert three is not one and three.get_cost(0, 0) == 9 and one.get_cost(0, 0) == 0
    assert three.copy().costmap.flags.writeable


def test_readers_never_see_a_half_applied_update():
    host, sub = make()
    size = 300
    host.publish(TOPIC, full_msg(np.zeros((size, size), np.uint8)))
    torn = []
    done = threading.Event()

    def read():
        while not done.is_set():
            costs = sub.get_costmap().costmap
            if costs.min() != costs.max():
                torn.append((int(costs.min()), int(costs.max())))

    readers = [threading.Thread(target=read) for _ in range(2)]
    for reader in readers:
        reader.start()
    for k in range(1, 200):
        # each update writes the whole grid with one value
        sub.costmap_update_callback(update_msg(0, 0, np.full((size, size), k % 256, np.uint8), stamp_ns=k))
    done.set()
    for reader in readers:
        reader.join()
    assert torn == []
    assert np.all(sub.get_costmap().costmap == 199)


def test_shutdown_unsubscribes():
    host, sub = make()
    sub.shutdown()
    host.publish(TOPIC, full_msg(np.zeros((2, 2), np.uint8)))
    assert not sub.is_costmap_received()
