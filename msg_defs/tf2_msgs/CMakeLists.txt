cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

# ROS 2's tf2_msgs (geometry2 release 0.36.4, Jazzy): the interface definitions are upstream's, unchanged, so the
# types (and their hashes) are the ones a real /tf or /tf_static publisher uses. Built only for the PyPI-wheels
# venv, where no tf2_msgs wheel exists (`pip install --no-build-isolation ./msg_defs/tf2_msgs`, see pyproject.toml);
# a full ROS 2 install has tf2_msgs already, and COLCON_IGNORE keeps colcon from building (and overlaying) it.

include(${CMAKE_CURRENT_LIST_DIR}/../cmake/ros_wheels.cmake)
vistamp_wheels_prefix()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  "srv/FrameGraph.srv"
  "action/LookupTransform.action"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

vistamp_wheels_fix_targets()
