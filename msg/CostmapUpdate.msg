# A changed window of a costmap with its exact costs: nav2_msgs/CostmapUpdate
# in ROS 1 form, the uint8 counterpart of map_msgs/OccupancyGridUpdate.
# data holds size_x * size_y costs of the window whose first cell is (x, y).
std_msgs/Header header
uint32 x
uint32 y
uint32 size_x
uint32 size_y
uint8[] data
