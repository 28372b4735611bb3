# 2D bounding box in float pixels (same fields as zed_msgs/BoundingBox2Df).
#      0 ------- 1
#      |         |
#      |         |
#      |         |
#      3 ------- 2
vistamp_msgs/Keypoint2Df[4] corners
