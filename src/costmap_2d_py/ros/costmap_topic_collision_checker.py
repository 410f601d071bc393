"""CostmapTopicCollisionChecker: footprint costs at poses on a mirrored costmap (Nav2's CostmapTopicCollisionChecker).

It joins a CostmapSubscriber (the costs) with the robot's footprint: a
FootprintSubscriber (the costmap's footprint topic, taken back into the
robot frame) or a fixed footprint ((N, 2) metres, or a footprint string as
the `footprint` parameter takes it). Poses are (x, y, theta) in the
costmap's frame, metres and radians (a sequence, or anything with .x, .y,
.theta such as a geometry_msgs/Pose2D).

- `score_pose(pose)`: the footprint's cost there (collision.py's rules);
  CollisionCheckerException when the costmap or footprint is not available,
  IllegalPoseException when the pose's centre is off the grid;
- `is_collision_free(pose)`: the score is below LETHAL_OBSTACLE (so unknown,
  255, is not free either); any exception logs an error and gives False.

With fetch_costmap_and_footprint=False the costmap snapshot and footprint of
the previous call are used again (cheap, for many poses in a row).
"""

import numpy as np

from .. import cost_values
from ..collision import CollisionCheckerException, FootprintCollisionChecker, IllegalPoseException
from ..footprint import as_footprint, make_footprint_from_string, transform_footprint


def _pose_xyt(pose):
    if hasattr(pose, "x"):
        return float(pose.x), float(pose.y), float(pose.theta)
    x, y, theta = pose
    return float(x), float(y), float(theta)


class CostmapTopicCollisionChecker:
    """costmap_sub: a CostmapSubscriber; footprint: a FootprintSubscriber, an
    (N, 2) footprint or a footprint string; name: for the log lines;
    unknown_is_valid: passed to the FootprintCollisionChecker."""

    def __init__(self, costmap_sub, footprint, name="collision_checker", unknown_is_valid=False):
        self.costmap_sub = costmap_sub
        self.name = name
        self.footprint_sub = None
        if isinstance(footprint, str):
            parsed = make_footprint_from_string(footprint)
            if parsed is None:
                raise CollisionCheckerException("Failed to create footprint from string %r" % footprint)
            self.footprint = parsed
        elif hasattr(footprint, "get_footprint_in_robot_frame"):
            self.footprint_sub = footprint
            self.footprint = np.zeros((0, 2))
        else:
            self.footprint = as_footprint(footprint)
        self.collision_checker = FootprintCollisionChecker(None, unknown_is_valid)

    def is_collision_free(self, pose, fetch_costmap_and_footprint=True):
        try:
            return self.score_pose(pose, fetch_costmap_and_footprint) < cost_values.LETHAL_OBSTACLE
        except CollisionCheckerException as error:
            self._log_error(error)
        return False

    def score_pose(self, pose, fetch_costmap_and_footprint=True):
        x, y, theta = _pose_xyt(pose)
        if fetch_costmap_and_footprint:
            self.collision_checker.set_costmap(self.costmap_sub.get_costmap())
        if self.collision_checker.get_costmap() is None:
            raise CollisionCheckerException("no costmap fetched yet")
        if self.collision_checker.world_to_map(x, y) is None:
            raise IllegalPoseException("Pose Goes Off Grid: (%g, %g)" % (x, y))
        return self.collision_checker.footprint_cost(self.get_footprint((x, y, theta), fetch_costmap_and_footprint))

    def get_footprint(self, pose, fetch_latest_footprint=True):
        """The footprint placed at `pose`, (N, 2) metres in the costmap's frame."""
        if fetch_latest_footprint and self.footprint_sub is not None:
            found = self.footprint_sub.get_footprint_in_robot_frame()
            if found is None:
                raise CollisionCheckerException("Current footprint not available.")
            self.footprint = found[0]
        if len(self.footprint) == 0:
            raise CollisionCheckerException("Current footprint not available.")
        x, y, theta = _pose_xyt(pose)
        return transform_footprint(x, y, theta, self.footprint)

    def _log_error(self, error):
        host = getattr(self.costmap_sub, "host", None)
        if host is not None:
            host.error_throttle(1.0, "%s: %s" % (self.name, error), key=(self.name, type(error).__name__))
