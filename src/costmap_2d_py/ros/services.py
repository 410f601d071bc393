"""The costmap services: Nav2's clearing and cost queries on each costmap, move_base's clear_costmaps on the node.

On every Costmap2DROS (names relative to the costmap's namespace, e.g.
/move_base/local_costmap/clear_entirely):

  clear_entirely       costmap_2d_py/ClearEntireCostmap        LayeredCostmap.reset_layers
  clear_around_robot   costmap_2d_py/ClearCostmapAroundRobot   LayeredCostmap.clear_region(inside=True)
  clear_except_region  costmap_2d_py/ClearCostmapExceptRegion  LayeredCostmap.clear_region(inside=False)
  get_cost             costmap_2d_py/GetCosts                  the master grid's cells or footprint costs

and on the node (NodeServices): clear_costmaps (std_srvs/Empty), every
costmap reset as move_base's clearCostmapsService does.

The semantics are Nav2's (clear_costmap_service.cpp and Costmap2DROS's
getCostsCallback); the clearing itself is core (layered_costmap.py,
layer.py) and this module only validates, locks, logs and answers. Every
handler takes the master grid's mutex, the lock the update cycle holds, so
a request lands between two cycles. A request with a bad value (a
reset_distance that is NaN, infinite or negative, an unknown layer name,
no poses, a pose that is not finite) gets success = false and one log line
naming the service, the field and the value, and changes nothing.
"""

import math

import numpy as np

from .. import cost_values
from ..collision import FootprintCollisionChecker
from .. import footprint as footprint_mod
from .. import host as host_mod

CLEAR_ENTIRELY = "costmap_2d_py/ClearEntireCostmap"
CLEAR_AROUND_ROBOT = "costmap_2d_py/ClearCostmapAroundRobot"
CLEAR_EXCEPT_REGION = "costmap_2d_py/ClearCostmapExceptRegion"
GET_COSTS = "costmap_2d_py/GetCosts"
EMPTY = "std_srvs/Empty"

_LOG_PERIOD_S = 1.0


class RequestError(ValueError):
    """A request field with a value the service refuses."""


def _finite(field, value):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise RequestError("%s: %r is not a number" % (field, value)) from None
    if not math.isfinite(number):
        raise RequestError("%s: %r is not a finite number" % (field, value))
    return number


def _names(request):
    names = list(getattr(request, "plugins", None) or [])
    for index, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise RequestError("plugins[%d]: %r is not a layer name" % (index, name))
    return names


class _Handlers:
    """Logging of refused requests, shared by the costmap and node services."""

    def __init__(self, host):
        self.host = host

    def _refuse(self, service, problem):
        self.host.error_throttle(_LOG_PERIOD_S, "%s: %s; request refused, nothing changed"
                                 % (self.host.resolve(service), problem),
                                 key="service:%s:%s" % (service, str(problem).split(":", 1)[0]))
        return {"success": False}


class CostmapServices(_Handlers):
    """The four services of one Costmap2DROS (see the module text)."""

    def __init__(self, costmap_ros):
        super().__init__(costmap_ros.host)
        self.costmap_ros = costmap_ros
        self.handles = []
        for name, type_name, handler in (
                ("clear_entirely", CLEAR_ENTIRELY, self.clear_entirely),
                ("clear_around_robot", CLEAR_AROUND_ROBOT, self.clear_around_robot),
                ("clear_except_region", CLEAR_EXCEPT_REGION, self.clear_except_region),
                ("get_cost", GET_COSTS, self.get_cost)):
            try:
                self.handles.append(self.host.advertise_service(name, type_name, handler))
            except NotImplementedError:  # a host without services (a bare Host subclass)
                return

    def shutdown(self):
        for handle in self.handles:
            try:
                handle.shutdown()
            except Exception:  # already gone with the node
                pass
        self.handles = []

    # -- clearing ------------------------------------------------------------------
    def clear_entirely(self, request):
        try:
            names = _names(request)
            plugins = self.costmap_ros.get_layered_costmap().reset_layers(names)
        except ValueError as exc:
            return self._refuse("clear_entirely", exc)
        self.host.info("%s: reset %s" % (self.host.resolve("clear_entirely"),
                                         ", ".join(p.get_short_name() for p in plugins) or "the master grid"))
        return {"success": True}

    def clear_around_robot(self, request):
        return self._clear_region("clear_around_robot", request, inside=True)

    def clear_except_region(self, request):
        return self._clear_region("clear_except_region", request, inside=False)

    def _clear_region(self, service, request, inside):
        try:
            reset_distance = _finite("reset_distance", getattr(request, "reset_distance", None))
            if reset_distance < 0.0:
                raise RequestError("reset_distance: %r is negative" % (reset_distance,))
            names = _names(request)
            layered = self.costmap_ros.get_layered_costmap()
            layered.get_named_plugins(names)  # a bad name is refused before the pose is looked up
        except ValueError as exc:
            return self._refuse(service, exc)
        pose = self.costmap_ros.get_robot_pose()
        if pose is None:
            self.host.error_throttle(_LOG_PERIOD_S, "%s: cannot clear the map because the robot pose cannot be "
                                     "retrieved" % self.host.resolve(service), key="service_pose:" + service)
            return {"success": False}
        try:
            cleared = layered.clear_region(pose[0], pose[1], reset_distance, inside, names)
        except ValueError as exc:
            return self._refuse(service, exc)
        self.host.debug("%s: cleared %s" % (self.host.resolve(service),
                                            ", ".join("%s %s" % (p.get_short_name(), w) for p, w in cleared)))
        return {"success": True}

    # -- costs ---------------------------------------------------------------------
    def get_cost(self, request):
        service = "get_cost"
        costmap_ros = self.costmap_ros
        poses = list(getattr(request, "poses", None) or [])
        use_footprint = bool(getattr(request, "use_footprint", False))
        try:
            if not poses:
                raise RequestError("poses: [] has no pose to get a cost for")
            wanted = [self._pose_fields(index, pose, use_footprint) for index, pose in enumerate(poses)]
        except ValueError as exc:
            result = self._refuse(service, exc)
            result["costs"] = []
            return result
        global_frame = costmap_ros.get_global_frame_id()
        success = True
        placed = []
        for index, (frame, stamp, x, y, q) in enumerate(wanted):
            if frame not in ("", global_frame):
                try:
                    transform = self.host.lookup_transform(global_frame, frame, stamp,
                                                           costmap_ros.get_transform_tolerance())
                except host_mod.TransformException as exc:
                    self.host.error_throttle(_LOG_PERIOD_S, "%s: poses[%d]: cannot transform (%.2f, %.2f) from %s "
                                             "to %s: %s" % (self.host.resolve(service), index, x, y, frame,
                                                            global_frame, exc), key="service_tf:" + service)
                    success = False
                    placed.append(None)
                    continue
                x, y, _ = transform.apply(np.array([[x, y, q[4]]]))[0]
                rotation = transform.rotation @ host_mod.quaternion_to_matrix(q[:4])
                q = host_mod.matrix_to_quaternion(rotation) + (0.0,)
            placed.append((x, y, host_mod.quaternion_to_yaw(*q[:4])))
        costs = []
        costmap = costmap_ros.get_costmap()
        footprint = costmap_ros.get_layered_costmap().get_footprint()
        with costmap.get_mutex():
            for pose in placed:
                if pose is None:
                    costs.append(float(cost_values.NO_INFORMATION))
                    continue
                x, y, yaw = pose
                if use_footprint:
                    oriented = footprint_mod.transform_footprint(x, y, yaw, footprint)
                    costs.append(FootprintCollisionChecker(costmap).footprint_cost(oriented))
                    continue
                cell = costmap.world_to_map(x, y)
                if cell is None:
                    success = False
                    costs.append(float(cost_values.LETHAL_OBSTACLE))
                else:
                    costs.append(float(costmap.get_cost(*cell)))
        return {"costs": costs, "success": success}

    @staticmethod
    def _pose_fields(index, pose_stamped, use_footprint):
        header = getattr(pose_stamped, "header", None)
        pose = getattr(pose_stamped, "pose", pose_stamped)
        frame = getattr(header, "frame_id", "") if header is not None else ""
        stamp = getattr(header, "stamp", 0.0) if header is not None else 0.0
        position, orientation = pose.position, pose.orientation
        x = _finite("poses[%d].pose.position.x" % index, position.x)
        y = _finite("poses[%d].pose.position.y" % index, position.y)
        z = _finite("poses[%d].pose.position.z" % index, position.z)
        q = tuple(_finite("poses[%d].pose.orientation.%s" % (index, axis), getattr(orientation, axis))
                  for axis in "xyzw")
        if sum(v * v for v in q) == 0.0:
            if use_footprint:
                raise RequestError("poses[%d].pose.orientation: (0, 0, 0, 0) is not a rotation" % index)
            q = (0.0, 0.0, 0.0, 1.0)
        return frame, stamp, x, y, q + (z,)


class NodeServices(_Handlers):
    """The node's ~clear_costmaps (std_srvs/Empty): move_base's
    clearCostmapsService over every costmap of the process, in order, each
    under its master grid's mutex (LayeredCostmap.reset_layers)."""

    def __init__(self, host, costmaps):
        super().__init__(host)
        self.costmaps = list(costmaps)
        self.handle = host.advertise_service("clear_costmaps", EMPTY, self.clear_costmaps)

    def clear_costmaps(self, request=None):
        for costmap_ros in self.costmaps:
            costmap_ros.reset_layers()
        self.host.info("%s: reset %s" % (self.host.resolve("clear_costmaps"),
                                         ", ".join(c.get_name() for c in self.costmaps)))
        return {}

    def shutdown(self):
        try:
            self.handle.shutdown()
        except Exception:  # already gone with the node
            pass
