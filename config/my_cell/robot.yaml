# "My cell", step 1 of 4: the robot. A UR5e on a bench, a flashlight clamped beside its flange.
# Replace what differs in your cell; then: vistamp-check-config (config/my_cell/README.md).
name: my_cell_ur5e

arm:
  # The nominal UR5e of ur_description. Your calibrated arm: run the planner with
  # robot_description_topic: /robot_description (planner.yaml), or save that topic to a file and give it here or to
  # vistamp-check-config --urdf. Links and joints must keep ur_description's names.
  urdf: ../robots/ur_description/urdf/ur5e.urdf
  root_link: base_link
  tip_link: tool0
  collision_links: [base_link_inertia, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link,
                    wrist_3_link]
  joint_limits: ../robots/ur_description/config/ur5e/joint_limits.yaml
  acceleration_limit: 3.14   # rad/s^2; UR publishes none
  stow_pose: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]   # where goals retract to: a pose that is free in your cell

base:
  type: fixed
  # Pose of base_link in the planning frame (world): measure it (or take it from your calibration's tf tree).
  mount: {xyz: [0.0, 0.0, 0.8], rpy: [0.0, 0.0, 0.0]}

flashlight:
  radius: 0.03
  length: 0.15
  link: tool0
  # The flashlight's base in tool0: 4 cm beside the flange axis, pointing 10 deg away from tool0's z.
  mount: {xyz: [0.04, 0.0, 0.0], rpy: [0.0, 0.1745, 0.0]}
  fov: {aperture_deg: 20.0, range: 3.0}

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
  excluded_pairs:
    - [wrist_1_link, wrist_3_link]          # never meet on a UR (test_collision_model.py proves it per robot)
    - [base_link_inertia, upper_arm_link]   # meet only with the arm swung down through the bench
  spheres:
    base_link_inertia: 3
    shoulder_link: 4
    upper_arm_link: 10
    forearm_link: 9
    wrist_1_link: 3
    wrist_2_link: 3
    wrist_3_link: 2
    flashlight: 3
