# A 2D image keypoint in integer pixels (same fields as zed_msgs/Keypoint2Di).
uint32[2] kp
