<?xml version="1.0"?>
<package format="2">
  <name>as_mil</name>
  <version>0.1.0</version>
  <description>
    Model-in-the-loop experiments on top of the DevKit's vehicle model (as_sim): the
    calibration of the plant's parameters from recorded bags (calibrate), by replaying the
    commands the engine driver received through the model and fitting its motor speeds and
    currents to the recorded engine data.
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>as_core</exec_depend>
  <exec_depend>node_kit</exec_depend>
  <exec_depend>as_sim</exec_depend>
  <exec_depend>devkit_analysis</exec_depend>
</package>
