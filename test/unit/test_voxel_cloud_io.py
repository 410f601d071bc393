"""ros.voxel_cloud_io: the two PointCloud messages of costmap_2d_cloud as they go on the wire."""

from io import BytesIO
from types import SimpleNamespace as NS

import numpy as np

from sensor_msgs.msg import PointCloud

from costmap_2d_py.ros.voxel_cloud_io import cloud_messages
from costmap_2d_py.tools.voxel_cloud import clouds


def test_messages_carry_frame_stamp_points_and_one_rgb_channel():
    data = np.array([(1 << 2) | (1 << 18), 1 << 0, 0], dtype=np.uint32)  # (0,0,2) marked, (1,0,0) unknown
    grid = NS(header=NS(frame_id="odom", stamp=NS(secs=12, nsecs=500)), data=data, size_x=3, size_y=1, size_z=4,
              origin=NS(x=1.0, y=-2.0, z=0.0), resolutions=NS(x=0.5, y=0.5, z=0.25))
    marked, unknown = cloud_messages(grid, clouds)
    for msg, point, colour in ((marked, (1.25, -1.75, 0.625), 0xFF0000), (unknown, (1.75, -1.75, 0.125), 0x0000FF)):
        buff = BytesIO()
        msg.serialize(buff)
        decoded = PointCloud()
        decoded.deserialize(buff.getvalue())
        assert decoded.header.frame_id == "odom"
        assert (decoded.header.stamp.secs, decoded.header.stamp.nsecs) == (12, 500)
        assert [(p.x, p.y, p.z) for p in decoded.points] == [point]
        assert [c.name for c in decoded.channels] == ["rgb"]
        assert np.array(decoded.channels[0].values, dtype=np.float32).view(np.uint32).tolist() == [colour]
