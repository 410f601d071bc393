"""Tests of ros/migration.py: the parameter trees before and after, and the log texts,
as costmap_2d's loadOldParameters / warnForOldParameters / copyParentParameters leave them."""

import copy
import os

import pytest
import yaml

from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.ros import migration

NS = "/costmap_node/costmap"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PRE_HYDRO_YAML = os.path.join(REPO, "test", "data", "conformance", "pre_hydro", "params.yaml")

FOOTPRINT = [[-0.325, -0.325], [-0.325, 0.325], [0.325, 0.325], [0.46, 0.0], [0.325, -0.325]]
LASER = {"sensor_frame": "base_laser", "data_type": "LaserScan", "topic": "scan", "marking": True,
         "clearing": True, "expected_update_rate": 0.4, "observation_persistence": 0.0}

# The pre_hydro conformance case's costmap parameters, inline so that the
# expectations below read against them (test_pre_hydro_yaml_matches_inline
# checks them against the case's params.yaml shipped in test/data).
PRE_HYDRO = {
    "global_frame": "map", "robot_base_frame": "base_link", "update_frequency": 5.0,
    "publish_frequency": 2.0, "static_map": True, "rolling_window": False, "map_type": "costmap",
    "transform_tolerance": 0.5, "obstacle_range": 2.5, "raytrace_range": 3.0,
    "max_obstacle_height": 2.0, "inflation_radius": 0.55, "cost_scaling_factor": 10.0,
    "footprint": FOOTPRINT, "footprint_padding": 0.01, "track_unknown_space": False,
    "lethal_cost_threshold": 100, "observation_sources": "laser_scan_sensor",
    "laser_scan_sensor": LASER,
}

PLUGINS_WARNING = 'costmap: Parameter "plugins" not provided, loading pre-Hydro parameters'


def make_host(costmap_params, extra=None):
    tree = {"costmap_node": {"costmap": copy.deepcopy(costmap_params)}}
    if extra:
        tree.update(copy.deepcopy(extra))
    return InMemoryHost(NS, params=tree)


def costmap_tree(host):
    return host.params.get(NS)


def test_pre_hydro_yaml_matches_inline():
    with open(PRE_HYDRO_YAML) as handle:
        data = yaml.safe_load(handle)
    assert data["costmap_node"]["costmap"] == PRE_HYDRO


def test_pre_hydro_case_tree():
    host = make_host(PRE_HYDRO)
    plugins = migration.migrate(host)
    assert plugins == [
        ("static_layer", "costmap_2d::StaticLayer"),
        ("obstacle_layer", "costmap_2d::ObstacleLayer"),
        ("inflation_layer", "costmap_2d::InflationLayer"),
    ]
    assert costmap_tree(host) == {
        "global_frame": "map", "robot_base_frame": "base_link", "update_frequency": 5.0,
        "publish_frequency": 2.0, "static_map": True, "rolling_window": False, "map_type": "costmap",
        "transform_tolerance": 0.5, "footprint": FOOTPRINT, "footprint_padding": 0.01,
        "plugins": [
            {"name": "static_layer", "type": "costmap_2d::StaticLayer"},
            {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
            {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"},
        ],
        # lethal_cost_threshold moved; track_unknown_space copied (the obstacle layer moves it later)
        "static_layer": {"lethal_cost_threshold": 100, "track_unknown_space": False},
        "obstacle_layer": {
            "max_obstacle_height": 2.0, "raytrace_range": 3.0, "obstacle_range": 2.5,
            "track_unknown_space": False, "laser_scan_sensor": LASER,
            "observation_sources": "laser_scan_sensor",
        },
        "inflation_layer": {"cost_scaling_factor": 10.0, "inflation_radius": 0.55},
    }
    assert host.logs == [("warn", PLUGINS_WARNING)]


def test_pre_hydro_rosparam_names():
    """What `rosparam list` shows below the costmap after the migration."""
    host = make_host(PRE_HYDRO)
    migration.migrate(host)
    names = [n[len(NS) + 1:] for n in host.params.names()]
    assert names == sorted([
        "footprint", "footprint_padding", "global_frame", "map_type", "plugins", "publish_frequency",
        "robot_base_frame", "rolling_window", "static_map", "transform_tolerance", "update_frequency",
        "inflation_layer/cost_scaling_factor", "inflation_layer/inflation_radius",
        "obstacle_layer/laser_scan_sensor/clearing", "obstacle_layer/laser_scan_sensor/data_type",
        "obstacle_layer/laser_scan_sensor/expected_update_rate", "obstacle_layer/laser_scan_sensor/marking",
        "obstacle_layer/laser_scan_sensor/observation_persistence",
        "obstacle_layer/laser_scan_sensor/sensor_frame", "obstacle_layer/laser_scan_sensor/topic",
        "obstacle_layer/max_obstacle_height", "obstacle_layer/observation_sources",
        "obstacle_layer/obstacle_range", "obstacle_layer/raytrace_range",
        "obstacle_layer/track_unknown_space",
        "static_layer/lethal_cost_threshold", "static_layer/track_unknown_space",
    ])


def test_voxel_map_type_tree():
    before = {
        "static_map": True, "map_type": "voxel", "map_topic": "/map", "unknown_cost_value": 255,
        "lethal_cost_threshold": 100, "track_unknown_space": True,
        "origin_z": 0.0, "z_resolution": 0.2, "z_voxels": 10, "mark_threshold": 0,
        "unknown_threshold": 15, "publish_voxel_map": True, "max_obstacle_height": 2.0,
        "raytrace_range": 3.0, "obstacle_range": 2.5,
        # tabs and repeated blanks separate sources as stringstream >> does;
        # a listed source without parameters is skipped.
        "observation_sources": " scan\t cloud  missing ",
        "scan": {"data_type": "LaserScan", "topic": "/scan"},
        "cloud": {"data_type": "PointCloud2", "topic": "cloud", "min_obstacle_height": 0.1},
        "inflation_radius": 0.3, "cost_scaling_factor": 3.0, "robot_radius": 0.2,
    }
    host = make_host(before)
    plugins = migration.migrate(host)
    assert plugins == [
        ("static_layer", "costmap_2d::StaticLayer"),
        ("obstacle_layer", "costmap_2d::VoxelLayer"),
        ("inflation_layer", "costmap_2d::InflationLayer"),
    ]
    assert costmap_tree(host) == {
        "static_map": True, "map_type": "voxel", "robot_radius": 0.2,
        "plugins": [
            {"name": "static_layer", "type": "costmap_2d::StaticLayer"},
            {"name": "obstacle_layer", "type": "costmap_2d::VoxelLayer"},
            {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"},
        ],
        "static_layer": {"map_topic": "/map", "unknown_cost_value": 255, "lethal_cost_threshold": 100,
                         "track_unknown_space": True},
        "obstacle_layer": {
            "origin_z": 0.0, "z_resolution": 0.2, "z_voxels": 10, "mark_threshold": 0,
            "unknown_threshold": 15, "publish_voxel_map": True, "max_obstacle_height": 2.0,
            "raytrace_range": 3.0, "obstacle_range": 2.5, "track_unknown_space": True,
            "observation_sources": " scan\t cloud  missing ",
            "scan": {"data_type": "LaserScan", "topic": "/scan"},
            "cloud": {"data_type": "PointCloud2", "topic": "cloud", "min_obstacle_height": 0.1},
        },
        "inflation_layer": {"cost_scaling_factor": 3.0, "inflation_radius": 0.3},
    }
    assert host.logs == [("warn", PLUGINS_WARNING)]


def test_static_map_false_tree():
    before = {
        "static_map": False, "map_topic": "map", "lethal_cost_threshold": 100,
        "track_unknown_space": False, "origin_z": 0.5, "z_voxels": 16,
        "observation_sources": "base_scan", "base_scan": {"topic": "base_scan"},
        "obstacle_range": 2.0, "inflation_radius": 0.55, "rolling_window": True,
    }
    host = make_host(before)
    plugins = migration.migrate(host)
    assert plugins == [
        ("obstacle_layer", "costmap_2d::ObstacleLayer"),
        ("inflation_layer", "costmap_2d::InflationLayer"),
    ]
    assert costmap_tree(host) == {
        # static-layer and voxel parameters stay unread at the top level
        "static_map": False, "map_topic": "map", "lethal_cost_threshold": 100,
        "origin_z": 0.5, "z_voxels": 16, "rolling_window": True,
        "plugins": [
            {"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
            {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"},
        ],
        "obstacle_layer": {"track_unknown_space": False, "obstacle_range": 2.0,
                           "observation_sources": "base_scan", "base_scan": {"topic": "base_scan"}},
        "inflation_layer": {"inflation_radius": 0.55},
    }


@pytest.mark.parametrize("static_map", ["true", 1, None])
def test_static_map_must_be_a_boolean(static_map):
    """getParam(name, bool&) fails on anything but an XmlRpc boolean: no static layer."""
    before = {"map_topic": "map", "map_type": 7}
    if static_map is not None:
        before["static_map"] = static_map
    host = make_host(before)
    plugins = migration.migrate(host)
    # a non-string map_type is not "voxel" either
    assert plugins == [("obstacle_layer", "costmap_2d::ObstacleLayer"),
                       ("inflation_layer", "costmap_2d::InflationLayer")]
    assert host.get_param("map_topic") == "map"
    assert not host.has_param("static_layer")


def test_empty_costmap_namespace():
    host = make_host({})
    assert migration.migrate(host) == [("obstacle_layer", "costmap_2d::ObstacleLayer"),
                                       ("inflation_layer", "costmap_2d::InflationLayer")]
    assert costmap_tree(host) == {"plugins": [{"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"},
                                              {"name": "inflation_layer", "type": "costmap_2d::InflationLayer"}]}


def test_plugins_given_with_stray_old_params():
    plugins = [
        {"name": "static", "type": "costmap_2d::StaticLayer"},
        {"name": "voxels", "type": "costmap_2d::VoxelLayer"},
        {"name": "obstacles", "type": "costmap_2d::ObstacleLayer"},
        {"name": "inflation", "type": "costmap_2d::InflationLayer"},
        {"name": "marker", "type": "example_layer_pkg::MarkerLayer"},
    ]
    before = {
        "plugins": plugins, "static_map": True, "map_type": "voxel",
        "map_topic": "/map", "track_unknown_space": True, "z_voxels": 12, "publish_voxel_map": True,
        "raytrace_range": 4.0, "max_obstacle_height": 1.5, "inflation_radius": 0.7,
        "observation_sources": "scan", "scan": {"topic": "scan"},
        "static": {"lethal_cost_threshold": 90},
        "voxels": {"observation_sources": "cloud"},
        # the layer's own value loses to the costmap-level one, as in the reference
        "inflation": {"inflation_radius": 0.4, "cost_scaling_factor": 5.0},
        "marker": {"mark_x": 1.0},
    }
    host = make_host(before)
    result = migration.migrate(host)
    assert result == [(p["name"], p["type"]) for p in plugins]
    after = {
        "plugins": plugins, "static_map": True, "map_type": "voxel",
        "map_topic": "/map", "track_unknown_space": True, "z_voxels": 12, "publish_voxel_map": True,
        "raytrace_range": 4.0, "max_obstacle_height": 1.5, "inflation_radius": 0.7,
        "observation_sources": "scan", "scan": {"topic": "scan"},
        "static": {"lethal_cost_threshold": 90, "map_topic": "/map", "track_unknown_space": True},
        # a VoxelLayer gets only the voxel parameters (the reference's else-if chain)
        "voxels": {"observation_sources": "cloud", "z_voxels": 12, "publish_voxel_map": True},
        "obstacles": {"max_obstacle_height": 1.5, "raytrace_range": 4.0, "track_unknown_space": True},
        "inflation": {"inflation_radius": 0.7, "cost_scaling_factor": 5.0},
        "marker": {"mark_x": 1.0},
    }
    assert costmap_tree(host) == after
    assert host.logs == [
        ("warn", 'costmap: Pre-Hydro parameter "static_map" unused since "plugins" is provided'),
        ("warn", 'costmap: Pre-Hydro parameter "map_type" unused since "plugins" is provided'),
    ]


def test_plugins_given_without_old_params_logs_nothing():
    plugins = [{"name": "inflation_layer", "type": "costmap_2d_py::InflationLayer"}]
    host = make_host({"plugins": plugins, "cost_scaling_factor": 2.0})
    assert migration.migrate(host) == [("inflation_layer", "costmap_2d_py::InflationLayer")]
    # this package's own type names are treated like the costmap_2d:: ones
    assert host.get_param("inflation_layer") == {"cost_scaling_factor": 2.0}
    assert host.logs == []


def test_copy_parents_deferred():
    plugins = [{"name": "obstacles", "type": "costmap_2d::ObstacleLayer"}]
    host = make_host({"plugins": plugins, "obstacle_range": 2.0})
    assert migration.migrate(host, copy_parents=False) == [("obstacles", "costmap_2d::ObstacleLayer")]
    assert not host.has_param("obstacles")
    migration.copy_parent_parameters(host, "obstacles", "costmap_2d::ObstacleLayer")
    assert host.get_param("obstacles/obstacle_range") == 2.0
    assert host.get_param("obstacle_range") == 2.0


def test_log_and_name_arguments():
    class Recorder:
        def __init__(self):
            self.lines = []

        def warn(self, text):
            self.lines.append(text)

    log = Recorder()
    host = make_host({"plugins": [], "map_type": "costmap"})
    migration.migrate(host, log=log, name="global_costmap")
    assert log.lines == ['global_costmap: Pre-Hydro parameter "map_type" unused since "plugins" is provided']
    assert host.logs == []


def test_old_parameters_migrated_once():
    """The second start finds `plugins` and only warns."""
    host = make_host(PRE_HYDRO)
    migration.migrate(host)
    first = costmap_tree(host)
    host.logs.clear()
    migration.migrate(host)
    assert costmap_tree(host) == first
    assert host.logs == [
        ("warn", 'costmap: Pre-Hydro parameter "static_map" unused since "plugins" is provided'),
        ("warn", 'costmap: Pre-Hydro parameter "map_type" unused since "plugins" is provided'),
    ]


@pytest.mark.parametrize("bad", [
    "static_layer",
    [{"name": "a"}],
    [{"name": "a", "type": 3}],
    ["costmap_2d::StaticLayer"],
])
def test_malformed_plugins_list(bad):
    host = make_host({"plugins": bad})
    with pytest.raises(migration.MigrationError) as info:
        migration.migrate(host)
    assert NS + "/plugins" in str(info.value)


def test_split_sources():
    assert migration.split_sources("") == []
    assert migration.split_sources("a b") == ["a", "b"]
    assert migration.split_sources("\ta\n\vb\f\rc  ") == ["a", "b", "c"]
    # a no-break space is not C-locale whitespace
    assert migration.split_sources("a\u00a0b") == ["a\u00a0b"]
