# Detected objects of one camera frame (same fields as zed_msgs/ObjectsStamped, the ZED ROS 2
# wrapper's ~/obj_det/objects topic). header.frame_id is the frame of every position below.

# Standard Header
std_msgs/Header header

# The detected objects
vistamp_msgs/Object[] objects
