# 2D skeleton joints (same fields as zed_msgs/Skeleton2D).
vistamp_msgs/Keypoint2Df[70] keypoints
