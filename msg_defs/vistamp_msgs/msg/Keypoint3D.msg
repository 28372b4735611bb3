# A 3D keypoint [m] (same fields as zed_msgs/Keypoint3D).
float32[3] kp
