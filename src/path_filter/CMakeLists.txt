cmake_minimum_required(VERSION 3.10)
project(path_filter C)

find_package(catkin REQUIRED COMPONENTS fmi_adapter dynamic_reconfigure)
catkin_python_setup()
generate_dynamic_reconfigure_options(cfg/PathFilter.cfg)
catkin_package(CATKIN_DEPENDS fmi_adapter as_core)

# The Path Filter FMU, from fmu/ with the fmi_adapter SDK. It lands in
# devel/share/path_filter/PathFilter.fmu, where path_filter_node looks first.
add_fmu(PathFilter_fmu
  FMI_VERSION 2
  MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fmu"
  MODEL_DESCRIPTION "${CMAKE_CURRENT_SOURCE_DIR}/fmu/modelDescription.xml"
  OUTPUT "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/PathFilter.fmu")
# The reference and the FMU agree to the last bits only without contractions
# (fused multiply-add) that Python's arithmetic does not make.
target_compile_options(PathFilter_fmu PRIVATE -ffp-contract=off)
add_dependencies(PathFilter_fmu ${PROJECT_NAME}_gencfg)

catkin_install_python(PROGRAMS nodes/path_filter_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/PathFilter.fmu"
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
