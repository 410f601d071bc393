"""Voxel grid -> marked / unknown PointClouds (`rosrun costmap_2d_py costmap_2d_cloud`): costmap_2d's costmap_2d_cloud node.

    rosrun costmap_2d_py costmap_2d_cloud voxel_grid:=/costmap_node/costmap/voxel_layer/voxel_grid

As costmap_2d_cloud: a node named costmap_2d_cloud subscribes `voxel_grid`
(costmap_2d_py/VoxelGrid, queue 1) and publishes, for each grid,
`voxel_marked_cloud` and `voxel_unknown_cloud` (sensor_msgs/PointCloud,
queue 2) in the grid's frame and stamp, every point with an "rgb" channel.
The points and colours are costmap_2d_py.tools.voxel_cloud's; here they
are only put into messages (one packed block each, no Point32 objects). An
empty grid is logged as an error and skipped, as in costmap_2d; a grid whose
sizes do not match its data is dropped with a throttled error.
"""

import sys
import time

import numpy as np

from ..tools.voxel_cloud import rgb_value, voxel_clouds
from ..voxel_grid import MARKED, UNKNOWN
from .conversions import point_cloud_message


def cloud_messages(grid):
    """A VoxelGrid message -> (marked cloud, unknown cloud), sensor_msgs/PointCloud."""
    marked, unknown = voxel_clouds(grid.data, grid.size_x, grid.size_y, grid.size_z,
                                   (grid.origin.x, grid.origin.y, grid.origin.z),
                                   (grid.resolutions.x, grid.resolutions.y, grid.resolutions.z))
    header = {"frame_id": grid.header.frame_id, "stamp": grid.header.stamp}
    out = []
    for points, status in ((marked, MARKED), (unknown, UNKNOWN)):
        values = np.full(points.shape[0], rgb_value(int(status)), dtype=np.float32)
        out.append(point_cloud_message({"header": header, "points": points,
                                        "channels": [{"name": "rgb", "values": values}]}))
    return out[0], out[1]


def main(argv=None):
    argv = list(sys.argv if argv is None else argv)
    import rospy
    from sensor_msgs.msg import PointCloud

    from .conversions import voxel_grid_class

    rospy.init_node("costmap_2d_cloud", argv=argv)
    pub_marked = rospy.Publisher("voxel_marked_cloud", PointCloud, queue_size=2)
    pub_unknown = rospy.Publisher("voxel_unknown_cloud", PointCloud, queue_size=2)
    topic = rospy.resolve_name("voxel_grid")

    def on_grid(grid):
        if len(grid.data) == 0:
            rospy.logerr("Received empty voxel grid")
            return
        start = time.perf_counter()
        try:
            marked, unknown = cloud_messages(grid)
        except ValueError as exc:
            rospy.logerr_throttle(5.0, "costmap_2d_cloud: dropping a voxel grid on %s: %s" % (topic, exc))
            return
        pub_marked.publish(marked)
        pub_unknown.publish(unknown)
        rospy.logdebug("Published %d points in %f seconds"
                       % (marked.packed_points.shape[0] + unknown.packed_points.shape[0], time.perf_counter() - start))

    rospy.Subscriber("voxel_grid", voxel_grid_class(), on_grid, queue_size=1)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
