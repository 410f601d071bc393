"""Plugin loader: pluginlib's ClassLoader for Python costmap layers (base class costmap_2d_py::Layer).

Where the classes come from, as with pluginlib:
  * every package that exports `<costmap_2d_py plugin="${prefix}/plugins.xml"/>`
    and is the base package itself or depends on it directly (what
    `rospack plugins --attrib=plugin costmap_2d_py` lists), found through
    rospkg's export lookup (the packages that depend on this one, and their
    manifests' exports), or by running rospack when rospkg cannot;
  * this package's own plugins.xml, found next to the sources or in the
    install share directory, so the built-in layers load with no ROS
    environment at all;
  * manifests given by hand: `ClassLoader(extra_manifests=[path, ...])`.

A manifest is pluginlib's class_loader format: a <library> (or several in a
<class_libraries>) of <class name="lookup::Name" type="python.module.Class"
base_class_type="costmap_2d_py::Layer">. Only classes declared there can be
loaded: a lookup name is resolved to its declared `type`, that one module is
imported and the class must derive from costmap_2d_py.layer.Layer. Nothing is
ever imported from a free-form parameter string.

Other packages are looked for when first needed, not when the loader is
made: a type declared in this package's own manifest (or a hand-given one)
loads without the crawl, which reads every package.xml on the ROS path
(0.1-0.15 s of a node's start-up). The crawl runs the first time a name is
not known yet, or the whole list is asked for (get_declared_classes, an
unknown type's error); its result is the same either way, since this
package's own declarations are read first and the first declaration of a
name wins.
"""

import importlib
import logging
import os
import re
import subprocess
import xml.etree.ElementTree as ElementTree

BASE_PACKAGE = "costmap_2d_py"
BASE_CLASS = "costmap_2d_py::Layer"

# A manifest is a few kB; anything far larger is not one.
_MAX_MANIFEST_BYTES = 1 << 20
_PYTHON_TYPE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)+$")
_HERE = os.path.dirname(os.path.abspath(__file__))

_logger = logging.getLogger(__name__)


class PluginError(Exception):
    """A plugin that cannot be found, loaded or created (pluginlib's
    LibraryLoadException / CreateClassException)."""


class ClassDescription:
    """One <class> of a manifest."""

    __slots__ = ("lookup_name", "type", "base_class_type", "package", "manifest_path", "library_path",
                 "description")

    def __init__(self, lookup_name, type_, base_class_type, package, manifest_path, library_path="",
                 description=""):
        self.lookup_name = lookup_name
        self.type = type_
        self.base_class_type = base_class_type
        self.package = package
        self.manifest_path = manifest_path
        self.library_path = library_path
        self.description = description

    def __repr__(self):
        return "ClassDescription(%r -> %r from %s)" % (self.lookup_name, self.type, self.manifest_path)


# --------------------------------------------------------------------------
# Manifests


def _read_xml(path):
    """Parse an XML file that must not carry a DTD (no entities, no external
    references: a manifest never needs them). Returns the root element."""
    with open(path, "rb") as handle:
        raw = handle.read(_MAX_MANIFEST_BYTES + 1)
    if len(raw) > _MAX_MANIFEST_BYTES:
        raise PluginError("%s: larger than %d bytes, not a plugin manifest" % (path, _MAX_MANIFEST_BYTES))
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        raise PluginError("%s: a DOCTYPE or ENTITY declaration is not allowed in a plugin manifest" % path)
    try:
        return ElementTree.fromstring(raw)
    except ElementTree.ParseError as exc:
        raise PluginError("%s: not well-formed XML: %s" % (path, exc)) from None


def parse_manifest(path, package=None, base_class=BASE_CLASS):
    """The classes of base `base_class` declared in the manifest at `path`,
    as [ClassDescription]; classes of other base classes are left out, as
    pluginlib does. Raises PluginError for an unreadable or malformed file."""
    try:
        root = _read_xml(path)
    except OSError as exc:
        raise PluginError("cannot read plugin manifest %s: %s" % (path, exc)) from None
    if root.tag == "class_libraries":
        libraries = root.findall("library")
    elif root.tag == "library":
        libraries = [root]
    else:
        raise PluginError('%s: the root element must be "library" or "class_libraries", not "%s"'
                          % (path, root.tag))
    classes = []
    for library in libraries:
        for element in library.findall("class"):
            type_ = element.get("type")
            if not type_:
                raise PluginError('%s: a <class> without a "type" attribute' % path)
            if element.get("base_class_type") != base_class:
                continue
            description = element.findtext("description", default="").strip()
            classes.append(ClassDescription(element.get("name") or type_, type_, base_class,
                                            package or "", os.path.abspath(path),
                                            library.get("path", ""), description))
    return classes


def _is_base_package_manifest(package_xml):
    try:
        root = _read_xml(package_xml)
    except (OSError, PluginError):
        return False
    return root.tag == "package" and (root.findtext("name") or "").strip() == BASE_PACKAGE


def own_manifest_path():
    """This package's plugins.xml: at the root of the source tree this module
    was imported from, else in <prefix>/share/costmap_2d_py of the install
    space it was imported from, else where rospkg finds the package. None
    when there is none."""
    # source tree (and catkin devel space, whose modules are the sources):
    # <repo>/src/costmap_2d_py/ros/plugin_loader.py
    repo = os.path.dirname(os.path.dirname(os.path.dirname(_HERE)))
    candidate = os.path.join(repo, "plugins.xml")
    if os.path.isfile(candidate) and _is_base_package_manifest(os.path.join(repo, "package.xml")):
        return candidate
    # install space: <prefix>/lib/python3/dist-packages/costmap_2d_py/ros
    directory = _HERE
    for _ in range(6):
        directory = os.path.dirname(directory)
        candidate = os.path.join(directory, "share", BASE_PACKAGE, "plugins.xml")
        if os.path.isfile(candidate):
            return candidate
    try:
        import rospkg

        candidate = os.path.join(rospkg.RosPack().get_path(BASE_PACKAGE), "plugins.xml")
        if os.path.isfile(candidate):
            return candidate
    except Exception:  # rospkg missing or package unknown: no manifest from there
        pass
    return None


# --------------------------------------------------------------------------
# Exporters


def find_exporters(package=BASE_PACKAGE, attrib="plugin", ros_paths=None, warn=None):
    """[(package name, attribute value)] for every package that exports
    <`package` `attrib`=...> and is `package` or depends on it directly,
    with ${prefix} replaced by the exporting package's directory: what
    `rospack plugins --attrib=<attrib> <package>` lists, through rospkg's own
    lookup (RosPack.get_depends_on, then each manifest's get_export).

    rospkg knows a catkin package's dependencies only through rosdep's view
    (without `rosdep init` / `rosdep update` it sees none, and says so on
    stderr); ClassLoader then asks the rospack tool.

    ros_paths: where rospkg looks for packages (default: ROS_PACKAGE_PATH
    and the ROS root). warn(text) hears of packages whose manifest cannot be
    read (they are skipped). Raises ImportError when rospkg is not importable.
    """
    warn = warn if warn is not None else _logger.warning
    import rospkg

    rospack = rospkg.RosPack(ros_paths=ros_paths) if ros_paths is not None else rospkg.RosPack()
    names = sorted(rospack.get_depends_on(package, implicit=False))
    if package in rospack.list():
        names.insert(0, package)
    found = []
    for name in names:
        try:
            values = rospack.get_manifest(name).get_export(package, attrib)
        except Exception as exc:  # one broken package must not hide the others
            warn("skipping package %s while looking for %s plugins: %s" % (name, package, exc))
            continue
        found.extend((name, value) for value in values)
    return found


def parse_rospack_plugins_output(text):
    """`rospack plugins` output ("<package> <value>" a line) -> [(package, value)]."""
    out = []
    for line in text.splitlines():
        parts = line.strip().split(None, 1)
        if len(parts) == 2:
            out.append((parts[0], parts[1]))
    return out


def rospack_plugins(package=BASE_PACKAGE, attrib="plugin", ros_paths=None, timeout_s=30.0):
    """Run `rospack plugins --attrib=<attrib> <package>` (over `ros_paths`
    as ROS_PACKAGE_PATH when given): [(package, value)]; raises PluginError
    when rospack is missing or fails."""
    env = None
    if ros_paths is not None:
        env = dict(os.environ, ROS_PACKAGE_PATH=os.pathsep.join(ros_paths))
    try:
        result = subprocess.run(["rospack", "plugins", "--attrib=%s" % attrib, package],
                                capture_output=True, text=True, timeout=timeout_s, check=False, env=env)
    except (OSError, subprocess.SubprocessError) as exc:
        raise PluginError("cannot run rospack: %s" % exc) from None
    if result.returncode != 0:
        raise PluginError("rospack plugins --attrib=%s %s failed: %s"
                          % (attrib, package, result.stderr.strip()))
    return parse_rospack_plugins_output(result.stdout)


# --------------------------------------------------------------------------
# The loader


class ClassLoader:
    """pluginlib's ClassLoader<costmap_2d_py::Layer>, with snake_case names.

    extra_manifests: plugins.xml paths to read as well (offline use, tests).
    ros_paths: directories to look for exporting packages in (default: the
        ROS environment's); use_ros=False looks nowhere, leaving this
        package's own manifest and the extra ones.
    """

    def __init__(self, package=BASE_PACKAGE, base_class=BASE_CLASS, extra_manifests=(), ros_paths=None,
                 use_ros=True, log=None):
        self.package = package
        self.base_class = base_class
        self.extra_manifests = [os.fspath(p) for p in extra_manifests]
        self.ros_paths = list(ros_paths) if ros_paths is not None else None
        self.use_ros = use_ros
        self._log = log
        self._classes = {}
        self._loaded = {}
        self.manifests = []
        self._discovered = False
        self._read_manifests(discover=False)

    def _warn(self, text):
        if self._log is not None:
            self._log.warn(text)
        else:
            _logger.warning(text)

    # -- discovery ---------------------------------------------------------
    def _discovered_manifests(self):
        if not self.use_ros:
            return []
        found = []
        try:
            found = find_exporters(self.package, "plugin", self.ros_paths, self._warn)
            if any(name != self.package for name, _ in found):
                return found
            # no dependent package: there is none, or rospkg has no dependency view (no rosdep)
        except ImportError:
            pass
        except Exception as exc:  # rospkg stops at the first malformed package.xml
            self._warn("rospkg cannot list the ROS packages (%s: %s); asking rospack"
                       % (type(exc).__name__, exc))
        try:
            return rospack_plugins(self.package, "plugin", self.ros_paths)
        except PluginError as exc:
            self._warn("no %s plugins from other packages: %s" % (self.package, exc))
            return found

    def refresh_declared_classes(self):
        """Read every manifest again, other packages' included (pluginlib's
        refreshDeclaredClasses)."""
        self._read_manifests(discover=True)

    def _discover(self):
        """Look for other packages' manifests, once (see the module's notes)."""
        if not self._discovered:
            self.refresh_declared_classes()

    def _read_manifests(self, discover):
        sources = []
        own = own_manifest_path() if self.package == BASE_PACKAGE else None
        if own is not None:
            sources.append((BASE_PACKAGE, own, False))
        if discover:
            sources.extend((pkg, path, False) for pkg, path in self._discovered_manifests())
        sources.extend((None, path, True) for path in self.extra_manifests)

        classes, seen, manifests = {}, set(), []
        for pkg, path, explicit in sources:
            key = os.path.realpath(path)
            if key in seen:
                continue
            seen.add(key)
            try:
                declared = parse_manifest(path, pkg, self.base_class)
            except PluginError as exc:
                if explicit:
                    raise
                # as pluginlib: a broken third-party manifest is reported and skipped
                self._warn("skipping plugin manifest of package %s: %s" % (pkg, exc))
                continue
            manifests.append(os.path.abspath(path))
            for desc in declared:
                known = classes.get(desc.lookup_name)
                if known is None:
                    classes[desc.lookup_name] = desc
                elif known.type != desc.type:
                    self._warn("plugin %s is declared as %s in %s and as %s in %s; using the first"
                               % (desc.lookup_name, known.type, known.manifest_path, desc.type,
                                  desc.manifest_path))
        self._classes = classes
        self.manifests = manifests
        self._loaded = {}
        self._discovered = discover or not self.use_ros

    # -- what is declared ----------------------------------------------------
    def get_declared_classes(self):
        """Every lookup name known, sorted."""
        self._discover()
        return sorted(self._classes)

    def _description(self, lookup_name):
        desc = self._classes.get(lookup_name)
        if desc is None and not self._discovered:
            self._discover()
            desc = self._classes.get(lookup_name)
        if desc is None:
            raise PluginError(
                "According to the loaded plugin descriptions the class %s with base class type %s does not "
                "exist. Declared types are %s"
                % (lookup_name, self.base_class, "".join(" " + name for name in self.get_declared_classes()))
            )
        return desc

    def get_class_description(self, lookup_name):
        return self._description(lookup_name).description

    def get_class_type(self, lookup_name):
        """The declared Python type, "module.Class"."""
        return self._description(lookup_name).type

    def get_class_package(self, lookup_name):
        return self._description(lookup_name).package

    def get_plugin_manifest_path(self, lookup_name):
        return self._description(lookup_name).manifest_path

    # -- loading -------------------------------------------------------------
    def load_class(self, lookup_name):
        """The class declared as `lookup_name`; PluginError when it is not
        declared, cannot be imported or does not derive from Layer."""
        cls = self._loaded.get(lookup_name)
        if cls is not None:
            return cls
        desc = self._description(lookup_name)
        from ..layer import Layer

        if not _PYTHON_TYPE.match(desc.type):
            raise PluginError('plugin %s (%s): type "%s" is not a Python "module.Class" path'
                              % (lookup_name, desc.manifest_path, desc.type))
        module_name, _, class_name = desc.type.rpartition(".")
        try:
            module = importlib.import_module(module_name)
        except Exception as exc:
            raise PluginError("Failed to load plugin %s: cannot import module %s (declared in %s): %s: %s"
                              % (lookup_name, module_name, desc.manifest_path, type(exc).__name__, exc)) from exc
        cls = getattr(module, class_name, None)
        if cls is None:
            raise PluginError("Failed to load plugin %s: module %s has no %s (declared in %s)"
                              % (lookup_name, module_name, class_name, desc.manifest_path))
        if not (isinstance(cls, type) and issubclass(cls, Layer)):
            raise PluginError("Failed to load plugin %s: %s (declared in %s) is not a subclass of "
                              "costmap_2d_py.layer.Layer" % (lookup_name, desc.type, desc.manifest_path))
        self._loaded[lookup_name] = cls
        return cls

    def create_instance(self, lookup_name):
        """A new instance of the class declared as `lookup_name` (not yet initialized)."""
        cls = self.load_class(lookup_name)
        try:
            return cls()
        except Exception as exc:
            raise PluginError("Failed to create plugin %s (%s): %s: %s"
                              % (lookup_name, self.get_class_type(lookup_name), type(exc).__name__, exc)) from exc
