# Parameters of examples/get_cost_online.py (its node is /get_cost_online):
#   rosparam load examples/get_cost_online.yaml /get_cost_online
# The costmap of examples/get_cost_offline.py: a static layer on /map and an
# inflation layer, a round robot of radius 0.2 m with no padding.
costmap:
  global_frame: map
  robot_base_frame: base_link
  update_frequency: 5.0
  robot_radius: 0.2
  footprint_padding: 0.0
  plugins:
    - {name: static_layer, type: "costmap_2d::StaticLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
  inflation_layer: {inflation_radius: 0.6, cost_scaling_factor: 3.0}
