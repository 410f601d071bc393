#!/usr/bin/python3
"""rostest node for move_base_layout.test: the live graph of launch/move_base.launch against move_base's names."""

import os
import signal
import subprocess
import time
import unittest

import rosgraph
import rospkg
import rospy
import rostest
import yaml
from std_srvs.srv import Empty

PKG = "costmap_2d_py"
NODE = "/move_base"
COSTMAPS = {"global_costmap": ["static_layer", "obstacle_layer", "inflation_layer"],
            "local_costmap": ["voxel_layer", "inflation_layer"]}
DEADLINE_S = 90.0

# what move_base's own costmaps publish (costmap_2d's Costmap2DROS and its layers)
def move_base_publications():
    topics = {}
    for costmap in COSTMAPS:
        ns = "%s/%s/" % (NODE, costmap)
        topics[ns + "costmap"] = "nav_msgs/OccupancyGrid"
        topics[ns + "costmap_updates"] = "map_msgs/OccupancyGridUpdate"
        topics[ns + "footprint"] = "geometry_msgs/PolygonStamped"
        topics[ns + "parameter_descriptions"] = "dynamic_reconfigure/ConfigDescription"
        topics[ns + "parameter_updates"] = "dynamic_reconfigure/Config"
        for layer in COSTMAPS[costmap]:
            topics[ns + layer + "/parameter_descriptions"] = "dynamic_reconfigure/ConfigDescription"
            topics[ns + layer + "/parameter_updates"] = "dynamic_reconfigure/Config"
    # the voxel layer's grid (costmap_2d/VoxelGrid there: the same fields and md5sum)
    topics[NODE + "/local_costmap/voxel_layer/voxel_grid"] = "costmap_2d_py/VoxelGrid"
    return topics


def move_base_services():
    services = [NODE + "/clear_costmaps"]
    for costmap, layers in COSTMAPS.items():
        services.append("%s/%s/set_parameters" % (NODE, costmap))
        services += ["%s/%s/%s/set_parameters" % (NODE, costmap, layer) for layer in layers]
    return services


ADDITIONS = {"costmap_raw": "costmap_2d_py/Costmap", "costmap_raw_updates": "costmap_2d_py/CostmapUpdate",
             "is_current": "std_msgs/Bool"}
ADDED_SERVICES = ["clear_entirely", "clear_around_robot", "clear_except_region", "get_cost"]
# move_base's own names, which this package does not provide
NOT_OURS_TOPICS = ["/move_base/goal", "/move_base/result", "/move_base/feedback", "/move_base/status",
                   "/move_base/cancel", "/move_base_simple/goal", "/cmd_vel", "/move_base/current_goal"]
NOT_OURS_SERVICES = ["/move_base/make_plan", "/move_base/set_parameters"]


class MoveBaseLayoutTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("move_base_layout_test")
        cls.master = rosgraph.Master("/move_base_layout_test")
        rospy.wait_for_service(NODE + "/clear_costmaps", DEADLINE_S)
        # both costmaps' reconfigure servers are up once the last layer's is
        rospy.wait_for_service(NODE + "/local_costmap/inflation_layer/set_parameters", DEADLINE_S)
        deadline = time.time() + DEADLINE_S
        while time.time() < deadline:
            cls.graph = cls.read_graph()
            if all(t in cls.graph["published"] for t in move_base_publications()):
                break
            time.sleep(0.2)

    @classmethod
    def read_graph(cls):
        publishers, subscribers, services = cls.master.getSystemState()
        types = dict(cls.master.getTopicTypes())
        return {
            "published": {t: types.get(t) for t, nodes in publishers if NODE in nodes},
            "subscribed": {t for t, nodes in subscribers if NODE in nodes},
            "services": {s for s, nodes in services if NODE in nodes},
            "all_topics": {t for t, _ in publishers} | {t for t, _ in subscribers},
            "all_services": {s for s, _ in services},
        }

    def test_move_base_topics_are_where_move_base_puts_them(self):
        published = self.graph["published"]
        for topic, type_name in sorted(move_base_publications().items()):
            self.assertIn(topic, published)
            self.assertEqual(published[topic], type_name, topic)
        for costmap in COSTMAPS:
            self.assertIn("%s/%s/footprint" % (NODE, costmap), self.graph["subscribed"])
        self.assertIn("/scan", self.graph["subscribed"])
        self.assertIn("/map", self.graph["subscribed"])

    def test_move_base_services_and_parameters(self):
        for service in move_base_services():
            self.assertIn(service, self.graph["services"])
        params = set(self.master.getParamNames())
        for costmap in COSTMAPS:
            for name in ("global_frame", "robot_base_frame", "update_frequency", "publish_frequency", "plugins",
                         "footprint", "transform_tolerance"):
                self.assertIn("%s/%s/%s" % (NODE, costmap, name), params)
        self.assertEqual(rospy.get_param(NODE + "/global_costmap/global_frame"), "map")
        self.assertEqual(rospy.get_param(NODE + "/local_costmap/global_frame"), "odom")
        self.assertEqual(rospy.get_param(NODE + "/local_costmap/robot_base_frame"), "base_link")
        rospy.ServiceProxy(NODE + "/clear_costmaps", Empty)()  # move_base's recovery call

    def test_additions_are_beside_them(self):
        for costmap in COSTMAPS:
            for name, type_name in ADDITIONS.items():
                self.assertEqual(self.graph["published"].get("%s/%s/%s" % (NODE, costmap, name)), type_name)
            for name in ADDED_SERVICES:
                self.assertIn("%s/%s/%s" % (NODE, costmap, name), self.graph["services"])
        self.assertIn("/diagnostics", self.graph["published"])

    def test_what_belongs_to_move_base_is_not_pretended(self):
        for topic in NOT_OURS_TOPICS:
            self.assertNotIn(topic, self.graph["all_topics"])
        for service in NOT_OURS_SERVICES:
            self.assertNotIn(service, self.graph["all_services"])

    def test_the_move_base_rviz_config_finds_its_topics(self):
        path = os.path.join(rospkg.RosPack().get_path(PKG), "launch", "move_base.rviz")
        with open(path) as handle:
            config = yaml.safe_load(handle)
        wanted = {"rviz/Map": ("nav_msgs/OccupancyGrid", "map_msgs/OccupancyGridUpdate"),
                  "rviz/Polygon": ("geometry_msgs/PolygonStamped", None)}
        checked = 0
        for display in config["Visualization Manager"]["Displays"]:
            types = wanted.get(display.get("Class"))
            if types is None or not str(display.get("Topic", "")).startswith(NODE + "/"):
                continue
            self.assertEqual(self.graph["published"].get(display["Topic"]), types[0], display["Name"])
            if types[1] is not None:
                self.assertEqual(self.graph["published"].get(display["Update Topic"]), types[1], display["Name"])
            checked += 1
        self.assertEqual(checked, 4)


    def test_the_rosrun_form_gives_the_same_names(self):
        # doc/topics.md: rosrun costmap_2d_py node __name:=move_base --costmaps global_costmap,local_costmap,
        # run here in the namespace /second with a copy of the parameters
        rospy.set_param("/second/move_base", rospy.get_param(NODE))
        env = dict(os.environ, ROS_NAMESPACE="/second")
        process = subprocess.Popen(["rosrun", "costmap_2d_py", "node", "__name:=move_base", "--costmaps",
                                    "global_costmap,local_costmap"], env=env, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            rospy.wait_for_service("/second/move_base/clear_costmaps", DEADLINE_S)
            rospy.wait_for_service("/second/move_base/local_costmap/get_cost", DEADLINE_S)
            publishers, _, _ = self.master.getSystemState()
            published = {t for t, nodes in publishers if "/second/move_base" in nodes}
            for topic in move_base_publications():
                if topic.endswith("_updates") or "parameter_" in topic or topic.endswith("voxel_grid"):
                    continue  # advertised later or by the layers' servers: the launch test covers them
                self.assertIn("/second" + topic, published)
        finally:
            os.killpg(process.pid, signal.SIGINT)
            process.wait(60)


if __name__ == "__main__":
    rostest.rosrun(PKG, "move_base_layout", MoveBaseLayoutTest)
