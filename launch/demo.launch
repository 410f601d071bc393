<launch>
  <!--
  The demo (`make demo` runs it): a bundled map published on /map, a
  simulated robot driving a loop through it, and the costmap node with a
  move_base robot's two costmaps, configured by the three move_base YAML
  files under config/demo/ and loaded as move_base loads them
  (move_base_costmaps.launch).

    roslaunch costmap_2d_py demo.launch                  (wall time)
    roslaunch costmap_2d_py demo.launch use_sim_time:=true time_scale:=2

  Topics: /map, /scan, /camera/depth/points, /tf;
  /costmap_node/global_costmap/{costmap,costmap_updates,footprint} (static +
  keepout filter + obstacle + inflation, frame map; the keepout mask on
  /keepout_mask with its info on /costmap_filter_info, keepout:=false
  leaves them out); /costmap_node/local_costmap/... (a 5 m
  rolling window in odom: voxel + inflation) and its voxel grid
  /costmap_node/local_costmap/voxel_layer/voxel_grid, drawn as cubes on
  /visualization_marker(_array) by costmap_markers. RViz: launch/costmap.rviz.

  map_server:=true publishes the map with the real map_server (where it is
  installed) instead of this package's map_publisher: the same map either way.

  navigate:=true (the default) also runs examples/navigate.py as /navigate:
  it drives the robot (cmd_vel) through the goals of config/demo/navigate.yaml
  on the two costmaps' raw costs, writes its report to navigate_report
  (JSON, when given) and exits; the robot waits for it instead of driving
  its waypoint loop. navigate:=false: the loop, as before.
  -->
  <arg name="map_file" default="$(find costmap_2d_py)/maps/demo_floor.yaml"/>
  <arg name="use_sim_time" default="false"/>
  <!-- with use_sim_time, sim_robot publishes /clock this many times faster than the wall clock -->
  <arg name="time_scale" default="1.0"/>
  <arg name="map_server" default="false"/>
  <arg name="markers" default="true"/>
  <!-- a keepout zone (maps/demo_keepout.yaml) in the global costmap -->
  <arg name="keepout" default="true"/>
  <arg name="keepout_mask_file" default="$(find costmap_2d_py)/maps/demo_keepout.yaml"/>
  <arg name="output" default="log"/>
  <arg name="navigate" default="true"/>
  <arg name="navigate_report" default=""/>
  <!-- the robot drives its waypoint loop unless something else drives it -->
  <arg name="follow_waypoints" default="$(eval not navigate)"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <node unless="$(arg map_server)" name="map_server" pkg="costmap_2d_py" type="map_publisher"
        args="$(arg map_file)" output="$(arg output)"/>
  <node if="$(arg map_server)" name="map_server" pkg="map_server" type="map_server"
        args="$(arg map_file)" output="$(arg output)"/>

  <!-- the global costmap's keepout zone: a Nav2 filter mask on /keepout_mask
       and its CostmapFilterInfo on /costmap_filter_info, both latched -->
  <node if="$(arg keepout)" name="keepout_mask_server" pkg="costmap_2d_py" type="map_publisher"
        args="$(arg keepout_mask_file)" output="$(arg output)">
    <remap from="map" to="/keepout_mask"/>
    <remap from="map_metadata" to="/keepout_mask_metadata"/>
    <remap from="static_map" to="/keepout_static_map"/>
  </node>
  <node if="$(arg keepout)" name="costmap_filter_info_server" pkg="costmap_2d_py"
        type="costmap_filter_info_server" output="$(arg output)">
    <param name="type" value="0"/>
    <param name="mask_topic" value="/keepout_mask"/>
    <param name="filter_info_topic" value="/costmap_filter_info"/>
  </node>

  <node name="sim_robot" pkg="costmap_2d_py" type="sim_robot" output="$(arg output)">
    <rosparam file="$(find costmap_2d_py)/config/demo/sim_robot.yaml" command="load"/>
    <param name="map_file" value="$(arg map_file)"/>
    <param name="time_scale" value="$(arg time_scale)"/>
    <param name="follow_waypoints" value="$(arg follow_waypoints)"/>
  </node>

  <node if="$(arg navigate)" name="navigate" pkg="costmap_2d_py" type="navigate.py" output="$(arg output)"
        required="false">
    <rosparam file="$(find costmap_2d_py)/config/demo/navigate.yaml" command="load"/>
    <param name="report_file" value="$(arg navigate_report)"/>
  </node>

  <include file="$(find costmap_2d_py)/launch/move_base_costmaps.launch">
    <arg name="costmap_common_params" value="$(find costmap_2d_py)/config/demo/costmap_common_params.yaml"/>
    <arg name="global_costmap_params" value="$(find costmap_2d_py)/config/demo/global_costmap_params.yaml"/>
    <arg name="local_costmap_params" value="$(find costmap_2d_py)/config/demo/local_costmap_params.yaml"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <node if="$(arg markers)" name="costmap_markers" pkg="costmap_2d_py" type="costmap_markers"
        output="$(arg output)">
    <remap from="voxel_grid" to="/costmap_node/local_costmap/voxel_layer/voxel_grid"/>
  </node>
</launch>
