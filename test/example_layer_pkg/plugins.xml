<!-- The layers of example_layer_pkg, in pluginlib's class_loader manifest format. -->
<library path="example_layer_pkg">
  <class name="example_layer_pkg::MarkerLayer"
         type="example_layer_pkg.marker_layer.MarkerLayer"
         base_class_type="costmap_2d_py::Layer">
    <description>Marks the cell at a fixed world point (parameters mark_x, mark_y) lethal.</description>
  </class>
</library>
