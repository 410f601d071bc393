"""Parameter migration: pre-Hydro costmap parameters -> a `plugins` list and layer namespaces.

costmap_2d's Costmap2DROS rewrites the parameter server before it loads any
plugin, and everything a user sees afterwards (`rosparam get`, the layers'
own parameters) depends on exactly what it moved where. This module does the
same rewriting on a host's parameter store (the real parameter server in the
ROS shell, a ParamStore offline), in the same order and with the same log
texts:

* no `plugins` parameter (noetic's loadOldParameters): build the default
  plugin list and move each old top-level parameter into the namespace of
  the layer that now reads it;
* `plugins` given (warnForOldParameters / checkOldParam): warn about each
  pre-Hydro parameter that is now ignored;
* either way, before each plugin is created (copyParentParameters): copy the
  costmap-level parameters that the plugin's type reads into its namespace.

All functions take a host whose namespace is the costmap's private one
(the reference's NodeHandle("~/" + name), e.g. /costmap_node/costmap).
Parameter values are handled as opaque XmlRpc values: moved as a whole, so a
sub-namespace (an observation source) moves with everything below it.

Python calls them before the layers exist, so the caller must read the
parameters it needs from the original layout first, as the reference does
with rolling_window, track_unknown_space and always_send_full_costmap.
"""

import re

# The C++ names are what the reference compares against; this package's own
# names are the same classes (plugins.xml), so they get the same treatment.
_STATIC = ("costmap_2d::StaticLayer", "costmap_2d_py::StaticLayer")
_VOXEL = ("costmap_2d::VoxelLayer", "costmap_2d_py::VoxelLayer")
_OBSTACLE = ("costmap_2d::ObstacleLayer", "costmap_2d_py::ObstacleLayer")
_INFLATION = ("costmap_2d::InflationLayer", "costmap_2d_py::InflationLayer")

# What copyParentParameters copies for each layer type, in its order.
_PARENT_PARAMETERS = (
    (_STATIC, ("map_topic", "unknown_cost_value", "lethal_cost_threshold", "track_unknown_space")),
    (_VOXEL, ("origin_z", "z_resolution", "z_voxels", "mark_threshold", "unknown_threshold", "publish_voxel_map")),
    (_OBSTACLE, ("max_obstacle_height", "raytrace_range", "obstacle_range", "track_unknown_space")),
    (_INFLATION, ("cost_scaling_factor", "inflation_radius")),
)

# Pre-Hydro parameters that only loadOldParameters reads.
OLD_PARAMETERS = ("static_map", "map_type")

# std::stringstream >> std::string splits on the C locale's isspace set only.
_CXX_WHITESPACE = re.compile(r"[ \t\n\v\f\r]+")


class MigrationError(ValueError):
    """The `plugins` parameter cannot be read as a list of {name, type}."""


def _costmap_name(host, name):
    if name is not None:
        return name
    parts = [p for p in host.namespace.split("/") if p]
    return parts[-1] if parts else ""


def move_parameter(old_host, new_host, name, should_delete=True):
    """Copy parameter (or namespace) `name` from `old_host` to `new_host` when
    it is set, then delete the original unless `should_delete` is False.
    An existing value under `new_host` is overwritten, as the reference does."""
    if not old_host.has_param(name):
        return
    value = old_host.get_param(name)
    new_host.set_param(name, value)
    if should_delete:
        old_host.delete_param(name)


def _get_bool(host, name):
    """roscpp's getParam(name, bool&): only an XmlRpc boolean counts."""
    value = host.get_param(name, None)
    return value if isinstance(value, bool) else None


def _get_string(host, name):
    """roscpp's getParam(name, std::string&): only an XmlRpc string counts."""
    value = host.get_param(name, None)
    return value if isinstance(value, str) else None


def split_sources(text):
    """'a  b\\tc' -> ['a', 'b', 'c'] (whitespace-separated, as stringstream >> does)."""
    return [word for word in _CXX_WHITESPACE.split(text) if word]


def load_old_parameters(host, log=None, name=None):
    """Write the default `plugins` list and move the pre-Hydro parameters
    into the layer namespaces (the reference's loadOldParameters).

    Returns the plugin list written, [{"name": ..., "type": ...}, ...].
    """
    log = host if log is None else log
    log.warn('%s: Parameter "plugins" not provided, loading pre-Hydro parameters' % _costmap_name(host, name))
    plugins = []

    if _get_bool(host, "static_map"):
        plugins.append({"name": "static_layer", "type": "costmap_2d::StaticLayer"})
        static_layer = host.child("static_layer")
        move_parameter(host, static_layer, "map_topic")
        move_parameter(host, static_layer, "unknown_cost_value")
        move_parameter(host, static_layer, "lethal_cost_threshold")
        # Kept: the obstacle layer below takes it too.
        move_parameter(host, static_layer, "track_unknown_space", False)

    obstacles = host.child("obstacle_layer")
    if _get_string(host, "map_type") == "voxel":
        plugins.append({"name": "obstacle_layer", "type": "costmap_2d::VoxelLayer"})
        for param in ("origin_z", "z_resolution", "z_voxels", "mark_threshold", "unknown_threshold",
                      "publish_voxel_map"):
            move_parameter(host, obstacles, param)
    else:
        plugins.append({"name": "obstacle_layer", "type": "costmap_2d::ObstacleLayer"})

    move_parameter(host, obstacles, "max_obstacle_height")
    move_parameter(host, obstacles, "raytrace_range")
    move_parameter(host, obstacles, "obstacle_range")
    move_parameter(host, obstacles, "track_unknown_space", True)
    # nh.param(..., std::string("")): a non-string value reads as "".
    sources = _get_string(host, "observation_sources") or ""
    for source in split_sources(sources):
        move_parameter(host, obstacles, source)
    move_parameter(host, obstacles, "observation_sources")

    inflation = host.child("inflation_layer")
    move_parameter(host, inflation, "cost_scaling_factor")
    move_parameter(host, inflation, "inflation_radius")
    plugins.append({"name": "inflation_layer", "type": "costmap_2d::InflationLayer"})

    host.set_param("plugins", plugins)
    return plugins


def warn_for_old_parameters(host, log=None, name=None):
    """Warn about each pre-Hydro parameter that `plugins` makes unused
    (the reference's warnForOldParameters / checkOldParam)."""
    log = host if log is None else log
    costmap_name = _costmap_name(host, name)
    for param in OLD_PARAMETERS:
        if host.has_param(param):
            log.warn('%s: Pre-Hydro parameter "%s" unused since "plugins" is provided' % (costmap_name, param))


def copy_parent_parameters(host, plugin_name, plugin_type):
    """Copy the costmap-level parameters that a layer of `plugin_type` reads
    into its namespace `plugin_name` (the reference's copyParentParameters).
    The costmap-level values stay where they are; a value the layer already
    has is overwritten by the costmap-level one, as in the reference."""
    target = host.child(plugin_name)
    for types, params in _PARENT_PARAMETERS:
        if plugin_type in types:
            for param in params:
                move_parameter(host, target, param, False)
            return


def plugin_list(host):
    """The `plugins` parameter as [(name, type), ...]; MigrationError when it
    is not a list of mappings with string `name` and `type`."""
    plugins = host.get_param("plugins")
    if not isinstance(plugins, (list, tuple)):
        raise MigrationError(
            "parameter %s must be a list of {name: ..., type: ...}, got %r" % (host.resolve("plugins"), plugins)
        )
    out = []
    for index, entry in enumerate(plugins):
        if not isinstance(entry, dict):
            raise MigrationError("%s[%d] must be a mapping with name and type, got %r"
                                 % (host.resolve("plugins"), index, entry))
        for key in ("name", "type"):
            if not isinstance(entry.get(key), str):
                raise MigrationError("%s[%d].%s must be a string, got %r"
                                     % (host.resolve("plugins"), index, key, entry.get(key)))
        out.append((entry["name"], entry["type"]))
    return out


def migrate(host, log=None, name=None, copy_parents=True):
    """Bring the costmap's parameters into the plugin layout the layers read.

    host: a host at the costmap's private namespace (e.g. /costmap_node/costmap).
    log: where warnings go (anything with .warn/.info; default: the host).
    name: the costmap's name for the log prefix (default: the namespace's
        last segment, "costmap" for /costmap_node/costmap).
    copy_parents: also run copy_parent_parameters for every plugin now. The
        reference does that one plugin at a time, right after logging
        'Using plugin' and right before creating it; a caller that wants that
        exact interleaving passes False and calls copy_parent_parameters itself.

    Returns the plugins as [(name, type), ...].
    """
    if not host.has_param("plugins"):
        load_old_parameters(host, log, name)
    else:
        warn_for_old_parameters(host, log, name)
    plugins = plugin_list(host)
    if copy_parents:
        for plugin_name, plugin_type in plugins:
            copy_parent_parameters(host, plugin_name, plugin_type)
    return plugins
