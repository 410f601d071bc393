# A move_base robot's costmap_common_params.yaml from before Hydro (the
# navigation tutorials' layout): no "plugins" list. Loaded into both
# global_costmap and local_costmap by move_base_costmaps.launch.
obstacle_range: 2.5
raytrace_range: 3.0
footprint: [[-0.325, -0.325], [-0.325, 0.325], [0.325, 0.325], [0.46, 0.0], [0.325, -0.325]]
inflation_radius: 0.55
cost_scaling_factor: 10.0
max_obstacle_height: 2.0
transform_tolerance: 0.5
observation_sources: laser_scan_sensor
laser_scan_sensor: {sensor_frame: base_laser, data_type: LaserScan, topic: scan, marking: true, clearing: true}
