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

The map is read here; its topics and service are ros/rig_io.py's
MapServerNode.
"""

import argparse
import sys

from ..map_io import MapFormatError, load_map, parse_map_yaml


def main(argv=None):
    from ..ros.rig_io import MapServerNode, own_arguments

    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(prog="map_publisher", description=__doc__.split("\n\n")[0])
    parser.add_argument("map_file", nargs="?", help="map_server YAML (default: the parameter ~map_file)")
    args = parser.parse_args(own_arguments(argv)[1:])
    node = MapServerNode("map_server", argv)
    map_file = args.map_file or node.private_param("map_file", "")
    if not map_file:
        node.logfatal("map_publisher: no map given (an argument, or the parameter ~map_file)")
        return 2
    frame_id = node.private_param("frame_id", "map")
    if not isinstance(frame_id, str):
        node.logfatal("map_publisher: ~frame_id must be a string, got %r" % (frame_id,))
        return 2
    try:
        image = parse_map_yaml(map_file).image
        node.loginfo('Loading map from image "%s"' % image)
        grid = load_map(map_file, frame=frame_id)
    except MapFormatError as exc:
        node.logfatal("map_publisher: %s" % exc)
        return 1
    node.serve_map(grid)
    node.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())
