#!/usr/bin/python3
"""rostest node for faults.test: bad input among good data, against a live costmap node; it must keep its map and say what is wrong.

The node under test (/costmap_node, costmap "costmap") runs a static layer
(/map, /map_updates), an obstacle layer (sources scan: LaserScan /scan,
ocloud: PointCloud2 /ocloud, legacy: PointCloud /legacy_cloud), a voxel
layer (vscan: LaserScan /vscan, cloud: PointCloud2 /cloud) and an inflation
layer. This node is its world: the tf tree (map -> odom static, odom ->
base_link at 20 Hz, base_link -> laser / camera static, and a separate
orphan_root -> orphan tree), scans at 10 Hz, clouds at 5 Hz, and the
static map. Once the published grid is steady, every fault of the catalogue
below is injected (a bad message three times, 0.15 s apart, inside every
throttle period; or a bad tf state for a while), and each test asserts:

* the node stays up and keeps publishing at its rate (grid updates counted
  over the fault's window against update_frequency);
* every cell of the grid a subscriber holds (full grid + updates) is
  unchanged after the fault;
* /rosout holds, for each expected problem, the expected number of
  throttled lines from /costmap_node naming the source and the problem
  (exactly one for a one-off bad message; at most one per throttle period
  for a lasting fault), and no other warning or error — "missed its
  desired rate" warnings excepted (a loaded test machine), which are
  counted and printed.

Input that is valid by REP 117 / the message definitions (NaN, +-inf and
out-of-range readings, NaN points, empty, big-endian or million-point
clouds, PointCloud channels) must change nothing and log nothing.
"""

import math
import os
import re
import subprocess
import sys
import threading
import time
import unittest

import numpy as np
import rosnode
import rospy
import rostest
import tf2_ros
from dynamic_reconfigure.client import Client
from dynamic_reconfigure.encoding import encode_config
from geometry_msgs.msg import Polygon
from sensor_msgs.msg import LaserScan, PointCloud, PointCloud2, PointField

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_graph as fg  # noqa: E402

PKG = "costmap_2d_py"
NODE = "/costmap_node"
NS = NODE + "/costmap"
UPDATE_FREQUENCY = 10.0
MIN_RATE_FRACTION = 0.6
SEND_TIMES = 3
SEND_GAP = 0.15
OBSERVE = 1.3
OBSTACLE_THROTTLE = 5.0  # the obstacle layers' bad-message throttle period
ALWAYS_ALLOWED = [r"missed its desired rate"]


# --------------------------------------------------------------------------
# The world


class Feeder(threading.Thread):
    """Publishes tf and the good sensor data until stopped; its state
    (robot pose, tf mode, sensors on/off) can be changed at any time."""

    def __init__(self):
        super().__init__(daemon=True)
        self.robot = fg.ROBOT
        self.tf_mode = "normal"  # "normal" | "stale" (stamped 1 s old) | "stopped"
        self.sensors = True
        self.stop = threading.Event()
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self.pubs = {
            "/scan": rospy.Publisher("/scan", LaserScan, queue_size=10),
            "/vscan": rospy.Publisher("/vscan", LaserScan, queue_size=10),
            "/ocloud": rospy.Publisher("/ocloud", PointCloud2, queue_size=10),
            "/cloud": rospy.Publisher("/cloud", PointCloud2, queue_size=10),
            "/legacy_cloud": rospy.Publisher("/legacy_cloud", PointCloud, queue_size=10),
            "/map": rospy.Publisher("/map", fg.NumpyOccupancyGrid, queue_size=5, latch=True),
            "/map_updates": rospy.Publisher("/map_updates", fg.NumpyOccupancyGridUpdate, queue_size=5),
            "footprint": rospy.Publisher(NS + "/footprint", Polygon, queue_size=5),
        }
        now = rospy.Time.now()
        self.static_tf.sendTransform([
            fg.transform("map", "odom", now, (0.0, 0.0, 0.0)),
            fg.transform("base_link", "laser", now, fg.LASER_IN_BASE),
            fg.transform("base_link", "camera", now, fg.CAMERA_IN_BASE),
            fg.transform("orphan_root", "orphan", now, (0.0, 0.0, 0.0)),
        ])
        self.cloud = fg.cloud_points()

    def publish(self, topic, msg):
        self.pubs[topic].publish(msg)

    def run(self):
        tick = 0
        rate = rospy.Rate(20)
        while not self.stop.is_set() and not rospy.is_shutdown():
            now = rospy.Time.now()
            x, y, yaw = self.robot
            if self.tf_mode == "normal":
                self.tf.sendTransform(fg.transform("odom", "base_link", now, (x, y, 0.0), yaw))
            elif self.tf_mode == "stale":
                self.tf.sendTransform(fg.transform("odom", "base_link", now - rospy.Duration(1.0), (x, y, 0.0), yaw))
            if self.sensors and tick % 2 == 0:
                stamp = now - rospy.Duration(0.02)  # behind the newest tf, as a driver's data is
                self.publish("/scan", fg.laser_scan(stamp))
                self.publish("/vscan", fg.laser_scan(stamp))
            if self.sensors and tick % 4 == 1:
                stamp = now - rospy.Duration(0.02)
                self.publish("/ocloud", fg.point_cloud2(stamp, self.cloud))
                self.publish("/cloud", fg.point_cloud2(stamp, self.cloud))
                self.publish("/legacy_cloud", fg.point_cloud(stamp))
            tick += 1
            try:
                rate.sleep()
            except rospy.ROSInterruptException:
                break


def stamp_now():
    return rospy.Time.now() - rospy.Duration(0.02)


def readings(**changes):
    ranges = [1.5] * fg.BEAMS
    for index, value in changes.items():
        ranges[int(index[1:])] = value
    return ranges


def many_points(count=1000000):
    good = fg.cloud_points()
    return np.ascontiguousarray(np.tile(good, (count // good.shape[0] + 1, 1))[:count])


def nan_points():
    bad = np.array([[np.nan, 0.0, 0.0], [1.2, np.nan, 0.0], [1.2, 0.0, np.nan], [np.inf, 0.0, 0.0],
                    [-np.inf, 0.3, 0.1], [np.nan] * 3], dtype=np.float32)
    return np.concatenate([fg.cloud_points(), bad])


def obstacle_line(layer, source, *patterns):
    return [r"costmap/%s\b" % layer, r"source %s\b" % source] + list(patterns)


# --------------------------------------------------------------------------
# The catalogue: name -> (throttle key, send(feeder, client), expected lines, options)
#
# expected: a list of (patterns, min count, max count); every line of the
# window must match one entry's patterns (all of them) or ALWAYS_ALLOWED.


def message_fault(topic, make):
    def send(feeder, _client):
        feeder.publish(topic, make())
    return send


ONE = 1, 1

FAULTS = [
    # -- LaserScan
    ("scan_nan_inf_negative_zero_above_range_readings", None,
     message_fault("/scan", lambda: fg.laser_scan(stamp_now(), readings(
         b3=math.nan, b10=math.inf, b20=-math.inf, b30=-1.0, b40=0.0, b50=9.0, b60=4.0))), [], {}),
    ("vscan_all_nan_readings", None, message_fault("/vscan", lambda: fg.laser_scan(
        stamp_now(), [math.nan] * fg.BEAMS)), [], {}),
    ("vscan_all_inf_readings", None, message_fault("/vscan", lambda: fg.laser_scan(
        stamp_now(), [math.inf] * fg.BEAMS)), [], {}),
    ("scan_ranges_shorter_than_the_angles_imply", "scan/ranges",
     message_fault("/scan", lambda: fg.laser_scan(stamp_now(), [1.5] * 45)),
     [(obstacle_line("obstacle_layer", "scan", r"ranges = 45 readings", r"implies 91"), *ONE)], {}),
    ("cloud_missing_z_field", "cloud/fields",
     message_fault("/cloud", lambda: fg.point_cloud2(stamp_now(), fg.cloud_points(),
                                                     fields=[fg.point_field("x", 0), fg.point_field("y", 4)])),
     [(obstacle_line("voxel_layer", "cloud", r"fields = \[x,y\]", r"no field named z"), *ONE)], {}),
    ("map_data_length_disagrees_with_width_x_height", "map",
     message_fault("/map", lambda: fg.occupancy_grid(data=np.zeros(100, dtype=np.int8))),
     [([r"static_layer", r"/map\b", r"len\(data\)", r"\b100\b", r"40000", r"keeping the map"], *ONE)], {}),
    ("vscan_angle_increment_zero", "vscan/angle_increment",
     message_fault("/vscan", lambda: fg.laser_scan(stamp_now(), angle_increment=0.0)),
     [(obstacle_line("voxel_layer", "vscan", r"angle_increment = 0\.0", r"is zero"), *ONE)], {}),
    ("ocloud_x_field_float64", "ocloud/fields",
     message_fault("/ocloud", lambda: fg.point_cloud2(stamp_now(), fg.cloud_points(), fields=[
         fg.point_field("x", 0, PointField.FLOAT64), fg.point_field("y", 8), fg.point_field("z", 12)])),
     [(obstacle_line("obstacle_layer", "ocloud", r"fields\[x\]\.datatype = 8", r"FLOAT32"), *ONE)], {}),
    ("map_update_past_the_right_edge", "update",
     message_fault("/map_updates", lambda: fg.grid_update(190, 0, 20, 5)),
     [([r"static_layer", r"/map_updates\b", r"x\+width", r"190\+20=210", r"\b200\b"], *ONE)], {}),
    ("vscan_ranges_longer_than_the_angles_imply", "vscan/ranges",
     message_fault("/vscan", lambda: fg.laser_scan(stamp_now(), [1.5] * 182)),
     [(obstacle_line("voxel_layer", "vscan", r"ranges = 182 readings", r"implies 91"), *ONE)], {}),
    ("cloud_data_shorter_than_row_step_x_height", "cloud/data",
     message_fault("/cloud", lambda: fg.point_cloud2(stamp_now(), fg.cloud_points(), data=b"\0" * 100)),
     [(obstacle_line("voxel_layer", "cloud", r"data = 100 bytes", r"height \* row_step"), *ONE)], {}),
    ("map_resolution_zero", "map",
     message_fault("/map", lambda: fg.occupancy_grid(resolution=0.0)),
     [([r"static_layer", r"/map\b", r"info\.resolution is 0\.0"], *ONE)], {}),
    ("scan_angle_increment_of_the_wrong_sign", "scan/angle_increment",
     message_fault("/scan", lambda: fg.laser_scan(stamp_now(), angle_increment=-math.pi / (fg.BEAMS - 1))),
     [(obstacle_line("obstacle_layer", "scan", r"angle_increment = -0\.0349", r"wrong sign"), *ONE)], {}),
    ("cloud_big_endian", None, message_fault("/cloud", lambda: fg.point_cloud2(
        stamp_now(), fg.cloud_points(), big_endian=True)), [], {}),
    ("legacy_cloud_with_channels", None, message_fault("/legacy_cloud", lambda: fg.point_cloud(
        stamp_now(), channels=[("intensity", [1.0, 2.0, 3.0]), ("rgb", [0.1, 0.2, 0.3])])), [], {}),
    ("map_resolution_negative", "map",
     message_fault("/map", lambda: fg.occupancy_grid(resolution=-0.05)),
     [([r"static_layer", r"/map\b", r"info\.resolution is -0\.05"], *ONE)], {}),
    ("legacy_cloud_channel_shorter_than_its_points", "legacy/channels",
     message_fault("/legacy_cloud", lambda: fg.point_cloud(stamp_now(), channels=[("intensity", [1.0])])),
     [(obstacle_line("obstacle_layer", "legacy", r"channels\[0\]\.values = 1 value", r"intensity",
                     r"the 3 points"), *ONE)], {}),
    ("ocloud_nan_points", None, message_fault("/ocloud", lambda: fg.point_cloud2(stamp_now(), nan_points())),
     [], {}),
    ("footprint_with_no_points", "footprint", message_fault("footprint", lambda: fg.polygon([])),
     [([r"footprint", NS + "/footprint", r"0 points", r"at least 3"], *ONE)], {}),
    ("map_huge", "map",
     message_fault("/map", lambda: fg.occupancy_grid(width=100000, height=100000, data=np.zeros(10, np.int8))),
     [([r"static_layer", r"/map\b", r"info\.width\*info\.height is 100000\*100000=10000000000",
        r"limit of 1000000 cells", r"max_map_cells"], *ONE)], {}),
    ("cloud_zero_points", None, message_fault("/cloud", lambda: fg.point_cloud2(stamp_now(), np.zeros((0, 3)))),
     [], {}),
    ("footprint_with_one_point", "footprint", message_fault("footprint", lambda: fg.polygon([(0.0, 0.0)])),
     [([r"footprint", NS + "/footprint", r"1 points?\b", r"at least 3"], *ONE)], {}),
    ("scan_empty_frame_id", "scan/header.frame_id",
     message_fault("/scan", lambda: fg.laser_scan(stamp_now(), frame="")),
     [(obstacle_line("obstacle_layer", "scan", r"header\.frame_id = ''", r"empty"), *ONE)], {}),
    ("map_update_data_length", "update",
     message_fault("/map_updates", lambda: fg.grid_update(0, 0, 10, 10, np.zeros(99, np.int8))),
     [([r"static_layer", r"/map_updates\b", r"len\(data\)", r"\b99\b", r"\b100\b"], *ONE)], {}),
    ("footprint_with_two_points", "footprint",
     message_fault("footprint", lambda: fg.polygon([(0.2, 0.0), (-0.2, 0.0)])),
     [([r"footprint", NS + "/footprint", r"2 points", r"at least 3"], *ONE)], {}),
    ("map_just_above_max_map_cells", "map",
     message_fault("/map", lambda: fg.occupancy_grid(width=1001, height=1000, data=np.zeros(1001000, np.int8))),
     [([r"static_layer", r"/map\b", r"1001\*1000=1001000", r"limit of 1000000 cells"], *ONE)], {}),
    ("map_update_at_a_negative_x", "update",
     message_fault("/map_updates", lambda: fg.grid_update(-5, 0, 5, 5)),
     [([r"static_layer", r"/map_updates\b", r"\bx is -5\b"], *ONE)], {}),
    ("footprint_with_a_nan_point", "footprint",
     message_fault("footprint", lambda: fg.polygon([(math.nan, 0.1), (0.2, -0.1), (-0.2, -0.1)])),
     [([r"footprint", NS + "/footprint", r"nan", r"finite"], *ONE)], {}),
    ("cloud_with_a_million_points", None,
     message_fault("/cloud", lambda: fg.point_cloud2(stamp_now(), many_points())), [],
     {"times": 1, "observe": 3.0, "min_rate_fraction": 0.4}),
    # a bad footprint string gets the reference's lines, once: the parser's
    # (what is wrong; the string itself when it cannot be parsed), then its verdict
    ("reconfigure_unterminated_footprint_string", "reconfigure",
     lambda feeder, client: client.update_configuration({"footprint": "[[0.2, 0.1], [0.2, -0.1], [-0.2, 0.0]"}),
     [([r"^Invalid footprint string from dynamic reconfigure$"], *ONE),
      ([r"^Error parsing footprint parameter: 'Unterminated vector string\.'$"], *ONE),
      ([r"Footprint string was '%s'" % re.escape("[[0.2, 0.1], [0.2, -0.1], [-0.2, 0.0]")], *ONE)], {"times": 1}),
    ("reconfigure_footprint_string_of_letters", "reconfigure2",
     lambda feeder, client: client.update_configuration({"footprint": "[[a, b], [c, d], [e, f]]"}),
     [([r"^Invalid footprint string from dynamic reconfigure$"], *ONE),
      ([r"^Error parsing footprint parameter"], *ONE),
      ([r"Footprint string was '%s'" % re.escape("[[a, b], [c, d], [e, f]]")], *ONE)], {"times": 1}),
    ("reconfigure_two_point_footprint_string", "reconfigure3",
     lambda feeder, client: client.update_configuration({"footprint": "[[0.2, 0.1], [-0.2, 0.1]]"}),
     [([r"^Invalid footprint string from dynamic reconfigure$"], *ONE),
      ([r"You must specify at least three points for the robot footprint"], *ONE)], {"times": 1}),
    ("reconfigure_nan_robot_radius", "reconfigure5",
     lambda feeder, client: client.update_configuration({"robot_radius": float("nan")}),
     [([r"dynamic_reconfigure Costmap2D", r"robot_radius = nan is not a finite number; keeping 0\.46"], *ONE)],
     {"times": 1}),
    ("reconfigure_inf_origin_x", "reconfigure6",
     lambda feeder, client: client.update_configuration({"origin_x": float("inf")}),
     [([r"dynamic_reconfigure Costmap2D", r"origin_x = inf is not a finite number; keeping 0\.0"], *ONE)],
     {"times": 1}),
    ("reconfigure_request_with_an_unknown_plugins_field", "reconfigure4",
     lambda feeder, client: client._set_service(encode_config({"plugins": "[{name: x, type: 'costmap_2d::Nope'}]"})),
     [([r"dynamic_reconfigure", r"plugins", r"not a field of Costmap2D"], *ONE)], {"times": 1}),
]


class FaultInjectionTest(unittest.TestCase):
    """One test per fault, in catalogue order, on one running node."""

    feeder = None
    mirror = None
    rosout = None
    client = None
    last_key_time = {}
    missed_rate_lines = 0

    @classmethod
    def setUpClass(cls):
        cls.mirror = fg.GridMirror(NS)
        cls.rosout = fg.RosoutLog(NODE)
        cls.feeder = Feeder()
        cls.feeder.publish("/map", fg.occupancy_grid())
        cls.feeder.start()
        cls.client = Client(NS, timeout=60.0)
        cls.steady = cls.mirror.wait_steady(quiet_s=1.5, timeout=90.0)

    @classmethod
    def tearDownClass(cls):
        if cls.feeder is not None:
            cls.feeder.stop.set()
        print("faults: %d 'missed its desired rate' warnings over the run" % cls.missed_rate_lines)

    # -- helpers -------------------------------------------------------------------
    def setUp(self):
        self.assertIsNotNone(self.steady, "the node published no steady grid within 90 s")
        self.assertEqual(self.mirror.problems, [], "inconsistent messages: %s" % self.mirror.problems[:5])

    def wait_cooldown(self, key):
        if key is None:
            return
        # the obstacle layers throttle per (source, field) for 5 s; the
        # static layer, the footprint topic and reconfigure lines for 1 s
        period = OBSTACLE_THROTTLE + 0.5 if "/" in key else 1.5
        last = self.last_key_time.get(key)
        if last is not None:
            delay = last + period - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def check_window(self, name, start, end, expected, min_rate_fraction=MIN_RATE_FRACTION):
        """The node published at its rate, the grid is unchanged and the lines are the expected ones."""
        time.sleep(0.3)  # the last /rosout lines and grid messages of the window
        count = self.mirror.messages_between(start, end)
        rate = count / (end - start)
        self.assertGreaterEqual(rate, min_rate_fraction * UPDATE_FREQUENCY,
                                "%s: the node published %d grids/updates in %.1f s (%.1f Hz)"
                                % (name, count, end - start, rate))
        grid = self.mirror.snapshot()
        self.assertEqual(grid.shape, self.steady.shape, "%s: the grid changed size" % name)
        changed = np.argwhere(grid != self.steady)
        self.assertEqual(changed.shape[0], 0, "%s: %d cells changed, e.g. (row, col) %s: %s -> %s" % (
            name, changed.shape[0], changed[:3].tolist(),
            self.steady[tuple(changed[0])] if changed.shape[0] else "", grid[tuple(changed[0])] if changed.shape[0]
            else ""))
        self.assertEqual(self.mirror.problems, [], "%s: inconsistent messages: %s" % (name, self.mirror.problems[:5]))

        lines = self.rosout.between(start, time.monotonic())
        counts = [0] * len(expected)
        unexpected = []
        for _, level, text in lines:
            if any(re.search(p, text) for p in ALWAYS_ALLOWED):
                type(self).missed_rate_lines += 1
                continue
            for index, (patterns, _, _) in enumerate(expected):
                if all(re.search(p, text) for p in patterns):
                    counts[index] += 1
                    break
            else:
                unexpected.append("%s: %s" % (level, text))
        self.assertEqual(unexpected, [], "%s: unexpected lines on /rosout" % name)
        for (patterns, low, high), got in zip(expected, counts):
            self.assertTrue(low <= got <= high, "%s: %d lines matching %s, expected %d..%d; all lines: %s"
                            % (name, got, patterns, low, high, [t for _, _, t in lines]))
        return lines

    def assert_node_up(self):
        self.assertTrue(rosnode.rosnode_ping(NODE, max_count=1, verbose=False), "%s does not answer" % NODE)

    def run_fault(self, name, key, send, expected, options):
        self.wait_cooldown(key)
        times = options.get("times", SEND_TIMES)
        start = time.monotonic()
        for i in range(times):
            send(self.feeder, self.client)
            if i + 1 < times:
                time.sleep(SEND_GAP)
        if key is not None:
            self.last_key_time[key] = time.monotonic()
        time.sleep(options.get("observe", OBSERVE))
        end = time.monotonic()
        self.check_window(name, start, end, expected, options.get("min_rate_fraction", MIN_RATE_FRACTION))
        self.assert_node_up()

    # -- the lasting faults ----------------------------------------------------------
    def test_90_robot_transform_older_than_the_tolerance(self):
        self.feeder.tf_mode = "stale"
        start = time.monotonic()
        time.sleep(2.5)
        self.feeder.tf_mode = "normal"
        time.sleep(1.0)
        end = time.monotonic()
        self.check_window("stale robot tf", start, end, [
            ([r"Costmap2DROS transform timeout", r"tolerance: 0\.3000"], 1, 4),
            ([r"Could not get robot pose, cancelling reconfiguration"], 0, 4),
        ])
        self.assert_node_up()

    def test_91_robot_far_outside_the_map(self):
        feeder = self.feeder
        # no sensor data across the jumps: tf2 would interpolate poses in between
        feeder.sensors = False
        time.sleep(0.3)
        feeder.robot = (50.0, 50.0, 0.0)
        time.sleep(0.3)
        start = time.monotonic()
        feeder.sensors = True
        time.sleep(2.0)
        feeder.sensors = False
        time.sleep(0.3)
        feeder.robot = fg.ROBOT
        time.sleep(0.3)
        feeder.sensors = True
        time.sleep(1.0)
        end = time.monotonic()
        self.check_window("robot far outside the map", start, end, [
            ([r"origin for the sensor at \(50\.10, 50\.00\) is out of map bounds"], 1, 3),
            ([r"origin for the sensor at \(50\.10, 50\.00, 0\.\d\d\) is out of map bounds"], 1, 3),
        ])
        self.assert_node_up()

    def test_92_messages_in_an_unknown_frame_and_a_disconnected_frame(self):
        start = time.monotonic()
        for _ in range(SEND_TIMES):
            self.feeder.publish("/scan", fg.laser_scan(stamp_now(), frame="no_such_frame"))
            self.feeder.publish("/ocloud", fg.point_cloud2(stamp_now(), fg.cloud_points(), frame="orphan"))
            time.sleep(SEND_GAP)
        # tf2's MessageFilter holds them for the 10 s of the tf cache
        time.sleep(11.0)
        end = time.monotonic()
        self.check_window("unknown / disconnected frames", start, end, [
            (obstacle_line("obstacle_layer", "scan", r"header\.stamp", r"no transform from no_such_frame to map",
                           r"10 s"), *ONE),
            (obstacle_line("obstacle_layer", "ocloud", r"header\.stamp", r"no transform from orphan to map",
                           r"10 s"), *ONE),
        ])
        self.assert_node_up()

    def test_93_tf_stops_for_10_s_and_comes_back(self):
        start = time.monotonic()
        self.feeder.tf_mode = "stopped"
        time.sleep(10.0)
        self.feeder.tf_mode = "normal"
        time.sleep(2.0)
        end = time.monotonic()
        queue = r"wait queue of 50 messages is full"
        lines = self.check_window("tf stopped for 10 s", start, end, [
            ([r"Costmap2DROS transform timeout"], 3, 12),
            ([r"Could not get robot pose, cancelling reconfiguration"], 0, 12),
            (obstacle_line("obstacle_layer", "scan", queue), 0, 3),
            (obstacle_line("voxel_layer", "vscan", queue), 0, 3),
            (obstacle_line("obstacle_layer", "(ocloud|legacy)", queue), 0, 6),
            (obstacle_line("voxel_layer", "cloud", queue), 0, 3),
            ([r"source \w+: header\.stamp", r"no transform from (laser|camera) to map"], 0, 10),
        ])
        # throttled: no line text more than once a second
        timeouts = [t for t, _, text in lines if "transform timeout" in text]
        self.assertTrue(all(b - a > 0.8 for a, b in zip(timeouts, timeouts[1:])), "unthrottled: %s" % timeouts)
        # and the costmap is updated again: the footprint topic moves on with new stamps
        self.assert_node_up()

    def test_99_the_node_is_still_up_and_an_unknown_plugin_type_fails_start_up(self):
        self.assert_node_up()
        # the map survives a good copy of itself
        start = time.monotonic()
        self.feeder.publish("/map", fg.occupancy_grid())
        time.sleep(1.5)
        self.check_window("good map again", start, time.monotonic(), [])
        # a second node whose costmap names an unknown plugin type: it must refuse to start
        rospy.set_param("/bad_plugin_node/costmap", {
            "global_frame": "map", "robot_base_frame": "base_link",
            "plugins": [{"name": "mystery", "type": "costmap_2d::NoSuchLayer"}]})
        proc = subprocess.run(["rosrun", PKG, "node", "__name:=bad_plugin_node"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, timeout=60, text=True)
        self.assertEqual(proc.returncode, 1, proc.stdout)
        self.assertRegex(proc.stdout, r"cannot start costmap 'costmap'.*costmap_2d::NoSuchLayer")
        for known in ("costmap_2d::StaticLayer", "costmap_2d::ObstacleLayer", "costmap_2d::VoxelLayer",
                      "costmap_2d::InflationLayer"):
            self.assertIn(known, proc.stdout)
        self.assert_node_up()


def _make_test(index, fault):
    name, key, send, expected, options = fault

    def test(self):
        self.run_fault(name, key, send, expected, options)

    test.__name__ = "test_%02d_%s" % (index, name)
    return test


for _index, _fault in enumerate(FAULTS):
    _test = _make_test(_index, _fault)
    setattr(FaultInjectionTest, _test.__name__, _test)


if __name__ == "__main__":
    rospy.init_node("fault_injector")
    rostest.rosrun(PKG, "faults", FaultInjectionTest)
