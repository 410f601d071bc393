# The demo robot's costmap parameters shared by both costmaps, in move_base's
# layout: no costmap namespace here; launch/move_base_costmaps.launch loads
# this file twice, into global_costmap and into local_costmap.
robot_base_frame: base_link
transform_tolerance: 0.5
# a 0.5 m x 0.4 m base (sim_robot's), x forward
footprint: [[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]]
footprint_padding: 0.01

static_layer:
  map_topic: /map
  subscribe_to_updates: false

# the global costmap's sensor layer: the laser only (at 0.25 m it misses low things)
obstacle_layer:
  observation_sources: scan
  max_obstacle_height: 2.0
  scan:
    data_type: LaserScan
    topic: /scan
    marking: true
    clearing: true
    inf_is_valid: true
    expected_update_rate: 0.5
    obstacle_range: 5.0
    raytrace_range: 6.0
    min_obstacle_height: 0.0
    max_obstacle_height: 2.0

# the local costmap's sensor layer: laser and depth camera into a 10 x 0.2 m voxel column
voxel_layer:
  observation_sources: scan depth
  publish_voxel_map: true
  origin_z: 0.0
  z_resolution: 0.2
  z_voxels: 10
  unknown_threshold: 15
  mark_threshold: 0
  max_obstacle_height: 2.0
  scan:
    data_type: LaserScan
    topic: /scan
    marking: true
    clearing: true
    inf_is_valid: true
    expected_update_rate: 0.5
    obstacle_range: 2.5
    raytrace_range: 3.0
    min_obstacle_height: 0.0
    max_obstacle_height: 2.0
  depth:
    data_type: PointCloud2
    topic: /camera/depth/points
    marking: true
    clearing: true
    expected_update_rate: 1.0
    obstacle_range: 3.0
    raytrace_range: 3.5
    # the floor is in view: points below 5 cm are not obstacles
    min_obstacle_height: 0.05
    max_obstacle_height: 2.0

inflation_layer:
  inflation_radius: 0.75
  cost_scaling_factor: 3.0
