"""ros/services: the costmap's clearing and get_cost services and the node's clear_costmaps, on an InMemoryHost."""

import math
from types import SimpleNamespace as NS

import numpy as np

from costmap_2d_py.cost_values import FREE_SPACE, LETHAL_OBSTACLE, NO_INFORMATION
from costmap_2d_py.host import InMemoryHost, yaw_to_quaternion
from costmap_2d_py.layer import CostmapLayer
from costmap_2d_py.layers.obstacle_layer import ObstacleLayer
from costmap_2d_py.ros.costmap_2d_ros import Costmap2DROS
from costmap_2d_py.ros.services import NodeServices

ROBOT = (2.2, 1.9, 0.3)
RES = 0.25


class FixedLayer(CostmapLayer):
    """Not clearable: one column of cost 100 at x = 1, merged with max."""

    def on_initialize(self):
        self.enabled = self.current = True
        self.match_size()

    def match_size(self):
        super().match_size()
        if self.size_x > 1:
            self.costmap[:, 1] = 100

    def update_bounds(self, robot_x, robot_y, robot_yaw, min_x, min_y, max_x, max_y):
        return -1e9, -1e9, 1e9, 1e9

    def update_costs(self, master_grid, min_i, min_j, max_i, max_j):
        self.update_with_max(master_grid, min_i, min_j, max_i, max_j)


class Loader:
    def create_instance(self, lookup_name):
        return {"obstacle": ObstacleLayer, "fixed": FixedLayer}[lookup_name]()


def make():
    params = {"costmap_node": {"costmap": {
        "width": 5, "height": 4, "resolution": RES, "publish_frequency": 1.0,
        "footprint": "[[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]",
        "plugins": [{"name": "fixed_layer", "type": "fixed"}, {"name": "obstacle_layer", "type": "obstacle"}],
        "obstacle_layer": {"footprint_clearing_enabled": False}}}}
    host = InMemoryHost("/costmap_node", params=params, now=100.0)
    host.transforms.set("map", "base_link", (ROBOT[0], ROBOT[1], 0.0), yaw=ROBOT[2])
    host.transforms.set("map", "odom", (1.0, -0.5, 0.0), yaw=math.pi / 2)
    costmap = Costmap2DROS("costmap", host, plugin_loader=Loader())
    obstacle = costmap.get_layered_costmap().get_plugin("obstacle_layer")
    obstacle.costmap[:, :] = LETHAL_OBSTACLE  # everything marked
    obstacle.add_extra_bounds(-1e3, -1e3, 1e3, 1e3)
    assert costmap.update_map()
    return costmap, host, obstacle


def test_every_costmap_offers_the_four_services():
    costmap, host, _ = make()
    assert host.service_names() == ["/costmap_node/costmap/clear_around_robot",
                                    "/costmap_node/costmap/clear_entirely",
                                    "/costmap_node/costmap/clear_except_region",
                                    "/costmap_node/costmap/get_cost"]
    costmap.shutdown()
    assert host.service_names() == []


def expected_window(reset_distance, size=(20, 16)):
    # Nav2: corners to cells with the clamping conversion, half-open window
    def cell(v, n):
        return min(max(int(math.floor(v / RES)), 0), n - 1) if v >= 0 else 0
    x0, y0 = cell(ROBOT[0] - reset_distance / 2, size[0]), cell(ROBOT[1] - reset_distance / 2, size[1])
    x1, y1 = cell(ROBOT[0] + reset_distance / 2, size[0]), cell(ROBOT[1] + reset_distance / 2, size[1])
    return x0, y0, x1, y1


def test_clear_around_robot_clears_the_square_in_clearable_layers_only():
    costmap, host, obstacle = make()
    assert host.call_service("costmap/clear_around_robot", NS(reset_distance=1.1, plugins=[])) == {"success": True}
    assert costmap.update_map()
    x0, y0, x1, y1 = expected_window(1.1)
    assert (x0, y0, x1, y1) == (6, 5, 11, 9)
    expected = np.full((16, 20), LETHAL_OBSTACLE)
    expected[y0:y1, x0:x1] = FREE_SPACE  # the fixed layer's column 1 is under lethal cells outside it
    assert costmap.get_costmap().costmap.tolist() == expected.tolist()


def test_clear_except_region_keeps_only_the_square():
    costmap, host, obstacle = make()
    assert host.call_service("costmap/clear_except_region", NS(reset_distance=1.1, plugins=[]))["success"]
    assert costmap.update_map()
    x0, y0, x1, y1 = expected_window(1.1)
    expected = np.full((16, 20), FREE_SPACE)
    expected[:, 1] = 100
    expected[y0:y1, x0:x1] = LETHAL_OBSTACLE
    assert costmap.get_costmap().costmap.tolist() == expected.tolist()


def test_bad_requests_are_refused_logged_and_change_nothing():
    costmap, host, obstacle = make()
    before = obstacle.costmap.copy()
    for service, request, text in (
            ("clear_around_robot", NS(reset_distance=float("nan"), plugins=[]), "reset_distance: nan"),
            ("clear_except_region", NS(reset_distance=-2.0, plugins=[]), "reset_distance: -2.0 is negative"),
            ("clear_around_robot", NS(reset_distance=float("inf"), plugins=[]), "reset_distance: inf"),
            ("clear_around_robot", NS(reset_distance=1.0, plugins=["voxel_layer"]), "plugins: no layer named"),
            ("clear_entirely", NS(plugins=["obstacle_layer", "nope"]), "'nope'")):
        host.advance(2.0)  # past the log throttle
        assert host.call_service("costmap/" + service, request) == {"success": False}
        line = host.messages("error")[-1]
        assert line.startswith("/costmap_node/costmap/%s: " % service) and text in line, line
    assert (obstacle.costmap == before).all()
    result = host.call_service("costmap/get_cost", NS(use_footprint=False, poses=[]))
    assert result == {"success": False, "costs": []}
    assert "poses: []" in host.messages("error")[-1]
    nan_pose = pose(float("nan"), 1.0)
    assert host.call_service("costmap/get_cost", NS(use_footprint=False, poses=[nan_pose]))["success"] is False
    assert "poses[0].pose.position.x: nan" in host.messages("error")[-1]


def test_clear_entirely_resets_the_master_and_the_layers():
    costmap, host, obstacle = make()
    assert host.call_service("costmap/clear_entirely", NS(plugins=[])) == {"success": True}
    assert (costmap.get_costmap().costmap == FREE_SPACE).all()
    assert (obstacle.costmap == FREE_SPACE).all()


def pose(x, y, yaw=0.0, frame="map"):
    qx, qy, qz, qw = yaw_to_quaternion(yaw)
    return NS(header=NS(frame_id=frame, stamp=0.0),
              pose=NS(position=NS(x=x, y=y, z=0.0), orientation=NS(x=qx, y=qy, z=qz, w=qw)))


def test_get_cost_at_points_is_the_master_cell():
    costmap, host, obstacle = make()
    obstacle.costmap[:, :] = FREE_SPACE
    obstacle.costmap[3, 7] = 200
    obstacle.add_extra_bounds(-1e3, -1e3, 1e3, 1e3)
    costmap.update_map()
    # (1.0, -0.5) + rotation by 90 degrees of (1.3, -0.85) is (1.85, 0.8): cell (7, 3)
    poses = [pose(7 * RES + 0.1, 3 * RES + 0.2), pose(1 * RES, 0.0), pose(-1.0, 0.0), pose(1.3, -0.85, frame="odom")]
    result = host.call_service("costmap/get_cost", NS(use_footprint=False, poses=poses))
    assert result == {"costs": [200.0, 100.0, float(LETHAL_OBSTACLE), 200.0], "success": False}


def bresenham(x0, y0, x1, y1):
    cells = []
    dx, dy = abs(x1 - x0), abs(y1 - y0)
    sx, sy = (1 if x1 >= x0 else -1), (1 if y1 >= y0 else -1)
    if dx >= dy:
        err, y = dx // 2, y0
        for i in range(dx + 1):
            cells.append((x0 + sx * i, y))
            err += dy
            if err >= dx:
                err, y = err - dx, y + sy
    else:
        err, x = dy // 2, x0
        for i in range(dy + 1):
            cells.append((x, y0 + sy * i))
            err += dx
            if err >= dy:
                err, x = err - dy, x + sx
    return cells


def test_get_cost_with_the_footprint_is_the_highest_cost_on_its_outline():
    costmap, host, obstacle = make()
    obstacle.costmap[:, :] = FREE_SPACE
    grid = np.arange(16 * 20, dtype=np.int64).reshape(16, 20) % 200
    obstacle.costmap[:, :] = grid
    obstacle.add_extra_bounds(-1e3, -1e3, 1e3, 1e3)
    costmap.update_map()
    master = costmap.get_costmap().costmap
    x, y, yaw = 2.6, 2.1, 0.4
    corners = np.array([[0.31, 0.21], [-0.31, 0.21], [-0.31, -0.21], [0.31, -0.21]])  # padded by 0.01
    c, s = math.cos(yaw), math.sin(yaw)
    world = np.stack([x + c * corners[:, 0] - s * corners[:, 1], y + s * corners[:, 0] + c * corners[:, 1]], 1)
    cells = [(int(px // RES), int(py // RES)) for px, py in world]
    outline = [cell for i in range(4) for cell in bresenham(*cells[i], *cells[(i + 1) % 4])]
    expected = max(int(master[cy, cx]) for cx, cy in outline)
    result = host.call_service("costmap/get_cost", NS(use_footprint=True, poses=[pose(x, y, yaw)]))
    assert result == {"costs": [float(expected)], "success": True}
    # a vertex off the map: lethal
    result = host.call_service("costmap/get_cost", NS(use_footprint=True, poses=[pose(0.1, 0.1)]))
    assert result["costs"] == [float(LETHAL_OBSTACLE)]


def test_node_clear_costmaps_resets_every_costmap():
    costmap, host, obstacle = make()
    node = NodeServices(host, [costmap])
    assert host.call_service("clear_costmaps", NS()) == {}
    assert (costmap.get_costmap().costmap == FREE_SPACE).all() and (obstacle.costmap == FREE_SPACE).all()
    node.shutdown()
    assert "/costmap_node/clear_costmaps" not in host.service_names()
