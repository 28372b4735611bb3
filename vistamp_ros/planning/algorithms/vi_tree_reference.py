"""Plain transcriptions of the VI-tree's Algorithms 1 and 3, for tests: the compiled code is held equal to these.

Nothing in the planners calls this module. ``visibility_lists_alg1`` and ``query_alg3`` are line-by-line Python
(sets, recursion) of the paper's pseudocode; ``visibility_list`` and ``query_python`` are the closed forms the
module docstring of ``vi_tree`` derives, written without numba; ``leaf_visibility`` and ``locate`` read a tree.
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms import vi_tree_kernels as VK
from vistamp_ros.planning.algorithms.vi_tree import VITree


def leaf_visibility(tree: VITree) -> np.ndarray:
    """The (m, m) bool leaf-to-leaf visibility matrix (symmetric, False on the diagonal)."""
    return np.unpackbits(tree.leaf_vis_packed, axis=1, count=tree.n_leaves).astype(bool)


def locate(tree: VITree, points: np.ndarray) -> np.ndarray:
    """Leaf node id containing each point (half-open cells; points outside the root are clamped into it)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    node = np.zeros(len(pts), dtype=np.int64)
    active = ~tree.is_leaf[node]
    while np.any(active):
        idx = np.flatnonzero(active)
        v = node[idx]
        ax = tree.split_axis[v]
        mid = tree.boxes[tree.children[v, 1], 0, ax]
        go_right = pts[idx, ax] >= mid
        node[idx] = tree.children[v, go_right.astype(np.int64)]
        active[idx] = ~tree.is_leaf[node[idx]]
    return node


def box_ball_fractions(boxes: np.ndarray, sphere: Sphere, n_grid: int = 128) -> np.ndarray:
    """vol(box_i & ball) / vol(ball) for boxes (k,2,3), by the column quadrature of ``vi_tree.BallQuadrature``
    (``vi_tree_kernels.box_ball_fractions_grid``, the kernel the compiled query uses)."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 2, 3)
    out = np.empty(len(boxes))
    VK.box_ball_fractions_grid(np.ascontiguousarray(boxes[:, 0]), np.ascontiguousarray(boxes[:, 1]),
                               np.ascontiguousarray(sphere.center, dtype=np.float64), float(sphere.radius),
                               int(n_grid), out)
    return out


def visibility_list(tree: VITree, v: int) -> np.ndarray:
    """Sorted node ids of node v's visibility list as Algorithm 1 leaves it, in closed form (``vi_tree``'s
    docstring): A = leaves seen by every leaf under v (AND of their rows); node b is listed iff all of b's leaves
    are in A."""
    rows = tree.leaf_vis_packed[tree.leaf_lo[v] : tree.leaf_hi[v]]
    seen = np.unpackbits(np.bitwise_and.reduce(rows, axis=0), count=tree.n_leaves).astype(np.int64)
    csum = np.concatenate([[0], np.cumsum(seen)])
    covered = (csum[tree.leaf_hi] - csum[tree.leaf_lo]) == (tree.leaf_hi - tree.leaf_lo)
    return np.flatnonzero(covered)


def visibility_lists_alg1(tree: VITree) -> list[set[int]]:
    """Algorithm 1's list propagation, literally, with Python sets: leaf pairs first, then a post-order pass that
    sets each internal node's list to the intersection of its children's and inserts the node into the lists of
    the nodes in it."""
    lists = [set() for _ in range(tree.n_nodes)]
    vis = leaf_visibility(tree)
    leaves = tree.leaf_nodes
    for a in range(tree.n_leaves):
        for b in range(a + 1, tree.n_leaves):
            if vis[a, b]:
                lists[leaves[a]].add(int(leaves[b]))
                lists[leaves[b]].add(int(leaves[a]))
    order = []

    def post(v):
        if not tree.is_leaf[v]:
            post(tree.children[v, 0])
            post(tree.children[v, 1])
        order.append(int(v))

    post(0)
    for v in order:
        if tree.is_leaf[v]:
            continue
        seen = lists[tree.children[v, 0]] & lists[tree.children[v, 1]]
        lists[v] = set(seen)
        for u in seen:
            lists[u].add(v)
    return lists


def query_alg3(tree: VITree, lists: list[set[int]], s: Sphere) -> dict[int, float]:
    """Algorithm 3, literally and recursively, over the lists of ``visibility_lists_alg1``."""
    res: dict[int, float] = {}

    def inside_ball(box):
        far = np.maximum(np.abs(box[0] - s.center), np.abs(box[1] - s.center))
        return far @ far <= s.radius**2

    def meets_ball(box):
        d = np.maximum(np.maximum(box[0] - s.center, s.center - box[1]), 0.0)
        return d @ d <= s.radius**2

    def rec(v):
        if inside_ball(tree.boxes[v]) or tree.is_leaf[v]:
            frac = box_ball_fractions(tree.boxes[v][None], s)[0]
            for u in lists[v]:
                res[u] = res.get(u, 0.0) + frac
            return
        for c in tree.children[v]:
            if meets_ball(tree.boxes[c]):
                rec(c)

    rec(0)
    return {k: v for k, v in res.items() if v > 0}


def query_python(tree: VITree, sphere: Sphere) -> dict[int, float]:
    """Algorithm 3 in plain Python over the closed-form pieces (traversal, ``box_ball_fractions``,
    ``visibility_list``), in the order the compiled ``vi_tree_kernels.query_nodes`` sums them."""
    c, r = sphere.center, sphere.radius
    stack, base = [0], []
    while stack:
        v = stack.pop()
        lo, hi = tree.boxes[v]
        far = np.maximum(np.abs(lo - c), np.abs(hi - c))
        if tree.is_leaf[v] or far @ far <= r * r:
            base.append(v)
            continue
        for ch in tree.children[v]:
            d = np.maximum(np.maximum(tree.boxes[ch, 0] - c, c - tree.boxes[ch, 1]), 0.0)
            if d @ d <= r * r:
                stack.append(int(ch))
    acc = np.zeros(tree.n_nodes)
    for v, frac in zip(base, box_ball_fractions(tree.boxes[base], sphere)):
        if frac > 0.0 and not tree.is_solid[v]:
            acc[visibility_list(tree, v)] += frac
    return {int(i): float(acc[i]) for i in np.flatnonzero(acc > 0.0)}
