"""Scene primitives as polygons for matplotlib: box faces, sphere and cone surfaces, region edges."""

from __future__ import annotations

import numpy as np

# corner index = 4*ix + 2*iy + iz of (lo, hi) choices; faces as corner loops
_FACES = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
_EDGES = np.array([[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7], [0, 4], [1, 5], [2, 6], [3, 7]])


def box_corners(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    idx = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)])
    return np.where(idx, hi, lo)


def box_faces(lo, hi) -> np.ndarray:
    """(6, 4, 3) quads of the box [lo, hi]."""
    return box_corners(lo, hi)[_FACES]


def box_edges(lo, hi) -> np.ndarray:
    """(12, 2, 3) segments of the box's wireframe."""
    return box_corners(lo, hi)[_EDGES]


def _grid_quads(p: np.ndarray) -> np.ndarray:
    """(n-1)(m-1) quads of an (n, m, 3) surface grid."""
    return np.stack([p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]], axis=2).reshape(-1, 4, 3)


def sphere_quads(center, radius: float, n: int = 12) -> np.ndarray:
    th, ph = np.meshgrid(np.linspace(0, np.pi, n + 1), np.linspace(0, 2 * np.pi, 2 * n + 1), indexing="ij")
    p = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    return _grid_quads(np.asarray(center, float) + radius * p)


def orthonormal_frame(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    helper = np.array([1.0, 0, 0]) if abs(a[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(a, helper)
    u /= np.linalg.norm(u)
    return a, u, np.cross(a, u)


def cone_quads(apex, axis, half_angle: float, range_: float, n: int = 24) -> np.ndarray:
    """Surface of {x : |x - apex| <= range, angle(x - apex, axis) <= half_angle}: lateral side + spherical cap."""
    a, u, w = orthonormal_frame(axis)
    phi = np.linspace(0, 2 * np.pi, n + 1)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * w  # (n+1, 3)
    t = np.linspace(0, range_, 6)
    side_dir = np.cos(half_angle) * a + np.sin(half_angle) * ring
    lateral = apex + t[None, :, None] * side_dir[:, None, :]
    psi = np.linspace(0, half_angle, 5)
    cap_dir = np.cos(psi)[None, :, None] * a + np.sin(psi)[None, :, None] * ring[:, None, :]
    cap = apex + range_ * cap_dir
    return np.concatenate([_grid_quads(lateral), _grid_quads(cap)])


def cone_outline_points(apex, axis, half_angle: float, range_: float, n: int = 48) -> np.ndarray:
    """Points whose convex hull is the clipped cone (apex + a dense sampling of the cap)."""
    a, u, w = orthonormal_frame(axis)
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    psi = np.linspace(0, half_angle, 6)
    d = (np.cos(psi)[:, None, None] * a
         + np.sin(psi)[:, None, None] * (np.cos(phi)[None, :, None] * u + np.sin(phi)[None, :, None] * w))
    return np.concatenate([np.asarray(apex, float)[None], apex + range_ * d.reshape(-1, 3)])
