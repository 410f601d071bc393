"""Typed parameter reads with roscpp's rules (one place for every layer).

roscpp's `nh.param<T>(name, value, default)` gives the default when the
parameter is missing *or* of another XmlRpc type, widens an int to a double,
and rounds a double asked for as an int (fmod(d, 1) < 0.5 -> floor, else
ceil). Layers read their parameters through these so a YAML file behaves
the same here as under the C++ node.
"""

import math
import numbers

import numpy as np


def as_double(value, default):
    """getParam(double): a double, or an int widened; anything else -> default."""
    if isinstance(value, (bool, np.bool_)):
        return default
    if isinstance(value, (numbers.Real, np.floating, np.integer)):
        return float(value)
    return default


def param_bool(host, name, default):
    """A bool parameter; a value of another type gives the default."""
    value = host.param(name, default)
    return bool(value) if isinstance(value, (bool, np.bool_)) else default


def param_double(host, name, default):
    return as_double(host.param(name, default), default)


def param_int(host, name, default):
    """An int parameter; a double is rounded as roscpp does."""
    value = host.param(name, default)
    if isinstance(value, (bool, np.bool_)):
        return default
    if isinstance(value, (numbers.Integral, np.integer)):
        return int(value)
    if isinstance(value, (numbers.Real, np.floating)) and math.isfinite(float(value)):
        d = float(value)
        return int(math.floor(d) if math.fmod(d, 1.0) < 0.5 else math.ceil(d))
    return default


def param_str(host, name, default):
    value = host.param(name, default)
    return value if isinstance(value, str) else default


def searched_double(host, key, default):
    """searchParam(key) from the host's namespace upwards, then getParam(double)."""
    found = host.search_param(key)
    if not found:
        return default
    return as_double(host.get_param(found, default), default)
