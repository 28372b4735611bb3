# 3D bounding box [m] (same fields as zed_msgs/BoundingBox3D).
#      1 ------- 2
#     /.        /|
#    0 ------- 3 |
#    | .       | |
#    | 5.......| 6
#    |.        |/
#    4 ------- 7
vistamp_msgs/Keypoint3D[8] corners
