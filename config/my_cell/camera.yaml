# "My cell", step 3 of 4: the ZED's extrinsic (its left camera frame in the planning frame), published with
#   vistamp-static-tf --config config/my_cell/camera.yaml
# Measure yours (hand-eye calibration); this one looks down at the table from above the bench.
transforms:
  - parent: world
    child: zed_left_camera_frame
    xyz: [-0.2, 0.0, 1.8]
    rpy: [0.0, 0.8, 0.0]
