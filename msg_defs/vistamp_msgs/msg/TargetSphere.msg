# A ball the flashlight cone has to see: {x : |x - center| <= radius}.
# header.frame_id names the frame of `center`: any frame TF connects to the planner's planning frame (the ball is
# transformed into it at header.stamp).

std_msgs/Header header

# Centre of the ball [m].
geometry_msgs/Point center

# Radius of the ball [m], must be > 0 and finite.
float64 radius

# Ids of the runtime collision objects the ball was made of (perception_node names the detections it enclosed).
# They still collide with the robot but do not occlude this target. Objects containing the centre always count.
string[] object_ids
