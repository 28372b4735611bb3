"""rosbag2 tools without rosbag2: generate, replay and record bags with the pure-Python `rosbags` library."""
