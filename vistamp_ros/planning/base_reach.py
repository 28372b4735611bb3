"""Where a mobile base can drive from the start: the reachable cells of a navigation grid (as a costmap gives).

A goal whose base stands where the base cannot get to (inside a room without a door, behind a wall) can never be
joined; goal samplers of the tree planners (and the OMPL peer) mask such bases out before IK's solutions are kept.
The roadmap planners use `roadmap_steps.reachable_bases` (the start component's own nodes) instead.

The grid's free cells depend only on the world (the base at each cell centre with the arm stowed, any of a few
headings, collision-free): ``World`` computes them once (`BaseCells`); a query only labels the 4-connected region
of its start (scipy.ndimage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

CELL = 0.25  # m
N_YAW = 4


@dataclass(frozen=True)
class BaseCells:
    """A ``cell`` grid over the base's x, y sampling box; ``free``: a base at the cell's centre (the given arm, one
    of ``N_YAW`` headings) is collision-free."""

    lo: np.ndarray
    cell: float
    free: np.ndarray  # (nx, ny) bool

    @staticmethod
    def compute(world, arm: np.ndarray, cell: float = CELL) -> "BaseCells":
        lo, hi = world.sample_lower[:2], world.sample_upper[:2]
        shape = np.maximum(1, np.ceil((hi - lo) / cell).astype(np.int64))
        ix, iy = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
        centres = lo + (np.stack([ix.ravel(), iy.ravel()], axis=1) + 0.5) * cell
        free = np.zeros(len(centres), dtype=bool)
        for yaw in np.linspace(-np.pi, np.pi, N_YAW, endpoint=False):
            states = np.concatenate([centres, np.full((len(centres), 1), yaw),
                                     np.broadcast_to(arm, (len(centres), len(arm)))], axis=1)
            free |= world.fast.states_valid(states)
        return BaseCells(np.array(lo, dtype=np.float64), float(cell), free.reshape(shape))

    def cells(self, xy: np.ndarray) -> np.ndarray:
        return np.clip(np.floor((np.asarray(xy) - self.lo) / self.cell).astype(np.int64), 0,
                       np.array(self.free.shape) - 1)


class DrivableBases:
    """A mask over base placements (m, 3): True where the base's cell, or a neighbour of it, is in the 4-connected
    free region of the start's cell (the start's own cell counts as free, whatever its centre)."""

    def __init__(self, query):  # a planning.query.Query (not imported: World imports this module)
        world = query.world
        grid = world.base_cells
        if grid is None:  # no stow pose: the grid with the start's arm, for this query only
            grid = BaseCells.compute(world, np.asarray(query.start[world.robot.n_base:], dtype=np.float64))
        self.grid = grid
        start = tuple(grid.cells(query.start[None, :2])[0])
        free = grid.free.copy()
        free[start] = True
        labels, _ = ndimage.label(free)  # 4-connectivity
        reach = labels == labels[start]
        # a base may stand next to a free cell (cells are coarser than the base)
        self.reach = ndimage.binary_dilation(reach, structure=ndimage.generate_binary_structure(2, 1))

    def __call__(self, bases: np.ndarray) -> np.ndarray:
        cells = self.grid.cells(np.asarray(bases)[:, :2])
        return self.reach[cells[:, 0], cells[:, 1]]
