"""Reference implementations for the visibility tests (no broadphase, no numba).

* ``numpy_segments_clear``: float64 numpy, every segment against every primitive. Boxes by the slab test,
  balls by the closest point of the segment (a different formula from the kernel's quadratic), triangles by
  signed volumes (orientation signs; a different method from the kernel's Moller-Trumbore).
* ``exact_segment_blocked``: the same predicates in exact rational arithmetic (``fractions.Fraction``): the
  ground truth for grazing / touching constructions whose coordinates are exactly representable.
* ``random_scene``: a Scene built programmatically (boxes, balls, closed meshes and loose triangles).

Semantics match ``vistamp_ros.visibility.raycast``: closed primitives, segment parameter t in [t0, 1 - eps]
(t0 = 0 by default, the Occluder's start_margin).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from vistamp_ros.scene.model import MeshObstacle, Scene
from vistamp_ros.visibility.bench import uv_sphere

EPS = 1e-9


# ----------------------------------------------------------------------------------------------- scenes
def box_mesh(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """A closed 12-triangle box surface."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def random_scene(rng: np.random.Generator, n_boxes=60, n_spheres=8, n_uv=3, n_loose=60, extent=3.0) -> Scene:
    lo = rng.uniform(-extent, extent, (n_boxes, 3))
    boxes = np.stack([lo, lo + rng.uniform(0.02, 1.0, (n_boxes, 3))], axis=1)
    spheres = np.column_stack([rng.uniform(-extent, extent, (n_spheres, 3)), rng.uniform(0.05, 0.6, n_spheres)])
    meshes = []
    for k in range(n_uv):
        v, f = uv_sphere(rng.uniform(-extent, extent, 3), rng.uniform(0.2, 0.8), n_lat=6, n_lon=10)
        meshes.append(MeshObstacle(f"uv{k}", v, f))
    if n_loose:
        centers = rng.uniform(-extent, extent, (n_loose, 1, 3))
        tri = centers + rng.normal(scale=0.3, size=(n_loose, 3, 3))
        meshes.append(MeshObstacle("loose", tri.reshape(-1, 3), np.arange(3 * n_loose).reshape(-1, 3)))
    ws = np.array([extent + 2.0] * 3)
    return Scene(name="random", workspace_lo=-ws, workspace_hi=ws, boxes=boxes, spheres=spheres,
                 meshes=tuple(meshes))


def random_segments(rng: np.random.Generator, n: int, extent=3.5, max_len=4.0):
    s = rng.uniform(-extent, extent, (n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return s, s + d * rng.uniform(0.01, max_len, (n, 1))


# ----------------------------------------------------------------------------------------- numpy float64
def _boxes_hit(o, d, t0, t1, lo, hi):
    """(M,) bool for one segment against M boxes."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - o) / d
        tb = (hi - o) / d
    tmin_ax, tmax_ax = np.minimum(ta, tb), np.maximum(ta, tb)
    zero = d == 0.0
    inside = (o >= lo) & (o <= hi)
    tmin_ax = np.where(zero, np.where(inside, -np.inf, np.inf), tmin_ax)
    tmax_ax = np.where(zero, np.where(inside, np.inf, -np.inf), tmax_ax)
    return np.maximum(t0, tmin_ax.max(axis=1)) <= np.minimum(t1, tmax_ax.min(axis=1))


def _spheres_hit(o, d, t0, t1, sph):
    f = o - sph[:, :3]
    t = np.clip(-(f @ d) / (d @ d), t0, t1) if np.any(d) else np.zeros(len(sph))
    p = f + t[:, None] * d
    return np.sum(p * p, axis=1) <= sph[:, 3] ** 2


def _vol(p, q, r, s):
    return np.einsum("...i,...i->...", q - p, np.cross(r - p, s - p))


def _tris_hit(a, b, tri):
    v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
    sa, sb = _vol(v0, v1, v2, a), _vol(v0, v1, v2, b)
    crossing = ~(((sa > 0) & (sb > 0)) | ((sa < 0) & (sb < 0)))
    w0, w1, w2 = _vol(a, b, v0, v1), _vol(a, b, v1, v2), _vol(a, b, v2, v0)
    inside = ((w0 >= 0) & (w1 >= 0) & (w2 >= 0)) | ((w0 <= 0) & (w1 <= 0) & (w2 <= 0))
    hit = crossing & inside & ~((sa == 0) & (sb == 0))
    for k in np.flatnonzero((sa == 0) & (sb == 0)):  # exactly coplanar: exact 2-D test
        hit[k] = _coplanar_exact([Fraction(x) for x in a], [Fraction(x) for x in b],
                                 [[Fraction(x) for x in v] for v in tri[k]])
    return hit


def numpy_segments_clear(scene: Scene, starts, ends, eps: float = EPS, t0: float = 0.0) -> np.ndarray:
    boxes, sph, tris = scene.boxes.reshape(-1, 2, 3), scene.spheres.reshape(-1, 4), scene.all_triangles()
    out = np.ones(len(starts), dtype=bool)
    t1 = 1.0 - eps
    for i, (s, e) in enumerate(zip(np.asarray(starts, float), np.asarray(ends, float))):
        d = e - s
        a, b = s + t0 * d, s + t1 * d
        blocked = (len(boxes) and _boxes_hit(s, d, t0, t1, boxes[:, 0], boxes[:, 1]).any()) or \
                  (len(sph) and _spheres_hit(s, d, t0, t1, sph).any()) or \
                  (len(tris) and _tris_hit(a, b, tris).any())
        out[i] = not blocked
    return out


# --------------------------------------------------------------------------------------------- exact (Q)
def _q(v):
    return [Fraction(float(x)) for x in v]


def _sub(p, q):
    return [p[0] - q[0], p[1] - q[1], p[2] - q[2]]


def _cross(p, q):
    return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]


def _dot(p, q):
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]


def _qvol(p, q, r, s):
    return _dot(_sub(q, p), _cross(_sub(r, p), _sub(s, p)))


def _o2(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _seg_seg2(a, b, c, d):
    d1, d2, d3, d4 = _o2(c, d, a), _o2(c, d, b), _o2(a, b, c), _o2(a, b, d)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True

    def on(p, q, r):
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    return (d1 == 0 and on(c, d, a)) or (d2 == 0 and on(c, d, b)) or (d3 == 0 and on(a, b, c)) or \
        (d4 == 0 and on(a, b, d))


def _coplanar_exact(a, b, tri) -> bool:
    n = _cross(_sub(tri[1], tri[0]), _sub(tri[2], tri[0]))
    k = max(range(3), key=lambda i: abs(n[i]))
    i, j = (k + 1) % 3, (k + 2) % 3
    A, B = (a[i], a[j]), (b[i], b[j])
    P = [(v[i], v[j]) for v in tri]

    def in_tri(p):
        o = [_o2(P[0], P[1], p), _o2(P[1], P[2], p), _o2(P[2], P[0], p)]
        return all(x >= 0 for x in o) or all(x <= 0 for x in o)

    return in_tri(A) or in_tri(B) or any(_seg_seg2(A, B, P[m], P[(m + 1) % 3]) for m in range(3))


def exact_box_hit(s, e, lo, hi, t0, t1) -> bool:
    s, e, lo, hi = _q(s), _q(e), _q(lo), _q(hi)
    tmin, tmax = t0, t1
    for k in range(3):
        d = e[k] - s[k]
        if d == 0:
            if s[k] < lo[k] or s[k] > hi[k]:
                return False
            continue
        ta, tb = (lo[k] - s[k]) / d, (hi[k] - s[k]) / d
        if ta > tb:
            ta, tb = tb, ta
        tmin, tmax = max(tmin, ta), min(tmax, tb)
    return tmin <= tmax


def exact_sphere_hit(s, e, sph, t0, t1) -> bool:
    s, e, c, r = _q(s), _q(e), _q(sph[:3]), Fraction(float(sph[3]))
    d, f = _sub(e, s), _sub(s, c)
    t = min(max(-_dot(f, d) / _dot(d, d), t0), t1) if _dot(d, d) else Fraction(0)
    p = [f[k] + t * d[k] for k in range(3)]
    return _dot(p, p) <= r * r


def exact_triangle_hit(s, e, tri, t0, t1) -> bool:
    s, e = _q(s), _q(e)
    d = _sub(e, s)
    a = [s[k] + t0 * d[k] for k in range(3)]
    b = [s[k] + t1 * d[k] for k in range(3)]
    v = [_q(x) for x in tri]
    sa, sb = _qvol(v[0], v[1], v[2], a), _qvol(v[0], v[1], v[2], b)
    if sa == 0 and sb == 0:
        return _coplanar_exact(a, b, v)
    if sa * sb > 0:
        return False
    w = [_qvol(a, b, v[0], v[1]), _qvol(a, b, v[1], v[2]), _qvol(a, b, v[2], v[0])]
    return all(x >= 0 for x in w) or all(x <= 0 for x in w)


def exact_segment_blocked(scene: Scene, s, e, eps: float = EPS, t0: float = 0.0) -> bool:
    """Exact rational decision; primitives whose AABB (padded by 1e-6) misses the segment's are skipped."""
    s, e = np.asarray(s, float), np.asarray(e, float)
    t0, t1 = Fraction(t0), Fraction(1.0 - eps)
    slo, shi = np.minimum(s, e) - 1e-6, np.maximum(s, e) + 1e-6
    for lo, hi in scene.boxes.reshape(-1, 2, 3):
        if np.all(hi >= slo) and np.all(lo <= shi) and exact_box_hit(s, e, lo, hi, t0, t1):
            return True
    for sph in scene.spheres.reshape(-1, 4):
        if np.all(sph[:3] + sph[3] >= slo) and np.all(sph[:3] - sph[3] <= shi) and \
                exact_sphere_hit(s, e, sph, t0, t1):
            return True
    for tri in scene.all_triangles():
        if np.all(tri.max(0) >= slo) and np.all(tri.min(0) <= shi) and exact_triangle_hit(s, e, tri, t0, t1):
            return True
    return False
