# Shared by the interface packages under msg_defs/ (include()d from their CMakeLists.txt): what building them
# against the ROS 2 Jazzy PyPI wheels needs. Both parts do nothing on a normal ROS 2 install (colcon).
#
# vistamp_wheels_prefix(): before find_package(ament_cmake) -- under scikit-build-core (pip), point CMake and
#   ament at the venv that holds the wheels.
# vistamp_wheels_fix_targets(): after rosidl_generate_interfaces()/ament_package() -- re-point wheel targets whose
#   include directories name the machine that built the wheels.

macro(vistamp_wheels_prefix)
  if(DEFINED SKBUILD)
    # Pitfall 2 of the PyPI wheels: CMake must find the ROS packages inside the venv (sys.prefix), and the rosidl
    # typesupport lookup reads AMENT_PREFIX_PATH.
    find_package(Python3 REQUIRED COMPONENTS Interpreter)
    execute_process(
      COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix)"
      OUTPUT_VARIABLE _vw_py_prefix
      OUTPUT_STRIP_TRAILING_WHITESPACE
      RESULT_VARIABLE _vw_py_result)
    if(NOT _vw_py_result EQUAL 0)
      message(FATAL_ERROR "${PROJECT_NAME}: cannot ask ${Python3_EXECUTABLE} for sys.prefix")
    endif()
    list(APPEND CMAKE_PREFIX_PATH "${_vw_py_prefix}")
    if(NOT DEFINED ENV{AMENT_PREFIX_PATH} OR "$ENV{AMENT_PREFIX_PATH}" STREQUAL "")
      set(ENV{AMENT_PREFIX_PATH} "${_vw_py_prefix}")
    endif()
    message(STATUS "${PROJECT_NAME}: building against the ROS 2 wheels in ${_vw_py_prefix}")
  endif()
endmacro()

macro(vistamp_wheels_fix_targets)
  # Pitfall 1 of the PyPI wheels: their exported `<pkg>::<pkg>__rosidl_generator_py` targets carry the include
  # directories of the machine that built the wheels (/opt/python/cp311-cp311/...), and CMake refuses targets that
  # include non-existent paths. Only targets with such a missing path are touched (a normal ROS install has none):
  # they are re-pointed at this interpreter's Python and NumPy headers.
  get_property(_vw_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
  set(_vw_bad_targets "")
  foreach(_tgt IN LISTS _vw_imported)
    if(_tgt MATCHES "__rosidl_generator_py$")
      get_target_property(_incs ${_tgt} INTERFACE_INCLUDE_DIRECTORIES)
      if(_incs)
        foreach(_inc IN LISTS _incs)
          if(NOT _inc MATCHES "^\\$<" AND NOT EXISTS "${_inc}")
            list(APPEND _vw_bad_targets ${_tgt})
            break()
          endif()
        endforeach()
      endif()
    endif()
  endforeach()
  if(_vw_bad_targets)
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
    execute_process(
      COMMAND "${Python3_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
      OUTPUT_VARIABLE _vw_numpy_inc
      OUTPUT_STRIP_TRAILING_WHITESPACE
      RESULT_VARIABLE _vw_np_result)
    if(NOT _vw_np_result EQUAL 0)
      message(FATAL_ERROR "${PROJECT_NAME}: cannot import numpy with ${Python3_EXECUTABLE}")
    endif()
    foreach(_tgt IN LISTS _vw_bad_targets)
      set_target_properties(${_tgt} PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${_vw_numpy_inc}")
    endforeach()
    list(LENGTH _vw_bad_targets _n)
    message(STATUS "${PROJECT_NAME}: re-pointed include directories of ${_n} rosidl_generator_py targets "
                   "(wheel build paths) at ${Python3_INCLUDE_DIRS};${_vw_numpy_inc}")
  endif()
endmacro()
