"""CostmapSubscriber: an exact mirror of a remote costmap from its raw-cost topics (Nav2's CostmapSubscriber).

`CostmapSubscriber("/costmap_node/costmap/costmap_raw")` subscribes to that
topic (costmap_2d_py/Costmap: the whole grid, uint8 costs 0..255) and to
`<topic>_updates` (costmap_2d_py/CostmapUpdate: a changed window), and keeps
a Costmap2D equal, cell for cell, to the costmap that publishes them:

- a full grid resets the mirror's size, resolution and origin when they
  changed (Nav2's haveCostmapParametersChanged) and copies every cost;
- an update writes its window, row by row, into the mirror;
- an update that does not fit the grid, or comes before any full grid, is
  dropped with one throttled warning naming the topic, the field and the
  value; so is a message whose fields are malformed.

The two topics arrive on two connections, so an update published just after
a full grid can be delivered before it. The last few updates are kept, and
those stamped at or after a full grid's stamp are written again on top of
it: what the publisher sent last wins, whatever the delivery order.

Costs are decoded with numpy straight from the message bytes
(conversions.costmap_to_array: a view, no per-cell Python); the only copy
is the one into the mirror.

Threads: the topic callbacks (rospy's threads, or whoever calls
`costmap_callback` / `costmap_update_callback`) and the readers share one
lock, `self._lock`, held while the mirror or its snapshot is touched, never
while a user callback runs. `get_costmap()` returns a snapshot: a Costmap2D
of its own, made at most once per change, shared by the callers until the
next change, its costs read-only (take `.copy()` to write into it).
"""

import collections
import threading

from ..collision import CollisionCheckerException
from ..costmap_2d import Costmap2D
from ..maps import MapDataError
from ..sensor_data import stamp_to_nsec
from . import conversions

COSTMAP = "costmap_2d_py/Costmap"
COSTMAP_UPDATE = "costmap_2d_py/CostmapUpdate"
# How many recent updates are kept to be written again over a late full grid.
RECENT_UPDATES = 8
_WARN_PERIOD_S = 5.0

# What a change callback gets: kind "full" or "update", the window of cells
# written ([x, x + size_x) x [y, y + size_y); the whole grid for "full"), and
# the message's header stamp in nanoseconds.
CostmapChange = collections.namedtuple("CostmapChange", "kind x y size_x size_y stamp_ns")


def _default_host():
    import rospy

    from .ros_host import default_host

    # names resolve in the node's namespace, as rospy.Subscriber resolves them
    return default_host().child(rospy.get_namespace())


class CostmapSubscriber:
    """Mirrors the costmap published on `topic_name` (+ "_updates").

    host: the host to subscribe through (default: rospy, topic names
        relative to the node's namespace); an InMemoryHost works offline.
    callback: callback(change) after each change is applied, with a
        CostmapChange; called on the thread that delivered the message, with
        no lock held.
    """

    def __init__(self, topic_name, host=None, callback=None):
        self.host = host if host is not None else _default_host()
        self.topic_name = topic_name
        self.callback = callback
        self._lock = threading.Lock()
        self._costmap = None  # the mirror, a Costmap2D, once a full grid came
        self._snapshot = None  # the shared read-only copy, None when stale
        self._frame_id = ""
        self._stamp_ns = None  # header stamp of the last change applied
        self._metadata = None
        self._full_stamp_ns = None
        self._recent = collections.deque(maxlen=RECENT_UPDATES)  # (stamp_ns, x, y, window)
        self.full_grids = 0
        self.updates = 0
        self.dropped = 0
        self._subs = [
            self.host.subscribe(topic_name, COSTMAP, self.costmap_callback, queue_size=1),
            # updates must not be lost to a slow reader: a deep queue
            self.host.subscribe(topic_name + "_updates", COSTMAP_UPDATE, self.costmap_update_callback,
                                queue_size=100),
        ]

    # -- reading -------------------------------------------------------------
    def is_costmap_received(self):
        with self._lock:
            return self._costmap is not None

    def get_costmap(self):
        """The mirror now, as a read-only Costmap2D snapshot (see the module text).

        Raises CollisionCheckerException when no full grid has come yet
        (Nav2's "Costmap is not available").
        """
        with self._lock:
            if self._costmap is None:
                raise CollisionCheckerException("Costmap is not available (nothing on %s yet)" % self.topic_name)
            if self._snapshot is None:
                snapshot = self._costmap.copy()
                snapshot.costmap.flags.writeable = False
                self._snapshot = snapshot
            return self._snapshot

    def get_frame_id(self):
        """The frame of the costs (the full grid's header.frame_id)."""
        with self._lock:
            return self._frame_id

    def get_stamp_ns(self):
        """The header stamp (integer nanoseconds) of the last message applied, or None."""
        with self._lock:
            return self._stamp_ns

    def get_metadata(self):
        """The last full grid's metadata: a dict of map_load_time_ns, update_time_ns, layer,
        resolution, size_x, size_y, origin_x, origin_y; None before one came."""
        with self._lock:
            return None if self._metadata is None else dict(self._metadata)

    def wait_for_costmap(self, timeout_s, sleep=None):
        """Wait up to timeout_s (wall seconds) for the first full grid; True once it is in."""
        import time

        deadline = time.monotonic() + float(timeout_s)
        while not self.is_costmap_received():
            if time.monotonic() >= deadline:
                return False
            (sleep or time.sleep)(0.02)
        return True

    def shutdown(self):
        for sub in self._subs:
            sub.unregister()
        self._subs = []

    # -- the topics ------------------------------------------------------------
    def _drop(self, what, problem, text):
        """Count a dropped message and log it, throttled per topic, message kind and problem."""
        self.dropped += 1
        self.host.warn_throttle(_WARN_PERIOD_S, "CostmapSubscriber %s: %s dropped: %s" % (self.topic_name, what, text),
                                key=(self.topic_name, what, problem))

    def costmap_callback(self, msg):
        """A full grid (costmap_2d_py/Costmap) from `topic_name`."""
        try:
            (size_x, size_y, resolution, origin_x, origin_y), costs = conversions.costmap_to_array(msg)
            stamp_ns = stamp_to_nsec(msg.header.stamp)
        except (MapDataError, ValueError, TypeError, AttributeError) as error:
            self._drop("full grid", getattr(error, "field", type(error).__name__), str(error))
            return
        meta = msg.metadata
        with self._lock:
            mirror = self._costmap
            if mirror is None:
                mirror = self._costmap = Costmap2D(size_x, size_y, resolution, origin_x, origin_y)
            elif (mirror.size_x != size_x or mirror.size_y != size_y or mirror.resolution != resolution
                  or mirror.origin_x != origin_x or mirror.origin_y != origin_y):
                mirror.resize_map(size_x, size_y, resolution, origin_x, origin_y)
            mirror.costmap[:, :] = costs
            # updates stamped at or after this grid were (or may have been) prepared after it
            kept = [entry for entry in self._recent if entry[0] >= stamp_ns]
            self._recent.clear()
            self._recent.extend(kept)
            for _, x, y, window in kept:
                if x + window.shape[1] <= size_x and y + window.shape[0] <= size_y:
                    mirror.costmap[y:y + window.shape[0], x:x + window.shape[1]] = window
            self._frame_id = msg.header.frame_id
            self._stamp_ns = max(stamp_ns, kept[-1][0]) if kept else stamp_ns
            self._full_stamp_ns = stamp_ns
            self._metadata = {
                "map_load_time_ns": stamp_to_nsec(meta.map_load_time), "update_time_ns": stamp_to_nsec(meta.update_time),
                "layer": meta.layer, "resolution": resolution, "size_x": size_x, "size_y": size_y,
                "origin_x": origin_x, "origin_y": origin_y,
            }
            self._snapshot = None
            self.full_grids += 1
        self._notify(CostmapChange("full", 0, 0, size_x, size_y, stamp_ns))

    def costmap_update_callback(self, msg):
        """A changed window (costmap_2d_py/CostmapUpdate) from `topic_name`_updates."""
        try:
            x, y, window = conversions.costmap_update_to_array(msg)
            stamp_ns = stamp_to_nsec(msg.header.stamp)
        except (MapDataError, ValueError, TypeError, AttributeError) as error:
            self._drop("update", getattr(error, "field", type(error).__name__), str(error))
            return
        size_y, size_x = window.shape
        with self._lock:
            self._recent.append((stamp_ns, x, y, window))
            mirror = self._costmap
            if mirror is not None and x + size_x <= mirror.size_x and y + size_y <= mirror.size_y:
                mirror.costmap[y:y + size_y, x:x + size_x] = window
                self._stamp_ns = stamp_ns
                self._snapshot = None
                self.updates += 1
                fits = True
            else:
                fits = False
                grid = None if mirror is None else (mirror.size_x, mirror.size_y)
        if not fits:
            if grid is None:
                self._drop("update", "no grid", "no full grid received yet on %s" % self.topic_name)
            else:
                self._drop("update", "window", "window x+size_x = %d+%d, y+size_y = %d+%d outside the %d x %d grid"
                           % (x, size_x, y, size_y, grid[0], grid[1]))
            return
        self._notify(CostmapChange("update", x, y, size_x, size_y, stamp_ns))

    def _notify(self, change):
        if self.callback is not None:
            self.callback(change)

