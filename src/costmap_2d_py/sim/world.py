"""The simulated robot's world, sensors and driver (no ROS): a height grid from a map, a laser, a depth camera, pure pursuit.

Used by sim/robot.py (the demo's robot), bench/soak.py and tests. Frames follow
ROS conventions: a laser scans in its x-y plane, counter-clockwise from
angle_min; a depth camera's optical frame has z forward, x right, y down.
All lengths are metres, angles radians; poses in the world are (x, y, z)
positions and 3 x 3 rotation matrices (p_world = R @ p_sensor + t).

The ray casting itself is sim/raycast.py.
"""

import math

import numpy as np

from . import raycast as _kernels


def rotation_rpy(roll, pitch, yaw):
    """3 x 3 rotation of fixed-axis roll (x), pitch (y), yaw (z), as tf's setRPY."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def yaw_quaternion(yaw):
    """(x, y, z, w) of a rotation by yaw about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


# Optical frame (z forward, x right, y down) in its camera_link (x forward, z up).
OPTICAL_IN_CAMERA_RPY = (-math.pi / 2, 0.0, -math.pi / 2)


class SimWorld:
    """Solid columns standing on the floor z = 0.

    heights: float32 (size_y, size_x), metres (0 = free); cell (0, 0) has
    its lower-left corner at (origin_x, origin_y); cells `resolution` wide.
    """

    def __init__(self, heights, resolution, origin_x=0.0, origin_y=0.0):
        heights = np.ascontiguousarray(heights, dtype=np.float32)
        if heights.ndim != 2 or heights.size == 0:
            raise ValueError("heights must be a non-empty 2-D array, got shape %s" % (heights.shape,))
        if not np.isfinite(heights).all() or (heights < 0).any():
            raise ValueError("heights must be finite and >= 0")
        resolution = float(resolution)
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise ValueError("resolution must be > 0, got %r" % resolution)
        self.heights = heights
        self.resolution = resolution
        self.origin_x = float(origin_x)
        self.origin_y = float(origin_y)

    @classmethod
    def from_map(cls, grid, wall_height=2.0, occupied_threshold=65):
        """Every map cell with a value >= occupied_threshold (0..100; -1 is
        unknown and stays open) becomes a column wall_height tall. `grid` is
        a map_io.MapGrid (or anything with data/resolution/origin_x/origin_y)."""
        data = np.asarray(grid.data).astype(np.int16)
        heights = np.where(data >= occupied_threshold, np.float32(wall_height), np.float32(0.0))
        return cls(heights, grid.resolution, grid.origin_x, grid.origin_y)

    def _cell_centres(self):
        size_y, size_x = self.heights.shape
        xs = self.origin_x + (np.arange(size_x) + 0.5) * self.resolution
        ys = self.origin_y + (np.arange(size_y) + 0.5) * self.resolution
        return xs[None, :], ys[:, None]

    def add_box(self, x, y, size_x, size_y, height, yaw=0.0):
        """A box centred on (x, y), size_x by size_y metres, rotated by yaw:
        every cell whose centre lies inside gets at least `height`."""
        xs, ys = self._cell_centres()
        c, s = math.cos(yaw), math.sin(yaw)
        u = (xs - x) * c + (ys - y) * s
        v = -(xs - x) * s + (ys - y) * c
        inside = (np.abs(u) <= 0.5 * size_x) & (np.abs(v) <= 0.5 * size_y)
        np.maximum(self.heights, np.where(inside, np.float32(height), np.float32(0.0)), out=self.heights)

    def add_cylinder(self, x, y, radius, height):
        xs, ys = self._cell_centres()
        inside = (xs - x) ** 2 + (ys - y) ** 2 <= radius * radius
        np.maximum(self.heights, np.where(inside, np.float32(height), np.float32(0.0)), out=self.heights)

    def add_obstacles(self, obstacles):
        """A list of dicts: {type: box, x, y, size_x, size_y, height[, yaw]}
        or {type: cylinder, x, y, radius, height}. ValueError names a bad entry."""
        for i, spec in enumerate(obstacles or []):
            try:
                kind = spec.get("type", "box")
                if kind == "box":
                    self.add_box(float(spec["x"]), float(spec["y"]), float(spec["size_x"]), float(spec["size_y"]),
                                 float(spec["height"]), float(spec.get("yaw", 0.0)))
                elif kind == "cylinder":
                    self.add_cylinder(float(spec["x"]), float(spec["y"]), float(spec["radius"]),
                                      float(spec["height"]))
                else:
                    raise ValueError("type must be box or cylinder, got %r" % (kind,))
            except (AttributeError, KeyError, TypeError, ValueError) as exc:
                raise ValueError("obstacle %d (%r): %s" % (i, spec, exc)) from None

    def clearance(self, polygon, max_distance=3.0):
        """Metres from a closed polygon ((N, 2), world frame, N >= 3) to the
        nearest column's cell centre; 0 when one is inside it, max_distance
        when none is that near."""
        polygon = np.ascontiguousarray(polygon, dtype=np.float64)
        if polygon.ndim != 2 or polygon.shape[0] < 3 or polygon.shape[1] != 2 or not np.isfinite(polygon).all():
            raise ValueError("a polygon must be a finite (N >= 3, 2) array, got shape %s" % (polygon.shape,))
        return float(_kernels.polygon_clearance(self.heights, self.origin_x, self.origin_y, self.resolution,
                                                polygon, float(max_distance)))

    def raycast(self, origin, directions, max_range):
        """Distances from `origin` (3,) along unit `directions` (N, 3) to the
        first surface: (N,) float64, inf where nothing is hit within max_range."""
        origin = np.asarray(origin, dtype=np.float64).reshape(3)
        directions = np.ascontiguousarray(directions, dtype=np.float64)
        if directions.ndim != 2 or directions.shape[1] != 3:
            raise ValueError("directions must be (N, 3), got shape %s" % (directions.shape,))
        if not np.isfinite(origin).all():
            raise ValueError("origin must be finite, got %s" % (origin,))
        norms = np.linalg.norm(directions, axis=1)
        if directions.shape[0] and not np.allclose(norms, 1.0, atol=1e-6):
            raise ValueError("directions must be unit vectors")
        ranges = np.empty(directions.shape[0], dtype=np.float64)
        _kernels.raycast(self.heights, self.origin_x, self.origin_y, self.resolution,
                         origin[0], origin[1], origin[2], directions, float(max_range), ranges)
        return ranges


class LaserModel:
    """A planar scanner: `beams` beams from angle_min to angle_max (inclusive),
    ranges in [range_min, range_max]. A beam that hits nothing within
    range_max reads +inf (REP 117); a `dropout_rate` fraction of beams reads
    exactly range_max (a no-echo reading); hits get gaussian noise."""

    def __init__(self, beams=720, fov=math.radians(270.0), range_min=0.05, range_max=8.0, noise_std=0.01,
                 dropout_rate=0.005):
        if int(beams) < 2:
            raise ValueError("beams must be >= 2, got %r" % beams)
        if not (0.0 < fov <= 2 * math.pi):
            raise ValueError("fov must be in (0, 2 pi], got %r" % fov)
        if not (0.0 <= range_min < range_max):
            raise ValueError("need 0 <= range_min < range_max, got %r, %r" % (range_min, range_max))
        self.beams = int(beams)
        self.angle_min = -0.5 * fov
        self.angle_max = 0.5 * fov
        self.angle_increment = fov / (self.beams - 1)
        self.range_min = float(range_min)
        self.range_max = float(range_max)
        self.noise_std = float(noise_std)
        self.dropout_rate = float(dropout_rate)
        angles = self.angle_min + self.angle_increment * np.arange(self.beams)
        self.directions = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)

    def scan(self, world, position, rotation, rng=None):
        """Ranges (beams,) float32 of a scan from a laser at `position` (3,)
        with `rotation` (3, 3) in the world. rng: numpy Generator for noise
        and dropouts (None: exact ranges)."""
        directions = self.directions @ np.asarray(rotation, dtype=np.float64).T
        ranges = world.raycast(position, directions, self.range_max)
        if rng is not None:
            hit = np.isfinite(ranges)
            if self.noise_std > 0:
                ranges[hit] += rng.normal(0.0, self.noise_std, int(hit.sum()))
            ranges[hit] = np.clip(ranges[hit], self.range_min, self.range_max)
            if self.dropout_rate > 0:
                ranges[rng.random(self.beams) < self.dropout_rate] = self.range_max
        return ranges.astype(np.float32)


class DepthCameraModel:
    """A pinhole depth camera, width x height pixels over hfov x vfov.

    Points come back organised, in the optical frame: float32 (height,
    width, 3); NaN where there is no return (nothing within max_depth, or
    nearer than min_depth). Depth noise grows with the square of the depth."""

    def __init__(self, width=80, height=60, hfov=math.radians(58.0), vfov=math.radians(45.0), min_depth=0.3,
                 max_depth=4.0, noise_std=0.002, noise_quadratic=0.002):
        if int(width) < 1 or int(height) < 1:
            raise ValueError("width and height must be >= 1")
        if not (0.0 < hfov < math.pi and 0.0 < vfov < math.pi):
            raise ValueError("fields of view must be in (0, pi)")
        if not (0.0 <= min_depth < max_depth):
            raise ValueError("need 0 <= min_depth < max_depth")
        self.width, self.height = int(width), int(height)
        self.min_depth, self.max_depth = float(min_depth), float(max_depth)
        self.noise_std, self.noise_quadratic = float(noise_std), float(noise_quadratic)
        fx = 0.5 * self.width / math.tan(0.5 * hfov)
        fy = 0.5 * self.height / math.tan(0.5 * vfov)
        u = (np.arange(self.width) + 0.5 - 0.5 * self.width) / fx
        v = (np.arange(self.height) + 0.5 - 0.5 * self.height) / fy
        rays = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=2).reshape(-1, 3)
        self.directions = rays / np.linalg.norm(rays, axis=1, keepdims=True)  # optical frame, unit
        # the longest ray of a pixel (its depth is max_depth)
        self.max_range = self.max_depth / float(self.directions[:, 2].min())

    def points(self, world, position, rotation, rng=None):
        """Organised cloud (height, width, 3) float32 in the optical frame of
        a camera whose optical frame sits at `position` with `rotation` in
        the world."""
        directions = self.directions @ np.asarray(rotation, dtype=np.float64).T
        ranges = world.raycast(position, directions, self.max_range)
        depth = ranges * self.directions[:, 2]
        valid = np.isfinite(depth) & (depth <= self.max_depth) & (depth >= self.min_depth)
        if rng is not None:
            # sigma(depth) = noise_std + noise_quadratic * depth^2, applied along the ray
            d = depth[valid]
            sigma = self.noise_std + self.noise_quadratic * d * d
            ranges[valid] *= 1.0 + sigma / d * rng.standard_normal(d.shape[0])
        pts = self.directions * ranges[:, None]
        pts[~valid] = np.nan
        return pts.reshape(self.height, self.width, 3).astype(np.float32)


class PurePursuit:
    """Follows a closed loop of waypoints ((N, 2) metres) at `speed` m/s,
    steering towards the point `lookahead` metres further along the loop
    than the nearest point ahead of the robot's progress."""

    def __init__(self, waypoints, speed=0.4, lookahead=0.6, max_angular_speed=1.2):
        points = np.asarray(waypoints, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 2:
            raise ValueError("waypoints must be a list of at least two [x, y], got shape %s" % (points.shape,))
        if not np.isfinite(points).all():
            raise ValueError("waypoints must be finite")
        self.starts = points
        self.ends = np.roll(points, -1, axis=0)
        seg = self.ends - self.starts
        self.lengths = np.hypot(seg[:, 0], seg[:, 1])
        if (self.lengths == 0).any():
            raise ValueError("consecutive waypoints must differ")
        self.cumulative = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.total_length = float(self.cumulative[-1])
        self.speed = float(speed)
        self.lookahead = float(lookahead)
        self.max_angular_speed = float(max_angular_speed)
        self.progress = 0.0  # arc length of the robot's projection on the loop

    def point_at(self, s):
        """(x, y) at arc length s (wrapped onto the loop)."""
        s = s % self.total_length
        i = int(np.searchsorted(self.cumulative, s, side="right") - 1)
        i = min(max(i, 0), len(self.lengths) - 1)
        f = (s - self.cumulative[i]) / self.lengths[i]
        return self.starts[i] + f * (self.ends[i] - self.starts[i])

    def start_pose(self):
        """(x, y, yaw): on the first waypoint, facing the second."""
        d = self.ends[0] - self.starts[0]
        return float(self.starts[0, 0]), float(self.starts[0, 1]), math.atan2(d[1], d[0])

    def _update_progress(self, x, y):
        seg = self.ends - self.starts
        rel = np.array([x, y]) - self.starts
        f = np.clip((rel * seg).sum(axis=1) / self.lengths ** 2, 0.0, 1.0)
        proj = self.starts + f[:, None] * seg
        dist = np.hypot(proj[:, 0] - x, proj[:, 1] - y)
        s = self.cumulative[:-1] + f * self.lengths
        ahead = (s - self.progress) % self.total_length
        # only a window ahead of the last progress (and a little behind) counts
        window = (ahead <= 2.0 * self.lookahead + 0.5) | (ahead >= self.total_length - 0.25)
        if window.any():
            dist = np.where(window, dist, np.inf)
            self.progress = float(s[int(np.argmin(dist))])

    def command(self, x, y, yaw):
        """(v, w): m/s and rad/s towards the lookahead point."""
        self._update_progress(x, y)
        tx, ty = self.point_at(self.progress + self.lookahead)
        alpha = math.atan2(ty - y, tx - x) - yaw
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        distance = max(math.hypot(tx - x, ty - y), 1e-6)
        v = self.speed * max(0.15, math.cos(alpha))
        w = v * 2.0 * math.sin(alpha) / distance
        w = max(-self.max_angular_speed, min(self.max_angular_speed, w))
        return v, w


def integrate_unicycle(x, y, yaw, v, w, dt):
    """The pose after driving at (v, w) for dt seconds (exact arc)."""
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw
    new_yaw = yaw + w * dt
    r = v / w
    nx = x + r * (math.sin(new_yaw) - math.sin(yaw))
    ny = y - r * (math.cos(new_yaw) - math.cos(yaw))
    return nx, ny, math.atan2(math.sin(new_yaw), math.cos(new_yaw))
