# The paper's simulated environment (Sec. V-A): two rooms inside x, y in [-2.25, 2.25] with a 2.75 m corridor
# all around them, closed by perimeter walls just inside the workspace.
#
# Rooms: walls 0.1 m thick and 2.5 m high, inner faces at x, y = +-2.15; the partition x in [-0.1, 0.1] is the
# two rooms' back-to-back walls (faces at x = -0.1 and x = +0.1).
# * windows room (x > 0): no door; three windows (sill 0.75 m, top 1.65 m) in each outer wall: 0.6 m wide in the
#   4.5 m east wall, 0.5 m wide in the 2.05 m north/south walls (three 0.6 m windows would leave 6 cm pillars).
#   Shelf boards 0.02 m thick along all four inner faces, tops at z = 0.53, 1.03, 1.53: each board runs from the
#   wall face to the far edge of its target slab (0.21 m deep: the paper's 0.2 m board plus the 1 cm its slabs
#   keep from the wall) and under the full slab length, so each of the 12 slab regions sits exactly on a board.
#   Boards on the windowed walls run across the windows *in front of* the wall face (they never enter the wall
#   boxes); boards at 1.01-1.03 and 1.51-1.53 thus cross each window opening (0.75-1.65) as window-sill shelves.
# * door room (x < 0): one door 1.0 m wide, 2.1 m high in the south wall, centred on the passage between the
#   container rows (x in [-1.74, -0.51], centre -1.125): door x in [-1.625, -0.625]. Ten open-top containers
#   (outer boxes = the paper's container regions, z in [0, 1], walls and floor 0.02 m); target regions are
#   their inner cavities.
name: double_room
description: Paper's simulated double room (windows room x > 0, door room x < 0) with a corridor all around.
workspace: {lo: [-5.0, -5.0, 0.0], hi: [5.0, 5.0, 2.5]}
default_robot: ur5_mobile

boxes:
  # perimeter walls, 5 cm thick, just inside the workspace boundary
  - {name: perimeter_e, lo: [4.95, -5.0, 0.0], hi: [5.0, 5.0, 2.5]}
  - {name: perimeter_w, lo: [-5.0, -5.0, 0.0], hi: [-4.95, 5.0, 2.5]}
  - {name: perimeter_n, lo: [-4.95, 4.95, 0.0], hi: [4.95, 5.0, 2.5]}
  - {name: perimeter_s, lo: [-4.95, -5.0, 0.0], hi: [4.95, -4.95, 2.5]}
  # solid room walls
  - {name: wall_w, lo: [-2.25, -2.25, 0.0], hi: [-2.15, 2.25, 2.5]}         # door room, west
  - {name: wall_n_door, lo: [-2.15, 2.15, 0.0], hi: [-0.1, 2.25, 2.5]}      # door room, north
  - {name: wall_mid, lo: [-0.1, -2.25, 0.0], hi: [0.1, 2.25, 2.5]}          # shared partition
  # windows-room shelf boards: <wall>_<tier>, tier 1..3 = board top at 0.53, 1.03, 1.53
  - {name: board_mid_1, lo: [0.1, -2.125, 0.51], hi: [0.31, 2.125, 0.53]}
  - {name: board_mid_2, lo: [0.1, -2.125, 1.01], hi: [0.31, 2.125, 1.03]}
  - {name: board_mid_3, lo: [0.1, -2.125, 1.51], hi: [0.31, 2.125, 1.53]}
  - {name: board_e_1, lo: [1.94, -2.125, 0.51], hi: [2.15, 2.125, 0.53]}
  - {name: board_e_2, lo: [1.94, -2.125, 1.01], hi: [2.15, 2.125, 1.03]}
  - {name: board_e_3, lo: [1.94, -2.125, 1.51], hi: [2.15, 2.125, 1.53]}
  - {name: board_n_1, lo: [0.15, 1.94, 0.51], hi: [2.15, 2.15, 0.53]}
  - {name: board_n_2, lo: [0.15, 1.94, 1.01], hi: [2.15, 2.15, 1.03]}
  - {name: board_n_3, lo: [0.15, 1.94, 1.51], hi: [2.15, 2.15, 1.53]}
  - {name: board_s_1, lo: [0.15, -2.15, 0.51], hi: [2.15, -1.94, 0.53]}
  - {name: board_s_2, lo: [0.15, -2.15, 1.01], hi: [2.15, -1.94, 1.03]}
  - {name: board_s_3, lo: [0.15, -2.15, 1.51], hi: [2.15, -1.94, 1.53]}

walls:
  # windows room outer walls: sill + lintel + 4 pillars each
  - name: wall_e
    lo: [2.15, -2.25, 0.0]
    hi: [2.25, 2.25, 2.5]
    holes:
      - {name: window_e1, span: [-1.7, -1.1], z: [0.75, 1.65]}
      - {name: window_e2, span: [-0.3, 0.3], z: [0.75, 1.65]}
      - {name: window_e3, span: [1.1, 1.7], z: [0.75, 1.65]}
  - name: wall_n_win
    lo: [0.1, 2.15, 0.0]
    hi: [2.15, 2.25, 2.5]
    holes:
      - {name: window_n1, span: [0.2, 0.7], z: [0.75, 1.65]}
      - {name: window_n2, span: [0.875, 1.375], z: [0.75, 1.65]}
      - {name: window_n3, span: [1.55, 2.05], z: [0.75, 1.65]}
  - name: wall_s_win
    lo: [0.1, -2.25, 0.0]
    hi: [2.15, -2.15, 2.5]
    holes:
      - {name: window_s1, span: [0.2, 0.7], z: [0.75, 1.65]}
      - {name: window_s2, span: [0.875, 1.375], z: [0.75, 1.65]}
      - {name: window_s3, span: [1.55, 2.05], z: [0.75, 1.65]}
  # door room south wall: two jambs + lintel
  - name: wall_s_door
    lo: [-2.15, -2.25, 0.0]
    hi: [-0.1, -2.15, 2.5]
    holes:
      - {name: door, span: [-1.625, -0.625], z: [0.0, 2.1]}

open_boxes:
  # door room containers, open top, 2 cm walls and floor (5 boxes each); e = row along the partition, w = west row;
  # 1..5 from south to north
  - {name: bin_e1, lo: [-0.51, -2.14, 0.0], hi: [-0.11, -1.56, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_e2, lo: [-0.51, -1.425, 0.0], hi: [-0.11, -0.575, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_e3, lo: [-0.51, -0.425, 0.0], hi: [-0.11, 0.425, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_e4, lo: [-0.51, 0.575, 0.0], hi: [-0.11, 1.425, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_e5, lo: [-0.51, 1.56, 0.0], hi: [-0.11, 2.14, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_w1, lo: [-2.14, -2.14, 0.0], hi: [-1.74, -1.56, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_w2, lo: [-2.14, -1.425, 0.0], hi: [-1.74, -0.575, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_w3, lo: [-2.14, -0.425, 0.0], hi: [-1.74, 0.425, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_w4, lo: [-2.14, 0.575, 0.0], hi: [-1.74, 1.425, 1.0], thickness: 0.02, open: ["+z"]}
  - {name: bin_w5, lo: [-2.14, 1.56, 0.0], hi: [-1.74, 2.14, 1.0], thickness: 0.02, open: ["+z"]}

target_regions:
  # windows room: the 0.2 m slabs above the boards (reference-implementation.md)
  - {name: shelf_mid_1, group: window, lo: [0.11, -2.125, 0.53], hi: [0.31, 2.125, 0.73]}
  - {name: shelf_mid_2, group: window, lo: [0.11, -2.125, 1.03], hi: [0.31, 2.125, 1.23]}
  - {name: shelf_mid_3, group: window, lo: [0.11, -2.125, 1.53], hi: [0.31, 2.125, 1.73]}
  - {name: shelf_e_1, group: window, lo: [1.94, -2.125, 0.53], hi: [2.14, 2.125, 0.73]}
  - {name: shelf_e_2, group: window, lo: [1.94, -2.125, 1.03], hi: [2.14, 2.125, 1.23]}
  - {name: shelf_e_3, group: window, lo: [1.94, -2.125, 1.53], hi: [2.14, 2.125, 1.73]}
  - {name: shelf_n_1, group: window, lo: [0.15, 1.94, 0.53], hi: [2.15, 2.14, 0.73]}
  - {name: shelf_n_2, group: window, lo: [0.15, 1.94, 1.03], hi: [2.15, 2.14, 1.23]}
  - {name: shelf_n_3, group: window, lo: [0.15, 1.94, 1.53], hi: [2.15, 2.14, 1.73]}
  - {name: shelf_s_1, group: window, lo: [0.15, -2.14, 0.53], hi: [2.15, -1.94, 0.73]}
  - {name: shelf_s_2, group: window, lo: [0.15, -2.14, 1.03], hi: [2.15, -1.94, 1.23]}
  - {name: shelf_s_3, group: window, lo: [0.15, -2.14, 1.53], hi: [2.15, -1.94, 1.73]}
  # door room: container cavities (outer box shrunk by the 2 cm walls, above the 2 cm floor)
  - {name: bin_e1, group: door, lo: [-0.49, -2.12, 0.02], hi: [-0.13, -1.58, 1.0]}
  - {name: bin_e2, group: door, lo: [-0.49, -1.405, 0.02], hi: [-0.13, -0.595, 1.0]}
  - {name: bin_e3, group: door, lo: [-0.49, -0.405, 0.02], hi: [-0.13, 0.405, 1.0]}
  - {name: bin_e4, group: door, lo: [-0.49, 0.595, 0.02], hi: [-0.13, 1.405, 1.0]}
  - {name: bin_e5, group: door, lo: [-0.49, 1.58, 0.02], hi: [-0.13, 2.12, 1.0]}
  - {name: bin_w1, group: door, lo: [-2.12, -2.12, 0.02], hi: [-1.76, -1.58, 1.0]}
  - {name: bin_w2, group: door, lo: [-2.12, -1.405, 0.02], hi: [-1.76, -0.595, 1.0]}
  - {name: bin_w3, group: door, lo: [-2.12, -0.405, 0.02], hi: [-1.76, 0.405, 1.0]}
  - {name: bin_w4, group: door, lo: [-2.12, 0.595, 0.02], hi: [-1.76, 1.405, 1.0]}
  - {name: bin_w5, group: door, lo: [-2.12, 1.58, 0.02], hi: [-1.76, 2.12, 1.0]}

start_states:
  # base centred in the east corridor (x in [2.25, 4.95]: 1.35 m to either wall), facing the rooms (yaw = pi);
  # arm folded over the base (upper arm up, forearm level, wrist_1 = 0, wrist_2 = pi/2) with the beam level at
  # z = 0.82 m pointing -x at the windows room. All links stay within x in [3.0, 3.9], |y| <= 0.3, z <= 1.0.
  - {name: corridor, robot: ur5_mobile,
     q: [3.6, 0.0, 3.141592653589793, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0]}
