cmake_minimum_required(VERSION 3.10)
project(as_sim C)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs as_core)
catkin_python_setup()
add_message_files(FILES EngineData.msg CasterTruth.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

# The vehicle model's time step, loaded by as_sim.plant through ctypes, and
# the MiL loop of as_sim.mil that runs it with the Path Filter FMU in C.
add_library(as_plant SHARED csrc/plant.c csrc/mil_loop.c)
target_compile_options(as_plant PRIVATE -std=c99 -O2 -Wall -Wextra)
# as_core/caster_kinematics.h, the kinematics the Path Filter FMU uses too
# (included as "caster_kinematics.h", as in the FMU's flat sources/ folder)
find_path(AS_SIM_CASTER_KINEMATICS_DIR caster_kinematics.h PATHS ${as_core_INCLUDE_DIRS} PATH_SUFFIXES as_core NO_DEFAULT_PATH)
target_include_directories(as_plant PRIVATE "${AS_SIM_CASTER_KINEMATICS_DIR}")
target_link_libraries(as_plant m)
set_target_properties(as_plant PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_LIB_DESTINATION}")

# `as_sim_mil` and `as_sim_study` on PATH in the devel space (rosrun as_sim mil
# and rosrun as_sim study are the same programs)
foreach(relay "as_sim_mil;as_sim.cli;The MiL runner" "as_sim_study;as_sim.study_cli;The tuning study")
  list(GET relay 0 RELAY_NAME)
  list(GET relay 1 RELAY_MODULE)
  list(GET relay 2 RELAY_WHAT)
  configure_file(cmake_relay.in "${CATKIN_DEVEL_PREFIX}/bin/${RELAY_NAME}" @ONLY
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
    WORLD_READ WORLD_EXECUTE)
  install(PROGRAMS "${CATKIN_DEVEL_PREFIX}/bin/${RELAY_NAME}"
    DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
endforeach()

catkin_install_python(PROGRAMS nodes/mil nodes/fig12 nodes/study nodes/engine_sim_node
  nodes/manual_input_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS as_plant LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
