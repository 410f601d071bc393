"""The map publisher (`rosrun costmap_2d_py map_publisher MAP.yaml`): map_server's publishing half, in Python.

    rosrun costmap_2d_py map_publisher maps/demo_floor.yaml [_frame_id:=map]

Reads a map in map_server's format with costmap_2d_py.map_io (the same
conversion as map_server) and publishes, as map_server does, latched:
`map` (nav_msgs/OccupancyGrid, header.frame_id = ~frame_id, default "map";
info.map_load_time and header.stamp = the time of loading) and
`map_metadata` (nav_msgs/MapMetaData), and serves `static_map`
(nav_msgs/GetMap). The grid goes out through rospy.numpy_msg, so a large
map is one buffer write. Debian has no map_server package; where the real
one is installed it can take this node's place unchanged.

The map file may also be given as the private parameter ~map_file (the
command line wins). A map that cannot be read stops the node with a
message naming the file and the field, and exit status 1.
"""

import argparse
import sys
import time


def grid_message(grid, stamp):
    """map_io.MapGrid -> numpy_msg(nav_msgs/OccupancyGrid) stamped `stamp` (a rospy.Time)."""
    from nav_msgs.msg import OccupancyGrid
    from rospy.numpy_msg import numpy_msg

    msg = numpy_msg(OccupancyGrid)()
    msg.header.frame_id = grid.frame
    msg.header.stamp = stamp
    info = msg.info
    info.map_load_time = stamp
    info.resolution = float(grid.resolution)
    info.width = grid.width
    info.height = grid.height
    info.origin.position.x = float(grid.origin_x)
    info.origin.position.y = float(grid.origin_y)
    info.origin.position.z = 0.0
    qx, qy, qz, qw = grid.origin_quaternion()
    info.origin.orientation.x, info.origin.orientation.y = qx, qy
    info.origin.orientation.z, info.origin.orientation.w = qz, qw
    msg.data = grid.data.reshape(-1)
    return msg


def main(argv=None):
    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(prog="map_publisher", description=__doc__.split("\n\n")[0])
    parser.add_argument("map_file", nargs="?", help="map_server YAML (default: the parameter ~map_file)")
    args = parser.parse_args([a for a in argv[1:] if ":=" not in a])

    import rospy
    from nav_msgs.msg import MapMetaData, OccupancyGrid
    from nav_msgs.srv import GetMap, GetMapResponse
    from rospy.numpy_msg import numpy_msg

    from ..map_io import MapFormatError, load_map, parse_map_yaml

    rospy.init_node("map_server", argv=argv, anonymous=False)
    map_file = args.map_file or rospy.get_param("~map_file", "")
    if not map_file:
        rospy.logfatal("map_publisher: no map given (an argument, or the parameter ~map_file)")
        return 2
    frame_id = rospy.get_param("~frame_id", "map")
    if not isinstance(frame_id, str):
        rospy.logfatal("map_publisher: ~frame_id must be a string, got %r" % (frame_id,))
        return 2
    try:
        image = parse_map_yaml(map_file).image
        rospy.loginfo('Loading map from image "%s"' % image)
        grid = load_map(map_file, frame=frame_id)
    except MapFormatError as exc:
        rospy.logfatal("map_publisher: %s" % exc)
        return 1

    # map_server stamps with the time of loading; in simulated time wait for a clock first
    if rospy.get_param("/use_sim_time", False):
        while rospy.Time.now().is_zero() and not rospy.is_shutdown():
            time.sleep(0.01)
    stamp = rospy.Time.now()
    msg = grid_message(grid, stamp)
    rospy.loginfo("Read a %d X %d map @ %.3f m/cell" % (grid.width, grid.height, grid.resolution))

    metadata_pub = rospy.Publisher("map_metadata", MapMetaData, queue_size=1, latch=True)
    metadata_pub.publish(msg.info)
    map_pub = rospy.Publisher("map", numpy_msg(OccupancyGrid), queue_size=1, latch=True)
    map_pub.publish(msg)

    def serve(_request):
        rospy.loginfo("Sending map")
        return GetMapResponse(map=msg)

    rospy.Service("static_map", GetMap, serve)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
