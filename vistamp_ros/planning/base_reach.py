"""Where a mobile base can drive from the start: the reachable cells of a navigation grid (as a costmap gives).

A goal whose base stands where the base cannot get to (inside a room without a door, behind a wall) can never be
joined; goal samplers of the tree planners (and the OMPL peer) mask such bases out before IK's solutions are kept.
The roadmap planners use `roadmap_steps.reachable_bases` (the start component's own nodes) instead.
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.query import Query


class DrivableBases:
    """Where a mobile base can drive from a start: 4-connected free cells of a ``cell`` grid over the sampling box,
    a cell free when the base stands there (stowed arm, one of ``n_yaw`` headings) without collision; a mask over
    base placements, their cell or a neighbour reachable."""

    def __init__(self, query: Query, cell: float = 0.25, n_yaw: int = 4):
        world = query.world
        self.lo, hi, self.cell = world.sample_lower[:2], world.sample_upper[:2], cell
        self.shape = np.maximum(1, np.ceil((hi - self.lo) / cell).astype(np.int64))
        ix, iy = np.meshgrid(np.arange(self.shape[0]), np.arange(self.shape[1]), indexing="ij")
        centres = self.lo + (np.stack([ix.ravel(), iy.ravel()], axis=1) + 0.5) * cell
        arm = world.robot.stow_arm if world.robot.stow_arm is not None else query.start[world.robot.n_base:]
        free = np.zeros(len(centres), dtype=bool)
        for yaw in np.linspace(-np.pi, np.pi, n_yaw, endpoint=False):
            states = np.concatenate([centres, np.full((len(centres), 1), yaw),
                                     np.broadcast_to(arm, (len(centres), len(arm)))], axis=1)
            free |= query.valid_many(states)
        free = free.reshape(self.shape)
        reach = np.zeros_like(free)
        start = self._cells(query.start[None, :2])[0]
        stack = [tuple(start)]
        free[tuple(start)] = True  # the start's own cell, whatever its centre
        while stack:
            i, j = stack.pop()
            if reach[i, j]:
                continue
            reach[i, j] = True
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if 0 <= a < self.shape[0] and 0 <= b < self.shape[1] and free[a, b] and not reach[a, b]:
                    stack.append((a, b))
        grown = reach.copy()  # a base may stand next to a free cell (cells are coarser than the base)
        grown[1:] |= reach[:-1]
        grown[:-1] |= reach[1:]
        grown[:, 1:] |= reach[:, :-1]
        grown[:, :-1] |= reach[:, 1:]
        self.reach = grown

    def _cells(self, xy: np.ndarray) -> np.ndarray:
        return np.clip(np.floor((np.asarray(xy) - self.lo) / self.cell).astype(np.int64), 0, self.shape - 1)

    def __call__(self, bases: np.ndarray) -> np.ndarray:
        cells = self._cells(np.asarray(bases)[:, :2])
        return self.reach[cells[:, 0], cells[:, 1]]
