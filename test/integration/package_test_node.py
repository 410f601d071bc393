#!/usr/bin/python3
"""rostest node: checks the catkin packaging of costmap_2d_py from inside a ROS graph.

Run by test_package.test under a real master. It checks that the generated
message travels over a real topic intact and matches costmap_2d/VoxelGrid on
the wire, that rospack finds the package and its exported plugins.xml, and
that the generated dynamic_reconfigure configs carry the reference defaults
and limits (served by a real dynamic_reconfigure server, read by a client).
"""

import os
import subprocess
import threading
import time
import unittest
import xml.etree.ElementTree as ElementTree

import rospy
import rospkg
import rostest

PKG = "costmap_2d_py"

# costmap_2d/msg/VoxelGrid.msg (noetic) as the reference spells it: our message
# must have the same md5 so that it is interchangeable with it on the wire.
REFERENCE_VOXEL_GRID_MSG = """Header header
uint32[] data
geometry_msgs/Point32 origin
geometry_msgs/Vector3 resolutions
uint32 size_x
uint32 size_y
uint32 size_z
"""

# name -> python type of the classes plugins.xml must declare.
EXPECTED_PLUGINS = {
    "costmap_2d_py::StaticLayer": "costmap_2d_py.layers.static_layer.StaticLayer",
    "costmap_2d_py::ObstacleLayer": "costmap_2d_py.layers.obstacle_layer.ObstacleLayer",
    "costmap_2d_py::VoxelLayer": "costmap_2d_py.layers.voxel_layer.VoxelLayer",
    "costmap_2d_py::InflationLayer": "costmap_2d_py.layers.inflation_layer.InflationLayer",
    "costmap_2d::StaticLayer": "costmap_2d_py.layers.static_layer.StaticLayer",
    "costmap_2d::ObstacleLayer": "costmap_2d_py.layers.obstacle_layer.ObstacleLayer",
    "costmap_2d::VoxelLayer": "costmap_2d_py.layers.voxel_layer.VoxelLayer",
    "costmap_2d::InflationLayer": "costmap_2d_py.layers.inflation_layer.InflationLayer",
    "costmap_2d_py::RangeSensorLayer": "costmap_2d_py.layers.range_sensor_layer.RangeSensorLayer",
    "range_sensor_layer::RangeSensorLayer": "costmap_2d_py.layers.range_sensor_layer.RangeSensorLayer",
    # Nav2's layer and costmap filters, under this package's and Nav2's names
    "costmap_2d_py::DenoiseLayer": "costmap_2d_py.layers.denoise_layer.DenoiseLayer",
    "costmap_2d_py::KeepoutFilter": "costmap_2d_py.filters.keepout_filter.KeepoutFilter",
    "costmap_2d_py::SpeedFilter": "costmap_2d_py.filters.speed_filter.SpeedFilter",
    "nav2_costmap_2d::DenoiseLayer": "costmap_2d_py.layers.denoise_layer.DenoiseLayer",
    "nav2_costmap_2d::KeepoutFilter": "costmap_2d_py.filters.keepout_filter.KeepoutFilter",
    "nav2_costmap_2d::SpeedFilter": "costmap_2d_py.filters.speed_filter.SpeedFilter",
}

# Defaults, minima and maxima of costmap_2d's cfg files (noetic) and range_sensor_layer's; None where
# the reference sets no limit (dynamic_reconfigure then uses +-inf or the
# int32 range).
INF = float("inf")
INT_MIN, INT_MAX = -2147483648, 2147483647
REFERENCE_CFG = {
    "Costmap2DConfig": {
        "transform_tolerance": (0.3, 0.0, 10.0),
        "update_frequency": (5.0, 0.0, 100.0),
        "publish_frequency": (0.0, 0.0, 100.0),
        "width": (10, 0, INT_MAX),
        "height": (10, 0, INT_MAX),
        "resolution": (0.05, 0.0, 50.0),
        "origin_x": (0.0, -INF, INF),
        "origin_y": (0.0, -INF, INF),
        "footprint": ("[]", "", ""),
        "robot_radius": (0.46, 0.0, 10.0),
        "footprint_padding": (0.01, -INF, INF),
    },
    "GenericPluginConfig": {
        "enabled": (True, False, True),
    },
    "InflationPluginConfig": {
        "enabled": (True, False, True),
        "cost_scaling_factor": (10.0, 0.0, 100.0),
        "inflation_radius": (0.55, 0.0, 50.0),
        "inflate_unknown": (False, False, True),
    },
    "ObstaclePluginConfig": {
        "enabled": (True, False, True),
        "footprint_clearing_enabled": (True, False, True),
        "max_obstacle_height": (2.0, 0.0, 50.0),
        "combination_method": (1, INT_MIN, INT_MAX),
    },
    "VoxelPluginConfig": {
        "enabled": (True, False, True),
        "footprint_clearing_enabled": (True, False, True),
        "max_obstacle_height": (2.0, 0.0, 50.0),
        "origin_z": (0.0, 0.0, INF),
        "z_resolution": (0.2, 0.0, 50.0),
        "z_voxels": (10, 0, 16),
        "unknown_threshold": (15, 0, 16),
        "mark_threshold": (0, 0, 16),
        "combination_method": (1, 0, 2),
    },
    # range_sensor_layer 0.5.0's cfg/RangeSensorLayer.cfg
    "RangeSensorLayerConfig": {
        "enabled": (True, False, True),
        "phi": (1.2, -INF, INF),
        "inflate_cone": (1.0, 0.0, 1.0),
        "no_readings_timeout": (0.0, 0.0, INF),
        "clear_threshold": (0.2, 0.0, 1.0),
        "mark_threshold": (0.8, 0.0, 1.0),
        "clear_on_max_reading": (False, False, True),
    },
}

# The three ways the obstacle and voxel layers combine into the master grid.
REFERENCE_COMBINATION_METHODS = {"Overwrite": 0, "Maximum": 1, "Nothing": 99}


def _wait_for(predicate, timeout_s):
    """Poll predicate() until it is true or timeout_s passes; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline or rospy.is_shutdown():
            return predicate()
        time.sleep(0.05)
    return True


class VoxelGridMessageTest(unittest.TestCase):
    """costmap_2d_py/VoxelGrid: generated, importable, wire-compatible, round-trips."""

    def test_md5_matches_costmap_2d_voxel_grid(self):
        import genmsg.gentools
        import genmsg.msg_loader
        from costmap_2d_py.msg import VoxelGrid

        rospack = rospkg.RosPack()
        search_path = {
            name: [os.path.join(rospack.get_path(name), "msg")]
            for name in ("std_msgs", "geometry_msgs")
        }
        context = genmsg.msg_loader.MsgContext.create_default()
        spec = genmsg.msg_loader.load_msg_from_string(
            context, REFERENCE_VOXEL_GRID_MSG, "costmap_2d/VoxelGrid")
        genmsg.msg_loader.load_depends(context, spec, search_path)
        self.assertEqual(VoxelGrid._md5sum, genmsg.gentools.compute_md5(context, spec))
        self.assertEqual(VoxelGrid._type, "costmap_2d_py/VoxelGrid")
        self.assertEqual(
            VoxelGrid.__slots__,
            ["header", "data", "origin", "resolutions", "size_x", "size_y", "size_z"])

    def test_round_trip_over_a_real_topic(self):
        from costmap_2d_py.msg import VoxelGrid

        received = []
        got_one = threading.Event()

        def on_message(msg):
            received.append(msg)
            got_one.set()

        topic = "voxel_grid_round_trip"
        subscriber = rospy.Subscriber(topic, VoxelGrid, on_message, queue_size=1)
        publisher = rospy.Publisher(topic, VoxelGrid, queue_size=1, latch=True)
        try:
            self.assertTrue(_wait_for(lambda: publisher.get_num_connections() > 0, 10.0),
                            "subscriber never connected to the publisher")
            sent = VoxelGrid()
            sent.header.seq = 7
            sent.header.stamp = rospy.Time(1234, 567000000)
            sent.header.frame_id = "odom"
            # Every bit pattern a column can hold, the all-ones column included.
            sent.data = [0, 1, 0x0000FFFF, 0xFFFF0000, 0x80000000, 0xFFFFFFFF]
            sent.origin.x, sent.origin.y, sent.origin.z = -1.5, 2.25, 0.125
            sent.resolutions.x, sent.resolutions.y, sent.resolutions.z = 0.05, 0.05, 0.2
            sent.size_x, sent.size_y, sent.size_z = 3, 2, 16
            publisher.publish(sent)
            self.assertTrue(got_one.wait(10.0), "no VoxelGrid came back on %s" % topic)
        finally:
            subscriber.unregister()
            publisher.unregister()

        back = received[0]
        self.assertEqual(back.header.frame_id, "odom")
        self.assertEqual(back.header.stamp, rospy.Time(1234, 567000000))
        self.assertEqual(list(back.data), [0, 1, 0x0000FFFF, 0xFFFF0000, 0x80000000, 0xFFFFFFFF])
        # Point32 is float32: these values are exact in float32.
        self.assertEqual((back.origin.x, back.origin.y, back.origin.z), (-1.5, 2.25, 0.125))
        self.assertEqual((back.resolutions.x, back.resolutions.y, back.resolutions.z),
                         (0.05, 0.05, 0.2))
        self.assertEqual((back.size_x, back.size_y, back.size_z), (3, 2, 16))


class PackageManifestTest(unittest.TestCase):
    """rospack / rospkg see the package and its plugins.xml export."""

    def test_rospkg_finds_the_package(self):
        path = rospkg.RosPack().get_path(PKG)
        self.assertTrue(os.path.isfile(os.path.join(path, "package.xml")), path)
        self.assertEqual(rospkg.RosPack().get_manifest(PKG).version.count("."), 2)

    def test_manifest_exports_plugins_xml(self):
        rospack = rospkg.RosPack()
        expected = os.path.join(rospack.get_path(PKG), "plugins.xml")
        self.assertEqual(rospack.get_manifest(PKG).get_export(PKG, "plugin"), [expected])

        output = subprocess.run(
            ["rospack", "plugins", "--attrib=plugin", PKG],
            check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            universal_newlines=True).stdout
        self.assertIn("%s %s" % (PKG, expected), output.splitlines())

    def test_plugins_xml_declares_every_layer_and_alias(self):
        path = os.path.join(rospkg.RosPack().get_path(PKG), "plugins.xml")
        classes = ElementTree.parse(path).getroot().findall("./library/class")
        declared = {c.get("name"): c.get("type") for c in classes}
        self.assertEqual(declared, EXPECTED_PLUGINS)
        for c in classes:
            self.assertEqual(c.get("base_class_type"), "costmap_2d_py::Layer")
            self.assertTrue((c.findtext("description") or "").strip(), c.get("name"))


class DynamicReconfigureTest(unittest.TestCase):
    """The generated cfg modules carry costmap_2d's defaults and limits."""

    def test_generated_defaults_and_limits(self):
        import importlib

        for config_name, params in REFERENCE_CFG.items():
            module = importlib.import_module("costmap_2d_py.cfg." + config_name)
            self.assertEqual(sorted(module.defaults), sorted(params), config_name)
            for name, (default, minimum, maximum) in params.items():
                where = "%s.%s" % (config_name, name)
                self.assertEqual(module.defaults[name], default, where)
                self.assertEqual(type(module.defaults[name]), type(default), where)
                self.assertEqual(module.min[name], minimum, where)
                self.assertEqual(module.max[name], maximum, where)

    def test_combination_method_enum(self):
        import ast

        from costmap_2d_py.cfg import ObstaclePluginConfig, VoxelPluginConfig

        for module in (ObstaclePluginConfig, VoxelPluginConfig):
            param = [p for p in module.config_description["parameters"]
                     if p["name"] == "combination_method"][0]
            enum = ast.literal_eval(param["edit_method"])["enum"]
            self.assertEqual({e["name"]: e["value"] for e in enum},
                             REFERENCE_COMBINATION_METHODS, module.__name__)

    def test_server_serves_reference_defaults(self):
        import dynamic_reconfigure.client
        import dynamic_reconfigure.server
        from costmap_2d_py.cfg import Costmap2DConfig

        applied = []
        server = dynamic_reconfigure.server.Server(
            Costmap2DConfig, lambda config, level: applied.append(config) or config,
            namespace="~costmap")
        client = dynamic_reconfigure.client.Client(
            rospy.resolve_name("~costmap"), timeout=10.0)
        try:
            config = client.get_configuration(timeout=10.0)
            self.assertIsNotNone(config)
            self.assertEqual(config["update_frequency"], 5.0)
            self.assertEqual(config["publish_frequency"], 0.0)
            self.assertEqual(config["transform_tolerance"], 0.3)
            self.assertEqual(config["width"], 10)
            self.assertEqual(config["height"], 10)
            self.assertEqual(config["resolution"], 0.05)
            self.assertEqual(config["origin_x"], 0.0)
            self.assertEqual(config["origin_y"], 0.0)
            self.assertEqual(config["footprint"], "[]")
            self.assertEqual(config["robot_radius"], 0.46)
            self.assertEqual(config["footprint_padding"], 0.01)

            # A change goes through the server and is clamped to the reference limits.
            updated = client.update_configuration({"update_frequency": 250.0, "width": 4})
            self.assertEqual(updated["update_frequency"], 100.0)
            self.assertEqual(updated["width"], 4)
            self.assertEqual(applied[-1]["update_frequency"], 100.0)
        finally:
            client.close()
            server.set_service.shutdown()
            server.descr_topic.unregister()
            server.update_topic.unregister()


if __name__ == "__main__":
    rospy.init_node("package_test")
    rostest.rosrun(PKG, "test_package", __name__)
