"""Deterministic interleavings for the race tests: a lock that says who waits for it, and a pause point.

A race test holds one thread at a critical point (`PausePoint`), starts a
second thread that does the conflicting thing, and waits until that thread
has either finished (it did not wait for the lock: the race happens) or is
blocked on the lock under test (`WatchedRLock.wait_blocked_or_done`). Which
of the two it is depends only on the code, never on the scheduler, so the
tests assert outcomes, not timings. The 30 s limits are a safety net that
turns a deadlock into a failure; no test relies on them passing.
"""

import threading
import time

SAFETY_NET_S = 30.0
_POLL_S = 0.005


class WatchedRLock:
    """A re-entrant lock (drop-in for threading.RLock in `with` statements
    and acquire/release) that records which threads are waiting for it."""

    def __init__(self):
        self._lock = threading.RLock()
        self._state = threading.Condition(threading.Lock())
        self._waiting = set()

    def acquire(self, blocking=True, timeout=-1):
        if self._lock.acquire(blocking=False):
            return True
        if not blocking:
            return False
        me = threading.get_ident()
        with self._state:
            self._waiting.add(me)
            self._state.notify_all()
        try:
            return self._lock.acquire(timeout=timeout)
        finally:
            with self._state:
                self._waiting.discard(me)

    def release(self):
        self._lock.release()

    def __enter__(self):
        self.acquire()
        return self

    def __exit__(self, *exc):
        self.release()
        return False

    def is_waiting(self, thread):
        """Whether `thread` is blocked on this lock now."""
        with self._state:
            return thread.ident in self._waiting

    def wait_blocked_or_done(self, thread):
        """Block until `thread` waits for this lock (True) or has ended (False)."""
        deadline = time.monotonic() + SAFETY_NET_S
        with self._state:
            while True:
                if thread.ident in self._waiting:
                    return True
                if not thread.is_alive():
                    return False
                if time.monotonic() > deadline:
                    raise AssertionError("%s neither waited for the lock nor ended: a deadlock?" % thread.name)
                self._state.wait(_POLL_S)


class PausePoint:
    """Holds the first thread that reaches `reached()` (while armed) until
    `release()`; other threads, and later calls, pass straight through."""

    def __init__(self, armed=True):
        self.armed = armed
        self._arrived = threading.Event()
        self._go = threading.Event()
        self.thread = None

    def reached(self):
        if not self.armed or self._arrived.is_set():
            return
        self.thread = threading.current_thread()
        self._arrived.set()
        if not self._go.wait(SAFETY_NET_S):
            raise AssertionError("PausePoint was never released")

    @property
    def arrived(self):
        return self._arrived.is_set()

    def wait_arrived(self, thread=None):
        """Block until a thread is held here; if `thread` ends first, fail."""
        deadline = time.monotonic() + SAFETY_NET_S
        while not self._arrived.wait(_POLL_S):
            if thread is not None and not thread.is_alive():
                raise AssertionError("%s ended without reaching the pause point" % thread.name)
            if time.monotonic() > deadline:
                raise AssertionError("no thread reached the pause point")

    def release(self):
        self._go.set()


def wait_for_one(**conditions):
    """Block until one of the named predicates holds; return its name."""
    deadline = time.monotonic() + SAFETY_NET_S
    while True:
        for name, holds in conditions.items():
            if holds():
                return name
        if time.monotonic() > deadline:
            raise AssertionError("none of %s came to hold: a deadlock?" % ", ".join(conditions))
        time.sleep(_POLL_S)


class Worker(threading.Thread):
    """A daemon thread that keeps what its target returned or raised."""

    def __init__(self, target, name):
        super().__init__(name=name, daemon=True)
        self._target_fn = target
        self.result = None
        self.error = None

    def run(self):
        try:
            self.result = self._target_fn()
        except BaseException as exc:  # noqa: BLE001  reported by the test that joins it
            self.error = exc

    def finish(self):
        """Join (safety net: SAFETY_NET_S) and return the result; re-raise an error."""
        self.join(SAFETY_NET_S)
        if self.is_alive():
            raise AssertionError("%s did not end: a deadlock?" % self.name)
        if self.error is not None:
            raise self.error
        return self.result


def start(target, name):
    worker = Worker(target, name)
    worker.start()
    return worker
