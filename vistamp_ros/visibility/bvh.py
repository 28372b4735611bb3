"""A bounding-volume hierarchy over axis-aligned boxes, built in numpy, traversed by the numba kernels.

Build: top-down with the surface-area heuristic (SAH). For a node's primitives, along each axis, the
primitives are sorted by centroid and every split position k is priced

    cost(k) = C_trav + C_prim * (A(left_k) * k + A(right_k) * (m - k)) / A(node),

A = surface area of the bounding box (the probability that a random line meeting the node meets the child
is proportional to it); prefix / suffix boxes come from cumulative min / max, so one sort per axis prices all
splits. The node becomes a leaf when that is cheaper (and it holds at most ``max_leaf`` primitives). SAH keeps
big primitives (room walls) high in the tree instead of inflating every node they share. Below depth
``MEDIAN_DEPTH`` the split falls back to the median (balanced), so the depth stays bounded for any input.

Nodes are stored in flat arrays, children of a node at ``left`` and ``left + 1``; a leaf (``left == -1``)
owns ``order[start : start + count]``. The primitive boxes handed in must already be *conservative* (padded by
the caller for rounding), since the traversal prunes a subtree whenever the segment misses its box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

C_TRAV, C_PRIM = 1.0, 1.5
MEDIAN_DEPTH = 40


@dataclass(frozen=True)
class BVH:
    lo: np.ndarray  # (K, 3) node box corners
    hi: np.ndarray  # (K, 3)
    left: np.ndarray  # (K,) int64, first child, -1 for a leaf
    start: np.ndarray  # (K,) int64, leaf range start into ``order``
    count: np.ndarray  # (K,) int64, leaf range length (0 for inner nodes)
    order: np.ndarray  # (P,) int64, primitive indices grouped by leaf
    depth: int

    @property
    def n_nodes(self) -> int:
        return len(self.left)


def _area(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    e = np.maximum(hi - lo, 0.0)
    return 2.0 * (e[..., 0] * e[..., 1] + e[..., 1] * e[..., 2] + e[..., 2] * e[..., 0])


def _sah_split(lo: np.ndarray, hi: np.ndarray, cen: np.ndarray):
    """Best SAH split of m >= 2 primitives: (cost, permutation, k) with the first k of the permutation left."""
    m = len(lo)
    best = (np.inf, None, 0)
    for axis in range(3):
        perm = np.argsort(cen[:, axis], kind="stable")
        plo, phi = lo[perm], hi[perm]
        a_left = _area(np.minimum.accumulate(plo, axis=0), np.maximum.accumulate(phi, axis=0))[:-1]
        a_right = _area(np.minimum.accumulate(plo[::-1], axis=0), np.maximum.accumulate(phi[::-1], axis=0))[::-1][1:]
        k = np.arange(1, m)
        cost = a_left * k + a_right * (m - k)
        i = int(np.argmin(cost))
        if cost[i] < best[0]:
            best = (float(cost[i]), perm, i + 1)
    return best


def build_bvh(prim_lo: np.ndarray, prim_hi: np.ndarray, max_leaf: int = 4) -> BVH:
    """BVH over P primitive boxes ``prim_lo``/``prim_hi`` (P, 3). P = 0 gives a tree with no nodes."""
    prim_lo = np.ascontiguousarray(prim_lo, dtype=np.float64).reshape(-1, 3)
    prim_hi = np.ascontiguousarray(prim_hi, dtype=np.float64).reshape(-1, 3)
    n = len(prim_lo)
    if max_leaf < 1:
        raise ValueError("max_leaf must be >= 1")
    cap = max(1, 2 * n)
    lo = np.empty((cap, 3))
    hi = np.empty((cap, 3))
    left = np.full(cap, -1, dtype=np.int64)
    start = np.zeros(cap, dtype=np.int64)
    count = np.zeros(cap, dtype=np.int64)
    order = np.arange(n, dtype=np.int64)
    if n == 0:
        return BVH(lo[:0], hi[:0], left[:0], start[:0], count[:0], order, 0)
    centroid = 0.5 * (prim_lo + prim_hi)

    n_nodes, depth = 1, 0
    stack = [(0, 0, n, 1)]  # node, begin, end, depth
    while stack:
        node, b, e, dep = stack.pop()
        depth = max(depth, dep)
        idx = order[b:e]
        m = e - b
        lo[node] = prim_lo[idx].min(axis=0)
        hi[node] = prim_hi[idx].max(axis=0)
        if m == 1:
            start[node], count[node] = b, 1
            continue
        if dep < MEDIAN_DEPTH:
            cost, perm, k = _sah_split(prim_lo[idx], prim_hi[idx], centroid[idx])
            area = float(_area(lo[node], hi[node]))
            split_cost = C_TRAV + C_PRIM * cost / area if area > 0 else np.inf
            if m <= max_leaf and m * C_PRIM <= split_cost:
                start[node], count[node] = b, m
                continue
            if perm is None or not np.isfinite(split_cost):  # degenerate (zero-area) node: median split
                perm, k = np.argsort(centroid[idx, 0], kind="stable"), m // 2
        else:
            if m <= max_leaf:
                start[node], count[node] = b, m
                continue
            c = centroid[idx]
            axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
            perm, k = np.argsort(c[:, axis], kind="stable"), m // 2
        order[b:e] = idx[perm]
        left[node] = n_nodes
        stack.append((n_nodes, b, b + k, dep + 1))
        stack.append((n_nodes + 1, b + k, e, dep + 1))
        n_nodes += 2
    return BVH(lo[:n_nodes].copy(), hi[:n_nodes].copy(), left[:n_nodes].copy(), start[:n_nodes].copy(),
               count[:n_nodes].copy(), order, depth)
