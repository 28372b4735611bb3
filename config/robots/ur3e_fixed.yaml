# UR3e on the cell's platform (the mount of ur5_fixed), with a flashlight offset and tilted on tool0.
# Units: metres, radians, seconds. Loaded by vistamp_ros.robot.load_robot("ur3e_fixed").
name: ur3e_fixed

arm:
  # ur_description 2.4.5's UR3e as xacro expands it (config/robots/ur_description/README.md).
  urdf: ur_description/urdf/ur3e.urdf
  root_link: base_link
  tip_link: tool0
  collision_links: [base_link_inertia, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link,
                    wrist_3_link]
  joint_limits: ur_description/config/ur3e/joint_limits.yaml   # 180 deg/s, wrist 3 360 deg/s; elbow +-pi
  # The UR3e's wrist 3 turns without limit (a continuous joint in its URDF): planned within two turns each way, like
  # the other joints (the C-space metric has no wrap-around).
  position_limits:
    wrist_3_joint: [-6.283185307179586, 6.283185307179586]
  acceleration_limit: 3.14
  stow_pose: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]

base:
  type: fixed
  mount: {xyz: [-0.3, 0.0, 0.75], rpy: [0.0, 0.0, 0.0]}

flashlight:
  radius: 0.025
  length: 0.12
  link: tool0
  # 2 cm to the side of the flange axis, tilted 0.25 rad about tool0's x.
  mount: {xyz: [0.0, 0.02, 0.005], rpy: [0.25, 0.0, 0.0]}
  fov: {aperture_deg: 10.0, range: 3.0}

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
  excluded_pairs:  # shown not to meet: test_collision_model.py::test_excluded_pairs_never_meet
    - [wrist_1_link, wrist_3_link]
    - [base_link_inertia, upper_arm_link]   # meet only with the arm swung down through the mount plane
  spheres:
    base_link_inertia: 3
    shoulder_link: 4
    upper_arm_link: 8
    forearm_link: 8
    wrist_1_link: 3
    wrist_2_link: 3
    wrist_3_link: 2
    flashlight: 3
