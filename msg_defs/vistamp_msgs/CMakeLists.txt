cmake_minimum_required(VERSION 3.16)
project(vistamp_msgs)

# Two ways to build this package:
#  * a normal ROS 2 Jazzy install: `colcon build` (nothing special happens below), and
#  * `pip install --no-build-isolation ./msg_defs/vistamp_msgs` into a venv that holds the ROS 2 Jazzy PyPI
#    wheels (scikit-build-core defines SKBUILD). See pyproject.toml.

if(DEFINED SKBUILD)
  # Pitfall 2 of the PyPI wheels: CMake must find the ROS packages inside the venv (sys.prefix), and the rosidl
  # typesupport lookup reads AMENT_PREFIX_PATH.
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix)"
    OUTPUT_VARIABLE _vistamp_py_prefix
    OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _vistamp_py_result)
  if(NOT _vistamp_py_result EQUAL 0)
    message(FATAL_ERROR "vistamp_msgs: cannot ask ${Python3_EXECUTABLE} for sys.prefix")
  endif()
  list(APPEND CMAKE_PREFIX_PATH "${_vistamp_py_prefix}")
  if(NOT DEFINED ENV{AMENT_PREFIX_PATH} OR "$ENV{AMENT_PREFIX_PATH}" STREQUAL "")
    set(ENV{AMENT_PREFIX_PATH} "${_vistamp_py_prefix}")
  endif()
  message(STATUS "vistamp_msgs: building against the ROS 2 wheels in ${_vistamp_py_prefix}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TargetSphere.msg"
  "msg/Keypoint2Di.msg"
  "msg/Keypoint2Df.msg"
  "msg/Keypoint3D.msg"
  "msg/BoundingBox2Di.msg"
  "msg/BoundingBox2Df.msg"
  "msg/BoundingBox3D.msg"
  "msg/Skeleton2D.msg"
  "msg/Skeleton3D.msg"
  "msg/Object.msg"
  "msg/ObjectsStamped.msg"
  "srv/PlanToIlluminate.srv"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

# Pitfall 1 of the PyPI wheels: their exported `<pkg>::<pkg>__rosidl_generator_py` targets carry the include
# directories of the machine that built the wheels (/opt/python/cp311-cp311/...), and CMake refuses targets that
# include non-existent paths. Only targets with such a missing path are touched (a normal ROS install has none):
# they are re-pointed at this interpreter's Python and NumPy headers.
get_property(_vistamp_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
set(_vistamp_bad_targets "")
foreach(_tgt IN LISTS _vistamp_imported)
  if(_tgt MATCHES "__rosidl_generator_py$")
    get_target_property(_incs ${_tgt} INTERFACE_INCLUDE_DIRECTORIES)
    if(_incs)
      foreach(_inc IN LISTS _incs)
        if(NOT _inc MATCHES "^\\$<" AND NOT EXISTS "${_inc}")
          list(APPEND _vistamp_bad_targets ${_tgt})
          break()
        endif()
      endforeach()
    endif()
  endif()
endforeach()
if(_vistamp_bad_targets)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
    OUTPUT_VARIABLE _vistamp_numpy_inc
    OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _vistamp_np_result)
  if(NOT _vistamp_np_result EQUAL 0)
    message(FATAL_ERROR "vistamp_msgs: cannot import numpy with ${Python3_EXECUTABLE}")
  endif()
  foreach(_tgt IN LISTS _vistamp_bad_targets)
    set_target_properties(${_tgt} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${_vistamp_numpy_inc}")
  endforeach()
  list(LENGTH _vistamp_bad_targets _n)
  message(STATUS "vistamp_msgs: re-pointed include directories of ${_n} rosidl_generator_py targets "
                 "(wheel build paths) at ${Python3_INCLUDE_DIRS};${_vistamp_numpy_inc}")
endif()
