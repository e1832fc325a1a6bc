<?xml version="1.0"?>
<package format="2">
  <name>as_mil</name>
  <version>0.1.0</version>
  <description>
    Model-in-the-loop experiments on top of the DevKit's vehicle model (as_sim): offline
    MiL runs of the model with the Path Filter (mil), the paper's Fig. 12 from the model
    (fig12), the tuning study of the filter on local processes or a Dask cluster (study),
    the calibration of the plant's parameters from recorded bags (calibrate), and the
    DevKit in the loop as one FMU (DevKitMiL.fmu: PathFilter.fmu into DevKitPlant.fmu).
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <!-- DevKitMiL.fmu is packed from the two FMUs they build (fmu/make_container.py) -->
  <build_depend>as_sim</build_depend>
  <build_depend>path_filter</build_depend>
  <build_depend>fmi_adapter</build_depend>
  <build_depend>as_core</build_depend>
  <build_depend>node_kit</build_depend>
  <exec_depend>as_core</exec_depend>
  <exec_depend>node_kit</exec_depend>
  <exec_depend>as_sim</exec_depend>
  <exec_depend>path_filter</exec_depend>
  <exec_depend>fmi_adapter</exec_depend>
  <exec_depend>devkit_analysis</exec_depend>
</package>
