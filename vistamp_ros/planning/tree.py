"""A growing search tree for the RRT variants: contiguous node storage, parents, weighted nearest neighbour.

Nearest-neighbour queries are a brute-force weighted distance over the contiguous array, one compiled pass: at the
tree sizes an RRT reaches within seconds (<= ~10^4 nodes, 9 dims) it takes a few microseconds, cheaper than
maintaining a k-d tree under insertion (the authors rebuilt theirs on every insert).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


class SearchTree:
    def __init__(self, root: np.ndarray, weights: np.ndarray, capacity: int = 1024) -> None:
        dof = len(root)
        self._q = np.empty((capacity, dof))
        self._parent = np.empty(capacity, dtype=np.int64)
        self._sqrt_w = np.asarray(weights, dtype=np.float64)  # d = |w * (a - b)|, as RobotModel.distance
        self._scaled = np.empty((capacity, dof))
        self.size = 0
        self.add(root, -1)

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.size == len(self._q):
            grow = len(self._q)
            self._q = np.concatenate([self._q, np.empty_like(self._q[:grow])])
            self._scaled = np.concatenate([self._scaled, np.empty_like(self._scaled[:grow])])
            self._parent = np.concatenate([self._parent, np.empty(grow, dtype=np.int64)])
        i = self.size
        self._q[i] = q
        self._scaled[i] = q * self._sqrt_w
        self._parent[i] = parent
        self.size += 1
        return i

    def node(self, i: int) -> np.ndarray:
        return self._q[i]

    @property
    def nodes(self) -> np.ndarray:
        return self._q[: self.size]

    @property
    def parents(self) -> np.ndarray:
        """Parent index of each node (-1 for a root)."""
        return self._parent[: self.size]

    def nearest(self, q: np.ndarray) -> int:
        return int(_nearest_row(self._scaled, self.size, np.ascontiguousarray(q * self._sqrt_w, dtype=np.float64)))

    def distance_to(self, i: int, q: np.ndarray) -> float:
        """Weighted distance from node i to q (``RobotModel.distance``)."""
        d = 0.0
        for a, b, w in zip(self._q[i].tolist(), q.tolist(), self._sqrt_w.tolist()):
            d += (w * (b - a)) ** 2
        return math.sqrt(d)

    def path_to(self, i: int) -> np.ndarray:
        """Root-to-node path."""
        out = []
        while i >= 0:
            out.append(self._q[i])
            i = int(self._parent[i])
        return np.asarray(out[::-1])


def steer(q_from: np.ndarray, q_to: np.ndarray, distance: float, max_extension: float) -> np.ndarray:
    """The standard RRT extension: move from ``q_from`` towards ``q_to`` by at most ``max_extension``."""
    if distance <= max_extension:
        return q_to.copy()
    return q_from + (q_to - q_from) * (max_extension / distance)


def extend(query, tree: SearchTree, q: np.ndarray, step: float, greedy: bool, on_new=None):
    """One RRT step from the node of ``tree`` nearest ``q`` (or, ``greedy``, steps until ``q`` is reached, a step
    collides or the query expires), each step checked on ``query``. Returns the last node added (None if the first
    step collides), or True as soon as ``on_new(node)`` (called for every node added) returns True."""
    near = tree.nearest(q)
    last = None
    while True:
        q_near = tree.node(near)
        dist = tree.distance_to(near, q)
        q_new = steer(q_near, q, dist, step)
        if not query.valid(q_new) or not query.edge_valid(q_near, q_new):
            return last
        near = last = tree.add(q_new, near)
        if on_new is not None and on_new(near):
            return True
        if not greedy or dist <= step or query.expired():
            return last


@njit(cache=True)
def _nearest_row(rows, n, x):
    """Index of the first of rows[:n] nearest to x in the Euclidean norm (rows and x already scaled)."""
    best, best_d = 0, np.inf
    for i in range(n):
        d = 0.0
        for k in range(x.shape[0]):
            t = rows[i, k] - x[k]
            d += t * t
        if d < best_d:
            best, best_d = i, d
    return best
