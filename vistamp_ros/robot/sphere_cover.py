"""Conservative sphere covers of triangle meshes, by recursive plane splits with exact polygon clipping.

Guarantee. Space is partitioned into convex cells by a binary tree of cutting planes. Every triangle is clipped
(Sutherland-Hodgman) into the cells it crosses, so the surface inside a cell is a finite set of convex polygons.
The cell's sphere is given a centre c (an approximate minimum enclosing ball centre of those polygons' corners,
Badoiu-Clarkson iterations) and the radius ``max |corner - c| + margin``. The distance to c is a convex function,
so its maximum over a convex polygon is reached at a corner: the sphere contains every surface point of the cell,
not only the sampled or original vertices. The cells partition space, hence the union of the leaf spheres contains
the whole surface. (It is a cover of the surface: an obstacle lying wholly inside a link without touching its
surface could be missed, exactly as by a mesh-mesh exact checker.)

Greedy refinement: the leaf whose sphere has the most volume outside the mesh is split next, by the plane (normal
one of the leaf's three principal axes or the link frame's x, y, z; through the midpoint of the corners' extent)
that leaves the children the least outside volume, until the link's sphere budget is spent. Boxes are better covered by `box_cover` (a grid of circumscribed
cell spheres, which bounds the protrusion beyond each face instead of the radius).
"""

from __future__ import annotations

import heapq

import numpy as np
from numba import njit


def _corners(polys: list) -> np.ndarray:
    return np.concatenate(polys, axis=0)


@njit(cache=True)
def _badoiu_clarkson(pts: np.ndarray, iters: int) -> np.ndarray:
    """Centre of an approximate minimum enclosing ball: c <- c + (farthest - c) / (i + 1), O(1/sqrt(iters))."""
    c = np.empty(3)
    for k in range(3):
        c[k] = 0.5 * (pts[:, k].min() + pts[:, k].max())
    for i in range(1, iters + 1):
        best, far = -1.0, 0
        for j in range(pts.shape[0]):
            d = (pts[j, 0] - c[0]) ** 2 + (pts[j, 1] - c[1]) ** 2 + (pts[j, 2] - c[2]) ** 2
            if d > best:
                best, far = d, j
        for k in range(3):
            c[k] += (pts[far, k] - c[k]) / (i + 1)
    return c


def enclosing_ball(points: np.ndarray, iters: int = 1000) -> tuple[np.ndarray, float]:
    """Approximate minimum enclosing ball centre (Badoiu-Clarkson), exact radius for that centre."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    c = _badoiu_clarkson(points, iters)
    r = float(np.sqrt(np.max(np.einsum("ij,ij->i", points - c, points - c))))  # exact, on the raw points
    return c, r


def _clip(poly: np.ndarray, s: np.ndarray, keep_positive: bool) -> np.ndarray | None:
    """Sutherland-Hodgman clip of a convex polygon against the half-space s >= 0 (or s <= 0)."""
    if not keep_positive:
        s = -s
    out = []
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        sa, sb = s[i], s[(i + 1) % n]
        if sa >= 0:
            out.append(a)
        if (sa >= 0) != (sb >= 0):
            t = sa / (sa - sb)
            out.append(a + t * (b - a))
    if len(out) < 3:
        return None if not out else np.array(out)  # degenerate sliver: keep its points anyway
    return np.array(out)


def split_polys(polys: list, normal: np.ndarray, offset: float) -> tuple[list, list]:
    """Polygons of the two half-spaces n.x <= offset and n.x >= offset (straddlers are clipped into both)."""
    pts = _corners(polys)
    sizes = np.array([len(p) for p in polys])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    s_all = pts @ normal - offset
    smin = np.minimum.reduceat(s_all, starts)
    smax = np.maximum.reduceat(s_all, starts)
    neg = [polys[i] for i in np.flatnonzero(smax <= 0)]
    pos = [polys[i] for i in np.flatnonzero(smin >= 0)]
    for i in np.flatnonzero((smin < 0) & (smax > 0)):
        s = s_all[starts[i] : starts[i] + sizes[i]]
        for keep_pos, dest in ((False, neg), (True, pos)):
            clipped = _clip(polys[i], s, keep_pos)
            if clipped is not None:
                dest.append(clipped)
    return neg, pos


class OutsideVolume:
    """Volume of a ball that lies outside a closed mesh (Monte Carlo on fixed points, inside test by ray parity).

    A quality measure that steers the refinement only; the coverage guarantee never depends on it.
    """

    def __init__(self, vertices, faces, n_points: int = 512, seed: int = 0):
        import trimesh

        self.mesh = trimesh.Trimesh(vertices, faces, process=False)
        rng = np.random.default_rng(seed)
        d = rng.normal(size=(n_points, 3))
        self.unit = d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0, 1, (n_points, 1)) ** (1 / 3)

    def __call__(self, center: np.ndarray, radius: float) -> float:
        x = center + radius * self.unit
        outside = 1.0 - self.mesh.contains(x).mean()
        return float(outside * 4.0 / 3.0 * np.pi * radius**3)


def _best_split(polys: list, score) -> tuple[list, list, tuple, tuple] | None:
    """Try a mid-extent cut across each principal axis; keep the one whose children waste the least volume."""
    pts = _corners(polys)
    centred = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    best, best_cost = None, (np.inf, np.inf)
    for axis in np.concatenate([vt, np.eye(3)]):  # principal axes and the link frame's axes
        proj = pts @ axis
        lo, hi = proj.min(), proj.max()
        if hi - lo < 1e-6:
            continue
        neg, pos = split_polys(polys, axis, 0.5 * (lo + hi))
        if not neg or not pos:
            continue
        bn, bp = enclosing_ball(_corners(neg)), enclosing_ball(_corners(pos))
        sn, sp = score(*bn), score(*bp)
        cost = (sn + sp, bn[1] ** 3 + bp[1] ** 3)
        if cost < best_cost:
            best, best_cost = (neg, pos, bn + (sn,), bp + (sp,)), cost
    return best


def cover_mesh(
    vertices: np.ndarray, faces: np.ndarray, n_spheres: int, margin: float, waste_goal: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Cover a closed mesh with at most `n_spheres` spheres (every surface point inside their union).

    Greedy: the leaf whose sphere has the most volume outside the mesh is split next, until the budget is spent
    or every such volume is below `waste_goal` (m^3). Returns (centres (S,3), radii (S,) including `margin`).
    """
    v = np.asarray(vertices, dtype=np.float64)
    score = OutsideVolume(v, faces)
    leaves: list[tuple[list, np.ndarray, float]] = []
    heap: list[tuple[float, int]] = []

    def push(polys, c, r, s):
        leaves.append((polys, c, r))
        heapq.heappush(heap, (-s, len(leaves) - 1))

    polys0 = [tri for tri in v[np.asarray(faces)]]
    c0, r0 = enclosing_ball(_corners(polys0))
    push(polys0, c0, r0, score(c0, r0))
    alive = {0}
    while heap and len(alive) < n_spheres:
        neg_s, idx = heapq.heappop(heap)
        if -neg_s <= waste_goal:
            break
        split = _best_split(leaves[idx][0], score)
        if split is None:
            continue  # cannot be split further; stays a leaf
        alive.discard(idx)
        for polys, ball in ((split[0], split[2]), (split[1], split[3])):
            push(polys, *ball)
            alive.add(len(leaves) - 1)
    order = sorted(alive)
    centres = np.array([leaves[i][1] for i in order]).reshape(-1, 3)
    radii = np.array([leaves[i][2] + margin for i in order])
    return centres, radii


def box_cover(center: np.ndarray, size: np.ndarray, cells: tuple[int, int, int], margin: float):
    """Spheres circumscribing a regular grid of cells of the box: they contain the whole solid box.

    A cell of half-sizes (hx, hy, hz) gets radius sqrt(hx^2 + hy^2 + hz^2): its corners are on the sphere, so the
    union contains every point of the box (corners included); the protrusion past the face normal to x is
    radius - hx. Returns (centres (n,3), radii (n,)).
    """
    size = np.asarray(size, dtype=np.float64)
    n = np.asarray(cells, dtype=np.int64)
    h = size / n / 2.0
    axes = [np.linspace(-size[i] / 2 + h[i], size[i] / 2 - h[i], n[i]) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3) + np.asarray(center)
    radii = np.full(len(grid), float(np.linalg.norm(h)) + margin)
    return grid, radii
