"""vistamp_ros."""
