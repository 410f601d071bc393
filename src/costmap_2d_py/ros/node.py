"""The costmap node (`rosrun costmap_2d_py node`): costmap_2d_node's drop-in replacement.

    rosrun costmap_2d_py node [--costmaps NAME[,NAME...]] [ROS remappings]

As costmap_2d_node, the node is named costmap_node and runs one costmap
named "costmap": parameters under ~costmap/ (/costmap_node/costmap/...),
topics ~costmap/costmap, ~costmap/costmap_updates, ~costmap/footprint,
~costmap/costmap_raw(_updates), ~costmap/is_current, the costmap's
services (ros/services.py), the node's ~clear_costmaps and /diagnostics
(ros/health.py).
Several costmaps can share the process, and its one tf2 buffer:
`--costmaps global_costmap,local_costmap` (or the private parameter
~costmaps, a list or a comma-separated string) makes one Costmap2DROS per
name, as move_base does with its two. The command line wins over the
parameter.

--help works without a ROS master: nothing talks to ROS before the
arguments are parsed.
"""

import argparse
import linecache
import sys
import threading

from costmap_2d_py.kernels import lean_cache

NODE_NAME = "costmap_node"
DEFAULT_COSTMAPS = ("costmap",)
# how often the main thread looks at rospy's shutdown besides being woken by it
SPIN_BACKSTOP_S = 5.0


def parse_costmap_names(value):
    """A list, or a comma/space separated string, of costmap names -> list of
    non-empty names; ValueError for anything else."""
    if isinstance(value, str):
        names = [part.strip() for part in value.replace(",", " ").split()]
    elif isinstance(value, (list, tuple)):
        if not all(isinstance(part, str) for part in value):
            raise ValueError("costmap names must be strings, got %r" % (value,))
        names = [part.strip() for part in value]
    else:
        raise ValueError("costmaps must be a list of names or a comma-separated string, got %r" % (value,))
    names = [n for n in names if n]
    for n in names:
        if n.startswith("/") or n.startswith("~"):
            raise ValueError("a costmap name is relative to the node (no leading / or ~): %r" % n)
    if len(set(names)) != len(names):
        raise ValueError("costmap names must be unique, got %r" % (names,))
    return names


def costmap_names(host, command_line=None):
    """The costmaps to run: --costmaps when given, else the node's private
    parameter ~costmaps (default ["costmap"]); ValueError for bad names."""
    if command_line is not None:
        return parse_costmap_names(command_line)
    return parse_costmap_names(host.get_param("costmaps", list(DEFAULT_COSTMAPS)))


def build_parser():
    parser = argparse.ArgumentParser(
        prog="node",
        description="costmap_2d_py node: a drop-in replacement for costmap_2d's costmap_2d_node. "
                    "Runs one costmap named 'costmap' under ~costmap/ unless --costmaps says otherwise. "
                    "ROS remappings (name:=value, __name:=...) are passed to rospy.",
    )
    parser.add_argument(
        "--costmaps", metavar="NAMES", default=None,
        help="comma-separated costmap names, e.g. global_costmap,local_costmap "
             "(default: the private parameter ~costmaps, else 'costmap')",
    )
    return parser


def own_arguments(argv):
    """The command line without ROS's remappings and special arguments
    (name:=value, __name:=..., as rospy.myargv strips them), program name first."""
    import rospy

    return rospy.myargv(argv)


def import_numba_without_scipy():
    """Import numba, and its numpy registry, while SciPy cannot be imported.

    numba imports SciPy when it starts (a version check, and a probe of
    scipy.linalg's BLAS when its numpy implementations load): about 130
    modules and 9-10 MB of the node's resident memory, for linear algebra
    that no costmap kernel uses. The node's process is ours, so its numba
    starts without them; SciPy becomes importable again right after, for any
    layer that wants it (numba's np.dot and np.linalg import it when a kernel
    first uses them; only np.convolve / np.correlate keep their plain loop
    instead of BLAS in this process). Does nothing when numba or SciPy is
    already imported.
    """
    if "numba" in sys.modules or "scipy" in sys.modules:
        return
    sys.modules["scipy"] = None  # `import scipy` raises ImportError
    try:
        import numba.np.arraymath  # noqa: F401  (numba's BLAS probe runs at its import)
    finally:
        del sys.modules["scipy"]


def spin_until_shutdown(backstop_s=SPIN_BACKSTOP_S):
    """rospy.spin() without its wake every 0.5 s: the main thread sleeps
    until rospy shuts down (a pre-shutdown hook wakes it), looking at
    is_shutdown() only every `backstop_s` besides; Ctrl-C shuts rospy down
    as rospy.spin() does."""
    import rospy.core

    done = threading.Event()
    rospy.core.add_preshutdown_hook(lambda reason: done.set())
    try:
        while not rospy.core.is_shutdown() and not done.wait(backstop_s):
            pass
    except KeyboardInterrupt:
        rospy.core.signal_shutdown("keyboard interrupt")


def main(argv=None):
    argv = list(sys.argv if argv is None else argv)
    # rospy's own arguments (remappings) are not ours to parse.
    args = build_parser().parse_args(own_arguments(argv)[1:])

    import_numba_without_scipy()
    lean_cache.install()
    import rospy

    from .costmap_2d_ros import Costmap2DROS
    from .ros_host import RosHost

    # pyparsing (rospy -> roslib -> catkin_pkg) walks the stack when it is
    # imported, which leaves its whole source in linecache: half a MB that
    # nothing here reads again (a traceback fills it back as needed)
    linecache.clearcache()
    rospy.init_node(NODE_NAME, argv=argv)
    # every subscription of this process is a costmap's, made before the first publication
    host = RosHost(close_unwanted_connections=True)
    try:
        names = costmap_names(host, args.costmaps)
    except ValueError as exc:
        rospy.logfatal("costmap_2d_py node: %s" % exc)
        return 2
    if not names:
        rospy.logfatal("costmap_2d_py node: no costmap names given")
        return 2

    costmaps = []
    try:
        for name in names:
            costmaps.append(Costmap2DROS(name, host))
            if rospy.is_shutdown():
                break
    except Exception as exc:  # a bad plugin type, a bad footprint: the reference dies too
        if rospy.is_shutdown():
            return 0
        rospy.logfatal("costmap_2d_py node: cannot start costmap %r: %s: %s"
                       % (names[len(costmaps)], type(exc).__name__, exc))
        for costmap in costmaps:
            costmap.shutdown()
        return 1

    from .health import CostmapDiagnostics
    from .services import NodeServices

    node_services = NodeServices(host, costmaps)
    diagnostics = CostmapDiagnostics(costmaps)
    spin_until_shutdown()
    diagnostics.shutdown()
    node_services.shutdown()
    for costmap in costmaps:
        costmap.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
