"""A small synthetic robot for the collision tests that must not depend on robot/: a box base on a planar
base (x, y, yaw) and one bar link on two revolute joints (pan about z, pitch about y), covered by balls that
circumscribe sub-boxes of each link (so the cover provably contains the meshes)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from vistamp_ros.scene.model import Scene

BASE_SIZE = np.array([0.4, 0.3, 0.2])  # base box, bottom on z = 0
BAR = (0.6, 0.06)  # bar length along its x, square cross-section
PIVOT_Z = 0.35


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def _box_balls(lo, hi, cells):
    """Balls circumscribing each cell of a grid over the box [lo, hi]."""
    lo, hi, cells = np.asarray(lo, float), np.asarray(hi, float), np.asarray(cells)
    step = (hi - lo) / cells
    idx = np.stack(np.meshgrid(*[np.arange(c) for c in cells], indexing="ij"), -1).reshape(-1, 3)
    centers = lo + (idx + 0.5) * step
    return centers, np.full(len(centers), 0.5 * np.linalg.norm(step) * (1 + 1e-6))


def _mesh(lo, hi):
    m = trimesh.creation.box(bounds=np.array([lo, hi], float))
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


@dataclass
class ToyRobot:
    name: str = "toy"
    dof: int = 5
    n_base: int = 3
    lower: np.ndarray = field(default_factory=lambda: np.array([-3.0, -3.0, -np.pi, -np.pi, -np.pi]))
    upper: np.ndarray = field(default_factory=lambda: np.array([3.0, 3.0, np.pi, np.pi, np.pi]))

    def __post_init__(self):
        blo, bhi = np.array([-0.2, -0.15, 0.0]), np.array([0.2, 0.15, 0.2])
        alo, ahi = np.array([0.0, -0.03, -0.03]), np.array([BAR[0], 0.03, 0.03])
        c0, r0 = _box_balls(blo, bhi, (4, 4, 2))
        c1, r1 = _box_balls(alo, ahi, (6, 1, 1))
        self.spheres_local = np.concatenate([c0, c1])
        self.spheres_radius = np.concatenate([r0, r1])
        self.spheres_link = np.r_[np.zeros(len(c0), int), np.ones(len(c1), int)]
        self.link_meshes = [_mesh(blo, bhi), _mesh(alo, ahi)]
        self.self_collision_pairs = np.array([[0, 1]])


def toy_fk(robot, Q):
    Q = np.atleast_2d(Q)
    out = np.tile(np.eye(4), (len(Q), 2, 1, 1))
    for n, (x, y, yaw, pan, pitch) in enumerate(Q):
        out[n, 0, :3, :3] = _rz(yaw)
        out[n, 0, :3, 3] = [x, y, 0.0]
        out[n, 1, :3, :3] = _rz(yaw) @ _rz(pan) @ _ry(pitch)
        out[n, 1, :3, 3] = [x, y, PIVOT_Z]
    return out


def toy_scene(boxes=(), spheres=(), meshes=(), lo=(-3, -3, 0), hi=(3, 3, 2)):
    return Scene(name="toy", workspace_lo=np.array(lo, float), workspace_hi=np.array(hi, float),
                 boxes=np.array(boxes, float).reshape(-1, 2, 3), spheres=np.array(spheres, float).reshape(-1, 4),
                 meshes=tuple(meshes))
