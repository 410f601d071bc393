# move_base's global_costmap_params.yaml when costmap_2d_py's node computes
# the global costmap (launch/move_base_costmaps.launch with the robot's own
# three files): move_base's costmap only copies the grid published on
# /costmap_node/global_costmap/costmap (and its _updates) through a static
# layer, and adds no layer of its own (the costs are already inflated).
# The node's global_costmap must publish: publish_frequency > 0.
global_costmap:
  global_frame: map
  robot_base_frame: base_link
  update_frequency: 5.0
  publish_frequency: 0.0
  plugins:
    - {name: costmap_2d_py, type: "costmap_2d::StaticLayer"}
  costmap_2d_py:
    map_topic: /costmap_node/global_costmap/costmap
    subscribe_to_updates: true
    trinary_costmap: false
    lethal_cost_threshold: 99
