# The demo's global costmap (move_base layout: starts with its namespace):
# the map from /map, laser obstacles and inflation, over the whole map.
global_costmap:
  global_frame: map
  update_frequency: 2.0
  publish_frequency: 1.0
  track_unknown_space: true
  plugins:
    - {name: static_layer, type: "costmap_2d::StaticLayer"}
    - {name: obstacle_layer, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
