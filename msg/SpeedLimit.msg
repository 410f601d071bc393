# A speed limit from the speed filter: the fields of nav2_msgs/SpeedLimit, in
# ROS 1 form.
std_msgs/Header header
# true: speed_limit is a percentage of the robot's maximum speed; false: m/s
bool percentage
# the maximum speed allowed; 0.0 means no limit
float64 speed_limit
