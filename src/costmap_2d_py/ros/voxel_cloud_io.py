"""The voxel-cloud node's ROS side (`rosrun costmap_2d_py costmap_2d_cloud`): a VoxelGrid in, two PointClouds out.

As costmap_2d's costmap_2d_cloud: a node named costmap_2d_cloud subscribes
`voxel_grid` (costmap_2d_py/VoxelGrid, queue 1) and publishes, for each
grid, `voxel_marked_cloud` and `voxel_unknown_cloud` (sensor_msgs/PointCloud,
queue 2) in the grid's frame and stamp, every point with an "rgb" channel.
tools/voxel_cloud.py computes the points and colours; this module decodes
the grid (markers_io.voxel_grid_arrays), packs the messages (one block
each, no Point32 objects) and runs the node. An empty grid is logged as an
error and skipped, as in costmap_2d; a grid whose sizes do not match its
data is dropped with a throttled error.
"""

import time

import numpy as np
import rospy
from sensor_msgs.msg import PointCloud

from .conversions import point_cloud_message, voxel_grid_class
from .markers_io import voxel_grid_arrays


def cloud_messages(grid, clouds):
    """A VoxelGrid message -> (marked cloud, unknown cloud) PointClouds;
    clouds(voxel arrays) -> ((points, rgb value) marked, (points, rgb value) unknown)."""
    header = {"frame_id": grid.header.frame_id, "stamp": grid.header.stamp}
    out = []
    for points, rgb in clouds(voxel_grid_arrays(grid)):
        values = np.full(points.shape[0], rgb, dtype=np.float32)
        out.append(point_cloud_message({"header": header, "points": points,
                                        "channels": [{"name": "rgb", "values": values}]}))
    return out[0], out[1]


class VoxelCloudNode:
    """Subscribes to `voxel_grid`, publishes `voxel_marked_cloud` and `voxel_unknown_cloud`."""

    def __init__(self, name, argv):
        rospy.init_node(name, argv=argv)
        self.topic = rospy.resolve_name("voxel_grid")
        self.pub_marked = rospy.Publisher("voxel_marked_cloud", PointCloud, queue_size=2)
        self.pub_unknown = rospy.Publisher("voxel_unknown_cloud", PointCloud, queue_size=2)

    def run(self, clouds):
        """clouds(voxel arrays) -> the two (points, rgb) pairs, for every grid; spins."""
        def on_grid(grid):
            if len(grid.data) == 0:
                rospy.logerr("Received empty voxel grid")
                return
            start = time.perf_counter()
            try:
                marked, unknown = cloud_messages(grid, clouds)
            except ValueError as exc:
                rospy.logerr_throttle(5.0, "costmap_2d_cloud: dropping a voxel grid on %s: %s" % (self.topic, exc))
                return
            self.pub_marked.publish(marked)
            self.pub_unknown.publish(unknown)
            rospy.logdebug("Published %d points in %f seconds"
                           % (marked.packed_points.shape[0] + unknown.packed_points.shape[0],
                              time.perf_counter() - start))

        self._sub = rospy.Subscriber("voxel_grid", voxel_grid_class(), on_grid, queue_size=1)
        rospy.spin()
        return 0
