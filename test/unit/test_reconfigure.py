"""ros/reconfigure.py: the start-up shortcut around dynamic_reconfigure's roslib.load_manifest (a private
attribute of roslib: the Debian versions it relies on are pinned here), and ParamReconfigure's requests
from several threads.

(The readers, clamps and ParamReconfigure's rules are tested in test_costmap_2d_ros.py.)
"""

import importlib.util
import subprocess
import sys
import threading

import pytest
import roslib.launcher as launcher

from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.ros import reconfigure

import interleave
from interleave import PausePoint, WatchedRLock

# The Debian packages whose private parts reconfigure.py relies on, as checked: roslib.launcher._bootstrapped
# (python3-roslib). A new version must be checked again (the tests below) before it is added here.
PINNED = {"python3-roslib": "1.15.8-3", "python3-dynamic-reconfigure": "1.7.3-1"}


def test_the_debian_versions_relied_on_are_the_pinned_ones():
    versions = {}
    for package in PINNED:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", package], capture_output=True, text=True)
        versions[package] = out.stdout.strip()
    assert versions == PINNED
    assert launcher.__file__.startswith("/usr/lib/python3/dist-packages/")


class _NoCrawl:
    """Stands in for roslib's RosPack: any use is a package-path crawl."""

    def __getattr__(self, name):
        raise AssertionError("roslib.load_manifest crawled the package path (RosPack.%s)" % name)


@pytest.fixture
def fresh_bootstrapped(monkeypatch):
    monkeypatch.setattr(launcher, "_bootstrapped", [p for p in launcher._bootstrapped if p != "dynamic_reconfigure"])
    monkeypatch.setattr(launcher, "_rospack", _NoCrawl())
    return launcher._bootstrapped


def test_load_manifest_of_dynamic_reconfigure_is_then_a_no_op(fresh_bootstrapped):
    assert importlib.util.find_spec("dynamic_reconfigure") is not None  # Debian's python3-dynamic-reconfigure
    with pytest.raises(AssertionError):
        launcher.load_manifest("dynamic_reconfigure")  # what the modules' import would do
    reconfigure._skip_dynamic_reconfigure_manifest()
    assert fresh_bootstrapped.count("dynamic_reconfigure") == 1
    path = list(sys.path)
    launcher.load_manifest("dynamic_reconfigure")
    assert sys.path == path
    reconfigure._skip_dynamic_reconfigure_manifest()  # idempotent
    assert fresh_bootstrapped.count("dynamic_reconfigure") == 1


def test_not_marked_when_the_package_is_not_importable(fresh_bootstrapped, monkeypatch):
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None)
    reconfigure._skip_dynamic_reconfigure_manifest()
    assert "dynamic_reconfigure" not in fresh_bootstrapped


def test_concurrent_requests_both_take_effect(monkeypatch):
    """Two update_configuration calls from two threads: as with
    dynamic_reconfigure's server, one request is applied after the other,
    and the configuration in force at the end has both changes."""
    applied = []
    server = reconfigure.ParamReconfigure(reconfigure.COSTMAP_2D_FIELDS, InMemoryHost("/costmap_node/costmap"),
                                          applied.append)
    server._lock = lock = WatchedRLock()
    pause = PausePoint()
    real_clamp = reconfigure.clamp_value

    def clamp(kind, value, low, high):
        # the first request has read the configuration it changes: hold it here
        if threading.current_thread().name == "first request":
            pause.reached()
        return real_clamp(kind, value, low, high)

    monkeypatch.setattr(reconfigure, "clamp_value", clamp)
    first = interleave.start(lambda: server.update_configuration({"transform_tolerance": 0.5}), "first request")
    pause.wait_arrived(first)
    second = interleave.start(lambda: server.update_configuration({"width": 20}), "second request")
    lock.wait_blocked_or_done(second)
    pause.release()
    first.finish()
    second.finish()

    assert len(applied) == 3  # start-up, then the two requests
    assert (applied[-1]["transform_tolerance"], applied[-1]["width"]) == (0.5, 20), "a request was lost"
    assert (server.config["transform_tolerance"], server.config["width"]) == (0.5, 20)
