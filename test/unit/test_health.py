"""ros/health: is_current published latched on change, and the diagnostics' statuses (no ROS master)."""

from types import SimpleNamespace as NS

from costmap_2d_py.host import InMemoryHost, LookupException
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS
from costmap_2d_py.ros.health import CostmapStatus, SourceStatus

LEVELS = NS(OK=0, WARN=1, ERROR=2)


class Loader:
    def create_instance(self, lookup_name):
        return ObstacleLayer()


class Stat:
    def __init__(self):
        self.level, self.message, self.values = None, None, {}

    def summary(self, level, message):
        self.level, self.message = level, message

    def add(self, key, value):
        self.values[key] = value


class NoTransforms:
    def lookup_transform(self, target_frame, source_frame, stamp):
        raise LookupException("no transform")


def make():
    params = {"costmap_node": {"costmap": {
        "width": 2, "height": 2, "resolution": 0.5, "update_frequency": 4.0,
        "plugins": [{"name": "obstacle_layer", "type": "obstacle"}],
        "obstacle_layer": {"observation_sources": "scan",
                           "scan": {"topic": "/scan", "data_type": "LaserScan", "expected_update_rate": 0.5}}}}}
    host = InMemoryHost("/costmap_node", params=params, now=50.0)
    host.transforms.set("map", "base_link", (0.5, 0.5, 0.0))
    costmap = Costmap2DROS("costmap", host, plugin_loader=Loader())
    return costmap, host


def test_is_current_is_latched_and_published_on_change_only():
    costmap, host = make()
    publication = host.publication("costmap/is_current")
    assert (publication.topic, publication.type_name, publication.latch) == (
        "/costmap_node/costmap/is_current", "std_msgs/Bool", True)
    costmap.update_map()
    costmap.update_map()
    assert [m.data for m in publication.messages] == [True]
    host.advance(1.0)  # the scan source (expected every 0.5 s) goes stale
    costmap.update_map()
    costmap.update_map()
    assert [m.data for m in publication.messages] == [True, False]
    host.transforms = NoTransforms()  # no robot pose: not current either, no new message
    assert costmap.update_map() is False
    assert [m.data for m in publication.messages] == [True, False]


def test_costmap_status_rates_and_levels():
    costmap, host = make()
    costmap.map_update_frequency = 4.0
    status = CostmapStatus(costmap, LEVELS)
    stat = status.fill(Stat())
    assert stat.values["update rate achieved (Hz)"] == "-" and stat.values["update_frequency (Hz)"] == "4.000"
    for _ in range(4):  # 4 cycles in 2 s: 2 Hz against 4 Hz asked
        costmap.update_map()
        host.advance(0.5)
    stat = status.fill(Stat())
    assert stat.values["update rate achieved (Hz)"] == "2.000" and stat.values["update cycles"] == "4"
    assert stat.level == LEVELS.WARN and "2.00 Hz, 4.00 Hz asked" in stat.message
    assert "not current" in stat.message and stat.values["is_current"] == "False"
    host.advance(1.0)
    stat = status.fill(Stat())
    assert stat.level == LEVELS.ERROR and "no update cycle" in stat.message


def test_source_status_age_against_expected_update_rate():
    costmap, host = make()
    layer = costmap.get_layered_costmap().get_plugin("obstacle_layer")
    [(source, buffer)] = layer.get_observation_sources()
    assert source == "scan"
    status = SourceStatus(costmap, layer, source, buffer, LEVELS)
    host.advance(0.25)
    stat = status.fill(Stat())
    assert stat.level == LEVELS.OK and stat.values["last message age (s)"] == "0.250"
    assert stat.values["expected_update_rate (s)"] == "0.500" and stat.values["topic"] == "/scan"
    host.advance(0.5)
    stat = status.fill(Stat())
    assert stat.level == LEVELS.WARN and "0.75 s" in stat.message and stat.values["is_current"] == "False"


class _Updater:
    def __init__(self, connections):
        self.publisher = NS(get_num_connections=lambda: connections[0])
        self.updates = 0

    def update(self):
        self.updates += 1


class _Stop:
    """A stop event whose wait() records the periods asked and says stop after `rounds`."""

    def __init__(self, rounds):
        self.periods = []
        self.rounds = rounds

    def wait(self, period):
        self.periods.append(period)
        return len(self.periods) > self.rounds


def test_the_diagnostics_timer_only_looks_for_a_subscriber_while_nobody_listens():
    from costmap_2d_py.ros import health

    connections = [0]
    diagnostics = health.CostmapDiagnostics.__new__(health.CostmapDiagnostics)
    diagnostics.updater = _Updater(connections)
    diagnostics._is_shutdown = lambda: False
    assert diagnostics.tick() is False and diagnostics.updater.updates == 0
    connections[0] = 1
    assert diagnostics.tick() is True and diagnostics.updater.updates == 1

    # the timer: 0.25 s while somebody listens, 1 s between looks while nobody does
    script = iter([1, 1, 0, 0, 1])

    def num_connections():
        return next(script)

    diagnostics.updater = _Updater(connections)
    diagnostics.updater.publisher = NS(get_num_connections=num_connections)
    diagnostics._stop = _Stop(rounds=5)
    diagnostics._run()
    assert diagnostics._stop.periods == [health.TIMER_PERIOD_S, health.TIMER_PERIOD_S, health.TIMER_PERIOD_S,
                                         health.IDLE_PERIOD_S, health.IDLE_PERIOD_S, health.TIMER_PERIOD_S]
    assert diagnostics.updater.updates == 3
