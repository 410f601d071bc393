"""ros/reconfigure.py: the start-up shortcut around dynamic_reconfigure's roslib.load_manifest (a private
attribute of roslib: the Debian versions it relies on are pinned here).

(The readers, clamps and ParamReconfigure are tested in test_costmap_2d_ros.py.)
"""

import importlib.util
import subprocess
import sys

import pytest
import roslib.launcher as launcher

from costmap_2d_py.ros import reconfigure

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
