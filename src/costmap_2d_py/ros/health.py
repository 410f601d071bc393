"""Health of the costmaps: a latched ~<costmap>/is_current on change, and /diagnostics through diagnostic_updater.

IsCurrentPublisher (one per Costmap2DROS, any host): `~<costmap>/is_current`
(std_msgs/Bool, latched) is published when Costmap2DROS.is_current()
changes, checked after every update cycle (and after a cycle skipped for
want of a robot pose), so a safety stop sees a stale sensor or a lost
transform from outside the process. The first cycle publishes the first
value.

CostmapDiagnostics (the node's, live only): a diagnostic_updater.Updater
with, per costmap, a status "<costmap>" (is_current, the update rate
achieved since the previous report against update_frequency, the cycle
count, whether the robot pose was available) and, per observation source
of its obstacle and voxel layers, a status "<costmap>/<layer>/<source>"
(the topic, the last message's age against expected_update_rate). The
Updater publishes every ~diagnostic_period (its default, 1 s); a 4 Hz
rospy timer calls its update(), the same interval at which it rechecks
that parameter. Levels: OK; WARN when the costmap is not current, its rate
is below 80 % of update_frequency, or a source is older than its
expected_update_rate; ERROR when no update cycle ran since the last
report although one was asked for.
"""

import threading
from types import SimpleNamespace

IS_CURRENT = "std_msgs/Bool"
RATE_WARN_FRACTION = 0.8
TIMER_PERIOD_S = 0.25
# with nobody on /diagnostics the timer only looks for a subscriber, this often
IDLE_PERIOD_S = 1.0


class IsCurrentPublisher:
    """Publishes `is_current` (latched) in the costmap's namespace on change."""

    def __init__(self, costmap_ros):
        self.costmap_ros = costmap_ros
        self.publication = costmap_ros.host.advertise("is_current", IS_CURRENT, latch=True, queue_size=1)
        self.value = None
        self._lock = threading.Lock()

    def check(self):
        """Publish when is_current() changed; returns the value."""
        value = bool(self.costmap_ros.is_current())
        with self._lock:
            changed = value != self.value
            self.value = value
        if changed:
            self.publication.publish(SimpleNamespace(data=value))
        return value

    def unregister(self):
        try:
            self.publication.unregister()
        except Exception:  # already gone with the node
            pass


def _sources(costmap_ros):
    for plugin in costmap_ros.get_layered_costmap().get_plugins():
        get_sources = getattr(plugin, "get_observation_sources", None)
        if get_sources is None:
            continue
        for source, buffer in get_sources():
            yield plugin, source, buffer


class CostmapStatus:
    """What one costmap reports; fill(stat) writes a DiagnosticStatusWrapper."""

    def __init__(self, costmap_ros, levels):
        self.costmap_ros = costmap_ros
        self.levels = levels
        self._last = None  # (cycle count, host time) at the previous report

    def fill(self, stat):
        costmap_ros = self.costmap_ros
        now = costmap_ros.host.now()
        cycles = costmap_ros.update_cycles
        asked = float(costmap_ros.map_update_frequency)
        achieved = None
        if self._last is not None and now > self._last[1]:
            achieved = (cycles - self._last[0]) / (now - self._last[1])
        self._last = (cycles, now)
        current = bool(costmap_ros.is_current())
        level, problems = self.levels.OK, []
        if not current:
            level = self.levels.WARN
            problems.append("not current" if costmap_ros.pose_available else "no robot pose")
        if asked > 0.0 and achieved is not None:
            if achieved == 0.0:
                level = self.levels.ERROR
                problems.append("no update cycle since the last report")
            elif achieved < RATE_WARN_FRACTION * asked:
                level = max(level, self.levels.WARN)
                problems.append("updating at %.2f Hz, %.2f Hz asked" % (achieved, asked))
        stat.summary(level, "; ".join(problems) if problems else "current, updating")
        stat.add("is_current", str(current))
        stat.add("robot pose available", str(costmap_ros.pose_available))
        stat.add("update_frequency (Hz)", "%.3f" % asked)
        stat.add("update rate achieved (Hz)", "-" if achieved is None else "%.3f" % achieved)
        stat.add("update cycles", str(cycles))
        stat.add("global_frame", costmap_ros.get_global_frame_id())
        return stat


class SourceStatus:
    """One observation source: its last message's age against expected_update_rate."""

    def __init__(self, costmap_ros, layer, source, buffer, levels):
        self.costmap_ros, self.layer, self.source, self.buffer = costmap_ros, layer, source, buffer
        self.levels = levels

    def fill(self, stat):
        buffer = self.buffer
        age = self.costmap_ros.host.now() - buffer.last_updated
        expected = buffer.expected_update_rate
        stale = expected > 0.0 and age > expected
        if stale:
            stat.summary(self.levels.WARN, "no message for %.2f s, expected every %.2f s" % (age, expected))
        else:
            stat.summary(self.levels.OK, "receiving" if expected > 0.0 else "no expected_update_rate set")
        stat.add("topic", buffer.topic_name)
        stat.add("last message age (s)", "%.3f" % age)
        stat.add("expected_update_rate (s)", "%.3f" % expected)
        stat.add("is_current", str(not stale))
        return stat


class CostmapDiagnostics:
    """/diagnostics for the costmaps of a node (rospy and diagnostic_updater)."""

    def __init__(self, costmaps, hardware_id="none"):
        import diagnostic_updater
        import rospy
        from diagnostic_msgs.msg import DiagnosticStatus

        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID(hardware_id)
        self.tasks = []
        for costmap_ros in costmaps:
            task = CostmapStatus(costmap_ros, DiagnosticStatus)
            self.tasks.append(task)
            self.updater.add(costmap_ros.get_name(), task.fill)
            for layer, source, buffer in _sources(costmap_ros):
                task = SourceStatus(costmap_ros, layer, source, buffer, DiagnosticStatus)
                self.tasks.append(task)
                self.updater.add("%s/%s/%s" % (costmap_ros.get_name(), layer.get_short_name(), source), task.fill)
        self._is_shutdown = rospy.is_shutdown
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="costmap_diagnostics", daemon=True)
        self._thread.start()

    def _run(self):
        period = TIMER_PERIOD_S
        while not self._stop.wait(period) and not self._is_shutdown():
            period = TIMER_PERIOD_S if self.tick() else IDLE_PERIOD_S

    def tick(self):
        """One timer period: the Updater's update() (which publishes when its
        ROS-time period is due), unless nobody listens on /diagnostics.
        Returns whether somebody listens (the timer runs at TIMER_PERIOD_S
        then, else it wakes only every IDLE_PERIOD_S to look)."""
        if self.updater.publisher.get_num_connections() > 0:
            self.updater.update()
            return True
        return False

    def shutdown(self):
        self._stop.set()
