"""Simulated time for less per /clock message, and waits that wake only when due.

Under /use_sim_time rospy subscribes /clock and, for every message, builds a
rospy.Time, takes its time condition and calls notifyAll(), which also
raises and filters a DeprecationWarning each time in Python 3.11. Every
thread waiting on that condition wakes to compare the time with its own
deadline. The costmap's update loop waited there, so a simulator's /clock
woke it at the clock's rate: 100 Hz from `rosbag play --clock`, 1 kHz from
a Gazebo world that does not throttle its clock, for a loop that runs at 5
or 10 Hz. roscpp's clock callback only stores the time.

install() replaces rospy's /clock callback with one that stores the same
rospy.Time under the same condition, notifies it only when a thread waits
on it (rospy.sleep, rospy.Rate, anything of rospy's), and wakes the threads
in wait_until_ns() whose deadline the new time reached, or that asked to
wake when time went back before a given time (a bag played again). Those
threads wait on a lock of their own, not on the condition, so a /clock
message that is not due wakes nobody. A loop's stop event, when it is a
host.WakingEvent, and rospy's shutdown release that lock too, so a waiting
loop does not wake every STOP_CHECK_S to look at them either: on a loop
waiting ~60 ms for each /clock, that was one more wake of an idle thread
per cycle.
"""

import threading

import rospy
import rospy.core
import rospy.impl.simtime
import rospy.rostime

_NSEC_PER_SEC = 1000000000
# how often a waiter looks at its stop event and at rospy's shutdown when
# nothing wakes it for them (a plain threading.Event)
STOP_CHECK_S = 0.05
# the same for a waiter that its stop (a WakingEvent) and rospy's shutdown
# wake: a backstop only (a test's own is_shutdown, say)
BACKSTOP_S = 1.0

# the one installed _Clock (rospy's time condition and the waiters), or None
_state = None


class _Waiter:
    """One wait_until_ns call: its lock (released when due) and its times."""

    __slots__ = ("lock", "deadline_ns", "since_ns")

    def __init__(self, deadline_ns, since_ns):
        self.lock = threading.Lock()
        self.lock.acquire()
        self.deadline_ns = deadline_ns
        self.since_ns = since_ns

    def due(self, now_ns):
        return now_ns >= self.deadline_ns or now_ns < self.since_ns


def _time_ns(stamp):
    return stamp.secs * _NSEC_PER_SEC + stamp.nsecs


def _rospy_time(stamp):
    """The rospy.Time rospy's own callback stores for a /clock stamp
    (genpy.Time: secs and nsecs as read from the wire)."""
    secs, nsecs = stamp.secs, stamp.nsecs
    if 0 <= nsecs < _NSEC_PER_SEC:
        t = object.__new__(rospy.Time)
        t.secs = secs
        t.nsecs = nsecs
        return t
    return rospy.Time(secs, nsecs)  # rospy normalises an out-of-range nsecs


class _Clock:
    def __init__(self, cond):
        self.cond = cond
        self.waiters = []
        self.shutdown_wakes = False  # rospy's shutdown ends the waits (a hook of it is in place)

    def on_clock(self, msg):
        """rospy's /clock callback, leaner: same time, same condition."""
        t = _rospy_time(msg.clock)
        now_ns = _time_ns(t)
        cond = self.cond
        with cond:
            rospy.rostime._rostime_current = t
            # a thread of rospy's waits on the condition: notify it as rospy does
            if getattr(cond, "_waiters", True):
                cond.notify_all()
            if self.waiters:
                waiting = []
                for waiter in self.waiters:
                    if waiter.due(now_ns):
                        waiter.lock.release()
                    else:
                        waiting.append(waiter)
                self.waiters = waiting

    def _release(self, waiter):
        """End `waiter`'s wait if it still waits (once: the list says so)."""
        with self.cond:
            if waiter in self.waiters:
                self.waiters.remove(waiter)
                waiter.lock.release()

    def release_all(self, reason=None):
        """End every wait (rospy's shutdown: its pre-shutdown hook)."""
        with self.cond:
            waiting, self.waiters = self.waiters, []
            for waiter in waiting:
                waiter.lock.release()

    def wait_until_ns(self, deadline_ns, since_ns, stop, is_shutdown):
        waiter = _Waiter(deadline_ns, since_ns)
        cond = self.cond
        with cond:
            # the time is read under the condition: a /clock message that
            # lands after the read finds this waiter in the list
            if waiter.due(_time_ns(rospy.rostime.get_rostime())):
                return
            self.waiters.append(waiter)
        add_waker = getattr(stop, "add_waker", None)
        remove_waker = add_waker(lambda: self._release(waiter)) if add_waker is not None else None
        check_s = BACKSTOP_S if remove_waker is not None and self.shutdown_wakes else STOP_CHECK_S
        try:
            while not waiter.lock.acquire(timeout=check_s):
                if stop.is_set() or is_shutdown():
                    return
        finally:
            if remove_waker is not None:
                remove_waker()
            with cond:
                if waiter in self.waiters:
                    self.waiters.remove(waiter)


def install(clock_sub=None, add_shutdown_hook=rospy.core.add_preshutdown_hook):
    """Put the lean callback on rospy's /clock subscription (`clock_sub`,
    default rospy's own, made by init_node under /use_sim_time), with
    rospy's shutdown ending every wait (`add_shutdown_hook`). Returns
    True when the lean clock is in place: at once if it already was, False
    with wall-clock time (no /clock subscription). Safe to call again."""
    global _state
    if _state is not None:
        return True
    sub = getattr(rospy.impl.simtime, "_clock_sub", None) if clock_sub is None else clock_sub
    if sub is None:
        return False
    clock = _Clock(rospy.rostime.get_rostime_cond())
    impl = sub.impl
    # ours first, then rospy's off: no message passes with neither
    try:
        impl.add_callback(clock.on_clock, None)
    except rospy.ROSException:
        return False  # the subscription is closed (rospy shutting down): rospy's waits stay as they are
    old = rospy.impl.simtime._set_rostime_clock_wrapper
    if any(cb is old and args is None for cb, args in impl.callbacks):
        impl.remove_callback(old, None)
    if add_shutdown_hook is not None:
        add_shutdown_hook(clock.release_all)
        clock.shutdown_wakes = True
    _state = clock
    return True


def installed():
    return _state is not None


def wait_until_ns(deadline_ns, since_ns, stop, is_shutdown=rospy.is_shutdown):
    """Block until ROS time (simulated, from /clock) reaches `deadline_ns`,
    goes back before `since_ns`, `stop` (a threading.Event) is set or
    is_shutdown() says so. Wakes on the /clock message that makes it due;
    with a WakingEvent for `stop` also at its set() and at rospy's shutdown
    (looking at both only every BACKSTOP_S besides), else every
    STOP_CHECK_S to look at them. Needs install()."""
    if _state is None:
        raise RuntimeError("lean_clock.install() has not put the lean /clock callback in place")
    _state.wait_until_ns(deadline_ns, since_ns, stop, is_shutdown)
