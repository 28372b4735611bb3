"""Exact Euclidean distance from points to the scene's obstacles (boxes, balls, mesh triangles), in numpy.

Used to size benchmark targets: the paper's targets have "radii [that] match their clearance to the nearest
obstacle". A point inside a solid (box or ball) has clearance 0. Mesh obstacles are surfaces (their triangles).
Independent of the planners' numba kernels on purpose (the test compares it with a brute-force surface sample).
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.scene.model import Scene


def points_to_boxes(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(N,) distance of each point to the nearest solid axis-aligned box ``boxes (B, 2, 3)`` (0 inside)."""
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    if len(boxes) == 0:
        return np.full(len(points), np.inf)
    lo, hi = boxes[None, :, 0, :], boxes[None, :, 1, :]
    excess = np.maximum(np.maximum(lo - points[:, None, :], points[:, None, :] - hi), 0.0)  # (N,B,3)
    return np.sqrt(np.einsum("nbk,nbk->nb", excess, excess)).min(axis=1)


def points_to_spheres(points: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """(N,) distance to the nearest solid ball ``spheres (S, 4) = (cx, cy, cz, r)`` (0 inside)."""
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    if len(spheres) == 0:
        return np.full(len(points), np.inf)
    d = np.linalg.norm(points[:, None, :] - spheres[None, :, :3], axis=2) - spheres[None, :, 3]
    return np.maximum(d, 0.0).min(axis=1)


def _closest_on_segments(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Closest points on segments a-b (T,3) to p (3,): (T,3)."""
    ab = b - a
    den = np.einsum("tk,tk->t", ab, ab)
    t = np.where(den > 0, np.einsum("tk,tk->t", p - a, ab) / np.where(den > 0, den, 1.0), 0.0)
    return a + np.clip(t, 0.0, 1.0)[:, None] * ab


def point_to_triangles(p: np.ndarray, tris: np.ndarray) -> float:
    """Distance from one point to the nearest of the triangles ``tris (T, 3, 3)``.

    The closest point is the plane projection when it falls inside the triangle, else the closest point on one of
    the three edges (this also covers degenerate triangles).
    """
    p = np.asarray(p, dtype=np.float64).reshape(3)
    if len(tris) == 0:
        return float("inf")
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    n = np.cross(b - a, c - a)
    nn = np.einsum("tk,tk->t", n, n)
    ok = nn > 1e-30
    s = np.where(ok, np.einsum("tk,tk->t", p - a, n) / np.where(ok, nn, 1.0), 0.0)
    proj = p - s[:, None] * n
    # barycentric sign test: proj on the inner side of all three edges
    inside = ok.copy()
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("tk,tk->t", np.cross(v - u, proj - u), n) >= 0.0
    best = np.where(inside, np.abs(s) * np.sqrt(nn), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        best = np.minimum(best, np.linalg.norm(_closest_on_segments(p, u, v) - p, axis=1))
    return float(best.min())


def scene_clearance(scene: Scene, points) -> np.ndarray:
    """(N,) distance of each point to the nearest obstacle of ``scene`` (boxes, balls, mesh triangles)."""
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    d = np.minimum(points_to_boxes(points, scene.boxes), points_to_spheres(points, scene.spheres))
    tris = scene.all_triangles()
    if len(tris):
        d = np.minimum(d, [point_to_triangles(p, tris) for p in points])
    return d
