# planner_node parameters for the paper's simulated double room: a UR5 on a holonomic base (9 joints).
#   ros2 run vistamp_ros planner_node --ros-args --params-file config/planner_double_room.yaml
#   .venv/bin/planner_node --ros-args --params-file config/planner_double_room.yaml
# Start states: base_x, base_y, base_yaw (m, m, rad in the planning frame) + the six UR joints. When
# /joint_states carries only the arm, the base is the last one seen there, else the scene's start state.
planner_node:
  ros__parameters:
    scene: double_room
    robot: ur5_mobile
    planning_frame: world
    fov_aperture_deg: 0.0        # 0 = the robot's default beam (30 deg full aperture)
    fov_range: 0.0               # 0 = the robot's default range (3 m)
    default_planner: fov_prm
    default_alpha: 0.75
    default_time_limit: 12.0
    max_time_limit: 600.0
    joint_states_topic: /joint_states
    driver_topic: /scaled_joint_trajectory_controller/joint_trajectory
    driver_joint_prefix: ""
    full_plan_topic: /vistamp/planned_trajectory
    marker_topic: /vistamp/markers
    scene_marker_topic: /vistamp/scene_markers
    collision_object_topic: /collision_object   # MoveIt's; perception_node publishes detected objects there
    collision_object_type: vistamp_msgs/msg/CollisionObject   # or moveit_msgs/msg/CollisionObject
    cache_dir: ""                # "" = $ROS_HOME/vistamp/double_room-ur5_mobile (ROS_HOME defaults to ~/.ros)
    autosave_period: 300.0
    velocity_scale: 0.5
    acceleration_scale: 0.5
    prebuild: true               # build (or load) the VI-tree at start; requests wait for it
    base_fallback: last_or_scene_start
