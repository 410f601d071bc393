"""The ROS shell: everything that imports rospy, tf2_ros or message modules."""
