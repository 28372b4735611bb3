#      0 ------- 1
#      |         |
#      |         |
#      |         |
#      3 ------- 2
zed_msgs/Keypoint2Di[4] corners
