"""A bounding-volume hierarchy over axis-aligned boxes, built and traversed by numba kernels.

Build: top-down with the surface-area heuristic (SAH). For a node's primitives, along each axis, the
primitives are sorted by centroid and every split position k is priced

    cost(k) = C_trav + C_prim * (A(left_k) * k + A(right_k) * (m - k)) / A(node),

A = surface area of the bounding box (the probability that a random line meeting the node meets the child
is proportional to it); prefix / suffix boxes come from one forward and one backward sweep, so one sort per
axis prices all splits. The node becomes a leaf when that is cheaper (and it holds at most ``max_leaf``
primitives). SAH keeps big primitives (room walls) high in the tree instead of inflating every node they share. From depth
``MEDIAN_DEPTH`` on the split is the median (balanced), so the depth stays bounded (MEDIAN_DEPTH + log2 P).

Nodes are stored in flat arrays, children of a node at ``left`` and ``left + 1``; a leaf (``left == -1``)
owns ``order[start : start + count]``. The primitive boxes handed in must already be *conservative* (padded by
the caller for rounding), since the traversal prunes a subtree whenever the segment misses its box.
The build itself is a numba kernel (a few ms for thousands of primitives).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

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


@njit(cache=True)
def _box_area(lx, ly, lz, hx, hy, hz):
    ex, ey, ez = max(hx - lx, 0.0), max(hy - ly, 0.0), max(hz - lz, 0.0)
    return 2.0 * (ex * ey + ey * ez + ez * ex)


@njit(cache=True)
def _sah_cost(plo, phi, idx):
    """Sweep over the primitives ``idx`` sorted along one axis: (best cost, k) with the first k going left."""
    m = idx.shape[0]
    acc = np.empty(m)  # acc[k-1] = area of the first k
    lx = ly = lz = np.inf
    hx = hy = hz = -np.inf
    for i in range(m):
        p = idx[i]
        lx, ly, lz = min(lx, plo[p, 0]), min(ly, plo[p, 1]), min(lz, plo[p, 2])
        hx, hy, hz = max(hx, phi[p, 0]), max(hy, phi[p, 1]), max(hz, phi[p, 2])
        acc[i] = _box_area(lx, ly, lz, hx, hy, hz)
    best, best_k = np.inf, 0
    lx = ly = lz = np.inf
    hx = hy = hz = -np.inf
    for i in range(m - 1, 0, -1):  # right part = idx[i:], left part = idx[:i]
        p = idx[i]
        lx, ly, lz = min(lx, plo[p, 0]), min(ly, plo[p, 1]), min(lz, plo[p, 2])
        hx, hy, hz = max(hx, phi[p, 0]), max(hy, phi[p, 1]), max(hz, phi[p, 2])
        cost = acc[i - 1] * i + _box_area(lx, ly, lz, hx, hy, hz) * (m - i)
        if cost < best:
            best, best_k = cost, i
    return best, best_k


@njit(cache=True)
def _sorted_along(cen, idx, axis):
    return idx[np.argsort(cen[idx, axis], kind="mergesort")]


@njit(cache=True)
def _build_kernel(plo, phi, max_leaf, lo, hi, left, start, count, order):
    n = plo.shape[0]
    cen = 0.5 * (plo + phi)
    st_node = np.empty(256, dtype=np.int64)
    st_b = np.empty(256, dtype=np.int64)
    st_e = np.empty(256, dtype=np.int64)
    st_d = np.empty(256, dtype=np.int64)
    st_node[0], st_b[0], st_e[0], st_d[0] = 0, 0, n, 1
    sp, n_nodes, depth = 1, 1, 0
    while sp > 0:
        sp -= 1
        node, b, e, dep = st_node[sp], st_b[sp], st_e[sp], st_d[sp]
        depth = max(depth, dep)
        m = e - b
        idx = order[b:e].copy()
        for k in range(3):
            lo[node, k] = plo[idx, k].min()
            hi[node, k] = phi[idx, k].max()
        if m == 1:
            start[node], count[node] = b, 1
            continue
        axis, split = -1, m // 2
        if dep < MEDIAN_DEPTH:
            best = np.inf
            for ax in range(3):
                cost, k = _sah_cost(plo, phi, _sorted_along(cen, idx, ax))
                if cost < best:
                    best, axis, split = cost, ax, k
            area = _box_area(lo[node, 0], lo[node, 1], lo[node, 2], hi[node, 0], hi[node, 1], hi[node, 2])
            split_cost = C_TRAV + C_PRIM * best / area if area > 0.0 else np.inf
            if m <= max_leaf and m * C_PRIM <= split_cost:
                start[node], count[node] = b, m
                continue
            if not np.isfinite(split_cost):  # degenerate (zero-area) node: median split
                axis, split = 0, m // 2
        else:
            if m <= max_leaf:
                start[node], count[node] = b, m
                continue
            ext = np.empty(3)
            for k in range(3):
                ext[k] = cen[idx, k].max() - cen[idx, k].min()
            axis, split = int(np.argmax(ext)), m // 2
        order[b:e] = _sorted_along(cen, idx, axis)
        left[node] = n_nodes
        st_node[sp], st_b[sp], st_e[sp], st_d[sp] = n_nodes, b, b + split, dep + 1
        st_node[sp + 1], st_b[sp + 1], st_e[sp + 1], st_d[sp + 1] = n_nodes + 1, b + split, e, dep + 1
        sp += 2
        n_nodes += 2
    return n_nodes, depth


def build_bvh(prim_lo: np.ndarray, prim_hi: np.ndarray, max_leaf: int = 4) -> BVH:
    """BVH over P primitive boxes ``prim_lo``/``prim_hi`` (P, 3). P = 0 gives a tree with no nodes."""
    prim_lo = np.ascontiguousarray(prim_lo, dtype=np.float64).reshape(-1, 3)
    prim_hi = np.ascontiguousarray(prim_hi, dtype=np.float64).reshape(-1, 3)
    n = len(prim_lo)
    if max_leaf < 1:
        raise ValueError("max_leaf must be >= 1")
    if not (np.all(np.isfinite(prim_lo)) and np.all(np.isfinite(prim_hi))):
        raise ValueError("primitive boxes must be finite")
    cap = max(1, 2 * n)
    lo = np.empty((cap, 3))
    hi = np.empty((cap, 3))
    left = np.full(cap, -1, dtype=np.int64)
    start = np.zeros(cap, dtype=np.int64)
    count = np.zeros(cap, dtype=np.int64)
    order = np.arange(n, dtype=np.int64)
    if n == 0:
        return BVH(lo[:0], hi[:0], left[:0], start[:0], count[:0], order, 0)
    n_nodes, depth = _build_kernel(prim_lo, prim_hi, int(max_leaf), lo, hi, left, start, count, order)
    return BVH(lo[:n_nodes].copy(), hi[:n_nodes].copy(), left[:n_nodes].copy(), start[:n_nodes].copy(),
               count[:n_nodes].copy(), order, int(depth))
