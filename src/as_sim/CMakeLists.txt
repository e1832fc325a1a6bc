cmake_minimum_required(VERSION 3.10)
project(as_sim C)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs as_core
  fmi_adapter)
catkin_python_setup()
add_message_files(FILES EngineData.msg CasterTruth.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

# The vehicle model's time step and its run (noise, start state), loaded by
# as_sim.plant through ctypes, and the MiL loop that runs it with a filter FMU
# handed over to C (Plant.run_commands; as_mil.mil hands it the Path Filter);
# DevKitPlant.fmu below compiles the first two files.
add_library(as_plant SHARED csrc/plant.c csrc/plant_run.c csrc/mil_loop.c)
target_compile_options(as_plant PRIVATE -std=c99 -O2 -Wall -Wextra)
# as_core/caster_kinematics.h, the kinematics the Path Filter FMU uses too
# (included as "caster_kinematics.h", as in the FMU's flat sources/ folder)
find_path(AS_SIM_CASTER_KINEMATICS_DIR caster_kinematics.h PATHS ${as_core_INCLUDE_DIRS} PATH_SUFFIXES as_core NO_DEFAULT_PATH)
target_include_directories(as_plant PRIVATE "${AS_SIM_CASTER_KINEMATICS_DIR}")
target_link_libraries(as_plant m)
set_target_properties(as_plant PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_LIB_DESTINATION}")

# DevKitPlant.fmu: the same two C files as libas_plant, with fmu/model.c, whose
# variables generate.py makes from as_sim.params.PlantParams (a new plant
# parameter appears in the FMU by itself). Generated at configure time, which
# `make build` runs every time; the files are rewritten only when they change.
set(PLANT_FMU_GEN "${CMAKE_CURRENT_BINARY_DIR}/devkit_plant_fmu")
set(_plant_pythonpath "${CMAKE_CURRENT_SOURCE_DIR}/src")
if(fmi_adapter_SOURCE_DIR)
  set(_plant_pythonpath "${_plant_pythonpath}:${fmi_adapter_SOURCE_DIR}/src")
endif()
if(node_kit_SOURCE_DIR)  # as_sim.params reads its parameters through node_kit.params
  set(_plant_pythonpath "${_plant_pythonpath}:${node_kit_SOURCE_DIR}/src")
endif()
if(DEFINED ENV{PYTHONPATH})
  set(_plant_pythonpath "${_plant_pythonpath}:$ENV{PYTHONPATH}")
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${_plant_pythonpath}"
          ${PYTHON_EXECUTABLE} "${CMAKE_CURRENT_SOURCE_DIR}/fmu/generate.py" "${PLANT_FMU_GEN}"
  RESULT_VARIABLE _plant_gen_result ERROR_VARIABLE _plant_gen_error)
if(NOT _plant_gen_result EQUAL 0)
  message(FATAL_ERROR "as_sim: fmu/generate.py failed: ${_plant_gen_error}")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/fmu/generate.py" "${CMAKE_CURRENT_SOURCE_DIR}/src/as_sim/params.py"
  "${CMAKE_CURRENT_SOURCE_DIR}/src/as_sim/plant.py"
  "${CMAKE_CURRENT_SOURCE_DIR}/src/as_sim/engine_sim.py")
set(PLANT_FMU_SOURCES
  "${CMAKE_CURRENT_SOURCE_DIR}/csrc/plant.c" "${CMAKE_CURRENT_SOURCE_DIR}/csrc/plant_run.c"
  "${CMAKE_CURRENT_SOURCE_DIR}/csrc/plant.h" "${CMAKE_CURRENT_SOURCE_DIR}/csrc/plant_run.h"
  "${AS_SIM_CASTER_KINEMATICS_DIR}/caster_kinematics.h"
  "${PLANT_FMU_GEN}/devkit_plant_parameters.h")
set(AS_SIM_SHARE "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}")
foreach(version 2 3)
  if(version EQUAL 2)
    set(_out "${AS_SIM_SHARE}/DevKitPlant.fmu")
  else()
    set(_out "${AS_SIM_SHARE}/fmi3/DevKitPlant.fmu")
  endif()
  add_fmu(DevKitPlant_fmi${version}
    FMI_VERSION ${version}
    MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fmu"
    CONFIG_DIR "${PLANT_FMU_GEN}"
    MODEL_DESCRIPTION "${PLANT_FMU_GEN}/fmi${version}ModelDescription.xml"
    OUTPUT "${_out}"
    SOURCES ${PLANT_FMU_SOURCES})
  target_include_directories(DevKitPlant_fmi${version} PRIVATE
    "${CMAKE_CURRENT_SOURCE_DIR}/csrc" "${AS_SIM_CASTER_KINEMATICS_DIR}")
endforeach()

catkin_install_python(PROGRAMS nodes/engine_sim_node nodes/manual_input_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS as_plant LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES "${AS_SIM_SHARE}/DevKitPlant.fmu" DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES "${AS_SIM_SHARE}/fmi3/DevKitPlant.fmu"
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/fmi3)
