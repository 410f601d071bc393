<launch>
  <!--
  costmap_2d's launch/example.launch, for costmap_2d_py's node: one costmap
  named "costmap" in the node costmap_node, parameters from
  config/example_params.yaml.

  NOTE: You'll need to bring up something that publishes sensor data (a
  LaserScan on base_scan), the tf from base_link to map, and something to
  visualize the costmap (RViz: /costmap_node/costmap/costmap), to see
  things work.

  As in the reference, /use_sim_time is set to true (a simulator or a bag
  with clock provides the time); on a real robot pass use_sim_time:=false.
  -->
  <arg name="use_sim_time" default="true"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <node name="costmap_node" pkg="costmap_2d_py" type="node" output="screen">
    <rosparam file="$(find costmap_2d_py)/config/example_params.yaml" command="load" ns="costmap" />
  </node>

</launch>
