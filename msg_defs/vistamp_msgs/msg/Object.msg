# One detected object. Field names, types and array sizes are those of zed_msgs/Object
# (stereolabs/zed-ros2-interfaces, zed_msgs 4.2.5+), so a ZED stream maps one-to-one.

# Object label
string label

# Object label ID
int16 label_id

# Object sublabel
string sublabel

# Object confidence level (1-99)
float32 confidence

# Object centroid position [m]
float32[3] position

# Position covariance (upper triangle of the 3x3 matrix: xx, xy, xz, yy, yz, zz)
float32[6] position_covariance

# Object velocity [m/s]
float32[3] velocity

# Tracking available
bool tracking_available

# Tracking state
# 0 -> OFF (object not valid)
# 1 -> OK
# 2 -> SEARCHING (occlusion occurred, trajectory is estimated)
# 3 -> TERMINATE (last searching state of the track: the track is deleted in the next frame)
int8 tracking_state

# Action state
# 0 -> IDLE
# 2 -> MOVING
int8 action_state

# 2D bounding box projected to the camera image
vistamp_msgs/BoundingBox2Di bounding_box_2d

# 3D bounding box in the header's frame
vistamp_msgs/BoundingBox3D bounding_box_3d

# 3D dimensions (width, height, length) [m]
float32[3] dimensions_3d

# Is skeleton available?
bool skeleton_available

# Skeleton format
# 0 -> POSE_18
# 1 -> POSE_34
# 2 -> POSE_38
# 3 -> POSE_70
int8 body_format

# 2D bounding box of the person's head projected to the camera image
vistamp_msgs/BoundingBox2Df head_bounding_box_2d

# 3D bounding box of the person's head
vistamp_msgs/BoundingBox3D head_bounding_box_3d

# 3D position of the centroid of the person's head [m]
float32[3] head_position

# 2D person skeleton projected to the camera image
vistamp_msgs/Skeleton2D skeleton_2d

# 3D person skeleton
vistamp_msgs/Skeleton3D skeleton_3d

# Confidence levels of each skeleton keypoint
float32[70] skeleton_keypoint_confidence
