# The camera's extrinsic for vistamp-static-tf (what static_transform_publisher takes): the pose of the ZED's left
# camera frame in the planning frame. An example for ur5_cell (a camera above and behind the arm, looking down at
# the table), not a calibration: measure yours (e.g. with a hand-eye calibration) and put it here.
#   vistamp-static-tf --config config/cell_camera.yaml
transforms:
  - parent: world
    child: zed_left_camera_frame
    xyz: [-0.6, 0.0, 1.9]
    rpy: [0.0, 0.7, 0.0]   # radians, ROS roll/pitch/yaw (fixed axes x, y, z): pitched down 40 deg towards +x
