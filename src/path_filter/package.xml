<?xml version="1.0"?>
<package format="2">
  <name>path_filter</name>
  <version>0.1.0</version>
  <description>
    The ActiveShuttle Path Filter (Schroeder, Lenord, Lange 2019, §3): an FMI 2.0
    co-simulation FMU built from C, its Python reference, and path_filter_node, which
    feeds /velDes through the FMU (with the FMI-Adapter) and publishes /velDesFil.
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>as_core</build_depend>
  <build_depend>fmi_adapter</build_depend>
  <build_depend>dynamic_reconfigure</build_depend>
  <exec_depend>fmi_adapter</exec_depend>
  <exec_depend>as_core</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>node_kit</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>dynamic_reconfigure</exec_depend>
</package>
