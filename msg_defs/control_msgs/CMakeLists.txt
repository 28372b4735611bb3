cmake_minimum_required(VERSION 3.16)
project(control_msgs)

# ROS 2's control_msgs (ros-controls/control_msgs tag 5.8.0, the Jazzy release): only the FollowJointTrajectory
# action and the two messages it uses (JointTolerance, JointComponentTolerance) are built, their definitions
# upstream's, unchanged, so the types (and their hashes) are the ones a real ros2_control joint_trajectory_controller
# serves. Built only for the PyPI-wheels venv, where no control_msgs wheel exists
# (`pip install --no-build-isolation ./msg_defs/control_msgs`, see pyproject.toml); a full ROS 2 install has the
# whole control_msgs already, and COLCON_IGNORE keeps colcon from building (and overlaying) this subset.

include(${CMAKE_CURRENT_LIST_DIR}/../cmake/ros_wheels.cmake)
vistamp_wheels_prefix()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointComponentTolerance.msg"
  "msg/JointTolerance.msg"
  "action/FollowJointTrajectory.action"
  DEPENDENCIES action_msgs builtin_interfaces std_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

vistamp_wheels_fix_targets()
