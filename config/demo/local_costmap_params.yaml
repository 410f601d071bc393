# The demo's local costmap (move_base layout: starts with its namespace): a
# 5 m x 5 m window rolling with the robot in odom, voxel obstacles from the
# laser and the depth camera, and inflation.
local_costmap:
  global_frame: odom
  update_frequency: 5.0
  publish_frequency: 2.0
  rolling_window: true
  width: 5.0
  height: 5.0
  resolution: 0.05
  plugins:
    - {name: voxel_layer, type: "costmap_2d::VoxelLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
