"""Numeric IK for a 6-joint arm the UR DH chain does not fit (the fallback of `ik.py`; slower than the closed form).

Seeds. At load, FK of ``N_SEEDS`` fixed random states within the arm's limits gives a table of tool0 poses,
indexed by a k-d tree over (position, ``ROTATION_SCALE`` x the rotation matrix's entries): the Frobenius distance
of two rotations is 2 sqrt(2) sin(angle / 2), so the tree's metric is position error plus ~0.3 m per radian.

Solve. For each requested pose the ``SEEDS_PER_POSE`` nearest table entries are refined by `ur_dh.refine`
(damped Gauss-Newton on the URDF chain); the converged ones, with duplicates (within 1e-6 rad modulo 2 pi) removed,
are the solutions. Unlike the closed form this need not return every solution branch, and a pose far from every
seed may get none: planners see fewer goals, never wrong ones (every returned state reaches the pose to
``REFINED_TOLERANCE``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from vistamp_ros.robot.ur_dh import arm_frames, refine

# The table size, seeds per pose and step cap: the smallest setting that solved all poses of the measurement in
# docs/results/numeric_ik/ (scripts/measure_numeric_ik.py).
N_SEEDS = 32768
SEEDS_PER_POSE = 8
ROTATION_SCALE = 0.1  # m per unit of rotation-matrix entry (~0.28 m per radian of angle)
NUMERIC_STEPS, NUMERIC_MAX_STEP = 60, 0.1  # refinement steps of at most 0.1 rad: seeds are up to ~1 rad away


def _features(T: np.ndarray) -> np.ndarray:
    return np.concatenate([T[:, :3, 3], ROTATION_SCALE * T[:, :3, :3].reshape(-1, 9)], axis=1)


@dataclass(frozen=True)
class NumericIK:
    """Seed table of one arm: states (N_SEEDS, 6) and the k-d tree of their tool0 poses (DH frame ``base``)."""

    seeds: np.ndarray
    tree: cKDTree

    @classmethod
    def build(cls, robot) -> "NumericIK":
        nb = robot.n_base
        lo, hi = np.maximum(robot.lower[nb:], -np.pi), np.minimum(robot.upper[nb:], np.pi)
        seeds = np.random.default_rng(1).uniform(lo, hi, (N_SEEDS, 6))  # not the load check's states (rng 0)
        return cls(seeds=seeds, tree=cKDTree(_features(arm_frames(robot, seeds)[:, -1])))

    def solve(self, robot, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Solutions (k, 6) of tool0 poses T (N, 4, 4) in the DH frame ``base`` and the pose index of each (k,)."""
        _, idx = self.tree.query(_features(T), k=SEEDS_PER_POSE)
        pose = np.repeat(np.arange(len(T)), SEEDS_PER_POSE)
        rows, reached = refine(robot, T[pose], self.seeds[idx.ravel()], steps=NUMERIC_STEPS, max_step=NUMERIC_MAX_STEP)
        rows, pose = rows[reached], pose[reached]
        if not len(rows):
            return rows, pose
        wrapped = np.round(((rows + np.pi) % (2.0 * np.pi) - np.pi) * 1e6).astype(np.int64)
        _, first = np.unique(np.concatenate([pose[:, None], wrapped], axis=1), axis=0, return_index=True)
        first = np.sort(first)
        return rows[first], pose[first]
