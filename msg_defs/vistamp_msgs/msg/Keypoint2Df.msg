# A 2D image keypoint in float pixels (same fields as zed_msgs/Keypoint2Df).
float32[2] kp
