<?xml version="1.0"?>
<package format="2">
  <name>devkit_analysis</name>
  <version>0.1.0</version>
  <description>
    Analysis of DevKit bags (real or simulated) with rosbags, no ROS needed: motor
    currents with and without the Path Filter, per profile segment, as tables and as the
    paper's Fig. 12 and Fig. 13 plots (analyze_bags).
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>as_core</exec_depend>
  <exec_depend>node_kit</exec_depend>
  <exec_depend>as_sim</exec_depend>
</package>
