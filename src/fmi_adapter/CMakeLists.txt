cmake_minimum_required(VERSION 3.10)
project(fmi_adapter C)

find_package(catkin REQUIRED)
catkin_python_setup()
# add_fmu() for this package and for every package that depends on it.
catkin_package(CFG_EXTRAS fmu_build.cmake)
include("${CATKIN_DEVEL_PREFIX}/share/${PROJECT_NAME}/cmake/fmu_build.cmake")

# Example FMUs built from this package's own C sources: the C++ adapter's
# TransportDelay, a DampedPendulum, a Selector (an Enumeration input, a
# model that fails on purpose) and Terminating (a model that asks to end the
# simulation), in FMI 2.0 and 3.0. The tests and the demo run them; they
# land in devel/share/fmi_adapter/fmus/fmi<2|3>/.
set(FMU_OUT "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_SHARE_DESTINATION}/fmus")
foreach(model transport_delay pendulum selector terminating)
  if(model STREQUAL transport_delay)
    set(name TransportDelay)
  elseif(model STREQUAL selector)
    set(name Selector)
  elseif(model STREQUAL terminating)
    set(name Terminating)
  else()
    set(name DampedPendulum)
  endif()
  foreach(version 2 3)
    add_fmu(${name}_fmi${version}
      FMI_VERSION ${version}
      MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/test_fmus/${model}"
      MODEL_DESCRIPTION "${CMAKE_CURRENT_SOURCE_DIR}/test_fmus/${model}/fmi${version}ModelDescription.xml"
      OUTPUT "${FMU_OUT}/fmi${version}/${name}.fmu")
  endforeach()
endforeach()
# The C++ adapter's own test FMU as its FMIAdapterTest.cpp knows it (x, y and
# d = 2 s, a fixed 1 ms step): the TransportDelay model in another
# configuration, for the conformance test of tests/fmi_adapter.
add_fmu(TransportDelay_cpp_conformance
  FMI_VERSION 2
  MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/test_fmus/transport_delay"
  CONFIG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/test_fmus/transport_delay_cpp"
  MODEL_DESCRIPTION "${CMAKE_CURRENT_SOURCE_DIR}/test_fmus/transport_delay_cpp/fmi2ModelDescription.xml"
  OUTPUT "${FMU_OUT}/cpp_conformance/TransportDelay.fmu")

catkin_install_python(PROGRAMS nodes/fmi_adapter_node
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# What add_fmu() needs in an install space (fmu_build.cmake finds them beside
# itself): the FMU SDK's sources and the FMI headers it compiles against.
install(DIRECTORY fmu_sdk DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY "${FMI_HEADERS_DIR}/" DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/fmi_headers
  FILES_MATCHING PATTERN "fmi2*.h" PATTERN "fmi3*.h")
install(DIRECTORY "${FMU_OUT}/" DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/fmus)
