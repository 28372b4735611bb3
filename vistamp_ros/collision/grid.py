"""Static uniform-grid broadphase over a scene's boxes, spheres and triangles, and the queries against it.

Every obstacle (boxes, then spheres, then triangles: one flat id space) is listed in each cell its AABB
overlaps, in CSR layout (``cell_start (C+1,)``, ``cell_items (K,)``).  A query (a ball, or an oriented box)
visits the cells its AABB overlaps and runs the exact primitive test (``primitives.py``) on the items listed
there, returning on the first hit.  Cell coordinates are clamped into the grid, so objects and queries outside
it land in border cells; the clamped index is monotone in the coordinate, hence two overlapping AABBs always
share a cell and the grid never loses a hit.  An item listed in several visited cells may be tested more than
once; that only costs time.

Free-space shortcut: ``cell_clear[c]`` is the chessboard (L-inf) distance, in cells, from cell c to the nearest
non-empty cell (exact two-pass 26-neighbour chamfer transform).  A query whose visited cell block lies within
chessboard distance ``span`` of the cell of its centre, with ``cell_clear > span``, visits only empty cells and
returns False at once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vistamp_ros.collision.primitives import obb_obb, obb_triangle, sphere_aabb, sphere_obb, sphere_sphere, sphere_triangle

_EYE = np.eye(3)


class SceneGrid:
    """The scene's obstacles as flat arrays plus the grid over them.

    ``box_lo/box_hi (NB,3)``, ``spheres (NS,4)``, ``tris (NT,3,3)``; item id ``k`` is box ``k`` if ``k < NB``,
    sphere ``k - NB`` if ``k < NB + NS``, else triangle ``k - NB - NS``.  The grid spans [lo, hi] with cubic cells
    of ``cell_size`` (grown by 25 % steps until there are at most ``max_cells``).
    """

    def __init__(self, boxes, spheres, triangles, lo, hi, cell_size: float, max_cells: int = 4_000_000):
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 2, 3)
        self.box_lo = np.ascontiguousarray(boxes[:, 0, :])
        self.box_hi = np.ascontiguousarray(boxes[:, 1, :])
        self.box_c = np.ascontiguousarray(0.5 * (self.box_lo + self.box_hi))
        self.box_h = np.ascontiguousarray(0.5 * (self.box_hi - self.box_lo))
        self.spheres = np.ascontiguousarray(np.asarray(spheres, dtype=np.float64).reshape(-1, 4))
        self.tris = np.ascontiguousarray(np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3))
        for name, arr in (("boxes", boxes), ("spheres", self.spheres), ("triangles", self.tris)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"SceneGrid: non-finite values in {name}")
        if np.any(self.box_hi < self.box_lo):
            raise ValueError(f"SceneGrid: box {int(np.argwhere(self.box_hi < self.box_lo)[0, 0])} has hi < lo")
        if np.any(self.spheres[:, 3] < 0):
            raise ValueError("SceneGrid: a sphere has a negative radius")
        if not (cell_size > 0 and np.isfinite(cell_size)):
            raise ValueError(f"SceneGrid: cell_size must be positive, got {cell_size}")
        lo = np.asarray(lo, dtype=np.float64).reshape(3)
        hi = np.asarray(hi, dtype=np.float64).reshape(3)
        if not np.all(hi > lo):
            raise ValueError(f"SceneGrid: empty grid bounds lo={lo} hi={hi}")
        cell = float(cell_size)
        while np.prod(np.maximum(np.ceil((hi - lo) / cell), 1.0)) > max_cells:
            cell *= 1.25
        self.cell_size = cell
        self.origin = lo.copy()
        self.inv_cell = 1.0 / cell
        self.dims = np.maximum(np.ceil((hi - lo) / cell), 1).astype(np.int64)
        obj_lo = np.concatenate([self.box_lo, self.spheres[:, :3] - self.spheres[:, 3:], self.tris.min(axis=1)])
        obj_hi = np.concatenate([self.box_hi, self.spheres[:, :3] + self.spheres[:, 3:], self.tris.max(axis=1)])
        self.cell_start, self.cell_items = _build_csr(np.ascontiguousarray(obj_lo), np.ascontiguousarray(obj_hi),
                                                      self.origin, self.inv_cell, self.dims)
        self.cell_clear = _chessboard_clearance(self.cell_start, self.dims)

    @property
    def n_objects(self) -> int:
        return len(self.box_lo) + len(self.spheres) + len(self.tris)

    def args(self) -> tuple:
        """The arrays in the order the kernels take them (``*grid.args()``)."""
        return (self.box_lo, self.box_hi, self.box_c, self.box_h, self.spheres, self.tris,
                self.origin, self.inv_cell, self.dims, self.cell_start, self.cell_items, self.cell_clear)


@njit(cache=True, inline="always")
def _cell(x, origin, inv, dim):
    i = int(np.floor((x - origin) * inv))
    return min(max(i, 0), dim - 1)


@njit(cache=True)
def _build_csr(obj_lo, obj_hi, origin, inv, dims):
    n_cells = dims[0] * dims[1] * dims[2]
    rng = np.empty((obj_lo.shape[0], 6), dtype=np.int64)
    for k in range(obj_lo.shape[0]):
        for a in range(3):
            rng[k, 2 * a] = _cell(obj_lo[k, a], origin[a], inv, dims[a])
            rng[k, 2 * a + 1] = _cell(obj_hi[k, a], origin[a], inv, dims[a])
    start = np.zeros(n_cells + 1, dtype=np.int64)
    for k in range(obj_lo.shape[0]):
        for i in range(rng[k, 0], rng[k, 1] + 1):
            for j in range(rng[k, 2], rng[k, 3] + 1):
                for l in range(rng[k, 4], rng[k, 5] + 1):
                    start[(i * dims[1] + j) * dims[2] + l + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    items = np.empty(start[n_cells], dtype=np.int64)
    fill = start[:n_cells].copy()
    for k in range(obj_lo.shape[0]):
        for i in range(rng[k, 0], rng[k, 1] + 1):
            for j in range(rng[k, 2], rng[k, 3] + 1):
                for l in range(rng[k, 4], rng[k, 5] + 1):
                    c = (i * dims[1] + j) * dims[2] + l
                    items[fill[c]] = k
                    fill[c] += 1
    return start, items


@njit(cache=True)
def _chessboard_clearance(cell_start, dims):
    nx, ny, nz = dims[0], dims[1], dims[2]
    big = nx + ny + nz + 1
    d = np.empty(nx * ny * nz, dtype=np.int64)
    for c in range(d.shape[0]):
        d[c] = 0 if cell_start[c + 1] > cell_start[c] else big
    for sweep in (1, -1):  # forward pass over the 13 neighbours already visited, then backward
        for ii in range(nx):
            i = ii if sweep == 1 else nx - 1 - ii
            for jj in range(ny):
                j = jj if sweep == 1 else ny - 1 - jj
                for ll in range(nz):
                    l = ll if sweep == 1 else nz - 1 - ll
                    c = (i * ny + j) * nz + l
                    best = d[c]
                    for di in range(-1, 2):
                        for dj in range(-1, 2):
                            for dl in range(-1, 2):
                                # neighbours strictly before (i, j, l) in this sweep's lexicographic order
                                key = (di * 3 + dj) * 3 + dl
                                if key * sweep >= 0:
                                    continue
                                a, b, e = i + di, j + dj, l + dl
                                if 0 <= a < nx and 0 <= b < ny and 0 <= e < nz:
                                    v = d[(a * ny + b) * nz + e] + 1
                                    if v < best:
                                        best = v
                    d[c] = best
    return d


@njit(cache=True, inline="always")
def _query_window(px, py, pz, ex, ey, ez, origin, inv, dims, cell_clear):
    """Cells overlapped by the AABB centre (px, py, pz) +- (ex, ey, ez): (i0, i1, j0, j1, l0, l1, empty).

    ``empty`` is True when the centre's cell is farther (in cells) from every occupied cell than the window
    reaches, so the query cannot touch anything and the caller returns at once.
    """
    i0, i1 = _cell(px - ex, origin[0], inv, dims[0]), _cell(px + ex, origin[0], inv, dims[0])
    j0, j1 = _cell(py - ey, origin[1], inv, dims[1]), _cell(py + ey, origin[1], inv, dims[1])
    l0, l1 = _cell(pz - ez, origin[2], inv, dims[2]), _cell(pz + ez, origin[2], inv, dims[2])
    ic = _cell(px, origin[0], inv, dims[0])
    jc = _cell(py, origin[1], inv, dims[1])
    lc = _cell(pz, origin[2], inv, dims[2])
    span = max(ic - i0, i1 - ic, jc - j0, j1 - jc, lc - l0, l1 - lc)
    empty = cell_clear[(ic * dims[1] + jc) * dims[2] + lc] > span
    return i0, i1, j0, j1, l0, l1, empty


@njit(cache=True, inline="always")
def sphere_hits_grid(cx, cy, cz, r, box_lo, box_hi, box_c, box_h, sph, tris, origin, inv, dims, cell_start, cell_items,
                     cell_clear):
    """True iff the ball touches an obstacle of the grid (early exit)."""
    nb = box_lo.shape[0]
    ns = sph.shape[0]
    pad = r + 1e-9  # a hair more than r: rounding can never drop a cell holding a touching object
    i0, i1, j0, j1, l0, l1, empty = _query_window(cx, cy, cz, pad, pad, pad, origin, inv, dims, cell_clear)
    if empty:
        return False
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            base = (i * dims[1] + j) * dims[2]
            for c in range(base + l0, base + l1 + 1):
                for t in range(cell_start[c], cell_start[c + 1]):
                    k = cell_items[t]
                    if k < nb:
                        if sphere_aabb(cx, cy, cz, r, box_lo[k, 0], box_lo[k, 1], box_lo[k, 2],
                                       box_hi[k, 0], box_hi[k, 1], box_hi[k, 2]):
                            return True
                    elif k < nb + ns:
                        k -= nb
                        if sphere_sphere(cx, cy, cz, r, sph[k, 0], sph[k, 1], sph[k, 2], sph[k, 3]):
                            return True
                    elif sphere_triangle(cx, cy, cz, r, tris[k - nb - ns]):
                        return True
    return False


@njit(cache=True)
def obb_hits_grid(b, R, h, box_lo, box_hi, box_c, box_h, sph, tris, origin, inv, dims, cell_start, cell_items, cell_clear):
    """True iff the oriented box (centre b, axes = columns of R, half extents h) touches an obstacle."""
    nb = box_lo.shape[0]
    ns = sph.shape[0]
    ext = np.empty(3)
    for a in range(3):
        ext[a] = abs(R[a, 0]) * h[0] + abs(R[a, 1]) * h[1] + abs(R[a, 2]) * h[2] + 1e-9
    i0, i1, j0, j1, l0, l1, empty = _query_window(b[0], b[1], b[2], ext[0], ext[1], ext[2], origin, inv, dims,
                                                   cell_clear)
    if empty:
        return False
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            base = (i * dims[1] + j) * dims[2]
            for c in range(base + l0, base + l1 + 1):
                for t in range(cell_start[c], cell_start[c + 1]):
                    k = cell_items[t]
                    if k < nb:
                        # cheap AABB reject first: the box's world AABB vs the obstacle
                        if (b[0] - ext[0] > box_hi[k, 0] or b[0] + ext[0] < box_lo[k, 0]
                                or b[1] - ext[1] > box_hi[k, 1] or b[1] + ext[1] < box_lo[k, 1]
                                or b[2] - ext[2] > box_hi[k, 2] or b[2] + ext[2] < box_lo[k, 2]):
                            continue
                        if obb_obb(b, R, h, box_c[k], _EYE, box_h[k]):
                            return True
                    elif k < nb + ns:
                        k -= nb
                        if sphere_obb(sph[k, 0], sph[k, 1], sph[k, 2], sph[k, 3], b, R, h):
                            return True
                    elif obb_triangle(b, R, h, tris[k - nb - ns]):
                        return True
    return False


@njit(cache=True)
def spheres_hit_scene(centers, radii, box_lo, box_hi, box_c, box_h, sph, tris, origin, inv, dims, cell_start,
                      cell_items, cell_clear):
    """(M,) bool: ball m touches some obstacle of the grid."""
    out = np.zeros(centers.shape[0], dtype=np.bool_)
    for m in range(centers.shape[0]):
        out[m] = sphere_hits_grid(centers[m, 0], centers[m, 1], centers[m, 2], radii[m], box_lo, box_hi, box_c, box_h,
                                  sph, tris, origin, inv, dims, cell_start, cell_items, cell_clear)
    return out


@njit(cache=True)
def obbs_hit_scene(centers, rots, halves, box_lo, box_hi, box_c, box_h, sph, tris, origin, inv, dims, cell_start,
                   cell_items, cell_clear):
    """(M,) bool: oriented box m (centre (3,), rotation (3,3), half extents (3,)) touches some obstacle."""
    out = np.zeros(centers.shape[0], dtype=np.bool_)
    for m in range(centers.shape[0]):
        out[m] = obb_hits_grid(centers[m], rots[m], halves[m], box_lo, box_hi, box_c, box_h, sph, tris,
                               origin, inv, dims, cell_start, cell_items, cell_clear)
    return out
