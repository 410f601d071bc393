"""ros/reconfigure.py: the start-up shortcut around dynamic_reconfigure's roslib.load_manifest.

(The readers, clamps and ParamReconfigure are tested in test_costmap_2d_ros.py.)
"""

import importlib.util
import sys

import pytest

from costmap_2d_py.ros import reconfigure

launcher = pytest.importorskip("roslib.launcher")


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
