#      0 ------- 1
#      |         |
#      |         |
#      |         |
#      3 ------- 2
zed_msgs/Keypoint2Df[4] corners
