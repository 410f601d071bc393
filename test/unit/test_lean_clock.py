"""ros/lean_clock.py: rospy's simulated time from /clock, and waits woken only when due (no master)."""

import threading
import types

import pytest
import rospy
import rospy.impl.simtime
import rospy.rostime
from rosgraph_msgs.msg import Clock

from costmap_2d_py.host import WakingEvent
from costmap_2d_py.ros import lean_clock

NS = 1000000000


class CountingCondition(threading.Condition):
    def __init__(self):
        super().__init__()
        self.notified = 0

    def notify_all(self):
        self.notified += 1
        super().notify_all()


class FakeSubscriberImpl:
    """rospy's _SubscriberImpl's callback list, copied on change as rospy does."""

    def __init__(self, callbacks):
        self.callbacks = list(callbacks)

    def add_callback(self, cb, cb_args):
        self.callbacks = self.callbacks + [(cb, cb_args)]

    def remove_callback(self, cb, cb_args):
        self.callbacks = [c for c in self.callbacks if c != (cb, cb_args)]

    def deliver(self, msg):
        for cb, args in self.callbacks:
            cb(msg) if args is None else cb(msg, args)


@pytest.fixture
def sim_time(monkeypatch):
    """Simulated time at 100 s, a fresh condition, no lean clock installed."""
    cond = CountingCondition()
    monkeypatch.setattr(rospy.rostime, "_rostime_cond", cond)
    monkeypatch.setattr(rospy.rostime, "_rostime_current", rospy.Time(100, 0))
    monkeypatch.setattr(rospy.rostime, "_rostime_initialized", True)
    monkeypatch.setattr(lean_clock, "_state", None)
    return cond


def clock(secs, nsecs=0):
    return Clock(clock=rospy.Time(secs, nsecs))


SHUTDOWN_HOOKS = []


def installed_clock():
    impl = FakeSubscriberImpl([(rospy.impl.simtime._set_rostime_clock_wrapper, None)])
    del SHUTDOWN_HOOKS[:]
    assert lean_clock.install(types.SimpleNamespace(impl=impl), add_shutdown_hook=SHUTDOWN_HOOKS.append)
    assert SHUTDOWN_HOOKS == [lean_clock._state.release_all]
    return impl


def start_wait(deadline_ns, since_ns, stop=None):
    stop = stop or threading.Event()
    done = threading.Event()

    def run():
        lean_clock.wait_until_ns(deadline_ns, since_ns, stop, lambda: False)
        done.set()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, done, stop


def wait_registered(count=1):
    for _ in range(500):
        with lean_clock._state.cond:
            if len(lean_clock._state.waiters) == count:
                return
        threading.Event().wait(0.01)
    raise AssertionError("the waiter never registered")


def test_install_replaces_rospys_callback(sim_time):
    impl = installed_clock()
    assert [cb for cb, _ in impl.callbacks] == [lean_clock._state.on_clock]
    assert lean_clock.installed()
    assert lean_clock.install(types.SimpleNamespace(impl=impl), add_shutdown_hook=SHUTDOWN_HOOKS.append)
    assert len(impl.callbacks) == 1 and len(SHUTDOWN_HOOKS) == 1  # again: nothing changes


def test_no_clock_subscription_is_wall_clock(sim_time, monkeypatch):
    monkeypatch.setattr(rospy.impl.simtime, "_clock_sub", None, raising=False)
    assert lean_clock.install() is False
    assert not lean_clock.installed()
    with pytest.raises(RuntimeError):
        lean_clock.wait_until_ns(0, 0, threading.Event())


@pytest.mark.parametrize("secs, nsecs", [(0, 0), (1000, 200000000), (4294967295, 999999999), (7, 2500000000)])
def test_time_as_rospy_stores_it(sim_time, secs, nsecs):
    impl = installed_clock()
    # genpy's deserializer hands secs and nsecs as read from the wire: an
    # out-of-range nsecs can come, which rospy normalises
    impl.deliver(types.SimpleNamespace(clock=types.SimpleNamespace(secs=secs, nsecs=nsecs)))
    now = rospy.get_rostime()
    expected = rospy.Time(secs, nsecs)
    assert type(now) is rospy.Time
    assert (now.secs, now.nsecs) == (expected.secs, expected.nsecs)
    assert rospy.Time.now().to_nsec() == secs * NS + nsecs


def test_rospy_waiters_are_notified_and_nobody_else(sim_time):
    impl = installed_clock()
    impl.deliver(clock(101))
    assert sim_time.notified == 0  # nobody waits on rospy's condition: no notify
    woke = threading.Event()

    def rospy_style_sleeper():
        with sim_time:
            sim_time.wait(30.0)
        woke.set()

    thread = threading.Thread(target=rospy_style_sleeper, daemon=True)
    thread.start()
    for _ in range(500):
        with sim_time:
            if sim_time._waiters:
                break
        threading.Event().wait(0.01)
    impl.deliver(clock(102))
    thread.join(10.0)
    assert woke.is_set() and sim_time.notified == 1


def test_wakes_on_the_clock_that_is_due(sim_time):
    impl = installed_clock()
    deadline = 100 * NS + 200000000
    thread, done, _ = start_wait(deadline, 100 * NS)
    wait_registered()
    impl.deliver(clock(100, 100000000))  # not due: the waiter stays
    thread.join(0.3)
    assert not done.is_set() and len(lean_clock._state.waiters) == 1
    impl.deliver(clock(100, 200000000))  # due exactly at the deadline
    thread.join(10.0)
    assert done.is_set() and lean_clock._state.waiters == []


def test_wakes_when_time_goes_back(sim_time):
    impl = installed_clock()
    thread, done, _ = start_wait(200 * NS, 100 * NS)
    wait_registered()
    impl.deliver(clock(99, 999999999))
    thread.join(10.0)
    assert done.is_set()


def test_already_due_returns_at_once(sim_time):
    installed_clock()
    lean_clock.wait_until_ns(100 * NS, 0, threading.Event(), lambda: False)
    lean_clock.wait_until_ns(300 * NS, 150 * NS, threading.Event(), lambda: False)  # time is before since
    assert lean_clock._state.waiters == []


def test_stop_and_shutdown_end_the_wait(sim_time):
    installed_clock()
    thread, done, stop = start_wait(500 * NS, 0)
    wait_registered()
    stop.set()
    thread.join(10.0)
    assert done.is_set() and lean_clock._state.waiters == []
    shutdown = threading.Event()
    thread = threading.Thread(target=lean_clock.wait_until_ns,
                              args=(500 * NS, 0, threading.Event(), shutdown.is_set), daemon=True)
    thread.start()
    wait_registered()
    shutdown.set()
    thread.join(10.0)
    assert not thread.is_alive() and lean_clock._state.waiters == []


def test_no_wake_is_lost_to_a_clock_racing_the_wait(sim_time):
    # the loop's pattern: a wait for the next tick while that tick's /clock
    # arrives at any moment; a wake lost between the time read and the
    # registration would leave the waiter asleep for good (it only polls stop)
    impl = installed_clock()
    for k in range(1, 301):
        deadline = (100 + k) * NS
        go = threading.Event()
        sender = threading.Thread(target=lambda d=deadline: (go.wait(), impl.deliver(clock(d // NS))),
                                  daemon=True)
        sender.start()
        thread, done, _ = start_wait(deadline, 0)
        go.set()
        thread.join(10.0)
        sender.join(10.0)
        assert done.is_set(), "wait %d missed its /clock" % k
    assert lean_clock._state.waiters == []


def test_a_closed_clock_subscription_is_left_alone(sim_time):
    class Closed(FakeSubscriberImpl):
        def add_callback(self, cb, cb_args):
            raise rospy.ROSException("subscriber [/clock] has been closed")

    impl = Closed([(rospy.impl.simtime._set_rostime_clock_wrapper, None)])
    assert lean_clock.install(types.SimpleNamespace(impl=impl), add_shutdown_hook=SHUTDOWN_HOOKS.append) is False
    assert not lean_clock.installed()
    assert impl.callbacks == [(rospy.impl.simtime._set_rostime_clock_wrapper, None)]


class CountingShutdown:
    """An is_shutdown that counts how often the wait looks at it."""

    def __init__(self):
        self.looks = 0

    def __call__(self):
        self.looks += 1
        return False


def test_a_waking_stop_ends_the_wait_without_the_wait_looking_at_it(sim_time):
    """With a WakingEvent for stop and rospy's shutdown hooked, a waiting
    loop sleeps until its /clock or its stop: no look every STOP_CHECK_S
    (with a plain Event it looks at stop and shutdown every 50 ms)."""
    installed_clock()
    stop = WakingEvent()
    shutdown = CountingShutdown()
    thread = threading.Thread(target=lean_clock.wait_until_ns, args=(500 * NS, 0, stop, shutdown), daemon=True)
    thread.start()
    wait_registered()
    thread.join(8 * lean_clock.STOP_CHECK_S)
    assert thread.is_alive() and shutdown.looks == 0
    stop.set()
    thread.join(lean_clock.BACKSTOP_S / 2)  # the set itself ends it, not the backstop
    assert not thread.is_alive() and shutdown.looks == 0 and lean_clock._state.waiters == []
    # a stop already set ends the wait at once
    lean_clock.wait_until_ns(500 * NS, 0, stop, shutdown)
    assert lean_clock._state.waiters == []


def test_a_plain_stop_is_still_looked_at(sim_time):
    installed_clock()
    shutdown = CountingShutdown()
    thread = threading.Thread(target=lean_clock.wait_until_ns, args=(500 * NS, 0, threading.Event(), shutdown),
                              daemon=True)
    thread.start()
    wait_registered()
    thread.join(6 * lean_clock.STOP_CHECK_S)
    assert shutdown.looks >= 2
    lean_clock._state.release_all()
    thread.join(10.0)
    assert not thread.is_alive()


def test_rospys_shutdown_ends_every_wait(sim_time):
    impl = installed_clock()
    waits = [start_wait(500 * NS, 0, WakingEvent()) for _ in range(3)]
    wait_registered(3)
    for hook in SHUTDOWN_HOOKS:
        hook("test shutdown")
    for thread, done, _ in waits:
        thread.join(lean_clock.BACKSTOP_S / 2)
        assert done.is_set()
    assert lean_clock._state.waiters == []
    impl.deliver(clock(600))  # a /clock after it releases nothing twice
    assert lean_clock._state.waiters == []


def test_a_stop_racing_the_clock_releases_the_wait_once(sim_time):
    impl = installed_clock()
    for k in range(1, 201):
        stop = WakingEvent()
        thread, done, _ = start_wait((100 + k) * NS, 0, stop)
        wait_registered()
        errors = []

        def set_stop():
            try:
                stop.set()
            except Exception as error:  # a double release: RuntimeError("release unlocked lock")
                errors.append(error)

        racer = threading.Thread(target=set_stop, daemon=True)
        racer.start()
        impl.deliver(clock(100 + k))  # a double release would raise here or in the racer
        racer.join(10.0)
        thread.join(10.0)
        assert done.is_set() and not errors, "wait %d: %s" % (k, errors)
    assert lean_clock._state.waiters == []
