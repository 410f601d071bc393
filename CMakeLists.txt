# Build description of costmap_2d_py: a pure-Python catkin package with its
# messages and services, six dynamic_reconfigure configs and rostest integration tests.
cmake_minimum_required(VERSION 3.0.2)
project(costmap_2d_py)

find_package(catkin REQUIRED COMPONENTS
  dynamic_reconfigure
  geometry_msgs
  message_generation
  std_msgs
)

# Puts src/costmap_2d_py (and its subpackages, see setup.py) on the devel and
# install Python path, merged with the generated msg/ and cfg/ modules.
catkin_python_setup()

add_message_files(FILES
  Costmap.msg
  CostmapFilterInfo.msg
  CostmapMetaData.msg
  CostmapUpdate.msg
  SpeedLimit.msg
  VoxelGrid.msg
)
add_service_files(FILES
  ClearCostmapAroundRobot.srv
  ClearCostmapExceptRegion.srv
  ClearEntireCostmap.srv
  GetCosts.srv
)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

generate_dynamic_reconfigure_options(
  cfg/Costmap2D.cfg
  cfg/GenericPlugin.cfg
  cfg/InflationPlugin.cfg
  cfg/ObstaclePlugin.cfg
  cfg/RangeSensorLayer.cfg
  cfg/VoxelPlugin.cfg
)

catkin_package(
  CATKIN_DEPENDS
    dynamic_reconfigure
    geometry_msgs
    message_runtime
    std_msgs
)

# The Python executables; run_demo is a bash developer tool, not installed.
file(GLOB COSTMAP_2D_PY_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/*)
list(REMOVE_ITEM COSTMAP_2D_PY_SCRIPTS ${PROJECT_SOURCE_DIR}/scripts/run_demo)
catkin_install_python(PROGRAMS ${COSTMAP_2D_PY_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)

install(FILES plugins.xml
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
)
install(DIRECTORY launch config maps
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
  PATTERN ".gitkeep" EXCLUDE
)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB COSTMAP_2D_PY_ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}
    ${PROJECT_SOURCE_DIR}/test/integration/*.test)
  foreach(rostest_file ${COSTMAP_2D_PY_ROSTESTS})
    add_rostest(${rostest_file})
  endforeach()
endif()
