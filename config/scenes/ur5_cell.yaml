# The paper's physical cell (Sec. V-B): a fixed UR5 beside a table carrying a three-tiered shelf built of
# nested open boxes. World z = 0 is the floor.
#
# * the arm stands on a stationary platform (the paper's arm sat on its mobile base, kept still): its mount
#   (ur5_fixed.yaml) is at (-0.3, 0, 0.75), level with the table top; the platform box stops 8 cm below the
#   mount plane, because the fast checker's sphere cover of base_link reaches 7 cm below it (the real mesh only
#   3 mm; the 8 cm stand for the adapter plate).
# * the table is in front of it (+x), its near edge 0.65 m from the arm's base axis.
# * table: x in [0.35, 1.15], y in [-0.6, 0.6], 4 cm top plate with its top at z = 0.75, 5 cm square legs.
# * shelf on the far half of the table (x in [0.75, 1.15]): three open-front (-x), bottomless boxes of 2 cm
#   boards nested inside each other, all standing on the table top: inner 0.3 m high, middle 0.6 m, outer 0.9 m.
#   Tiers: table top inside the inner box (z 0.75), inner box's top (1.05), middle box's top (1.35).
# * target regions: where object centres go (0.15 m slabs above each surface, 1 cm in from the boards).
name: ur5_cell
description: Fixed UR5 on a platform beside a table with a three-tiered nested-box shelf (paper's physical experiment).
workspace: {lo: [-1.0, -1.5, 0.0], hi: [2.0, 1.5, 2.5]}
default_robot: ur5_fixed

boxes:
  - {name: platform, lo: [-0.6, -0.3, 0.0], hi: [0.0, 0.3, 0.67]}
  - {name: table_top, lo: [0.35, -0.6, 0.71], hi: [1.15, 0.6, 0.75]}
  - {name: table_leg_1, lo: [0.37, -0.58, 0.0], hi: [0.42, -0.53, 0.71]}
  - {name: table_leg_2, lo: [0.37, 0.53, 0.0], hi: [0.42, 0.58, 0.71]}
  - {name: table_leg_3, lo: [1.08, -0.58, 0.0], hi: [1.13, -0.53, 0.71]}
  - {name: table_leg_4, lo: [1.08, 0.53, 0.0], hi: [1.13, 0.58, 0.71]}

open_boxes:
  # each: back (+x), two sides (+-y) and a top (+z) plate; open front (-x) and bottom (-z)
  - {name: shelf_outer, lo: [0.75, -0.5, 0.75], hi: [1.15, 0.5, 1.65], thickness: 0.02, open: ["-x", "-z"]}
  - {name: shelf_middle, lo: [0.75, -0.48, 0.75], hi: [1.13, 0.48, 1.35], thickness: 0.02, open: ["-x", "-z"]}
  - {name: shelf_inner, lo: [0.75, -0.46, 0.75], hi: [1.11, 0.46, 1.05], thickness: 0.02, open: ["-x", "-z"]}

target_regions:
  - {name: table, group: table, lo: [0.36, -0.59, 0.75], hi: [0.74, 0.59, 0.9]}
  - {name: shelf_1, group: shelf_1, lo: [0.76, -0.43, 0.75], hi: [1.08, 0.43, 0.9]}    # inside the inner box
  - {name: shelf_2, group: shelf_2, lo: [0.76, -0.45, 1.05], hi: [1.10, 0.45, 1.2]}    # on the inner box
  - {name: shelf_3, group: shelf_3, lo: [0.76, -0.47, 1.35], hi: [1.12, 0.47, 1.5]}    # on the middle box

start_states:
  # UR home (upper arm up, forearm level towards the table, wrist down): relative to the mount the links stay
  # within x in [-0.08, 0.53], |y| <= 0.21, z in [-0.02, 0.58], i.e. x <= 0.23 here, short of the table's 0.35.
  - {name: home, robot: ur5_fixed, q: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]}
