cmake_minimum_required(VERSION 3.10)
project(as_mil)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

set(AS_MIL_SHARE "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}")

# DevKitMiL.fmu: the model-in-the-loop, PathFilter.fmu (path_filter) into
# DevKitPlant.fmu (as_sim) as config/devkit_system.ssd connects them, in
# fmpy's FMU container (FMI 3.0); and the scenarios' command profiles as its
# input files (profiles/<NAME>.csv). make_container.py imports as_mil.outputs and
# fmi_adapter's system description: the packages' sources, as in the devel space.
set(MIL_FMU "${AS_MIL_SHARE}/DevKitMiL.fmu")
set(_mil_pythonpath "${CMAKE_CURRENT_SOURCE_DIR}/src")
foreach(pkg as_sim as_core fmi_adapter node_kit path_filter)
  if(${pkg}_SOURCE_DIR)
    set(_mil_pythonpath "${_mil_pythonpath}:${${pkg}_SOURCE_DIR}/src")
  endif()
endforeach()
if(DEFINED ENV{PYTHONPATH})
  set(_mil_pythonpath "${_mil_pythonpath}:$ENV{PYTHONPATH}")
endif()
set(_mil_depends "${CMAKE_CURRENT_SOURCE_DIR}/config/devkit_system.ssd"
    "${CMAKE_CURRENT_SOURCE_DIR}/fmu/make_container.py")
foreach(fmu_target DevKitPlant_fmi2 PathFilter_fmu)
  if(TARGET ${fmu_target})
    list(APPEND _mil_depends ${fmu_target})
  endif()
endforeach()
add_custom_command(OUTPUT "${MIL_FMU}"
  COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${_mil_pythonpath}"
          ${PYTHON_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/fmu/make_container.py"
          "${CMAKE_CURRENT_SOURCE_DIR}/config/devkit_system.ssd" "${MIL_FMU}"
          --share "${CATKIN_DEVEL_PREFIX}/share" --profiles "${AS_MIL_SHARE}/profiles"
  DEPENDS ${_mil_depends}
  COMMENT "Packing ${MIL_FMU} and the profiles"
  VERBATIM)
add_custom_target(DevKitMiL_fmu ALL DEPENDS "${MIL_FMU}")

# The commands on PATH in the devel space, each the same program as its
# `rosrun as_mil <node>` (setup.py's console scripts name them alike)
foreach(relay "devkit_mil;as_mil.mil_cli;The MiL runner"
              "devkit_fig12;as_mil.fig12;The Fig. 12 of the model"
              "devkit_study;as_mil.study_cli;The tuning study"
              "devkit_calibrate;as_mil.calibrate_cli;The calibration")
  list(GET relay 0 RELAY_NAME)
  list(GET relay 1 RELAY_MODULE)
  list(GET relay 2 RELAY_WHAT)
  configure_file(cmake_relay.in "${CATKIN_DEVEL_PREFIX}/bin/${RELAY_NAME}" @ONLY
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
    WORLD_READ WORLD_EXECUTE)
  install(PROGRAMS "${CATKIN_DEVEL_PREFIX}/bin/${RELAY_NAME}"
    DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
endforeach()

catkin_install_python(PROGRAMS nodes/mil nodes/fig12 nodes/study nodes/calibrate
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES "${MIL_FMU}" DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY "${AS_MIL_SHARE}/profiles" DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
