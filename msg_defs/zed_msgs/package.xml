<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- Upstream's package.xml of zed_msgs 5.3.0 (stereolabs/zed-ros2-interfaces), trimmed to what is built here:
       ObjectsStamped and the messages it uses, so geometry_msgs, shape_msgs and the lint test depends are dropped. -->
  <name>zed_msgs</name>
  <version>5.3.0</version>
  <description>
    Subset of zed_msgs 5.3.0: ObjectsStamped (the ZED ROS 2 wrapper's object detection topic) and the messages it
    is made of, built for a venv of the ROS 2 PyPI wheels.
  </description>
  <maintainer email="dev@vistamp.invalid">vistamp developers</maintainer>
  <license>Apache License 2.0</license>
  <url type="website">https://www.stereolabs.com/</url>
  <url type="repository">https://github.com/stereolabs/zed-ros2-interfaces</url>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
