"""The test rig: a simulated world and robot, the demo, a map publisher and the lockstep player.

Nothing in the library (the core, layers/, kernels/, ros/) imports this
package. What the rig computes lives here; how it talks ROS lives in small
modules of the ROS shell (ros/bag_io.py, ros/rig_io.py, ros/demo_monitor.py,
ros/lockstep_io.py).
"""
