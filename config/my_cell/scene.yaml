# "My cell", step 2 of 4: the fixed obstacles, in the planning frame (world, z = 0 the floor), metres.
# Objects that move (mugs, boxes) are not here: perception_node publishes them as collision objects at run time.
name: my_cell
description: A UR5e on a bench facing a table with one shelf board (the example of config/my_cell/README.md).
workspace: {lo: [-1.0, -1.5, 0.0], hi: [2.0, 1.5, 2.3]}

boxes:
  - {name: bench, lo: [-0.3, -0.3, 0.0], hi: [0.3, 0.3, 0.72]}       # stops below the mount plane (0.8)
  - {name: table_top, lo: [0.5, -0.7, 0.72], hi: [1.3, 0.7, 0.76]}
  - {name: shelf_board, lo: [1.0, -0.7, 1.2], hi: [1.3, 0.7, 1.23]}
  - {name: wall, lo: [1.4, -1.5, 0.0], hi: [1.45, 1.5, 2.3]}

target_regions:
  - {name: table, group: table, lo: [0.55, -0.65, 0.76], hi: [1.25, 0.65, 0.9]}

start_states:
  - {name: home, robot: my_cell_ur5e, q: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]}
