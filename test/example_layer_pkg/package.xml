<?xml version="1.0"?>
<!-- A third-party costmap layer written in Python, registered the way any
     package registers costmap_2d_py plugins: a plugins.xml exported under
     the costmap_2d_py tag. Used by the plugin loader's tests. -->
<package format="3">
  <name>example_layer_pkg</name>
  <version>0.1.0</version>
  <description>An example costmap_2d_py layer plugin: marks one fixed cell lethal.</description>
  <maintainer email="maintainers@users.noreply.github.com">costmap_2d_py maintainers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>costmap_2d_py</depend>

  <export>
    <costmap_2d_py plugin="${prefix}/plugins.xml"/>
  </export>
</package>
