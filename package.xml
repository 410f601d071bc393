<?xml version="1.0"?>
<package format="3">
  <name>costmap_2d_py</name>
  <version>0.1.0</version>
  <description>
    A drop-in replacement for the ROS 1 costmap_2d package, written in Python
    with numba kernels: same parameters, topics, message types, plugin type
    names and cell-for-cell identical costs.
  </description>

  <maintainer email="maintainers@users.noreply.github.com">costmap_2d_py maintainers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>rospy</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_py</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>map_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>diagnostic_msgs</depend>
  <exec_depend>diagnostic_updater</exec_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <exec_depend>rosbag</exec_depend>
  <exec_depend>roscpp</exec_depend>
  <exec_depend>rosnode</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rospkg</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>rosservice</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <costmap_2d_py plugin="${prefix}/plugins.xml"/>
  </export>
</package>
