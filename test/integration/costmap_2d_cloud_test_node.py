#!/usr/bin/python3
"""rostest node for costmap_2d_cloud.test: the tool's clouds for one voxel grid.

Expected, from costmap_2d_cloud.cpp's loops (y, x, z) written out here: a
voxel with both of its bits set is a marked point, one bit an unknown point,
at the voxel's centre as float32; every point's "rgb" value is the bits of
0xFF0000 (marked) or 0x0000FF (unknown).
"""

import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from costmap_2d_py.msg import VoxelGrid
from sensor_msgs.msg import PointCloud

PKG = "costmap_2d_py"
SIZE_X, SIZE_Y, SIZE_Z = 4, 3, 5
ORIGIN, RESOLUTIONS = (-1.0, 0.5, 0.0), (0.25, 0.25, 0.5)


def grid_data():
    data = np.zeros(SIZE_X * SIZE_Y, dtype=np.uint32)
    data[0] = (1 << 1) | (1 << 17)            # (0, 0, 1) marked
    data[1 * SIZE_X + 2] = (1 << 0) | (1 << 4)  # (2, 1, 0) and (2, 1, 4) unknown
    data[2 * SIZE_X + 3] = (1 << 3) | (1 << 19) | (1 << 18)  # (3, 2, 3) marked, (3, 2, 2) unknown
    return data


def expected():
    marked, unknown = [], []
    data = grid_data()
    for y in range(SIZE_Y):
        for x in range(SIZE_X):
            for z in range(SIZE_Z):
                bits = bin(int(data[y * SIZE_X + x]) & (((1 << z) << 16) | (1 << z))).count("1")
                centre = tuple(float(np.float32(o + (i + 0.5) * r))
                               for o, i, r in zip(ORIGIN, (x, y, z), RESOLUTIONS))
                if bits == 2:
                    marked.append(centre)
                elif bits == 1:
                    unknown.append(centre)
    return marked, unknown


class CloudTest(unittest.TestCase):
    def test_marked_and_unknown_clouds(self):
        lock = threading.Lock()
        clouds = {}

        def keep(name):
            def callback(msg):
                with lock:
                    clouds[name] = msg
            return callback

        subs = [rospy.Subscriber("/voxel_marked_cloud", PointCloud, keep("marked")),
                rospy.Subscriber("/voxel_unknown_cloud", PointCloud, keep("unknown"))]
        pub = rospy.Publisher("/voxel_grid", VoxelGrid, queue_size=1)
        grid = VoxelGrid()
        grid.header.frame_id = "odom"
        grid.data = grid_data().tolist()
        grid.origin.x, grid.origin.y, grid.origin.z = ORIGIN
        grid.resolutions.x, grid.resolutions.y, grid.resolutions.z = RESOLUTIONS
        grid.size_x, grid.size_y, grid.size_z = SIZE_X, SIZE_Y, SIZE_Z
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with lock:
                if len(clouds) == 2:
                    break
            grid.header.stamp = rospy.Time.now()
            pub.publish(grid)
            time.sleep(0.5)
        self.assertEqual(sorted(clouds), ["marked", "unknown"])
        want_marked, want_unknown = expected()
        self.assertEqual(len(want_marked), 2)
        self.assertEqual(len(want_unknown), 3)
        for name, want, colour in (("marked", want_marked, 0xFF0000), ("unknown", want_unknown, 0x0000FF)):
            msg = clouds[name]
            self.assertEqual(msg.header.frame_id, "odom")
            self.assertEqual([(p.x, p.y, p.z) for p in msg.points], want)
            self.assertEqual([c.name for c in msg.channels], ["rgb"])
            self.assertEqual(np.array(msg.channels[0].values, dtype=np.float32).view(np.uint32).tolist(),
                             [colour] * len(want))
        for sub in subs:
            sub.unregister()


if __name__ == "__main__":
    rospy.init_node("costmap_2d_cloud_test")
    rostest.rosrun(PKG, "costmap_2d_cloud", CloudTest)
