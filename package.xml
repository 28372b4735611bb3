<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vistamp_ros</name>
  <version>0.1.0</version>
  <description>Sampling-based visibility task planning (VI-tree, VisIK, FOV-PRM, FOV-RRT) for a UR5 with a flashlight.</description>
  <maintainer email="dev@vistamp.invalid">vistamp developers</maintainer>
  <license>BSD-3-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>vistamp_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <!-- the ZED wrapper's detections (perception_node's default message_type): no rosdep key, built from source
       (stereolabs/zed-ros2-interfaces 5.x); msg_defs/zed_msgs holds the subset used here -->
  <exec_depend>zed_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>coal</exec_depend>
  <!-- the UR5 URDF and meshes (robot/urdf.py finds them through the ament index or the wheel's share) -->
  <exec_depend>example-robot-data</exec_depend>
  <!-- pip keys of rosdep; requirements/runtime.txt pins the same packages for a pip install -->
  <exec_depend>python3-trimesh-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-pytransform3d-pip</exec_depend>
  <exec_depend>python3-toppra-pip</exec_depend>
  <!-- the benchmark's OMPL peer (vistamp-bench) -->
  <exec_depend>ompl</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- references the tests compare against: pinocchio's kinematics, trimesh's triangle ray engine (rtree) -->
  <test_depend>pinocchio</test_depend>
  <test_depend>python3-rtree</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
