"""Clearance tables: a proof that a self pair is apart, from one stored distance per cell of its two joints.

Take a self pair (a, b) of a serial chain with exactly two revolute joints j1 < j2 between the links (e.g. the
UR5's forearm and wrist 2, joined through wrist 1 and wrist 2). The pose of b relative to a depends on their angles
(t1, t2) only, and 2 pi-periodically. Grid the torus with G x G cells of width h = 2 pi / G and keep the exact mesh
distance d(c) at each cell centre c, computed with ``coal.distance`` the first time a state lands in the cell.

Bound. In a's frame, turning joint 2 by e2 moves a point x of b along a circle about joint 2's axis, by at most
|e2| ||x - o2|| (o2: a point on that axis); turning joint 1 by e1 moves it by at most |e1| ||x - o1||. Both
||x - o2|| <= r2 = max over b's vertices of their distance to o2, and ||x - o1|| <= r1 = ||o2 - o1|| + r2, are
invariant under both rotations (o2 is rigid in joint 1's child frame, o1 lies on joint 1's axis). So for a state
(t1, t2) = c + (e1, e2) with |e| <= h / 2,

    distance(t1, t2)  >=  d(c) - (|e1| r1 + |e2| r2),

and the pair is certainly apart when d(c) > |e1| r1 + |e2| r2 + margin; only the other states need
``coal.collide``. The margin (10 um) covers the rounding of the distance and of the angles.
"""

from __future__ import annotations

import coal
import numpy as np

from vistamp_ros.robot.kinematics import REVOLUTE, frame_poses_batch

MARGIN = 1e-5  # m


class PairClearance:
    """Lazily filled clearance table of one self pair (see the module docstring)."""

    def __init__(self, robot, geom_a, geom_b, verts_b: np.ndarray, frame_a: int, frame_b: int, joints: tuple,
                 cells: int = 128):
        self.robot, self.geom_a, self.geom_b = robot, geom_a, geom_b
        self.frame_a, self.frame_b = int(frame_a), int(frame_b)
        self.q1, self.q2 = (int(robot.chain_qidx[j]) for j in joints)
        self.cells = int(cells)
        self.h = 2.0 * np.pi / self.cells
        F = frame_poses_batch(robot, np.zeros((1, robot.dof)), np.arange(len(robot.chain_qidx) + 1))[0]
        o1, o2 = F[joints[0] + 1, :3, 3], F[joints[1] + 1, :3, 3]  # chain frame j + 1 sits on joint j's axis
        Fb = F[self.frame_b]
        world_b = np.asarray(verts_b, dtype=np.float64) @ Fb[:3, :3].T + Fb[:3, 3]
        self.r2 = float(np.max(np.linalg.norm(world_b - o2, axis=1)))
        self.r1 = float(np.linalg.norm(o2 - o1)) + self.r2
        self.table = np.full((self.cells, self.cells), np.nan)
        self.n_computed = 0
        self._req, self._res = coal.DistanceRequest(), coal.DistanceResult()

    def _cells(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cell index and offset from its centre (|offset| <= h / 2 up to rounding) of angles t."""
        k = np.rint(np.mod(t, 2.0 * np.pi) / self.h).astype(np.int64)
        offset = np.abs(np.mod(t - k * self.h + np.pi, 2.0 * np.pi) - np.pi)
        return k % self.cells, offset

    def _fill(self, k1: np.ndarray, k2: np.ndarray) -> None:
        Q = np.zeros((len(k1), self.robot.dof))
        Q[:, self.q1], Q[:, self.q2] = k1 * self.h, k2 * self.h
        P = frame_poses_batch(self.robot, Q, np.array([self.frame_a, self.frame_b]))
        for n in range(len(Q)):
            ta = coal.Transform3s(np.ascontiguousarray(P[n, 0, :3, :3]), np.ascontiguousarray(P[n, 0, :3, 3]))
            tb = coal.Transform3s(np.ascontiguousarray(P[n, 1, :3, :3]), np.ascontiguousarray(P[n, 1, :3, 3]))
            self._res.clear()
            self.table[k1[n], k2[n]] = coal.distance(self.geom_a, ta, self.geom_b, tb, self._req, self._res)
        self.n_computed += len(Q)

    def certified(self, Q: np.ndarray) -> np.ndarray:
        """(N,) True where the pair is proven apart at the states Q (N, dof); fills the cells it needs."""
        Q = np.asarray(Q, dtype=np.float64).reshape(-1, self.robot.dof)
        k1, e1 = self._cells(Q[:, self.q1])
        k2, e2 = self._cells(Q[:, self.q2])
        d = self.table[k1, k2]
        todo = np.isnan(d)
        if todo.any():
            cells = np.unique(k1[todo] * self.cells + k2[todo])
            self._fill(cells // self.cells, cells % self.cells)
            d = self.table[k1, k2]
        return d > e1 * self.r1 + e2 * self.r2 + MARGIN


def clearance_tables(robot, pairs: np.ndarray, geoms: list, verts: list, cells: int = 128) -> dict:
    """{pair index: PairClearance} for every listed self pair with exactly two revolute joints between its links
    (and no prismatic one) on the robot's serial chain."""
    out = {}
    frames, qidx, types = (np.asarray(x) for x in (robot.link_frame, robot.chain_qidx, robot.chain_type))
    for p, (a, b) in enumerate(np.asarray(pairs, dtype=np.int64).reshape(-1, 2)):
        if geoms[a] is None or geoms[b] is None:
            continue
        (fa, la), (fb, lb) = sorted(((int(frames[a]), int(a)), (int(frames[b]), int(b))))
        moving = [j for j in range(fa, fb) if qidx[j] >= 0]
        if len(moving) != 2 or any(types[j] != REVOLUTE for j in moving):
            continue
        out[p] = PairClearance(robot, geoms[la], geoms[lb], verts[lb], fa, fb, tuple(moving), cells)
    return out
