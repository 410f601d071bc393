# The demo's global costmap (move_base layout: starts with its namespace):
# the map from /map, a keepout zone, laser obstacles and inflation, over the
# whole map.
global_costmap:
  global_frame: map
  update_frequency: 2.0
  publish_frequency: 1.0
  track_unknown_space: true
  plugins:
    - {name: static_layer, type: "costmap_2d::StaticLayer"}
    - {name: keepout_filter, type: "nav2_costmap_2d::KeepoutFilter"}
    - {name: obstacle_layer, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
  # Nav2's keepout filter: the zone of maps/demo_keepout.yaml becomes lethal
  # (and is inflated like a wall); its mask and info come from demo.launch
  keepout_filter:
    filter_info_topic: /costmap_filter_info
