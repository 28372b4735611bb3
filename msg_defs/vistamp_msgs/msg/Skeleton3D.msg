# 3D skeleton joints (same fields as zed_msgs/Skeleton3D).
vistamp_msgs/Keypoint3D[70] keypoints
