<launch>
  <!--
  A move_base robot's costmap configuration, unchanged, served by
  costmap_2d_py: the three files a move_base launch loads, loaded the way
  move_base loads them, and one node running both costmaps.

    roslaunch costmap_2d_py move_base_costmaps.launch
        costmap_common_params:=/path/costmap_common_params.yaml
        global_costmap_params:=/path/global_costmap_params.yaml
        local_costmap_params:=/path/local_costmap_params.yaml

  As in move_base's own launch files:
  * costmap_common_params.yaml holds keys without a costmap namespace and
    is loaded twice, into global_costmap and into local_costmap;
  * global_costmap_params.yaml / local_costmap_params.yaml start with their
    "global_costmap:" / "local_costmap:" key and are loaded at the node.
  Pre-Hydro files (no "plugins" list) are migrated at start, as costmap_2d
  does. With node_name:=move_base the topics and parameters get move_base's
  names (/move_base/global_costmap/costmap, ...); do not run move_base's
  own costmaps at the same time then.
  -->
  <arg name="costmap_common_params"/>
  <arg name="global_costmap_params"/>
  <arg name="local_costmap_params"/>
  <arg name="node_name" default="costmap_node"/>
  <arg name="output" default="screen"/>

  <node name="$(arg node_name)" pkg="costmap_2d_py" type="node" output="$(arg output)"
        args="--costmaps global_costmap,local_costmap">
    <rosparam file="$(arg costmap_common_params)" command="load" ns="global_costmap" />
    <rosparam file="$(arg costmap_common_params)" command="load" ns="local_costmap" />
    <rosparam file="$(arg local_costmap_params)" command="load" />
    <rosparam file="$(arg global_costmap_params)" command="load" />
  </node>

</launch>
