"""Which points lie inside the scene's obstacles: closed boxes and balls exactly, closed triangle meshes by ray parity.

Used to reject targets inside obstacles, goal positions inside obstacles, and (in the VI-tree build) samples a
sensor cannot occupy. The kernels are compiled (numba) and shared with the VI-tree's node classifier.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vistamp_ros.scene.model import Scene

PARITY_DIR = np.array([3.0, 2.0, 1.0]) / np.sqrt(14.0)  # a direction not parallel to axis-aligned faces/edges


@njit(cache=True)
def in_boxes_or_balls(pts, blo, bhi, sph):
    """(N,) bool: the point lies in (or on) one of the closed boxes [blo, bhi] or balls (x, y, z, r)."""
    out = np.zeros(pts.shape[0], dtype=np.bool_)
    for i in range(pts.shape[0]):
        x, y, z = pts[i, 0], pts[i, 1], pts[i, 2]
        for b in range(blo.shape[0]):
            if blo[b, 0] <= x <= bhi[b, 0] and blo[b, 1] <= y <= bhi[b, 1] and blo[b, 2] <= z <= bhi[b, 2]:
                out[i] = True
                break
        if out[i]:
            continue
        for b in range(sph.shape[0]):
            dx, dy, dz = x - sph[b, 0], y - sph[b, 1], z - sph[b, 2]
            if dx * dx + dy * dy + dz * dz <= sph[b, 3] * sph[b, 3]:
                out[i] = True
                break
    return out


@njit(cache=True)
def parity_inside(pts, v0, e1, e2, mesh_lo, mesh_hi, mesh_start, out):
    """Set out[i] for points inside a closed mesh: an odd number of crossings of the ray p + t d, t > 0, with the
    mesh's triangles (Moller-Trumbore). Mesh k owns triangles [mesh_start[k], mesh_start[k + 1]); points outside
    its bounds are skipped. Triangles with |det| <= 1e-14 (parallel to d) never count."""
    dx, dy, dz = PARITY_DIR[0], PARITY_DIR[1], PARITY_DIR[2]
    for i in range(pts.shape[0]):
        if out[i]:
            continue
        px, py, pz = pts[i, 0], pts[i, 1], pts[i, 2]
        for k in range(mesh_lo.shape[0]):
            if not (mesh_lo[k, 0] <= px <= mesh_hi[k, 0] and mesh_lo[k, 1] <= py <= mesh_hi[k, 1]
                    and mesh_lo[k, 2] <= pz <= mesh_hi[k, 2]):
                continue
            hits = 0
            for f in range(mesh_start[k], mesh_start[k + 1]):
                ax, ay, az = e1[f, 0], e1[f, 1], e1[f, 2]
                bx, by, bz = e2[f, 0], e2[f, 1], e2[f, 2]
                qx, qy, qz = dy * bz - dz * by, dz * bx - dx * bz, dx * by - dy * bx  # pvec = d x e2
                det = ax * qx + ay * qy + az * qz
                if abs(det) <= 1e-14:
                    continue
                inv = 1.0 / det
                tx, ty, tz = px - v0[f, 0], py - v0[f, 1], pz - v0[f, 2]
                u = (tx * qx + ty * qy + tz * qz) * inv
                cx, cy, cz = ty * az - tz * ay, tz * ax - tx * az, tx * ay - ty * ax  # qvec = tvec x e1
                v = (dx * cx + dy * cy + dz * cz) * inv
                t = (cx * bx + cy * by + cz * bz) * inv
                if u >= 0.0 and v >= 0.0 and u + v <= 1.0 and t > 0.0:
                    hits += 1
            if hits % 2 == 1:
                out[i] = True
                break


@njit(cache=True)
def in_single_obstacle(lo, hi, blo, bhi, sph):
    """The closed box [lo, hi] lies inside one obstacle box or ball (exact; meshes not considered)."""
    for b in range(blo.shape[0]):
        if (blo[b, 0] <= lo[0] and blo[b, 1] <= lo[1] and blo[b, 2] <= lo[2]
                and bhi[b, 0] >= hi[0] and bhi[b, 1] >= hi[1] and bhi[b, 2] >= hi[2]):
            return True
    for b in range(sph.shape[0]):
        far = 0.0
        for a in range(3):
            d = max(abs(lo[a] - sph[b, a]), abs(hi[a] - sph[b, a]))
            far += d * d
        if far <= sph[b, 3] * sph[b, 3]:
            return True
    return False


class SolidTester:
    """Point-in-obstacle tests for a scene: closed boxes and balls exactly; triangle meshes by ray parity.

    Parity is only meaningful for watertight meshes (every edge shared by exactly two faces); open meshes (e.g. a
    container modelled as a surface) have no interior and are ignored here - they still occlude rays.
    """

    def __init__(self, scene: Scene):
        self.boxes = np.asarray(scene.boxes, dtype=np.float64).reshape(-1, 2, 3)
        self.boxes_lo = np.ascontiguousarray(self.boxes[:, 0])
        self.boxes_hi = np.ascontiguousarray(self.boxes[:, 1])
        self.spheres = np.ascontiguousarray(np.asarray(scene.spheres, dtype=np.float64).reshape(-1, 4))
        bounds, tris = [], []  # of the closed meshes
        for mesh in scene.meshes:
            faces = np.asarray(mesh.faces, dtype=np.int64)
            if len(faces) == 0:
                continue
            edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
            _, counts = np.unique(edges, axis=0, return_counts=True)
            if np.all(counts == 2):
                bounds.append(np.asarray(mesh.bounds, dtype=np.float64))
                tris.append(np.asarray(mesh.triangles, dtype=np.float64).reshape(-1, 3, 3))
        tri = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
        bnd = np.asarray(bounds, dtype=np.float64).reshape(-1, 2, 3)
        c = np.ascontiguousarray
        #: the closed meshes as the kernels take them: (v0, e1, e2, bounds lo, bounds hi, triangle offsets)
        self.mesh_arrays = (c(tri[:, 0]), c(tri[:, 1] - tri[:, 0]), c(tri[:, 2] - tri[:, 0]), c(bnd[:, 0]),
                            c(bnd[:, 1]), np.cumsum([0] + [len(t) for t in tris]).astype(np.int64))

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: the point lies in (or on the boundary of) some box / ball, or inside a closed mesh."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        inside = in_boxes_or_balls(pts, self.boxes_lo, self.boxes_hi, self.spheres)
        parity_inside(pts, *self.mesh_arrays, inside)
        return inside

    def box_in_single_obstacle(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """True if the closed box [lo, hi] lies inside one obstacle box or ball (exact; meshes not considered)."""
        return bool(in_single_obstacle(np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64),
                                          self.boxes_lo, self.boxes_hi, self.spheres))
