<!-- Layers this package provides, in pluginlib's class_loader manifest format.
     "type" is the Python module path and class; the costmap_2d:: (and, for
     Nav2's layers, nav2_costmap_2d::; for the range sensor layer,
     range_sensor_layer::) names are aliases so that unchanged
     YAML files load these classes. -->
<class_libraries>
  <library path="costmap_2d_py">
    <class name="costmap_2d_py::StaticLayer"
           type="costmap_2d_py.layers.static_layer.StaticLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Copies a nav_msgs/OccupancyGrid map (and its updates) into the costmap.</description>
    </class>
    <class name="costmap_2d_py::ObstacleLayer"
           type="costmap_2d_py.layers.obstacle_layer.ObstacleLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Marks obstacles seen by laser scans and point clouds and clears free space by 2D raytracing.</description>
    </class>
    <class name="costmap_2d_py::VoxelLayer"
           type="costmap_2d_py.layers.voxel_layer.VoxelLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Tracks obstacles in a 3D voxel grid, clears by 3D raytracing and projects the columns onto the costmap.</description>
    </class>
    <class name="costmap_2d_py::InflationLayer"
           type="costmap_2d_py.layers.inflation_layer.InflationLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Spreads decaying cost around lethal cells out to the inflation radius.</description>
    </class>
    <class name="costmap_2d_py::RangeSensorLayer"
           type="costmap_2d_py.layers.range_sensor_layer.RangeSensorLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Updates occupancy probabilities in the cone of sonar and IR sensor_msgs/Range readings.</description>
    </class>

    <class name="costmap_2d::StaticLayer"
           type="costmap_2d_py.layers.static_layer.StaticLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::StaticLayer under the C++ costmap_2d name.</description>
    </class>
    <class name="costmap_2d::ObstacleLayer"
           type="costmap_2d_py.layers.obstacle_layer.ObstacleLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::ObstacleLayer under the C++ costmap_2d name.</description>
    </class>
    <class name="costmap_2d::VoxelLayer"
           type="costmap_2d_py.layers.voxel_layer.VoxelLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::VoxelLayer under the C++ costmap_2d name.</description>
    </class>
    <class name="costmap_2d::InflationLayer"
           type="costmap_2d_py.layers.inflation_layer.InflationLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::InflationLayer under the C++ costmap_2d name.</description>
    </class>
    <class name="range_sensor_layer::RangeSensorLayer"
           type="costmap_2d_py.layers.range_sensor_layer.RangeSensorLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::RangeSensorLayer under the C++ range_sensor_layer name.</description>
    </class>

    <class name="costmap_2d_py::DenoiseLayer"
           type="costmap_2d_py.layers.denoise_layer.DenoiseLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Removes groups of obstacle cells smaller than minimal_group_size from the master grid (Nav2's DenoiseLayer).</description>
    </class>
    <class name="costmap_2d_py::KeepoutFilter"
           type="costmap_2d_py.filters.keepout_filter.KeepoutFilter"
           base_class_type="costmap_2d_py::Layer">
      <description>Writes the occupied cells of a filter mask into the master grid (Nav2's KeepoutFilter).</description>
    </class>
    <class name="costmap_2d_py::SpeedFilter"
           type="costmap_2d_py.filters.speed_filter.SpeedFilter"
           base_class_type="costmap_2d_py::Layer">
      <description>Publishes the speed limit of the filter mask cell under the robot (Nav2's SpeedFilter).</description>
    </class>

    <class name="nav2_costmap_2d::DenoiseLayer"
           type="costmap_2d_py.layers.denoise_layer.DenoiseLayer"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::DenoiseLayer under the Nav2 name.</description>
    </class>
    <class name="nav2_costmap_2d::KeepoutFilter"
           type="costmap_2d_py.filters.keepout_filter.KeepoutFilter"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::KeepoutFilter under the Nav2 name.</description>
    </class>
    <class name="nav2_costmap_2d::SpeedFilter"
           type="costmap_2d_py.filters.speed_filter.SpeedFilter"
           base_class_type="costmap_2d_py::Layer">
      <description>Alias of costmap_2d_py::SpeedFilter under the Nav2 name.</description>
    </class>
  </library>
</class_libraries>
