"""Shared core of the DevKit stack: kinematics and command profiles (no ROS)."""
