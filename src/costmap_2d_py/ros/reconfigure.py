"""dynamic_reconfigure for Costmap2DROS and its layers, live or on any host.

Two ways to serve a cfg's fields, with one callback signature,
`callback(config) -> None` where `config` is a plain dict of the cfg's
fields (name -> value, already of the cfg's types and clamped to its range):

* `RosReconfigureServer`: a real `dynamic_reconfigure.server.Server` on the
  generated module `costmap_2d_py.cfg.<Name>Config`, at a namespace of the
  ROS graph (what rqt_reconfigure and `dynparam` talk to). Used by RosHost.
* `ParamReconfigure`: no ROS at all. It reads the fields from a host's
  parameters once, calls the callback and writes the values back, as the
  server does at start-up; `update_configuration(changes)` plays a later
  reconfigure request. Used with InMemoryHost / ReplayHost.

Both read parameter values the way the C++ server (roscpp's getParam)
does, not the way Python's server does: a double given for an int field is
rounded (roscpp's rule), an int for a double is widened, any other type
mismatch keeps the cfg's default; then numbers are clamped to the cfg's
range (strings are never clamped). So `width: 6.0` in a YAML file gives the
int 6, as costmap_2d_node reads it, and a footprint given as a list (which
footprint parsing writes back as a string before the server starts) can
never reach the callback as a list.

rospy and dynamic_reconfigure are imported only by RosReconfigureServer, so
this module stays importable without ROS.
"""

import math
import threading

INF = float("inf")
INT_MIN, INT_MAX = -2147483648, 2147483647

# Costmap2D.cfg (the costmap's own fields): name, type, default, min, max.
# test_costmap_2d_ros.py checks this table against cfg/Costmap2D.cfg.
COSTMAP_2D_FIELDS = (
    ("transform_tolerance", "double", 0.3, 0.0, 10.0),
    ("update_frequency", "double", 5.0, 0.0, 100.0),
    ("publish_frequency", "double", 0.0, 0.0, 100.0),
    ("width", "int", 10, 0, INT_MAX),
    ("height", "int", 10, 0, INT_MAX),
    ("resolution", "double", 0.05, 0.0, 50.0),
    ("origin_x", "double", 0.0, -INF, INF),
    ("origin_y", "double", 0.0, -INF, INF),
    ("footprint", "str", "[]", "", ""),
    ("robot_radius", "double", 0.46, 0.0, 10.0),
    ("footprint_padding", "double", 0.01, -INF, INF),
)

# The cfg a layer class is served with, by class name (the reference's
# choice per layer); a layer may name its own with a class attribute
# `dynamic_reconfigure_config = "<Name>"` (a cfg of this package).
LAYER_CONFIGS = (
    ("VoxelLayer", "VoxelPlugin"),
    ("ObstacleLayer", "ObstaclePlugin"),
    ("InflationLayer", "InflationPlugin"),
    ("StaticLayer", "GenericPlugin"),
)


def layer_config_name(layer):
    """The cfg name ("ObstaclePlugin", ...) for a layer object, or None when
    the layer has no `reconfigure` method (nothing to serve)."""
    if not callable(getattr(layer, "reconfigure", None)):
        return None
    explicit = getattr(layer, "dynamic_reconfigure_config", None)
    if explicit:
        return explicit
    # Walk the class hierarchy so a subclass of ObstacleLayer is served as one.
    for cls in type(layer).__mro__:
        for class_name, cfg_name in LAYER_CONFIGS:
            if cls.__name__ == class_name:
                return cfg_name
    return "GenericPlugin"


# --------------------------------------------------------------------------
# Reading values as roscpp does


def round_like_roscpp(value):
    """roscpp's getParam(int&) on an XmlRpc double: fmod(d, 1) < 0.5 rounds
    down, anything else rounds up (so 2.5 -> 3, -2.5 -> -3, -2.2 -> -3)."""
    if math.fmod(value, 1.0) < 0.5:
        return int(math.floor(value))
    return int(math.ceil(value))


def coerce_value(kind, value, default):
    """A parameter-server value read as a cfg field of `kind` ("int",
    "double", "bool", "str"); `default` when roscpp's getParam would fail."""
    is_bool = isinstance(value, bool)
    is_number = isinstance(value, (int, float)) and not is_bool
    if kind == "int":
        if is_number and isinstance(value, int):
            return int(value)
        if is_number and math.isfinite(value):
            return round_like_roscpp(float(value))
        return default
    if kind == "double":
        return float(value) if is_number else default
    if kind == "bool":
        return value if is_bool else default
    if kind == "str":
        return value if isinstance(value, str) else default
    raise ValueError("unknown dynamic_reconfigure field type %r" % (kind,))


def clamp_value(kind, value, low, high):
    """The server's clamp: numbers into [low, high]; strings and bools as they are."""
    if kind in ("int", "double"):
        if high != "" and value > high:
            value = high
        if low != "" and value < low:
            value = low
        if kind == "int":
            value = int(value)
    return value


def refuse_non_finite(fields, config, previous, log, cfg_name):
    """Put back the previous value of every double field that is NaN or
    infinite in `config` (a request's values, dict): the server's clamp lets
    NaN through (every comparison with it is false) and an unbounded field
    takes inf, and either would reach the grid's geometry or the footprint.
    One `log("warn", text)` line per refused field. Returns `config`."""
    for name, kind, _, _, _ in fields:
        if kind != "double" or name not in config:
            continue
        value = config[name]
        if isinstance(value, float) and not math.isfinite(value):
            kept = previous.get(name)
            log("warn", "dynamic_reconfigure %s: %s = %r is not a finite number; keeping %r"
                % (cfg_name, name, value, kept))
            config[name] = kept
    return config


def read_config(fields, host):
    """The cfg's fields read from the host's (relative) parameters, coerced
    and clamped: a dict name -> value."""
    config = {}
    for name, kind, default, low, high in fields:
        value = coerce_value(kind, host.get_param(name, default), default)
        config[name] = clamp_value(kind, value, low, high)
    return config


# --------------------------------------------------------------------------
# Without ROS


class ParamReconfigure:
    """dynamic_reconfigure's start-up on a host's parameters, without a server.

    fields: (name, type, default, min, max) tuples, e.g. COSTMAP_2D_FIELDS.
    host: a host whose namespace is the cfg's (the costmap's private one).
    callback(config): called once from the constructor, then on every
    `update_configuration`, one request at a time: like dynamic_reconfigure's
    Server (its `mutex`), a request holds `_lock` from reading the
    configuration it changes to the end of its callback.
    """

    def __init__(self, fields, host, callback):
        self.fields = tuple(fields)
        self.host = host
        self.callback = callback
        self._lock = threading.RLock()
        self.config = refuse_non_finite(self.fields, read_config(self.fields, host),
                                        {f[0]: f[2] for f in self.fields}, host.log, "start-up")
        self._apply(self.config)

    def _apply(self, config):
        self.callback(dict(config))
        # As the server does, the configuration used is written back.
        for name, value in config.items():
            self.host.set_param(name, value)

    def update_configuration(self, changes):
        """Apply `changes` (name -> value) as a reconfigure request would;
        returns the new configuration."""
        with self._lock:
            config = dict(self.config)
            by_name = {f[0]: f for f in self.fields}
            for name, value in changes.items():
                if name not in by_name:
                    raise KeyError("%s is not a field of this configuration" % name)
                _, kind, default, low, high = by_name[name]
                config[name] = clamp_value(kind, coerce_value(kind, value, config[name]), low, high)
            refuse_non_finite(self.fields, config, self.config, self.host.log, "request")
            self.config = config
            self._apply(config)
            return dict(config)

    def shutdown(self):
        pass


# --------------------------------------------------------------------------
# With ROS


def _skip_dynamic_reconfigure_manifest():
    """Spare the import of dynamic_reconfigure its roslib.load_manifest.

    This relies on a private attribute of roslib (launcher._bootstrapped, the
    list load_manifest consults first); test_reconfigure.py pins the Debian
    versions it was checked with and the behaviour relied on.

    Its modules call roslib.load_manifest('dynamic_reconfigure') when first
    imported, which crawls the whole ROS package path (0.2-0.3 s of a
    node's start) only to find a catkin package, for which it adds nothing
    to sys.path. When the Python package is importable as installed, that
    is the outcome anyway: record it as done, as roslib itself would."""
    import importlib.util

    try:
        import roslib.launcher
    except ImportError:
        return
    bootstrapped = getattr(roslib.launcher, "_bootstrapped", None)
    if not isinstance(bootstrapped, list) or "dynamic_reconfigure" in bootstrapped:
        return
    if importlib.util.find_spec("dynamic_reconfigure") is not None:
        bootstrapped.append("dynamic_reconfigure")


def _load_cfg_module(cfg_name):
    import importlib

    _skip_dynamic_reconfigure_manifest()
    return importlib.import_module("costmap_2d_py.cfg.%sConfig" % cfg_name)


def cfg_fields(cfg_module):
    """(name, type, default, min, max) of every field of a generated cfg module."""
    from dynamic_reconfigure.encoding import extract_params

    return tuple(
        (p["name"], p["type"], p["default"], p["min"], p["max"])
        for p in extract_params(cfg_module.config_description)
    )


class RosReconfigureServer:
    """A dynamic_reconfigure server for cfg `cfg_name` ("Costmap2D",
    "ObstaclePlugin", ...) at the absolute `namespace`, reading the parameter
    server as roscpp does (see the module docstring)."""

    def __init__(self, cfg_name, namespace, callback):
        import rospy

        _skip_dynamic_reconfigure_manifest()
        from dynamic_reconfigure.server import Server

        module = _load_cfg_module(cfg_name)
        fields = cfg_fields(module)
        self.cfg_name = cfg_name
        self.namespace = namespace
        self.callback = callback

        # The server reads its start-up values from the parameter server the
        # Python way; give it roscpp's reading instead (see the module text)
        # by putting the values roscpp would read there first: the server
        # writes its whole configuration back right after anyway.
        ns = namespace.rstrip("/") + "/"
        for name, kind, default, _low, _high in fields:
            if rospy.has_param(ns + name):
                raw = rospy.get_param(ns + name)
                value = coerce_value(kind, raw, default)
                if type(value) is not type(raw) or value != raw:
                    rospy.set_param(ns + name, value)

        names = [f[0] for f in fields]
        previous = {f[0]: f[2] for f in fields}  # the cfg's defaults until the first configuration

        def log(level, text):
            (rospy.logwarn if level == "warn" else rospy.loginfo)(text)

        def on_config(config, level):
            # A request may carry fields the cfg does not have (the standard
            # client refuses them, a raw service call does not); the server
            # would keep them in its config for good. Say so and drop them.
            unknown = sorted(k for k in config if k not in names and k != "groups")
            for name in unknown:
                rospy.logwarn("dynamic_reconfigure %s at %s: ignoring %s, which is not a field of %s.cfg"
                              % (cfg_name, namespace, name, cfg_name))
                del config[name]
            refuse_non_finite(fields, config, previous, log, "%s at %s" % (cfg_name, namespace))
            values = {name: config[name] for name in names if name in config}
            self.callback(dict(values))
            previous.clear()
            previous.update(values)
            return config

        self._server = Server(module, on_config, namespace=ns)

    @property
    def config(self):
        return dict(self._server.config)

    def update_configuration(self, changes):
        return self._server.update_configuration(changes)

    def shutdown(self):
        server = self._server
        for handle in (getattr(server, "set_service", None), getattr(server, "descr_topic", None),
                       getattr(server, "update_topic", None)):
            if handle is None:
                continue
            stop = getattr(handle, "shutdown", None) or getattr(handle, "unregister", None)
            if stop is not None:
                stop()
