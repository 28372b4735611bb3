# UR5 on a fixed mount: the paper's physical cell experiment (6 DOF). Units: metres, radians, seconds.
# Loaded by vistamp_ros.robot.load_robot("ur5_fixed").
name: ur5_fixed

arm:
  # Universal Robots UR5 from the example-robot-data wheel (BSD-3): kinematic chain + watertight collision STLs.
  urdf: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
  root_link: base_link   # arm base frame ("armbase" in the IK API); ur-analytic-ik's frame `base` is this rotated pi about z
  tip_link: tool0
  collision_links: [base_link, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link, wrist_3_link]
  # Elbow limited to [-pi, pi] as in the official UR ROS 2 description (see ur5_mobile.yaml); others keep +-2 pi.
  position_limits:
    elbow_joint: [-3.141592653589793, 3.141592653589793]
  # Velocity (180 deg/s) and position limits from ur_description's config/ur5/joint_limits.yaml (vendored,
  # unchanged); it has no acceleration limits (has_acceleration_limits: false), so acceleration_limit applies.
  joint_limits: ur_description/config/ur5/joint_limits.yaml
  acceleration_limit: 3.14   # rad/s^2 (180 deg/s^2; UR publishes none)
  # Retract pose: UR home (upper arm up, forearm level, wrist down). Goals retract to it (planning/context.py).
  stow_pose: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]

base:
  type: fixed
  # World pose of the arm's root_link: the cell's stationary platform (ur5_cell.yaml, box `platform`) puts the
  # mount 0.75 m above the floor, level with the table top, 0.3 m behind the world origin. The paper's arm stood on
  # its (stationary) mobile base beside the table. A floor-level mount cannot light the 10 deg cell targets: with
  # it only 3 of 20 benchmark pairs have any state that sees >= 77 % of the ball, against 18 of 20 with this mount
  # (10,000 candidate apex positions per pair; see docs/results/README.md). The base_link mesh reaches 3 mm below
  # its frame.
  mount: {xyz: [-0.3, 0.0, 0.75], rpy: [0.0, 0.0, 0.0]}

flashlight:
  radius: 0.025
  length: 0.12
  # The paper's physical cell used a narrower beam: full aperture 10 deg, range 3 m.
  fov: {aperture_deg: 10.0, range: 3.0}

# Same metric and weights as ur5_mobile (raw 9 - i for arm joint i, times 1/9).
joint_weights:
  scale: 0.1111111111111111
  shoulder_pan_joint: 8
  shoulder_lift_joint: 7
  elbow_joint: 6
  wrist_1_joint: 5
  wrist_2_joint: 4
  wrist_3_joint: 3

collision:
  sphere_margin: 0.001
  excluded_pairs:  # shown not to meet: test_collision_model.py (see collision_model.self_collision_pairs)
    - [wrist_1_link, wrist_3_link]
    - [wrist_1_link, flashlight]
    - [wrist_2_link, flashlight]
    - [base_link, upper_arm_link]   # meet only with the arm swung down through the mount plane
  spheres:
    base_link: 3
    shoulder_link: 4
    upper_arm_link: 10
    forearm_link: 9
    wrist_1_link: 3
    wrist_2_link: 3
    wrist_3_link: 2
    flashlight: 3
