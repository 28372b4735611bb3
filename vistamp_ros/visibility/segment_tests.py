"""Exact float64 segment-vs-primitive predicates (numba, scalar arguments so that they inline).

A segment is ``x(t) = o + t d`` for ``t in [t0, t1]``. Primitives are closed sets; a primitive blocks the
segment iff it contains some ``x(t)``.

* box (slab test): per axis the set of t with lo_k <= o_k + t d_k <= hi_k is the interval between
  (lo_k - o_k) / d_k and (hi_k - o_k) / d_k (or everything / nothing when d_k == 0, decided by o_k alone, which
  is what makes segments running exactly in a face plane come out right); the box is hit iff the intersection
  of the three intervals with [t0, t1] is non-empty. Divisions, not reciprocal multiplications, so each
  interval end is a single correctly rounded operation.
* sphere (analytic): |o + t d - c|^2 <= r^2 is a t-quadratic a t^2 + 2 b t + g <= 0 with a = d.d,
  b = d.(o - c), g = |o - c|^2 - r^2; the roots are found with the cancellation-free formula
  q = -(b + sign(b) sqrt(b^2 - a g)), t = q / a and g / q, and the root interval is intersected with [t0, t1].
* triangle (Moller-Trumbore): solve o + t d = v0 + u e1 + v e2 by Cramer's rule; hit iff u, v >= 0,
  u + v <= 1 (each with a 1e-12 relative slack so that a segment through a shared mesh edge or vertex cannot
  slip between the two triangles by rounding) and t in [t0, t1]. When the segment is parallel to the plane
  to 1e-12 relative, it is hit only if it lies in the plane (to 1e-12 of the scale) and meets the triangle
  in the 2-D projection along the dominant normal axis (point-in-triangle / segment-segment tests).
"""

from __future__ import annotations

import numpy as np
from numba import njit

BARY_TOL = 1e-12
PARALLEL_TOL = 1e-12


@njit(cache=True, inline="always")
def _slab_axis(o, d, lo, hi, tmin, tmax):
    """Intersect [tmin, tmax] with the t-interval of lo <= o + t d <= hi; returns (tmin, tmax)."""
    if d == 0.0:
        if o < lo or o > hi:
            return 1.0, 0.0
        return tmin, tmax
    ta = (lo - o) / d
    tb = (hi - o) / d
    if ta > tb:
        ta, tb = tb, ta
    if ta > tmin:
        tmin = ta
    if tb < tmax:
        tmax = tb
    return tmin, tmax


@njit(cache=True, inline="always")
def seg_box(ox, oy, oz, dx, dy, dz, t0, t1, lox, loy, loz, hix, hiy, hiz):
    tmin, tmax = _slab_axis(ox, dx, lox, hix, t0, t1)
    if tmin > tmax:
        return False
    tmin, tmax = _slab_axis(oy, dy, loy, hiy, tmin, tmax)
    if tmin > tmax:
        return False
    tmin, tmax = _slab_axis(oz, dz, loz, hiz, tmin, tmax)
    return tmin <= tmax


@njit(cache=True, inline="always")
def seg_sphere(ox, oy, oz, dx, dy, dz, t0, t1, cx, cy, cz, r):
    fx, fy, fz = ox - cx, oy - cy, oz - cz
    a = dx * dx + dy * dy + dz * dz
    b = dx * fx + dy * fy + dz * fz
    g = fx * fx + fy * fy + fz * fz - r * r
    if a == 0.0:  # a point
        return g <= 0.0
    disc = b * b - a * g
    if disc < 0.0:
        return False
    sq = np.sqrt(disc)
    q = -(b + sq) if b >= 0.0 else -(b - sq)
    if q == 0.0:  # b == 0 and disc == 0: tangent at t = 0
        ta = 0.0
        tb = 0.0
    else:
        ta = q / a
        tb = g / q
    if ta > tb:
        ta, tb = tb, ta
    return ta <= t1 and tb >= t0


@njit(cache=True, inline="always")
def _orient2(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def _point_in_tri2(px, py, ax, ay, bx, by, cx, cy):
    o1 = _orient2(ax, ay, bx, by, px, py)
    o2 = _orient2(bx, by, cx, cy, px, py)
    o3 = _orient2(cx, cy, ax, ay, px, py)
    return (o1 >= 0.0 and o2 >= 0.0 and o3 >= 0.0) or (o1 <= 0.0 and o2 <= 0.0 and o3 <= 0.0)


@njit(cache=True)
def _on_seg2(ax, ay, bx, by, px, py):
    """p collinear with a-b assumed: is it within their bounding box?"""
    return min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)


@njit(cache=True)
def _seg_seg2(ax, ay, bx, by, cx, cy, ex, ey):
    d1 = _orient2(cx, cy, ex, ey, ax, ay)
    d2 = _orient2(cx, cy, ex, ey, bx, by)
    d3 = _orient2(ax, ay, bx, by, cx, cy)
    d4 = _orient2(ax, ay, bx, by, ex, ey)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and ((d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)):
        return True
    if d1 == 0.0 and _on_seg2(cx, cy, ex, ey, ax, ay):
        return True
    if d2 == 0.0 and _on_seg2(cx, cy, ex, ey, bx, by):
        return True
    if d3 == 0.0 and _on_seg2(ax, ay, bx, by, cx, cy):
        return True
    if d4 == 0.0 and _on_seg2(ax, ay, bx, by, ex, ey):
        return True
    return False


@njit(cache=True)
def _seg_tri_coplanar(ox, oy, oz, dx, dy, dz, t0, t1, v0, e1, e2, nx, ny, nz):
    """Segment (nearly) parallel to the triangle's plane: hit iff it lies in the plane and meets it in 2-D."""
    ax, ay, az = ox + t0 * dx, oy + t0 * dy, oz + t0 * dz
    bx, by, bz = ox + t1 * dx, oy + t1 * dy, oz + t1 * dz
    nn = np.sqrt(nx * nx + ny * ny + nz * nz)
    sa = (nx * (ax - v0[0]) + ny * (ay - v0[1]) + nz * (az - v0[2])) / nn
    sb = (nx * (bx - v0[0]) + ny * (by - v0[1]) + nz * (bz - v0[2])) / nn
    scale = (abs(ax - v0[0]) + abs(ay - v0[1]) + abs(az - v0[2]) + abs(dx) + abs(dy) + abs(dz)
             + abs(e1[0]) + abs(e1[1]) + abs(e1[2]) + abs(e2[0]) + abs(e2[1]) + abs(e2[2]))
    tol = PARALLEL_TOL * scale
    if (sa > tol and sb > tol) or (sa < -tol and sb < -tol):
        return False
    # project along the dominant normal axis
    k = 0
    if abs(ny) > abs(nx):
        k = 1
    if abs(nz) > max(abs(nx), abs(ny)):
        k = 2
    i, j = (k + 1) % 3, (k + 2) % 3
    a = (ax, ay, az)
    b = (bx, by, bz)
    p0i, p0j = v0[i], v0[j]
    p1i, p1j = v0[i] + e1[i], v0[j] + e1[j]
    p2i, p2j = v0[i] + e2[i], v0[j] + e2[j]
    if _point_in_tri2(a[i], a[j], p0i, p0j, p1i, p1j, p2i, p2j):
        return True
    if _point_in_tri2(b[i], b[j], p0i, p0j, p1i, p1j, p2i, p2j):
        return True
    return (_seg_seg2(a[i], a[j], b[i], b[j], p0i, p0j, p1i, p1j)
            or _seg_seg2(a[i], a[j], b[i], b[j], p1i, p1j, p2i, p2j)
            or _seg_seg2(a[i], a[j], b[i], b[j], p2i, p2j, p0i, p0j))


@njit(cache=True)
def seg_triangle(ox, oy, oz, dx, dy, dz, t0, t1, v0, e1, e2, n):
    """Moller-Trumbore on the closed triangle v0 + u e1 + v e2 (n = e1 x e2 precomputed)."""
    px = dy * e2[2] - dz * e2[1]
    py = dz * e2[0] - dx * e2[2]
    pz = dx * e2[1] - dy * e2[0]
    det = e1[0] * px + e1[1] * py + e1[2] * pz
    nn = np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    dn = np.sqrt(dx * dx + dy * dy + dz * dz)
    if abs(det) <= PARALLEL_TOL * nn * dn:
        return _seg_tri_coplanar(ox, oy, oz, dx, dy, dz, t0, t1, v0, e1, e2, n[0], n[1], n[2])
    inv = 1.0 / det
    sx, sy, sz = ox - v0[0], oy - v0[1], oz - v0[2]
    u = (sx * px + sy * py + sz * pz) * inv
    if u < -BARY_TOL or u > 1.0 + BARY_TOL:
        return False
    qx = sy * e1[2] - sz * e1[1]
    qy = sz * e1[0] - sx * e1[2]
    qz = sx * e1[1] - sy * e1[0]
    v = (dx * qx + dy * qy + dz * qz) * inv
    if v < -BARY_TOL or u + v > 1.0 + BARY_TOL:
        return False
    t = (e2[0] * qx + e2[1] * qy + e2[2] * qz) * inv
    return t0 <= t <= t1
