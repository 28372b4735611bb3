"""Points inside obstacles (scene/solids.py): boxes and balls exactly, closed meshes by parity, open meshes never."""

from __future__ import annotations

import numpy as np

from vistamp_ros.scene.model import MeshObstacle, Scene
from vistamp_ros.scene.solids import SolidTester


def test_solid_tester_boxes_spheres_closed_and_open_meshes():
    cube_v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float) + [5, 5, 0]
    cube_f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    closed = MeshObstacle("cube", cube_v, cube_f)
    open_ = MeshObstacle("open", cube_v + [2, 0, 0], cube_f[:-2])
    scene = Scene(name="s", workspace_lo=np.zeros(3), workspace_hi=np.full(3, 10.0),
                  boxes=np.array([[[0, 0, 0], [1, 1, 1]]], float), spheres=np.array([[3, 3, 3, 0.5]]),
                  meshes=(closed, open_))
    tester = SolidTester(scene)
    pts = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [3, 3, 3.4], [3, 3, 3.6], [5.5, 5.5, 0.5], [5.5, 5.5, 1.5],
                    [5.2, 5.7, 0.9], [7.5, 5.5, 0.5]])
    assert tester.contains(pts).tolist() == [True, False, True, False, True, False, True, False]
    assert tester.box_in_single_obstacle(np.array([0.2, 0.2, 0.2]), np.array([0.8, 0.8, 0.8]))
    assert tester.box_in_single_obstacle(np.array([2.9, 2.9, 2.9]), np.array([3.1, 3.1, 3.1]))
    assert not tester.box_in_single_obstacle(np.array([0.2, 0.2, 0.2]), np.array([1.2, 0.8, 0.8]))
