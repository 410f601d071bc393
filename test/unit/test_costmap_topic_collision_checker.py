"""Tests of ros/costmap_topic_collision_checker.py: footprint scores on a mirrored costmap, no master."""

from types import SimpleNamespace as Msg

import numpy as np
import pytest

from costmap_2d_py.collision import CollisionCheckerException, IllegalPoseException
from costmap_2d_py.footprint import transform_footprint
from costmap_2d_py.host import InMemoryHost, StaticTransforms
from costmap_2d_py.ros.costmap_subscriber import CostmapSubscriber
from costmap_2d_py.ros.costmap_topic_collision_checker import CostmapTopicCollisionChecker
from costmap_2d_py.ros.footprint_subscriber import FootprintSubscriber

from test_costmap_subscriber import full_msg, update_msg

TOPIC = "/costmap_node/costmap/costmap_raw"
SQUARE = np.array([[-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [0.5, -0.5]])


def nav2_grid():
    """Nav2's unknown_is_valid_does_not_hide_lethal grid: 100 x 100 cells of 0.1 m."""
    grid = np.zeros((100, 100), np.uint8)
    grid[48:53, 44:46] = 255
    grid[54:57, 48:53] = 254
    return grid


def checker_on(grid, footprint=SQUARE, **kwargs):
    host = InMemoryHost("/client")
    sub = CostmapSubscriber(TOPIC, host=host)
    host.publish(TOPIC, full_msg(grid, resolution=0.1))
    return host, sub, CostmapTopicCollisionChecker(sub, footprint, **kwargs)


def test_scores_are_the_footprint_costs_on_the_mirror():
    host, sub, checker = checker_on(nav2_grid())
    assert checker.score_pose((5.0, 5.0, 0.0)) == 255.0  # Nav2's numbers for this grid
    assert not checker.is_collision_free(Msg(x=5.0, y=5.0, theta=0.0))
    assert checker.score_pose((2.0, 2.0, 0.3)) == 0.0 and checker.is_collision_free((2.0, 2.0, 0.3))
    _, _, lenient = checker_on(nav2_grid(), unknown_is_valid=True)
    assert lenient.score_pose((5.0, 5.0, 0.0)) == 254.0
    # a change on the topic is seen by the next fetch, not by a call that does not fetch
    host.publish(TOPIC + "_updates", update_msg(15, 15, np.full((1, 10), 253, np.uint8), stamp_ns=9))
    assert checker.score_pose((2.0, 2.0, 0.0), fetch_costmap_and_footprint=False) == 0.0
    assert checker.score_pose((2.0, 2.0, 0.0)) == 253.0


def test_footprint_string():
    _, _, checker = checker_on(nav2_grid(), footprint="[[-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [0.5, -0.5]]")
    assert checker.score_pose((5.0, 5.0, 0.0)) == 255.0
    with pytest.raises(CollisionCheckerException):
        checker_on(nav2_grid(), footprint="[[1, 2]]")


def test_off_grid_and_missing_costmap():
    host, sub, checker = checker_on(nav2_grid())
    with pytest.raises(IllegalPoseException):
        checker.score_pose((-0.1, 5.0, 0.0))
    assert not checker.is_collision_free((10.1, 5.0, 0.0))
    assert checker.score_pose((9.7, 5.0, 0.0)) == 254.0  # centre on the grid, a vertex off it
    errors = host.messages("error")
    assert len(errors) == 1 and "Pose Goes Off Grid" in errors[0]
    empty = CostmapTopicCollisionChecker(CostmapSubscriber("/other/costmap_raw", host=host), SQUARE)
    with pytest.raises(CollisionCheckerException):
        empty.score_pose((1.0, 1.0, 0.0))
    assert not empty.is_collision_free((1.0, 1.0, 0.0))


def test_footprint_from_the_footprint_topic():
    transforms = StaticTransforms()
    transforms.set("map", "base_link", (3.0, 3.0, 0.0), yaw=0.4)
    host = InMemoryHost("/client", transforms=transforms)
    sub = CostmapSubscriber(TOPIC, host=host)
    host.publish(TOPIC, full_msg(nav2_grid(), resolution=0.1))
    footprints = FootprintSubscriber("/costmap_node/costmap/footprint", "base_link", host=host)
    checker = CostmapTopicCollisionChecker(sub, footprints)
    with pytest.raises(CollisionCheckerException):
        checker.score_pose((5.0, 5.0, 0.0))  # no footprint yet
    placed = transform_footprint(3.0, 3.0, 0.4, SQUARE)
    host.publish("/costmap_node/costmap/footprint",
                 Msg(header=Msg(frame_id="map", stamp=1.0),
                     polygon=Msg(points=[Msg(x=x, y=y, z=0.0) for x, y in placed])))
    assert checker.score_pose((5.0, 5.0, 0.0)) == 255.0
    assert np.allclose(checker.get_footprint((0.0, 0.0, 0.0)), SQUARE, rtol=0, atol=1e-12)
