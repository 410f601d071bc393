# The fleet example's configuration A: a global costmap over the room of
# sim/fleet_bags.py (static map + laser obstacles + inflation), the robot a
# 0.5 x 0.4 m rectangle.
costmap_node:
  costmap:
    global_frame: map
    robot_base_frame: base_link
    update_frequency: 5.0
    publish_frequency: 5.0
    transform_tolerance: 0.5
    footprint: '[[0.25,0.2],[-0.25,0.2],[-0.25,-0.2],[0.25,-0.2]]'
    plugins:
    - {name: static_layer, type: 'costmap_2d::StaticLayer'}
    - {name: obstacle_layer, type: 'costmap_2d::ObstacleLayer'}
    - {name: inflation_layer, type: 'costmap_2d::InflationLayer'}
    obstacle_layer:
      observation_sources: laser
      laser: {sensor_frame: laser, data_type: LaserScan, topic: /scan, marking: true, clearing: true,
        obstacle_range: 3.5, raytrace_range: 4.0}
    inflation_layer: {inflation_radius: 0.5, cost_scaling_factor: 10.0}
