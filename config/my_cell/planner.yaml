# "My cell", step 4 of 4: planner_node's parameters.
#   ros2 run vistamp_ros planner_node --ros-args --params-file config/my_cell/planner.yaml
planner_node:
  ros__parameters:
    scene: config/my_cell/scene.yaml
    robot: config/my_cell/robot.yaml
    robot_description_topic: /robot_description   # the calibrated URDF robot_state_publisher publishes
    robot_description_timeout: 30.0
    planning_frame: world
    default_planner: fov_prm
    default_time_limit: 12.0
    driver_joint_prefix: ""
    velocity_scale: 0.3
    acceleration_scale: 0.3
    prebuild: true
    base_fallback: none
