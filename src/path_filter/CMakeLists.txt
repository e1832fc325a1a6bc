cmake_minimum_required(VERSION 3.10)
project(path_filter C)

find_package(catkin REQUIRED COMPONENTS fmi_adapter dynamic_reconfigure as_core)
catkin_python_setup()
generate_dynamic_reconfigure_options(cfg/PathFilter.cfg)
# The .cfg reads its names and defaults from these two: a change to either
# must regenerate it (dynamic_reconfigure knows only the .cfg itself).
add_custom_command(OUTPUT "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_INCLUDE_DESTINATION}/PathFilterConfig.h"
  APPEND DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/path_filter/parameters.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/fmu/modelDescription.xml")
catkin_package(CATKIN_DEPENDS fmi_adapter as_core)

# as_core's caster kinematics in C, shared with the plant (as_sim).
find_file(CASTER_KINEMATICS_H as_core/caster_kinematics.h PATHS ${as_core_INCLUDE_DIRS} NO_DEFAULT_PATH)
if(NOT CASTER_KINEMATICS_H)
  message(FATAL_ERROR "as_core/caster_kinematics.h is not in as_core's include dirs (${as_core_INCLUDE_DIRS})")
endif()
get_filename_component(CASTER_KINEMATICS_DIR "${CASTER_KINEMATICS_H}" DIRECTORY)

# The Path Filter FMU, from fmu/ with the fmi_adapter SDK. It lands in
# devel/share/path_filter/PathFilter.fmu, where path_filter_node looks first.
add_fmu(PathFilter_fmu
  FMI_VERSION 2
  MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fmu"
  MODEL_DESCRIPTION "${CMAKE_CURRENT_SOURCE_DIR}/fmu/modelDescription.xml"
  OUTPUT "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/PathFilter.fmu"
  # as_core's caster kinematics (shared with the plant), packed into sources/
  # with model.c so that an importer can rebuild the FMU from them alone
  SOURCES "${CASTER_KINEMATICS_H}")
target_include_directories(PathFilter_fmu PRIVATE "${CASTER_KINEMATICS_DIR}")
# The reference and the FMU agree to the last bits only without contractions
# (fused multiply-add) that Python's arithmetic does not make.
target_compile_options(PathFilter_fmu PRIVATE -ffp-contract=off)
add_dependencies(PathFilter_fmu ${PROJECT_NAME}_gencfg)

catkin_install_python(PROGRAMS nodes/path_filter_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/PathFilter.fmu"
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
