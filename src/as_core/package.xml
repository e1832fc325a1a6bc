<?xml version="1.0"?>
<package format="2">
  <name>as_core</name>
  <version>0.1.0</version>
  <description>
    What the Path Filter and the DevKit simulator share, in plain Python: the
    kinematics of the driven wheels and the swivel casters (design note §2),
    the named command profiles (S_FIELD, S_TURN, S_REV, S_BF), and what a motion
    segment is and when a caster flips (motion), which the MiL runner and the
    bag analysis both judge by.
  </description>
  <maintainer email="devkit@example.com">ActiveShuttle DevKit maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
</package>
