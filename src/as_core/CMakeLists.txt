cmake_minimum_required(VERSION 3.10)
project(as_core)
find_package(catkin REQUIRED)
catkin_python_setup()
# include/as_core/caster_kinematics.h: the C twin of as_core.kinematics, for
# the Path Filter FMU and the vehicle model (header-only).
catkin_package(INCLUDE_DIRS include)
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
