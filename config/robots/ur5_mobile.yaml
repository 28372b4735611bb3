# UR5 on a holonomic planar base: the paper's 9-DOF robot (prismatic x, prismatic y, revolute yaw + 6 UR5 joints).
# Units: metres, radians, seconds. Loaded by vistamp_ros.robot.load_robot("ur5_mobile").
name: ur5_mobile

arm:
  # Universal Robots UR5 from the example-robot-data wheel (BSD-3): kinematic chain + watertight collision STLs.
  # package:// resolves through the ament index, else the wheel's cmeel.prefix/share/<package> tree.
  urdf: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
  root_link: base_link   # arm base frame ("armbase" in the IK API); ur-analytic-ik's frame `base` is this rotated pi about z
  tip_link: tool0        # flange frame; the flashlight is attached here
  collision_links: [base_link, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link, wrist_3_link]
  # Position limits narrowed from the URDF's (a widening is rejected). The elbow is limited to [-pi, pi] as in the
  # official UR ROS 2 description (Universal_Robots_ROS2_Description, config/ur5/joint_limits.yaml) - beyond that
  # the forearm would pass through the upper arm. This URDF already says +-pi for the elbow; the entry keeps the
  # narrowing explicit should the URDF change. The other five joints keep the URDF's +-2 pi.
  position_limits:
    elbow_joint: [-3.141592653589793, 3.141592653589793]
  # Velocity (180 deg/s on every joint; this URDF says 3.15 and 3.2) and position limits from ur_description's
  # config/ur5/joint_limits.yaml (Universal_Robots_ROS2_Description, vendored unchanged). UR publishes no
  # acceleration limit (that file has has_acceleration_limits: false); 180 deg/s^2 (3.14 rad/s^2) is the usual
  # time-parameterisation value.
  joint_limits: ur_description/config/ur5/joint_limits.yaml
  acceleration_limit: 3.14
  # Travel / retract pose of the roadmap planners: upper arm and forearm vertical, wrists at 0 (the flashlight
  # 1.3 m up, 0.31 m to the side of the mount). Base motions are sampled with it and goals and starts retract to
  # it (planning/retract.py). Zero wrists and pan let a start of any winding unwind into it (both 2 pi copies of
  # 0 are within +-2 pi; RobotModel.winding_offset): with the folded pose (wrist_2 = pi/2) 8 of 20 benchmark
  # starts could not retract, with this one all but one retract by a straight or staged chain.
  stow_pose: [0.0, -1.5708, 0.0, 0.0, 0.0, 0.0]

base:
  type: planar           # world -> prismatic base_x (world x) -> prismatic base_y (world y) -> revolute base_yaw (z)
  # x/y limits: the scene's workspace is not known here; +-5 m is the paper's workspace box. The collision checker
  # intersects these with the scene bounds. Yaw is limited to [-pi, pi] with no wrap-around: distances and
  # interpolation treat yaw as a plain interval, so a turn from 3.1 to -3.1 goes the long way (6.2 rad).
  joints:
    base_x: {lower: -5.0, upper: 5.0, velocity: 1.0, acceleration: 1.0}
    base_y: {lower: -5.0, upper: 5.0, velocity: 1.0, acceleration: 1.0}
    base_yaw: {lower: -3.141592653589793, upper: 3.141592653589793, velocity: 1.0, acceleration: 1.0}
  # The base body: a box resting on the floor, centred on the base frame: x, y in [-0.3, 0.3], z in [0, 0.4].
  box: {size: [0.6, 0.6, 0.4]}
  # Pose of the arm's root_link (base_link) in the base frame: on the top centre of the box.
  mount: {xyz: [0.0, 0.0, 0.4], rpy: [0.0, 0.0, 0.0]}

flashlight:
  # A cylinder along tool0's +z, back face on the flange: z in [0, length]. The beam apex is the centre of the front
  # face, (0, 0, length) in tool0, and the beam points along tool0 +z.
  radius: 0.025
  length: 0.12
  # Default beam: full aperture 30 deg (half-angle 15 deg), range 3 m (paper, Sec. V).
  fov: {aperture_deg: 30.0, range: 3.0}

# C-space metric d(q0, q1) = sqrt(sum_i (w_i (q1_i - q0_i))^2). Paper's reference weights: base translation 9,
# arm joint i (1..6) 9 - i; we give base_yaw 9 as well (it swings the whole arm like a translation). The listed
# raw weights are multiplied by `scale` = 1/9 so that the largest is 1: a weighted step of 0.01 moves the base at
# most 1 cm, and the same arm joint has the same weight on the fixed robot.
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
  # Conservative sphere covers (see vistamp_ros/robot/sphere_cover.py): spheres per link, margin added to every
  # radius. The base box is covered by a grid of circumscribed cell spheres (cells per axis).
  sphere_margin: 0.001
  excluded_pairs:  # shown not to meet: test_collision_model.py (see collision_model.self_collision_pairs)
    - [base_box, shoulder_link]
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
  base_box_cells: [3, 3, 2]
