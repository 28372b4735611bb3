cmake_minimum_required(VERSION 3.16)
project(vistamp_msgs)

# Two ways to build this package:
#  * a normal ROS 2 Jazzy install: `colcon build` (nothing special happens below), and
#  * `pip install --no-build-isolation ./msg_defs/vistamp_msgs` into a venv that holds the ROS 2 Jazzy PyPI
#    wheels (scikit-build-core defines SKBUILD). See pyproject.toml.

include(${CMAKE_CURRENT_LIST_DIR}/../cmake/ros_wheels.cmake)
vistamp_wheels_prefix()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TargetSphere.msg"
  "msg/CollisionObject.msg"
  "srv/PlanToIlluminate.srv"
  "srv/ApplyCollisionObjects.srv"
  "srv/GetCollisionObjects.srv"
  "action/Illuminate.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs trajectory_msgs shape_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

vistamp_wheels_fix_targets()
