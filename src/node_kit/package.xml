<?xml version="1.0"?>
<package format="2">
  <name>node_kit</name>
  <version>0.1.0</version>
  <description>
    What every node and tool of the stack shares, on the ground floor: the
    lockstep clock of a simulated run (a barrier that lets simulated time past
    a tick only once every node of the chain has done its part of it), its
    report message, and a recorder that takes part in it. It depends on
    nothing of the DevKit.
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
</package>
