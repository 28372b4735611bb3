# planner_node parameters for the paper's physical cell: a fixed UR5 beside a table with a nested-box shelf.
#   ros2 run vistamp_ros planner_node --ros-args --params-file config/planner_ur5_cell.yaml
# With the UR ROS 2 driver started with tf_prefix:=ur_, set driver_joint_prefix: ur_ (its /joint_states and
# joint_trajectory topic then use ur_shoulder_pan_joint, ...).
planner_node:
  ros__parameters:
    scene: ur5_cell
    robot: ur5_fixed
    planning_frame: world
    fov_aperture_deg: 0.0
    fov_range: 0.0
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
    cache_dir: ""                # "" = $ROS_HOME/vistamp/ur5_cell-ur5_fixed
    autosave_period: 300.0
    velocity_scale: 0.3          # a real arm: start slow
    acceleration_scale: 0.3
    prebuild: true
    base_fallback: none          # fixed robot: no base joints
