# 2D bounding box in integer pixels (same fields as zed_msgs/BoundingBox2Di).
#      0 ------- 1
#      |         |
#      |         |
#      |         |
#      3 ------- 2
vistamp_msgs/Keypoint2Di[4] corners
