# A costmap with the example third-party layer (test/example_layer_pkg), by
# its type name from that package's plugins.xml. Load into the costmap's
# namespace, e.g. <rosparam file="..." command="load" ns="costmap"/> in the
# node costmap_node (test/integration/docs_example_layer.test does).
global_frame: map
robot_base_frame: base_link
publish_frequency: 2.0
width: 4
height: 4
resolution: 0.1
plugins:
  - {name: marker, type: "example_layer_pkg::MarkerLayer"}
marker: {mark_x: 1.25, mark_y: 0.55}
