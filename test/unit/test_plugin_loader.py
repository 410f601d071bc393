"""Tests of ros/plugin_loader.py: pluginlib-style discovery, the declared-only
rule, the Layer subclass check and pluginlib's unknown-type message."""

import importlib.util
import os
import sys
import textwrap

import numpy as np
import pytest

from costmap_2d_py import cost_values
from costmap_2d_py.costmap_2d import Costmap2D
from costmap_2d_py.host import InMemoryHost
from costmap_2d_py.layer import Layer
from costmap_2d_py.ros import plugin_loader
from costmap_2d_py.ros.plugin_loader import ClassLoader, PluginError

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLE_PKG = os.path.join(REPO, "test", "example_layer_pkg")
EXAMPLE_MANIFEST = os.path.join(EXAMPLE_PKG, "plugins.xml")
EXAMPLE_SRC = os.path.join(EXAMPLE_PKG, "src")

BUILTIN = {
    "StaticLayer": "costmap_2d_py.layers.static_layer.StaticLayer",
    "ObstacleLayer": "costmap_2d_py.layers.obstacle_layer.ObstacleLayer",
    "VoxelLayer": "costmap_2d_py.layers.voxel_layer.VoxelLayer",
    "InflationLayer": "costmap_2d_py.layers.inflation_layer.InflationLayer",
}
# layers of other packages than costmap_2d, under their C++ names: C++ name -> Python type
OTHER_ALIASES = {
    "range_sensor_layer::RangeSensorLayer": "costmap_2d_py.layers.range_sensor_layer.RangeSensorLayer",
}
# Nav2's layers and filters: costmap_2d_py:: names with nav2_costmap_2d:: aliases
NAV2 = {
    "DenoiseLayer": "costmap_2d_py.layers.denoise_layer.DenoiseLayer",
    "KeepoutFilter": "costmap_2d_py.filters.keepout_filter.KeepoutFilter",
    "SpeedFilter": "costmap_2d_py.filters.speed_filter.SpeedFilter",
}
OWN_NAMES = sorted(["costmap_2d::" + n for n in BUILTIN] + ["costmap_2d_py::" + n for n in BUILTIN]
                   + ["nav2_costmap_2d::" + n for n in NAV2] + ["costmap_2d_py::" + n for n in NAV2]
                   + list(OTHER_ALIASES) + ["costmap_2d_py::" + n.split("::")[1] for n in OTHER_ALIASES])


def write_manifest(directory, classes, root="library", base="costmap_2d_py::Layer", filename=None):
    body = "".join('  <class name="%s" type="%s" base_class_type="%s"><description>d</description></class>\n'
                   % (name, type_, base) for name, type_ in classes)
    filename = filename or "plugins_%d.xml" % len(os.listdir(str(directory)))
    path = os.path.join(str(directory), filename)
    with open(path, "w") as handle:
        handle.write("<%s>\n%s</%s>\n" % (root, body, root))
    return path


@pytest.fixture
def example_on_path(monkeypatch):
    monkeypatch.syspath_prepend(EXAMPLE_SRC)
    yield
    for name in [m for m in sys.modules if m.startswith("example_layer_pkg")]:
        del sys.modules[name]


class Recorder:
    def __init__(self):
        self.lines = []

    def warn(self, text):
        self.lines.append(text)


# -- this package's manifest ------------------------------------------------------


def test_own_manifest_is_the_repository_plugins_xml():
    assert plugin_loader.own_manifest_path() == os.path.join(REPO, "plugins.xml")


def test_offline_loader_knows_the_builtin_names():
    loader = ClassLoader(use_ros=False)
    assert loader.get_declared_classes() == OWN_NAMES
    assert loader.manifests == [os.path.join(REPO, "plugins.xml")]
    for short, type_ in BUILTIN.items():
        # the costmap_2d:: names are aliases of the same Python classes
        assert loader.get_class_type("costmap_2d::" + short) == type_
        assert loader.get_class_type("costmap_2d_py::" + short) == type_
        assert loader.get_class_package("costmap_2d::" + short) == "costmap_2d_py"
        assert loader.get_class_description("costmap_2d_py::" + short) != ""
    for short, type_ in NAV2.items():
        # and the nav2_costmap_2d:: names of Nav2's layers and filters
        assert loader.get_class_type("nav2_costmap_2d::" + short) == type_
        assert loader.get_class_type("costmap_2d_py::" + short) == type_
        assert issubclass(loader.load_class("nav2_costmap_2d::" + short), Layer)


@pytest.mark.parametrize("cpp_name", sorted(OTHER_ALIASES))
def test_other_packages_cpp_names_load_this_packages_layers(cpp_name):
    # e.g. range_sensor_layer::RangeSensorLayer in an unchanged costmap_2d YAML
    loader = ClassLoader(use_ros=False)
    module_name, _, class_name = OTHER_ALIASES[cpp_name].rpartition(".")
    cls = loader.load_class(cpp_name)
    assert (cls.__module__, cls.__name__) == (module_name, class_name) and issubclass(cls, Layer)
    assert loader.load_class("costmap_2d_py::" + cpp_name.split("::")[1]) is cls
    assert loader.get_class_package(cpp_name) == "costmap_2d_py"
    assert isinstance(loader.create_instance(cpp_name), cls)


@pytest.mark.parametrize("short", sorted(BUILTIN))
def test_builtin_layer_loads_or_fails_cleanly(short):
    loader = ClassLoader(use_ros=False)
    module_name, _, class_name = BUILTIN[short].rpartition(".")
    if importlib.util.find_spec(module_name) is not None:
        cls = loader.load_class("costmap_2d::" + short)
        assert cls.__module__ == module_name and cls.__name__ == class_name
        assert issubclass(cls, Layer)
        assert loader.load_class("costmap_2d_py::" + short) is cls
        assert isinstance(loader.create_instance("costmap_2d::" + short), cls)
    else:
        # not written yet: a clear error naming the module, never an ImportError
        with pytest.raises(PluginError) as info:
            loader.load_class("costmap_2d::" + short)
        assert "cannot import module %s" % module_name in str(info.value)


def test_alias_in_a_temporary_manifest(tmp_path, example_on_path):
    manifest = write_manifest(tmp_path, [("my_robot::Marker", "example_layer_pkg.marker_layer.MarkerLayer"),
                                         ("other::Marker", "example_layer_pkg.marker_layer.MarkerLayer")])
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False)
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["my_robot::Marker", "other::Marker"])
    cls = loader.load_class("my_robot::Marker")
    assert cls.__name__ == "MarkerLayer" and issubclass(cls, Layer)
    assert loader.load_class("other::Marker") is cls
    assert loader.get_plugin_manifest_path("my_robot::Marker") == manifest


# -- refusals ----------------------------------------------------------------------


def test_unknown_type_lists_the_declared_types():
    loader = ClassLoader(use_ros=False)
    with pytest.raises(PluginError) as info:
        loader.create_instance("costmap_2d::NoSuchLayer")
    assert str(info.value) == (
        "According to the loaded plugin descriptions the class costmap_2d::NoSuchLayer with base class type "
        "costmap_2d_py::Layer does not exist. Declared types are  costmap_2d::InflationLayer "
        "costmap_2d::ObstacleLayer costmap_2d::StaticLayer costmap_2d::VoxelLayer costmap_2d_py::DenoiseLayer "
        "costmap_2d_py::InflationLayer costmap_2d_py::KeepoutFilter costmap_2d_py::ObstacleLayer "
        "costmap_2d_py::RangeSensorLayer costmap_2d_py::SpeedFilter costmap_2d_py::StaticLayer "
        "costmap_2d_py::VoxelLayer nav2_costmap_2d::DenoiseLayer nav2_costmap_2d::KeepoutFilter "
        "nav2_costmap_2d::SpeedFilter range_sensor_layer::RangeSensorLayer"
    )


def test_undeclared_module_path_is_not_imported():
    """A parameter naming a Python path directly is not a declared type."""
    loader = ClassLoader(use_ros=False)
    with pytest.raises(PluginError) as info:
        loader.load_class("example_layer_pkg.marker_layer.MarkerLayer")
    assert "does not exist" in str(info.value)
    assert "example_layer_pkg.marker_layer" not in sys.modules


def test_class_not_derived_from_layer_is_refused(tmp_path, monkeypatch):
    (tmp_path / "not_a_layer_mod.py").write_text(textwrap.dedent("""
        class NotALayer:
            def update_bounds(self, *args):
                return args[3:]
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    manifest = write_manifest(tmp_path, [("bad::NotALayer", "not_a_layer_mod.NotALayer")])
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False)
    with pytest.raises(PluginError) as info:
        loader.create_instance("bad::NotALayer")
    assert "not_a_layer_mod.NotALayer" in str(info.value)
    assert "is not a subclass of costmap_2d_py.layer.Layer" in str(info.value)


@pytest.mark.parametrize("type_", ["os.system", "subprocess.Popen", "builtins.eval"])
def test_malicious_type_string_is_refused(tmp_path, monkeypatch, type_):
    calls = []
    monkeypatch.setattr(os, "system", lambda *a: calls.append(a))
    manifest = write_manifest(tmp_path, [("evil::Layer", type_)])
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False)
    with pytest.raises(PluginError) as info:
        loader.create_instance("evil::Layer")
    assert "is not a subclass of costmap_2d_py.layer.Layer" in str(info.value)
    assert calls == []


@pytest.mark.parametrize("type_", ["os", "os.system; rm -rf", "../etc.passwd", "a..b", ".relative.Mod"])
def test_type_that_is_not_a_python_path_is_refused(tmp_path, type_):
    manifest = write_manifest(tmp_path, [("evil::Layer", type_)])
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False)
    with pytest.raises(PluginError) as info:
        loader.load_class("evil::Layer")
    assert 'is not a Python "module.Class" path' in str(info.value)


def test_missing_module_and_missing_class(tmp_path):
    manifest = write_manifest(tmp_path, [("x::Missing", "no_such_module_anywhere.Layer"),
                                         ("x::NoClass", "costmap_2d_py.cost_values.NoSuchClass")])
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False)
    with pytest.raises(PluginError) as info:
        loader.load_class("x::Missing")
    assert "cannot import module no_such_module_anywhere" in str(info.value)
    with pytest.raises(PluginError) as info:
        loader.load_class("x::NoClass")
    assert "module costmap_2d_py.cost_values has no NoSuchClass" in str(info.value)


def test_other_base_class_is_not_declared(tmp_path):
    manifest = write_manifest(tmp_path, [("cpp::Layer", "some.module.Layer")], base="costmap_2d::Layer")
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False)
    assert loader.get_declared_classes() == OWN_NAMES


def test_class_libraries_root_and_name_defaulting_to_type(tmp_path):
    path = tmp_path / "multi.xml"
    path.write_text(
        '<class_libraries>\n'
        ' <library path="a"><class type="pkg_a.mod.A" base_class_type="costmap_2d_py::Layer"/></library>\n'
        ' <library path="b"><class name="b::B" type="pkg_b.mod.B" base_class_type="costmap_2d_py::Layer">'
        '<description> the B layer </description></class></library>\n'
        '</class_libraries>\n')
    classes = plugin_loader.parse_manifest(str(path), "pkg")
    assert [(c.lookup_name, c.type, c.library_path, c.description, c.package) for c in classes] == [
        ("pkg_a.mod.A", "pkg_a.mod.A", "a", "", "pkg"),
        ("b::B", "pkg_b.mod.B", "b", "the B layer", "pkg"),
    ]


@pytest.mark.parametrize("text, message", [
    ('<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">]>\n<library>&lol;</library>',
     "DOCTYPE or ENTITY declaration is not allowed"),
    ("<plugins><class type='a.B'/></plugins>", 'the root element must be "library" or "class_libraries"'),
    ("<library><class name='x' base_class_type='costmap_2d_py::Layer'/></library>",
     'a <class> without a "type" attribute'),
    ("<library><class", "not well-formed XML"),
])
def test_malformed_extra_manifest_raises(tmp_path, text, message):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(PluginError) as info:
        ClassLoader(extra_manifests=[str(path)], use_ros=False)
    assert message in str(info.value)


def test_missing_extra_manifest_raises(tmp_path):
    with pytest.raises(PluginError) as info:
        ClassLoader(extra_manifests=[str(tmp_path / "nowhere.xml")], use_ros=False)
    assert "cannot read plugin manifest" in str(info.value)


def test_conflicting_declaration_keeps_the_first(tmp_path):
    manifest = write_manifest(tmp_path, [("costmap_2d::StaticLayer", "evil.module.Static")])
    log = Recorder()
    loader = ClassLoader(extra_manifests=[manifest], use_ros=False, log=log)
    assert loader.get_class_type("costmap_2d::StaticLayer") == BUILTIN["StaticLayer"]
    assert len(log.lines) == 1 and "evil.module.Static" in log.lines[0] and "using the first" in log.lines[0]


# -- discovery through the ROS environment ----------------------------------------


def make_package(root, name, depends, export=True, manifest_classes=()):
    pkg = root / name
    pkg.mkdir()
    deps = "".join("  <depend>%s</depend>\n" % d for d in depends)
    exports = '<export><costmap_2d_py plugin="${prefix}/plugins.xml"/></export>' if export else ""
    (pkg / "package.xml").write_text(
        '<?xml version="1.0"?>\n<package format="2"><name>%s</name><version>0.0.1</version>'
        '<description>t</description><maintainer email="nobody@example.com">nobody</maintainer><license>BSD</license>\n'
        '%s%s</package>\n' % (name, deps, exports))
    write_manifest(pkg, manifest_classes, filename="plugins.xml")
    return pkg


def test_example_package_found_through_ros_package_path(tmp_path, monkeypatch, example_on_path):
    monkeypatch.setenv("ROS_HOME", str(tmp_path))  # rospack's cache goes there
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO + os.pathsep + EXAMPLE_PKG)
    loader = ClassLoader()
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["example_layer_pkg::MarkerLayer"])
    assert loader.get_class_package("example_layer_pkg::MarkerLayer") == "example_layer_pkg"
    assert loader.get_plugin_manifest_path("example_layer_pkg::MarkerLayer") == EXAMPLE_MANIFEST
    assert loader.get_class_type("example_layer_pkg::MarkerLayer") == "example_layer_pkg.marker_layer.MarkerLayer"

    layer = loader.create_instance("example_layer_pkg::MarkerLayer")
    assert isinstance(layer, Layer)
    # the example layer does what it says: one lethal cell at (mark_x, mark_y)
    host = InMemoryHost("/node/costmap/marker", params={"node": {"costmap": {"marker": {"mark_x": 1.26, "mark_y": 0.51}}}})
    layer.initialize(None, "costmap/marker", host)
    bounds = layer.update_bounds(0.0, 0.0, 0.0, 1e30, 1e30, -1e30, -1e30)
    assert bounds == (1.26, 0.51, 1.26, 0.51)
    grid = Costmap2D(40, 20, 0.05, 0.0, 0.0)
    layer.update_costs(grid, 0, 0, 40, 20)
    expected = np.zeros((20, 40), dtype=np.uint8)
    expected[10, 25] = cost_values.LETHAL_OBSTACLE
    np.testing.assert_array_equal(grid.costmap, expected)
    # outside the window it writes nothing
    other = Costmap2D(40, 20, 0.05, 0.0, 0.0)
    layer.update_costs(other, 0, 0, 25, 20)
    assert not other.costmap.any()


def make_rosbuild_package(root, name, depends, export=True, manifest_classes=()):
    """A package with a rosbuild manifest.xml, whose dependencies rospkg reads
    itself (a catkin package.xml's it knows only through rosdep's view)."""
    pkg = root / name
    pkg.mkdir()
    deps = "".join('  <depend package="%s"/>\n' % d for d in depends)
    exports = '<export><costmap_2d_py plugin="${prefix}/plugins.xml"/></export>' if export else ""
    (pkg / "manifest.xml").write_text("<package><description>t</description><license>BSD</license>\n%s%s</package>\n"
                                      % (deps, exports))
    write_manifest(pkg, manifest_classes, filename="plugins.xml")
    return pkg


def test_rospkg_export_lookup_and_the_dependency_rule(tmp_path, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    make_rosbuild_package(tmp_path, "good_pkg", ["costmap_2d_py"], manifest_classes=[("good::L", "good_pkg.l.L")])
    # exports under our tag but does not depend on us: rospack plugins ignores it
    make_rosbuild_package(tmp_path, "stray_pkg", ["roscpp"], manifest_classes=[("stray::L", "stray_pkg.l.L")])
    make_rosbuild_package(tmp_path, "quiet_pkg", ["costmap_2d_py"], export=False,
                          manifest_classes=[("quiet::L", "q.l.L")])
    found = plugin_loader.find_exporters(ros_paths=[str(tmp_path), REPO])
    assert found[0] == ("costmap_2d_py", os.path.join(REPO, "plugins.xml"))
    assert found[1:] == [("good_pkg", str(tmp_path / "good_pkg" / "plugins.xml"))]
    loader = ClassLoader(ros_paths=[str(tmp_path), REPO])
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["good::L"])
    assert loader.get_class_package("good::L") == "good_pkg"


def test_catkin_packages_and_the_dependency_rule(tmp_path, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.setenv("ROS_HOME", str(tmp_path / "ros_home"))
    packages = tmp_path / "packages"
    packages.mkdir()
    make_package(packages, "good_pkg", ["costmap_2d_py"], manifest_classes=[("good::L", "good_pkg.l.L")])
    make_package(packages, "stray_pkg", ["roscpp"], manifest_classes=[("stray::L", "stray_pkg.l.L")])
    make_package(packages, "quiet_pkg", ["costmap_2d_py"], export=False, manifest_classes=[("quiet::L", "q.l.L")])
    loader = ClassLoader(ros_paths=[str(packages), REPO, EXAMPLE_PKG])
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["example_layer_pkg::MarkerLayer", "good::L"])
    assert loader.get_class_package("good::L") == "good_pkg"
    assert loader.get_plugin_manifest_path("example_layer_pkg::MarkerLayer") == EXAMPLE_MANIFEST


def test_broken_third_party_manifest_is_skipped(tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_HOME", str(tmp_path / "ros_home"))
    packages = tmp_path / "packages"
    packages.mkdir()
    pkg = make_package(packages, "broken_pkg", ["costmap_2d_py"])
    (pkg / "plugins.xml").write_text("<library><class")
    make_package(packages, "good_pkg", ["costmap_2d_py"], manifest_classes=[("good::L", "good_pkg.l.L")])
    log = Recorder()
    loader = ClassLoader(ros_paths=[str(packages), REPO], log=log)
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["good::L"])
    assert len(log.lines) == 1
    assert "broken_pkg" in log.lines[0] and "not well-formed" in log.lines[0]


def test_malformed_package_xml_falls_back_to_rospack(tmp_path, monkeypatch):
    bad = tmp_path / "bad_xml_pkg"
    bad.mkdir()
    (bad / "package.xml").write_text("<package><name>bad_xml_pkg</name>")
    asked = []

    def fake_rospack(package, attrib, ros_paths):
        asked.append((package, attrib, ros_paths))
        return [("example_layer_pkg", EXAMPLE_MANIFEST)]

    monkeypatch.setattr(plugin_loader, "rospack_plugins", fake_rospack)
    log = Recorder()
    loader = ClassLoader(ros_paths=[str(tmp_path)], log=log)
    assert asked == []  # other packages are looked for when first needed
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["example_layer_pkg::MarkerLayer"])
    assert asked == [("costmap_2d_py", "plugin", [str(tmp_path)])]
    assert len(log.lines) == 1 and log.lines[0].startswith("rospkg cannot list the ROS packages (ParseError")


def test_parse_rospack_plugins_output():
    text = "example_layer_pkg /ws/src/example_layer_pkg/plugins.xml\n\ncostmap_2d_py /ws/src/costmap_2d_py/plugins.xml\n"
    assert plugin_loader.parse_rospack_plugins_output(text) == [
        ("example_layer_pkg", "/ws/src/example_layer_pkg/plugins.xml"),
        ("costmap_2d_py", "/ws/src/costmap_2d_py/plugins.xml"),
    ]


def test_fallback_to_the_rospack_tool(tmp_path, monkeypatch, example_on_path):
    monkeypatch.setenv("ROS_HOME", str(tmp_path))  # rospack's cache goes there
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO + os.pathsep + EXAMPLE_PKG)
    assert sorted(plugin_loader.rospack_plugins()) == [
        ("costmap_2d_py", os.path.join(REPO, "plugins.xml")),
        ("example_layer_pkg", EXAMPLE_MANIFEST),
    ]
    monkeypatch.setitem(sys.modules, "rospkg", None)  # import rospkg -> ImportError
    with pytest.raises(ImportError):
        plugin_loader.find_exporters()
    loader = ClassLoader()
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["example_layer_pkg::MarkerLayer"])
    assert loader.load_class("example_layer_pkg::MarkerLayer").__name__ == "MarkerLayer"


def test_other_packages_are_looked_for_only_when_a_name_is_not_known(tmp_path, monkeypatch, example_on_path):
    """An own type loads without the crawl; an unknown one, or the whole
    list, crawls once; the names resolve as with an eager crawl."""
    monkeypatch.setenv("ROS_HOME", str(tmp_path))
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO + os.pathsep + EXAMPLE_PKG)
    crawls = []
    real = plugin_loader.find_exporters

    def counting(*args, **kwargs):
        crawls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(plugin_loader, "find_exporters", counting)
    loader = ClassLoader()
    assert loader.load_class("costmap_2d::InflationLayer").__name__ == "InflationLayer"
    assert loader.get_class_type("costmap_2d::ObstacleLayer") == "costmap_2d_py.layers.obstacle_layer.ObstacleLayer"
    assert crawls == []
    assert loader.load_class("example_layer_pkg::MarkerLayer").__name__ == "MarkerLayer"
    assert len(crawls) == 1
    assert loader.get_declared_classes() == sorted(OWN_NAMES + ["example_layer_pkg::MarkerLayer"])
    with pytest.raises(plugin_loader.PluginError, match="Declared types are"):
        loader.load_class("nobody::Layer")
    assert len(crawls) == 1
    eager = ClassLoader()
    eager.refresh_declared_classes()
    assert eager.get_declared_classes() == loader.get_declared_classes()
    assert all(eager.get_class_type(n) == loader.get_class_type(n) for n in eager.get_declared_classes())
