"""ros/deferred.py: sensor messages kept for the update loop (no master).

With no loop registered a message is delivered by its receiving thread at
once; with one, it waits for the loop's drain(), which delivers every
waiting message in arrival order, each with its own arrival time as
delivery_time(); the last loop to close delivers what is left; past the
limits the receiving thread drains; two drains never overlap, so the order
holds when two costmaps' loops drain at once.
"""

import threading
import time

import pytest

from costmap_2d_py.ros import deferred


class _Raw:
    def __init__(self, n, size=10):
        self.n = n
        self._buff = b"x" * size


def _recorder():
    got = []

    def deliver(raw):
        got.append((raw.n, deferred.delivery_time()))

    return got, deliver


def test_without_a_loop_the_receiving_thread_delivers_at_once():
    deliveries = deferred.Deliveries()
    got, deliver = _recorder()
    assert deliveries.offer(deliver, _Raw(1), 10, 5.0) is False
    assert got == [] and deliveries.pending() == 0 and deliveries.delivered_at_once == 1


def test_a_loop_gets_every_message_in_order_each_with_its_arrival_time():
    deliveries = deferred.Deliveries()
    drainer = deliveries.drainer()
    got, deliver = _recorder()
    for n in range(5):
        assert deliveries.offer(deliver, _Raw(n), 10, 100.0 + n) is True
    assert got == [] and deliveries.pending() == 5
    drainer.drain()
    assert got == [(n, 100.0 + n) for n in range(5)]
    assert deferred.delivery_time() is None  # outside a delivery
    assert deliveries.pending() == 0 and deliveries.deferred == 5
    drainer.drain()  # nothing waits: nothing happens
    assert len(got) == 5


def test_the_last_loop_to_close_delivers_what_waits_and_later_messages_come_at_once():
    deliveries = deferred.Deliveries()
    first, second = deliveries.drainer(), deliveries.drainer()
    got, deliver = _recorder()
    deliveries.offer(deliver, _Raw(1), 10, 1.0)
    first.close()
    first.close()  # twice is once
    assert got == []  # the other loop still drains
    second.close()
    assert got == [(1, 1.0)]
    assert deliveries.offer(deliver, _Raw(2), 10, 2.0) is False


def test_a_delivery_that_raises_keeps_the_others_waiting_and_the_time_unset():
    deliveries = deferred.Deliveries()
    drainer = deliveries.drainer()
    got, deliver = _recorder()

    def bad(raw):
        raise RuntimeError("broken callback")

    deliveries.offer(bad, _Raw(0), 10, 1.0)
    deliveries.offer(deliver, _Raw(1), 10, 2.0)
    with pytest.raises(RuntimeError):
        drainer.drain()
    assert deferred.delivery_time() is None and deliveries.pending() == 1
    drainer.drain()
    assert got == [(1, 2.0)]


@pytest.mark.parametrize("limit", ["messages", "bytes"])
def test_past_a_limit_the_receiving_thread_drains_everything_then_its_own(limit, monkeypatch):
    monkeypatch.setattr(deferred, "MAX_MESSAGES", 3 if limit == "messages" else 1000)
    monkeypatch.setattr(deferred, "MAX_BYTES", 1000 if limit == "bytes" else 1 << 30)
    deliveries = deferred.Deliveries()
    deliveries.drainer()
    got, deliver = _recorder()
    size = 300 if limit == "bytes" else 1
    for n in range(3):
        deliveries.offer(deliver, _Raw(n), size, float(n))
    assert got == []
    assert deliveries.offer(deliver, _Raw(3), size, 3.0) is True  # the fourth is over the limit
    assert got == [(n, float(n)) for n in range(4)] and deliveries.pending() == 0


def test_two_loops_draining_at_once_keep_the_arrival_order():
    """Two costmaps' loops drain the same queue. A slow delivery in one must
    not let the other deliver later messages first: drains are one at a
    time. (Without the drain lock, the second thread pops message 1 while
    the first still delivers message 0, and 1 lands before 0.)"""
    deliveries = deferred.Deliveries()
    a, b = deliveries.drainer(), deliveries.drainer()
    order = []
    lock = threading.Lock()

    def deliver(raw):
        if raw.n % 10 == 0:
            time.sleep(0.005)  # a slow callback: the other drainer would overtake it
        with lock:
            order.append(raw.n)

    total = 200
    for n in range(total):
        deliveries.offer(deliver, _Raw(n), 1, float(n))
    start = threading.Barrier(2)

    def run(drainer):
        start.wait()
        drainer.drain()

    threads = [threading.Thread(target=run, args=(d,)) for d in (a, b)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert order == list(range(total))


def test_messages_offered_while_a_loop_drains_all_arrive_in_order():
    deliveries = deferred.Deliveries()
    drainer = deliveries.drainer()
    got = []
    done = threading.Event()

    def producer(base):
        for n in range(300):
            deliveries.offer(lambda raw: got.append(raw.n), _Raw(base + n), 1, 0.0)

    def loop():
        while not done.is_set():
            drainer.drain()

    consumer = threading.Thread(target=loop)
    consumer.start()
    producers = [threading.Thread(target=producer, args=(base,)) for base in (0, 1000)]
    for thread in producers:
        thread.start()
    for thread in producers:
        thread.join()
    done.set()
    consumer.join()
    drainer.close()
    assert sorted(got) == list(range(300)) + list(range(1000, 1300))
    for base in (0, 1000):  # each producer's messages in the order it offered them
        mine = [n for n in got if base <= n < base + 300]
        assert mine == sorted(mine)


def test_a_drain_from_inside_a_delivery_goes_on_in_order_and_keeps_each_time():
    """A callback that unsubscribes drains (what waits is delivered first):
    inside a drain that must neither deadlock nor lose the outer message's
    time."""
    deliveries = deferred.Deliveries()
    drainer = deliveries.drainer()
    got = []

    def inner(raw):
        got.append((raw.n, deferred.delivery_time()))

    def outer(raw):
        got.append((raw.n, deferred.delivery_time()))
        deliveries.drain()  # e.g. an unregister() from the callback
        got.append((raw.n, deferred.delivery_time()))

    deliveries.offer(outer, _Raw(0), 1, 10.0)
    deliveries.offer(inner, _Raw(1), 1, 11.0)
    deliveries.offer(inner, _Raw(2), 1, 12.0)
    drainer.drain()
    assert got == [(0, 10.0), (1, 11.0), (2, 12.0), (0, 10.0)]
    assert deferred.delivery_time() is None


def test_a_subscription_that_ends_gets_its_own_messages_without_waiting_for_a_drain():
    """unregister() may run under the costmap's mutex (stop, a reset) while
    the update loop drains a callback that waits for that mutex: taking the
    subscription's own messages must not wait for the drain (it would
    deadlock), and must leave the others in the queue, in order."""
    deliveries = deferred.Deliveries()
    drainer = deliveries.drainer()
    mutex = threading.Lock()
    got = []
    in_drain = threading.Event()

    def needs_the_mutex(raw):
        in_drain.set()
        with mutex:
            got.append(("other", raw.n, deferred.delivery_time()))

    def mine(raw):
        got.append(("mine", raw.n, deferred.delivery_time()))

    deliveries.offer(needs_the_mutex, _Raw(0), 1, 1.0)
    deliveries.offer(mine, _Raw(1), 1, 2.0)
    deliveries.offer(needs_the_mutex, _Raw(2), 1, 3.0)
    deliveries.offer(mine, _Raw(3), 1, 4.0)
    mutex.acquire()  # the thread that ends the subscription holds the mutex
    loop = threading.Thread(target=drainer.drain)
    loop.start()
    assert in_drain.wait(5.0)  # the drain is inside the first callback, waiting for the mutex
    ender = threading.Thread(target=deliveries.deliver_now, args=(mine,))
    ender.start()
    ender.join(5.0)
    finished = not ender.is_alive()
    mutex.release()
    loop.join(5.0)
    assert finished, "deliver_now waited for the drain"
    assert got[:2] == [("mine", 1, 2.0), ("mine", 3, 4.0)]
    assert got[2:] == [("other", 0, 1.0), ("other", 2, 3.0)]
    assert deliveries.pending() == 0
