cmake_minimum_required(VERSION 3.16)
project(zed_msgs)

# Stereolabs' zed_msgs (stereolabs/zed-ros2-interfaces tag 5.3.0, commit e970087): only ObjectsStamped, the type of
# the ZED wrapper's ~/obj_det/objects topic, and the messages it is made of are built, their definitions upstream's,
# unchanged, so the types (and their hashes) are the ones a real ZED camera node publishes. Built only for the
# PyPI-wheels venv, where no zed_msgs wheel exists (`pip install --no-build-isolation ./msg_defs/zed_msgs`, see
# pyproject.toml); on a full ROS 2 install zed-ros2-interfaces is built from source and COLCON_IGNORE keeps colcon
# from building (and overlaying) this subset. Upstream's CMakeLists.txt also builds the other messages and services.

include(${CMAKE_CURRENT_LIST_DIR}/../cmake/ros_wheels.cmake)
vistamp_wheels_prefix()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BoundingBox2Df.msg"
  "msg/BoundingBox2Di.msg"
  "msg/BoundingBox3D.msg"
  "msg/Keypoint2Df.msg"
  "msg/Keypoint2Di.msg"
  "msg/Keypoint3D.msg"
  "msg/Skeleton2D.msg"
  "msg/Skeleton3D.msg"
  "msg/Object.msg"
  "msg/ObjectsStamped.msg"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

vistamp_wheels_fix_targets()
