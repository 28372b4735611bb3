# A ball the flashlight cone has to see: {x : |x - center| <= radius}.
# header.frame_id names the frame of `center` (the planner works in its world frame and
# answers FRAME_MISMATCH for any other frame).

std_msgs/Header header

# Centre of the ball [m].
geometry_msgs/Point center

# Radius of the ball [m], must be > 0 and finite.
float64 radius
