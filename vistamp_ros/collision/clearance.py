"""Clearance tables: a proof that a self pair is apart, from one stored distance per cell of its two joints.

Take a self pair (a, b) of a serial chain with exactly two revolute joints j1 < j2 between the links (e.g. the
UR5's forearm and wrist 2, joined through wrist 1 and wrist 2). The pose of b relative to a depends on their angles
(t1, t2) only, and 2 pi-periodically. Grid the torus with G x G cells of width h = 2 pi / G and keep the exact mesh
distance d(c) at each cell centre c, computed with ``coal.distance`` (see Cache below for when).

Bound. In a's frame, turning joint 2 by e2 moves a point x of b along a circle about joint 2's axis, by at most
|e2| ||x - o2|| (o2: a point on that axis); turning joint 1 by e1 moves it by at most |e1| ||x - o1||. Both
||x - o2|| <= r2 = max over b's vertices of their distance to o2, and ||x - o1|| <= r1 = ||o2 - o1|| + r2, are
invariant under both rotations (o2 is rigid in joint 1's child frame, o1 lies on joint 1's axis). So for a state
(t1, t2) = c + (e1, e2) with |e| <= h / 2,

    distance(t1, t2)  >=  d(c) - (|e1| r1 + |e2| r2),

and the pair is certainly apart when d(c) > |e1| r1 + |e2| r2 + margin; only the other states need
``coal.collide``. The margin (10 um) covers the rounding of the distance and of the angles.

Cache. A full table costs G^2 distance calls (128^2 x ~155 us = 2.5 s per pair). It is a property of the robot
model alone, so it is filled once and stored on disk (``$VISTAMP_CACHE_DIR`` or ``~/.cache/vistamp_ros``, as the
fast tier's tables and sphere covers), keyed by both meshes and the pair's relative pose at every cell centre: a
different mesh, kinematics or grid is a different file. With ``precompute=False`` the cells are filled lazily
instead, the first time a state lands in them, and nothing is stored.
"""

from __future__ import annotations

import hashlib

import coal
import numpy as np

from vistamp_ros.robot.collision_model import cache_root, write_cache_file
from vistamp_ros.robot.kinematics import REVOLUTE, frame_poses_batch

MARGIN = 1e-5  # m
_VERSION = b"clearance-v1"


class PairClearance:
    """Clearance table of one self pair: loaded or filled whole, or filled lazily (see the module docstring)."""

    def __init__(self, robot, geom_a, geom_b, mesh_a: tuple, mesh_b: tuple, frame_a: int, frame_b: int,
                 joints: tuple, cells: int = 128, precompute: bool = True):
        self.robot, self.geom_a, self.geom_b = robot, geom_a, geom_b
        self.frame_a, self.frame_b = int(frame_a), int(frame_b)
        self.q1, self.q2 = (int(robot.chain_qidx[j]) for j in joints)
        self.cells = int(cells)
        self.h = 2.0 * np.pi / self.cells
        F = frame_poses_batch(robot, np.zeros((1, robot.dof)), np.arange(len(robot.chain_qidx) + 1))[0]
        o1, o2 = F[joints[0] + 1, :3, 3], F[joints[1] + 1, :3, 3]  # chain frame j + 1 sits on joint j's axis
        Fb = F[self.frame_b]
        world_b = np.asarray(mesh_b[0], dtype=np.float64) @ Fb[:3, :3].T + Fb[:3, 3]
        self.r2 = float(np.max(np.linalg.norm(world_b - o2, axis=1)))
        self.r1 = float(np.linalg.norm(o2 - o1)) + self.r2
        self.table = np.full((self.cells, self.cells), np.nan)
        self.n_computed = 0
        self._req, self._res = coal.DistanceRequest(), coal.DistanceResult()
        if precompute:
            self._load_or_fill(mesh_a, mesh_b)

    def _centre_states(self, k1: np.ndarray, k2: np.ndarray) -> np.ndarray:
        Q = np.zeros((len(k1), self.robot.dof))
        Q[:, self.q1], Q[:, self.q2] = k1 * self.h, k2 * self.h
        return Q

    def _cache_path(self, mesh_a: tuple, mesh_b: tuple):
        k = np.arange(self.cells * self.cells)
        P = frame_poses_batch(self.robot, self._centre_states(k // self.cells, k % self.cells),
                              np.array([self.frame_a, self.frame_b]))
        relative = np.linalg.solve(P[:, 0], P[:, 1])  # pose of b in a's frame at every cell centre
        h = hashlib.sha256(_VERSION)
        for arr in (*mesh_a, *mesh_b):
            h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
        h.update(np.round(relative, 12).tobytes())
        return cache_root() / f"clearance-{h.hexdigest()[:24]}.npy"

    def _load_or_fill(self, mesh_a: tuple, mesh_b: tuple) -> None:
        """Load the full table from the disk cache, or fill every cell and store it (a miss or an unwritable
        cache only costs time)."""
        path = self._cache_path(mesh_a, mesh_b)
        try:
            table = np.load(path)
            if table.shape == self.table.shape and not np.isnan(table).any():
                self.table = table
                return
        except (OSError, ValueError):
            pass
        k = np.arange(self.cells * self.cells)
        self._fill(k // self.cells, k % self.cells)
        write_cache_file(path, lambda tmp: np.save(tmp, self.table))

    def _cells(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cell index and offset from its centre (|offset| <= h / 2 up to rounding) of angles t."""
        k = np.rint(np.mod(t, 2.0 * np.pi) / self.h).astype(np.int64)
        offset = np.abs(np.mod(t - k * self.h + np.pi, 2.0 * np.pi) - np.pi)
        return k % self.cells, offset

    def _fill(self, k1: np.ndarray, k2: np.ndarray) -> None:
        Q = self._centre_states(k1, k2)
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


def clearance_tables(robot, pairs: np.ndarray, geoms: list, meshes: list, cells: int = 128,
                     precompute: bool = True) -> dict:
    """{pair index: PairClearance} for every listed self pair with exactly two revolute joints between its links
    (and no prismatic one) on the robot's serial chain. ``meshes[link]`` = (vertices, faces) or None."""
    out = {}
    frames, qidx, types = (np.asarray(x) for x in (robot.link_frame, robot.chain_qidx, robot.chain_type))
    for p, (a, b) in enumerate(np.asarray(pairs, dtype=np.int64).reshape(-1, 2)):
        if geoms[a] is None or geoms[b] is None:
            continue
        (fa, la), (fb, lb) = sorted(((int(frames[a]), int(a)), (int(frames[b]), int(b))))
        moving = [j for j in range(fa, fb) if qidx[j] >= 0]
        if len(moving) != 2 or any(types[j] != REVOLUTE for j in moving):
            continue
        out[p] = PairClearance(robot, geoms[la], geoms[lb], meshes[la], meshes[lb], fa, fb, tuple(moving), cells,
                               precompute)
    return out
