<?xml version="1.0"?>
<package format="2">
  <name>as_sim</name>
  <version>0.1.0</version>
  <description>
    The ActiveShuttle DevKit stand-in: the vehicle model of the paper's §2 (casters with
    bore friction and stiction, driven wheels with traction and torque limits, PI engine
    driver, normal forces) in C, as a library and as DevKitPlant.fmu, the engine-data
    simulator node and the manual-mode input node. The experiments on top of it (MiL
    runs, the tuning study, the calibration) are as_mil's.
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>as_core</build_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <build_depend>geometry_msgs</build_depend>
  <!-- fmu/generate.py imports as_sim.params, which reads parameters through node_kit.params -->
  <build_depend>node_kit</build_depend>
  <!-- add_fmu() for DevKitPlant.fmu -->
  <build_depend>fmi_adapter</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>node_kit</exec_depend>
  <exec_depend>as_core</exec_depend>
</package>
