<launch>
  <!--
  The costmaps of a move_base robot where move_base puts them, with no
  move_base running: one node named move_base (node_name) running
  global_costmap and local_costmap from a move_base robot's three YAML
  files (move_base_costmaps.launch loads them as move_base's launch files
  do). Tools and RViz configs made for move_base find:

    /move_base/{global,local}_costmap/costmap, costmap_updates, footprint,
    <layer>/voxel_grid, set_parameters, <layer>/set_parameters, and every
    parameter under /move_base/{global,local}_costmap/;
    /move_base/clear_costmaps (std_srvs/Empty);
    and this package's additions: costmap_raw, costmap_raw_updates,
    is_current, clear_entirely, clear_around_robot, clear_except_region,
    get_cost on each costmap, /diagnostics.

  Not provided (they belong to move_base and its planners): the move_base
  action (/move_base/goal, ...), /move_base_simple/goal, /cmd_vel,
  /move_base/make_plan, /move_base/current_goal, move_base's own
  /move_base/set_parameters, the planners' plans. doc/topics.md has the
  table; launch/move_base.rviz is launch/costmap.rviz with these names.

    roslaunch costmap_2d_py move_base.launch        (the demo's three files)
    roslaunch costmap_2d_py move_base.launch costmap_common_params:=... global_costmap_params:=... local_costmap_params:=...
  -->
  <arg name="costmap_common_params" default="$(find costmap_2d_py)/config/demo/costmap_common_params.yaml"/>
  <arg name="global_costmap_params" default="$(find costmap_2d_py)/config/demo/global_costmap_params.yaml"/>
  <arg name="local_costmap_params" default="$(find costmap_2d_py)/config/demo/local_costmap_params.yaml"/>
  <arg name="node_name" default="move_base"/>
  <arg name="output" default="screen"/>

  <include file="$(find costmap_2d_py)/launch/move_base_costmaps.launch">
    <arg name="costmap_common_params" value="$(arg costmap_common_params)"/>
    <arg name="global_costmap_params" value="$(arg global_costmap_params)"/>
    <arg name="local_costmap_params" value="$(arg local_costmap_params)"/>
    <arg name="node_name" value="$(arg node_name)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
</launch>
