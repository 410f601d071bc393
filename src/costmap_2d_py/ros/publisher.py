"""Costmap2DPublisher: the master grid on `<topic>` (full OccupancyGrid) and `<topic>_updates` (windows).

The reference's Costmap2DPublisher, written against the host interface:

* costs become occupancy values through one 256-entry table (0 -> 0,
  1..252 -> 1..98, 253 -> 99, 254 -> 100, 255 -> -1), applied to a whole
  array at once by a kernel (kernels/translate.py);
* `update_bounds` accumulates the cell window changed since the last
  publish; `publish_costmap` sends the full grid when the grid's size,
  resolution (compared as float32, the message's type) or origin changed
  since the last full grid (or always, with always_send_full_costmap),
  else the accumulated window as an update, then empties the window — and
  does nothing at all, window included, while nobody subscribes to the full
  topic;
* a new subscriber of the full topic gets the full grid from
  `on_new_subscription`, which the ROS host calls from its subscriber
  callback. The topic is not latched (as in the reference).

The exact costs, Nav2's costmap_raw, go the same way on `<topic>_raw`
(costmap_2d_py/Costmap, uint8 0..255) and `<topic>_raw_updates`
(costmap_2d_py/CostmapUpdate): the same decision (full grid or window),
taken at the same publish_costmap call over the same window, so a raw
update is sent exactly when and where an OccupancyGrid update would be.
As in Nav2 each raw topic is built only while it has subscribers (a
publish cycle with no subscriber to any of the grid topics does no work at
all), and metadata.layer is "master". metadata.map_load_time is when the
publisher first built a raw grid of the current size, resolution and
origin (Nav2 leaves it and update_time zero), metadata.update_time the stamp of the last update cycle
(`note_update`). A new subscriber of `<topic>_raw` gets the current full
grid at once, as from a latched topic but never a stale one
(`on_new_raw_subscription`); that does not count as a full grid sent on
`<topic>` (the OccupancyGrid's subscribers still get theirs).

Messages are built here as light objects with the messages' attribute
layout (types.SimpleNamespace: header.stamp in float seconds, info.origin.
position.x, data as a flat int8 numpy array). The host's publications get
`convert(type_name, message)` of them: identity by default (in-memory hosts,
tests), `conversions.to_message` in the ROS shell, which wraps the same
arrays in numpy_msg messages without copying them.
"""

import threading
from types import SimpleNamespace

import numpy as np

from .. import cost_values
from ..kernels.translate import translate_window

OCCUPANCY_GRID = "nav_msgs/OccupancyGrid"
OCCUPANCY_GRID_UPDATE = "map_msgs/OccupancyGridUpdate"
COSTMAP = "costmap_2d_py/Costmap"
COSTMAP_UPDATE = "costmap_2d_py/CostmapUpdate"
# Nav2's name of the combined grid in costmap_raw's metadata.layer
MASTER_LAYER = "master"


def _cost_translation_table():
    table = np.empty(256, dtype=np.int16)
    costs = np.arange(256, dtype=np.int64)
    # the regular costs 1..252 scale onto 1..98, integer division as in C
    table[:] = 1 + (97 * (costs - 1)) // 251
    table[cost_values.FREE_SPACE] = 0
    table[cost_values.INSCRIBED_INFLATED_OBSTACLE] = 99
    table[cost_values.LETHAL_OBSTACLE] = 100
    table[cost_values.NO_INFORMATION] = -1
    return table.astype(np.int8)


# COST_TRANSLATION_TABLE[cost] is the occupancy value published for `cost`.
COST_TRANSLATION_TABLE = _cost_translation_table()
COST_TRANSLATION_TABLE.flags.writeable = False


def translate_costs(costs):
    """Costs (uint8 array, any shape) -> occupancy values (int8, same shape, a new array)."""
    costs = np.asarray(costs)
    if costs.dtype != np.uint8:
        raise TypeError("translate_costs takes a uint8 cost array, got dtype %s" % costs.dtype)
    out = np.empty(costs.shape, dtype=np.int8)
    if costs.size:
        flat = np.ascontiguousarray(costs).reshape(-1)
        translate_window(flat, flat.size, 0, 1, flat.size, COST_TRANSLATION_TABLE, out.reshape(-1))
    return out


def translate_grid_window(grid, x0, y0, width, height, headroom=0):
    """The occupancy values of grid[y0:y0 + height, x0:x0 + width] (grid:
    uint8, C-contiguous (size_y, size_x)), flat int8, a new array; read in
    place, without a copy of the window. headroom: spare bytes left before
    the values in the same buffer (the array's base), in which a transport
    can put its header and send header and values as one frame without
    copying them (the ROS packers do: conversions._frame_in_headroom)."""
    buffer = np.empty(headroom + width * height, dtype=np.uint8)
    out = buffer[headroom:].view(np.int8)
    if out.size:
        size_x = grid.shape[1]
        translate_window(grid.reshape(-1), size_x, y0 * size_x + x0, height, width, COST_TRANSLATION_TABLE, out)
    return out


def frame_headroom(frame_id):
    """The room a grid's or an update's values leave before them: enough
    for TCPROS's length and the message's fields before its data
    (nav_msgs/OccupancyGrid: header, info and array length, 100 bytes and
    the frame id; an OccupancyGridUpdate 40 and the frame id), with some
    to spare."""
    return 128 + len(frame_id.encode("utf-8"))


def make_header(frame_id, stamp):
    """std_msgs/Header-like: stamp in seconds."""
    return SimpleNamespace(seq=0, stamp=stamp, frame_id=frame_id)


def make_occupancy_grid(frame_id, stamp, resolution, width, height, origin_x, origin_y, data):
    """nav_msgs/OccupancyGrid-like. resolution: metres (the float32 value);
    origin: metres, the corner of cell (0, 0); data: flat int8 (width*height,)."""
    origin = SimpleNamespace(position=SimpleNamespace(x=origin_x, y=origin_y, z=0.0),
                             orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0))
    info = SimpleNamespace(map_load_time=0.0, resolution=resolution, width=width, height=height, origin=origin)
    return SimpleNamespace(header=make_header(frame_id, stamp), info=info, data=data)


def make_occupancy_grid_update(frame_id, stamp, x, y, width, height, data):
    """map_msgs/OccupancyGridUpdate-like; data: flat int8 (width*height,), row-major."""
    return SimpleNamespace(header=make_header(frame_id, stamp), x=x, y=y, width=width, height=height, data=data)


def make_costmap_raw(frame_id, stamp, layer, map_load_time, update_time, resolution, size_x, size_y,
                     origin_x, origin_y, data):
    """costmap_2d_py/Costmap-like (nav2_msgs/Costmap): times in seconds,
    resolution the float32 value, origin the corner of cell (0, 0), data
    flat uint8 (size_x * size_y,), row-major."""
    origin = SimpleNamespace(position=SimpleNamespace(x=origin_x, y=origin_y, z=0.0),
                             orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0))
    metadata = SimpleNamespace(map_load_time=map_load_time, update_time=update_time, layer=layer,
                               resolution=resolution, size_x=size_x, size_y=size_y, origin=origin)
    return SimpleNamespace(header=make_header(frame_id, stamp), metadata=metadata, data=data)


def make_costmap_update(frame_id, stamp, x, y, size_x, size_y, data):
    """costmap_2d_py/CostmapUpdate-like; data flat uint8 (size_x * size_y,), row-major."""
    return SimpleNamespace(header=make_header(frame_id, stamp), x=x, y=y, size_x=size_x, size_y=size_y, data=data)


def _identity(type_name, message):
    return message


class Costmap2DPublisher:
    """Publishes `costmap` (a Costmap2D) on `<topic_name>` and `<topic_name>_updates`
    through `host` (topic names resolve in the host's namespace, the
    reference's private NodeHandle)."""

    def __init__(self, host, costmap, global_frame, topic_name="costmap", always_send_full_costmap=False,
                 convert=None):
        self.host = host
        self.costmap = costmap
        self.global_frame = global_frame
        self.topic_name = topic_name
        self.always_send_full_costmap = bool(always_send_full_costmap)
        self.convert = convert if convert is not None else _identity
        self.costmap_pub = host.advertise(topic_name, OCCUPANCY_GRID, latch=False, queue_size=1)
        self.costmap_update_pub = host.advertise(topic_name + "_updates", OCCUPANCY_GRID_UPDATE, latch=False,
                                                 queue_size=1)
        self.costmap_raw_pub = host.advertise(topic_name + "_raw", COSTMAP, latch=False, queue_size=1)
        self.costmap_raw_update_pub = host.advertise(topic_name + "_raw_updates", COSTMAP_UPDATE, latch=False,
                                                     queue_size=1)
        self.map_load_time = 0.0
        self.update_time = 0.0
        self._load_geometry = None
        # the last full grid prepared: what publish_costmap compares against
        self.grid = None
        self._grid_resolution = np.float32(0.0)
        self._grid_width = 0
        self._grid_height = 0
        self.saved_origin_x = float("nan")
        self.saved_origin_y = float("nan")
        # on_new_subscription runs on the host's thread, publish_costmap on the update loop's
        self._lock = threading.RLock()
        self._reset_window()

    # -- the changed window --------------------------------------------------
    def _reset_window(self):
        self.xn = self.yn = 0
        self.x0 = self.costmap.size_x
        self.y0 = self.costmap.size_y

    def update_bounds(self, x0, xn, y0, yn):
        """Grow the window to publish by the cells [x0, xn) x [y0, yn)."""
        with self._lock:
            self.x0 = min(int(x0), self.x0)
            self.xn = max(int(xn), self.xn)
            self.y0 = min(int(y0), self.y0)
            self.yn = max(int(yn), self.yn)

    def get_window(self):
        """(x0, xn, y0, yn) accumulated since the last publish."""
        return self.x0, self.xn, self.y0, self.yn

    # -- messages ----------------------------------------------------------------
    def _mutex(self):
        get_mutex = getattr(self.costmap, "get_mutex", None)
        return get_mutex() if get_mutex is not None else threading.RLock()

    def note_update(self, stamp):
        """An update cycle computed the costs at `stamp` (seconds): the raw
        grids' metadata.update_time."""
        self.update_time = stamp

    def _update_grid_params(self):
        """Remember the geometry the next publish_costmap compares against."""
        costmap = self.costmap
        self.saved_origin_x = float(costmap.origin_x)
        self.saved_origin_y = float(costmap.origin_y)
        self._grid_resolution = np.float32(costmap.resolution)
        self._grid_width, self._grid_height = int(costmap.size_x), int(costmap.size_y)

    def prepare_grid(self):
        """Build the full grid from the costmap now and remember its geometry;
        returns the light OccupancyGrid."""
        costmap = self.costmap
        # lock order everywhere: the costmap's mutex, then the publisher's own
        with self._mutex(), self._lock:
            resolution = float(costmap.resolution)
            width, height = int(costmap.size_x), int(costmap.size_y)
            wx, wy = costmap.map_to_world(0, 0)
            data = translate_grid_window(costmap.costmap, 0, 0, width, height, frame_headroom(self.global_frame))
            # origin = centre of cell (0, 0) less half a cell, in double as the reference
            grid = make_occupancy_grid(self.global_frame, self.host.now(), float(np.float32(resolution)), width,
                                       height, wx - resolution / 2, wy - resolution / 2, data)
            # the bytes before data in its buffer are free: a ROS packer frames the grid there
            grid.spare_headroom = True
            self._update_grid_params()
            self.grid = grid
        return grid

    def prepare_costmap(self):
        """The full grid's exact costs now (Nav2's prepareCostmap): the light
        Costmap, its data a copy of the grid. Leaves the geometry that
        publish_costmap compares against alone."""
        costmap = self.costmap
        with self._mutex(), self._lock:
            resolution = float(costmap.resolution)
            size_x, size_y = int(costmap.size_x), int(costmap.size_y)
            geometry = (size_x, size_y, resolution, float(costmap.origin_x), float(costmap.origin_y))
            now = self.host.now()
            if geometry != self._load_geometry:
                self._load_geometry = geometry
                self.map_load_time = now
            wx, wy = costmap.map_to_world(0, 0)
            return make_costmap_raw(self.global_frame, now, MASTER_LAYER, self.map_load_time, self.update_time,
                                    float(np.float32(resolution)), size_x, size_y,
                                    wx - resolution / 2, wy - resolution / 2, costmap.costmap.reshape(-1).copy())

    def _full_grid_needed(self):
        costmap = self.costmap
        return (self.always_send_full_costmap
                or self._grid_resolution != np.float32(costmap.resolution)
                or self._grid_width != costmap.size_x
                or self._grid_height != costmap.size_y
                or self.saved_origin_x != costmap.origin_x
                or self.saved_origin_y != costmap.origin_y)

    def _window_cells(self):
        # clip to the grid: the C++ would read past it, here it cannot
        costmap = self.costmap
        xn = min(self.xn, costmap.size_x)
        yn = min(self.yn, costmap.size_y)
        x0, y0 = self.x0, self.y0
        width, height = max(0, xn - x0), max(0, yn - y0)
        return x0, y0, width, height, costmap.costmap[y0:y0 + height, x0:x0 + width]

    def _prepare_update(self):
        with self._mutex():
            x0, y0, width, height, _ = self._window_cells()
            data = translate_grid_window(self.costmap.costmap, x0, y0, width, height,
                                         frame_headroom(self.global_frame))
        update = make_occupancy_grid_update(self.global_frame, self.host.now(), x0, y0, width, height, data)
        # the bytes before data in its buffer are free: a ROS packer frames the update there
        update.spare_headroom = True
        return update

    def _prepare_costmap_update(self):
        with self._mutex():
            x0, y0, width, height, window = self._window_cells()
            data = np.ascontiguousarray(window).reshape(-1).copy()
        return make_costmap_update(self.global_frame, self.host.now(), x0, y0, width, height, data)

    # -- publishing ------------------------------------------------------------------
    def publish_costmap(self):
        """Publish the full grid or the changed window (see the module text).
        Returns "full", "update" or None, for the caller's bookkeeping."""
        grid_wanted = self.costmap_pub.get_num_connections() > 0
        raw_wanted = self.costmap_raw_pub.get_num_connections() > 0
        raw_update_wanted = self.costmap_raw_update_pub.get_num_connections() > 0
        if not (grid_wanted or raw_wanted or raw_update_wanted):
            # nobody listens: no work, and the window keeps growing
            return None
        sent, outgoing = None, []
        with self._mutex(), self._lock:
            if self._full_grid_needed():
                sent = "full"
                self._update_grid_params()
                if grid_wanted:
                    outgoing.append((self.costmap_pub, OCCUPANCY_GRID, self.prepare_grid()))
                if raw_wanted:
                    outgoing.append((self.costmap_raw_pub, COSTMAP, self.prepare_costmap()))
            elif self.x0 < self.xn:
                sent = "update"
                # costmap_2d sends OccupancyGrid updates only while the full topic has subscribers
                if grid_wanted:
                    outgoing.append((self.costmap_update_pub, OCCUPANCY_GRID_UPDATE, self._prepare_update()))
                if raw_update_wanted:
                    outgoing.append((self.costmap_raw_update_pub, COSTMAP_UPDATE, self._prepare_costmap_update()))
            self._reset_window()
        # sent with no lock held, as the reference publishes after releasing the costmap
        for publication, type_name, message in outgoing:
            publication.publish(self.convert(type_name, message))
        return sent if outgoing else None

    def on_new_subscription(self, peer_publish=None):
        """A subscriber joined `<topic_name>`: give it the full grid.

        peer_publish: sends a message to that one subscriber (rospy's
        SubscribeListener.peer_subscribe gives one); without it the converted
        message is only returned. Like the reference this also becomes the
        grid the next publish_costmap compares against.

        Before the costmap has a size (a subscriber that connects while the
        node starts) there is no grid to give: nothing is sent, None is
        returned, and the first publish_costmap sends the full grid.
        """
        return self._send_full(peer_publish, OCCUPANCY_GRID, self.prepare_grid)

    def _send_full(self, peer_publish, type_name, prepare):
        with self._mutex():
            if self.costmap.size_x == 0 or self.costmap.size_y == 0 or not self.costmap.resolution > 0.0:
                return None
            message = self.convert(type_name, prepare())
        if peer_publish is not None:
            peer_publish(message)
        return message

    def on_new_raw_subscription(self, peer_publish=None):
        """A subscriber joined `<topic_name>_raw`: give it the current full
        grid of exact costs (see on_new_subscription; None before the
        costmap has a size)."""
        return self._send_full(peer_publish, COSTMAP, self.prepare_costmap)
