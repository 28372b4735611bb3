<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- Upstream's package.xml of control_msgs 5.8.0 (Jazzy), trimmed to what is built here: only the
       FollowJointTrajectory action and its messages JointTolerance and JointComponentTolerance (a subset of
       control_msgs), so geometry_msgs, sensor_msgs and the lint test depends are dropped. -->
  <name>control_msgs</name>
  <version>5.8.0</version>
  <description>
    Subset of control_msgs 5.8.0 (ROS 2 Jazzy): the FollowJointTrajectory action and the JointTolerance and
    JointComponentTolerance messages, built for a venv of the ROS 2 PyPI wheels.
  </description>
  <maintainer email="dev@vistamp.invalid">vistamp developers</maintainer>

  <license>BSD-3-Clause</license>

  <url type="website">https://control.ros.org</url>
  <url type="repository">https://github.com/ros-controls/control_msgs</url>
  <author email="sglaser@willowgarage.com">Stuart Glaser</author>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
