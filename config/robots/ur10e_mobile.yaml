# UR10e on the 3-DOF planar base of ur5_mobile, with a flashlight bolted off-centre and tilted on tool0.
# Units: metres, radians, seconds. Loaded by vistamp_ros.robot.load_robot("ur10e_mobile").
name: ur10e_mobile

arm:
  # ur_description 2.4.5's UR10e as xacro expands it (config/robots/ur_description/README.md): kinematics from its
  # default_kinematics.yaml, collision STLs, joint limits. A calibrated arm: the URDF robot_state_publisher
  # publishes (docs/ROBOT.md).
  urdf: ur_description/urdf/ur10e.urdf
  root_link: base_link
  tip_link: tool0
  collision_links: [base_link_inertia, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link,
                    wrist_3_link]
  joint_limits: ur_description/config/ur10e/joint_limits.yaml   # 120 deg/s base/shoulder, 180 deg/s elbow/wrists
  acceleration_limit: 3.14   # rad/s^2 (180 deg/s^2; UR publishes none)
  stow_pose: [0.0, -1.5708, 0.0, 0.0, 0.0, 0.0]

base:
  type: planar
  joints:
    base_x: {lower: -5.0, upper: 5.0, velocity: 1.0, acceleration: 1.0}
    base_y: {lower: -5.0, upper: 5.0, velocity: 1.0, acceleration: 1.0}
    base_yaw: {lower: -3.141592653589793, upper: 3.141592653589793, velocity: 1.0, acceleration: 1.0}
  box: {size: [0.6, 0.6, 0.4]}
  mount: {xyz: [0.0, 0.0, 0.4], rpy: [0.0, 0.0, 0.0]}

flashlight:
  radius: 0.025   # a cylinder; or box: [x, y, z] (standing on its base face), or mesh: {file: ..., scale: [1, 1, 1]}
  length: 0.12
  link: tool0
  # 3 cm off the flange axis and tilted 0.3 rad (17 deg) about tool0's y: the beam is not tool0's z.
  mount: {xyz: [0.03, 0.0, 0.01], rpy: [0.0, 0.3, 0.0]}
  fov: {aperture_deg: 30.0, range: 3.0}

joint_weights:
  scale: 0.1111111111111111
  base_x: 9
  base_y: 9
  base_yaw: 9
  shoulder_pan_joint: 8
  shoulder_lift_joint: 7
  elbow_joint: 6
  wrist_1_joint: 5
  wrist_2_joint: 4
  wrist_3_joint: 3

collision:
  sphere_margin: 0.001
  excluded_pairs:  # shown not to meet: test_collision_model.py::test_excluded_pairs_never_meet
    - [base_box, shoulder_link]
    - [wrist_1_link, wrist_3_link]
    - [base_link_inertia, upper_arm_link]   # meet only with the arm swung down through the mount plane
  spheres:
    base_link_inertia: 3
    shoulder_link: 4
    upper_arm_link: 14
    forearm_link: 12
    wrist_1_link: 3
    wrist_2_link: 3
    wrist_3_link: 2
    flashlight: 3
  base_box_cells: [3, 3, 2]
