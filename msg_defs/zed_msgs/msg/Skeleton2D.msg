# Skeleton joints
zed_msgs/Keypoint2Df[70] keypoints
