"""Sensor messages handed to the update loop, to be processed where it runs.

A costmap uses its sensors' observations only in its update cycle. The
reference processes each message at once in a callback thread (projected,
transformed, buffered), and so did this package: every scan woke its
topic's thread to run the whole sensor path on its own, a few milliseconds
after the tf messages and tens of milliseconds before the cycle. On a
machine where the first pass through code after a wake is what costs (a
VM's vCPU that idled has cold caches; see bench/README), that is one more
cold pass per message.

Here a live RosHost's sensor subscriptions (the raw ones:
sensor_data.WIRE_DECODERS) give their messages to the process's one
Deliveries while an update loop runs (`drainer()`), with the ROS time at
which each came. The loop delivers them (`Drainer.drain()`) at the start of
each of its iterations, before the cycle, in the order they came, and each
callback sees, as host.now(), the time its message came (`delivery_time()`),
so what it computes (an observation buffer's last update, a wait queue's
age check, a throttled line) is what it would have computed then. With no
loop running (none started, update_frequency 0, all shut down) messages are
delivered at once, as before.

A subscription that ends (its layer deactivated, reset or shut down)
first has its own waiting messages delivered, by the thread that ends it
(`deliver_now`), as the reference's messages were already in their
buffers when it unsubscribed. That thread may hold the costmap's mutex
(Costmap2DROS.stop, a reset): it does not wait for a drain in progress.

At most MAX_MESSAGES or MAX_BYTES wait: a message beyond them makes the
receiving thread deliver everything waiting, then its own (a cycle that
takes seconds delays nothing by more than that). Drains never overlap, so
the order holds whoever drains.
"""

import collections
import threading

MAX_MESSAGES = 256
MAX_BYTES = 64 << 20

_local = threading.local()


def delivery_time():
    """The ROS time (rospy.Time) at which the message whose callback this
    thread runs now came, or None outside a deferred delivery."""
    return getattr(_local, "time", None)


def _deliver_at(deliver, raw, now):
    """deliver(raw) with delivery_time() giving `now` meanwhile (the time
    of an enclosing delivery is back afterwards)."""
    outer = getattr(_local, "time", None)
    _local.time = now
    try:
        deliver(raw)
    finally:
        _local.time = outer


class Drainer:
    """An update loop's registration: drain() each iteration, close() when it ends."""

    def __init__(self, deliveries):
        self._deliveries = deliveries
        self._closed = False

    def drain(self):
        self._deliveries.drain()

    def close(self):
        """Stop taking messages for this loop; what waits is delivered now
        when no other loop is left to do it."""
        if self._closed:
            return
        self._closed = True
        self._deliveries.unregister()


class Deliveries:
    """The waiting messages of a process: (deliver, raw, size, time), in arrival order."""

    def __init__(self):
        self._lock = threading.Lock()  # the queue and the count of loops
        # one drain at a time, so arrival order holds; re-entrant: a callback
        # that unsubscribes (which drains first) runs inside a drain
        self._drain_lock = threading.RLock()
        self._queue = collections.deque()
        self._bytes = 0
        self._drainers = 0
        self.deferred = 0  # statistics (tests)
        self.delivered_at_once = 0

    def drainer(self):
        with self._lock:
            self._drainers += 1
        return Drainer(self)

    def unregister(self):
        with self._lock:
            self._drainers -= 1
            last = self._drainers == 0
        if last:
            self.drain()

    def offer(self, deliver, raw, size, now):
        """Keep `raw` for deliver(raw) at the next drain (True), or False
        when no loop drains: the caller delivers it now. Over the limits the
        caller's thread drains everything first (True: its message was
        delivered too)."""
        with self._lock:
            if self._drainers == 0:
                self.delivered_at_once += 1
                return False
            self._queue.append((deliver, raw, size, now))
            self._bytes += size
            self.deferred += 1
            full = len(self._queue) > MAX_MESSAGES or self._bytes > MAX_BYTES
        if full:
            self.drain()
        return True

    def deliver_now(self, deliver):
        """Take the waiting messages whose deliver is `deliver` (one
        subscription's) out of the queue and deliver them in this thread,
        oldest first, each with its time; the others stay. Never waits for
        a drain in progress."""
        with self._lock:
            mine = [item for item in self._queue if item[0] == deliver]
            if not mine:
                return
            self._queue = collections.deque(item for item in self._queue if item[0] != deliver)
            self._bytes -= sum(item[2] for item in mine)
        for deliver_one, raw, _, now in mine:
            _deliver_at(deliver_one, raw, now)

    def pending(self):
        with self._lock:
            return len(self._queue)

    def drain(self):
        """Deliver every waiting message, oldest first, each with its time."""
        with self._drain_lock:
            while True:
                with self._lock:
                    if not self._queue:
                        return
                    deliver, raw, size, now = self._queue.popleft()
                    self._bytes -= size
                _deliver_at(deliver, raw, now)


_process = Deliveries()


def process_deliveries():
    """The process's Deliveries (every RosHost subscription of it)."""
    return _process
