# A small scene for fast tests: one wall with a window, a crate, an open bin, a ball and a tetrahedron mesh.
name: tiny
description: 4 x 4 x 2.5 m test room with one of each obstacle kind.
workspace: {lo: [-2.0, -2.0, 0.0], hi: [2.0, 2.0, 2.5]}
default_robot: ur5_mobile

walls:
  # 0.1 m thick wall at x = 1.0 .. 1.1 with a 0.6 x 0.6 m window (sill 0.8, top 1.4): 4 boxes.
  - {name: wall, lo: [1.0, -1.5, 0.0], hi: [1.1, 1.5, 2.0],
     holes: [{name: window, span: [-0.3, 0.3], z: [0.8, 1.4]}]}

boxes:
  - {name: crate, lo: [-1.7, 1.1, 0.0], hi: [-1.1, 1.7, 0.5]}

open_boxes:
  # open-top bin, 2 cm walls and floor: 5 boxes
  - {name: bin, lo: [-1.7, -1.7, 0.0], hi: [-1.1, -1.1, 0.6], thickness: 0.02, open: ["+z"]}

spheres:
  - {name: ball, center: [0.3, 1.5, 1.2], radius: 0.2}

meshes:
  - {name: tetra, file: meshes/tetra.stl, position: [0.3, -1.6, 0.0], rpy: [0.0, 0.0, 0.5], scale: 1.0}

target_regions:
  - {name: behind_window, lo: [1.4, -0.4, 0.8], hi: [1.8, 0.4, 1.4], group: window}
  - {name: in_bin, lo: [-1.68, -1.68, 0.02], hi: [-1.12, -1.12, 0.6], group: bin}   # the bin's cavity
  - {name: on_crate, lo: [-1.65, 1.15, 0.5], hi: [-1.15, 1.65, 0.7], group: crate}

start_states:
  # base at (-0.3, 0) facing +x, arm folded over the base with the beam level at z = 0.82 m towards the window;
  # every obstacle is >= 1.3 m from the base axis (base half-diagonal 0.42 m + UR5 reach 0.85 m = 1.27 m).
  - {name: center, robot: ur5_mobile, q: [-0.3, 0.0, 0.0, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0]}
