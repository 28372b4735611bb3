# Standard Header
std_msgs/Header header

# Array of `object_stamped` topics
zed_msgs/Object[] objects
