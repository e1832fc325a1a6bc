<?xml version="1.0"?>
<package format="2">
  <name>fmi_adapter</name>
  <version>0.1.0</version>
  <description>
    Runs any FMI 2.0 or 3.0 FMU (co-simulation, or model exchange integrated with CVode)
    as a ROS node or inside one: the FMIAdapter library over fmpy and the fmi_adapter_node.
    Also the small C SDK (add_fmu) with which this workspace builds its FMUs.
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>node_kit</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <test_depend>rostest</test_depend>
</package>
