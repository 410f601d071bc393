# Demo costmap for `make demo`: a 6 m x 6 m rolling window around base_link in
# odom, an obstacle layer (no sensor is running in the demo, so it stays free)
# and an inflation layer. No static map. Loaded into /costmap_node.
costmap:
  global_frame: odom
  robot_base_frame: base_link
  update_frequency: 5.0
  publish_frequency: 2.0
  transform_tolerance: 0.5
  rolling_window: true
  width: 6
  height: 6
  resolution: 0.05
  robot_radius: 0.2
  plugins:
    - {name: obstacle_layer, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
  obstacle_layer:
    observation_sources: scan
    scan:
      data_type: LaserScan
      topic: /scan
      marking: true
      clearing: true
      obstacle_range: 2.5
      raytrace_range: 3.0
  inflation_layer:
    inflation_radius: 0.5
    cost_scaling_factor: 10.0
