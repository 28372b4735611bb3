"""Exact primitive overlap tests (numba, scalar arguments, inlined into the kernels).  Touching = overlap.

* sphere (c, r) vs axis-aligned box [lo, hi]: the closest box point is the clamp of c, so the squared distance is
  ``d2 = sum_k max(lo_k - c_k, 0, c_k - hi_k)^2``; overlap iff ``d2 <= r^2`` (boxes are solid).
* sphere vs sphere: ``|c1 - c2|^2 <= (r1 + r2)^2``.
* sphere vs triangle: closest point by Voronoi regions (Ericson, *Real-Time Collision Detection* 5.1.5) --
  the three vertex regions, three edge regions (projection onto the edge), else the face (barycentric
  projection); zero-area triangles fall back to the closest of their three edges; overlap iff ``d2 <= r^2``.
  Triangles are surfaces.
* sphere vs oriented box (centre b, rotation R, half extents h): express c in the box frame, ``p = R^T (c - b)``,
  then the axis-aligned test with [-h, h].
* oriented box vs oriented box: separating-axis theorem with the 15 axes (3 + 3 face normals, 9 edge cross
  products; Ericson 4.4.1).  ``|R|`` gets +1e-12 so that (near-)parallel edges, whose cross product vanishes,
  cannot produce a false separation -- this can only make the test report overlap, never miss one.
* oriented box vs triangle: SAT with 13 axes (3 box normals, the triangle normal, 9 box-axis x triangle-edge
  products; Akenine-Moller), with the triangle expressed in the box frame.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_SAT_EPS = 1e-12


@njit(cache=True, inline="always")
def sphere_aabb(cx, cy, cz, r, lx, ly, lz, hx, hy, hz):
    d2 = 0.0
    e = max(lx - cx, cx - hx)
    if e > 0.0:
        d2 += e * e
    e = max(ly - cy, cy - hy)
    if e > 0.0:
        d2 += e * e
    e = max(lz - cz, cz - hz)
    if e > 0.0:
        d2 += e * e
    return d2 <= r * r


@njit(cache=True, inline="always")
def sphere_sphere(ax, ay, az, ar, bx, by, bz, br):
    dx = ax - bx
    dy = ay - by
    dz = az - bz
    s = ar + br
    return dx * dx + dy * dy + dz * dz <= s * s


@njit(cache=True)
def _closest_on_segment(px, py, pz, ax, ay, az, bx, by, bz):
    ux, uy, uz = bx - ax, by - ay, bz - az
    den = ux * ux + uy * uy + uz * uz
    t = 0.0
    if den > 0.0:
        t = min(max(((px - ax) * ux + (py - ay) * uy + (pz - az) * uz) / den, 0.0), 1.0)
    return ax + t * ux, ay + t * uy, az + t * uz


@njit(cache=True)
def closest_point_triangle(px, py, pz, tri):
    """Closest point of triangle ``tri (3,3)`` to p; returns (x, y, z)."""
    ax, ay, az = tri[0, 0], tri[0, 1], tri[0, 2]
    bx, by, bz = tri[1, 0], tri[1, 1], tri[1, 2]
    cx, cy, cz = tri[2, 0], tri[2, 1], tri[2, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az  # vertex region A
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bx, by, bz  # vertex region B
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)  # edge AB
        return ax + v * abx, ay + v * aby, az + v * abz
    qx, qy, qz = px - cx, py - cy, pz - cz
    d5 = abx * qx + aby * qy + abz * qz
    d6 = acx * qx + acy * qy + acz * qz
    if d6 >= 0.0 and d5 <= d6:
        return cx, cy, cz  # vertex region C
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)  # edge AC
        return ax + w * acx, ay + w * acy, az + w * acz
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))  # edge BC
        return bx + w * (cx - bx), by + w * (cy - by), bz + w * (cz - bz)
    den = va + vb + vc
    if not (den > 0.0):  # zero-area triangle: the closest point lies on an edge
        best = np.inf
        rx, ry, rz = ax, ay, az
        for e in range(3):
            f = (e + 1) % 3
            sx, sy, sz = _closest_on_segment(px, py, pz, tri[e, 0], tri[e, 1], tri[e, 2],
                                             tri[f, 0], tri[f, 1], tri[f, 2])
            dd = (sx - px) ** 2 + (sy - py) ** 2 + (sz - pz) ** 2
            if dd < best:
                best = dd
                rx, ry, rz = sx, sy, sz
        return rx, ry, rz
    v = vb / den  # face region, barycentric (1 - v - w, v, w)
    w = vc / den
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w


@njit(cache=True, inline="always")
def sphere_triangle(cx, cy, cz, r, tri):
    qx, qy, qz = closest_point_triangle(cx, cy, cz, tri)
    return (qx - cx) ** 2 + (qy - cy) ** 2 + (qz - cz) ** 2 <= r * r


@njit(cache=True, inline="always")
def sphere_obb(cx, cy, cz, r, b, R, h):
    """Ball vs box centred at b (3,) with axes = columns of R (3,3) and half extents h (3,)."""
    dx, dy, dz = cx - b[0], cy - b[1], cz - b[2]
    d2 = 0.0
    for k in range(3):
        e = abs(R[0, k] * dx + R[1, k] * dy + R[2, k] * dz) - h[k]
        if e > 0.0:
            d2 += e * e
    return d2 <= r * r


@njit(cache=True)
def obb_obb(ca, Ra, ha, cb, Rb, hb):
    """SAT: boxes (centre, axes as columns, half extents) overlap (touching included)."""
    R = np.empty((3, 3))
    A = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            R[i, j] = Ra[0, i] * Rb[0, j] + Ra[1, i] * Rb[1, j] + Ra[2, i] * Rb[2, j]
            A[i, j] = abs(R[i, j]) + _SAT_EPS
    d0, d1, d2 = cb[0] - ca[0], cb[1] - ca[1], cb[2] - ca[2]
    t = np.empty(3)
    for i in range(3):
        t[i] = Ra[0, i] * d0 + Ra[1, i] * d1 + Ra[2, i] * d2
    for i in range(3):  # A's face normals
        if abs(t[i]) > ha[i] + hb[0] * A[i, 0] + hb[1] * A[i, 1] + hb[2] * A[i, 2]:
            return False
    for j in range(3):  # B's face normals
        ra = ha[0] * A[0, j] + ha[1] * A[1, j] + ha[2] * A[2, j]
        if abs(t[0] * R[0, j] + t[1] * R[1, j] + t[2] * R[2, j]) > ra + hb[j]:
            return False
    for i in range(3):  # edge-edge: axis a_i x b_j
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            ra = ha[i1] * A[i2, j] + ha[i2] * A[i1, j]
            rb = hb[j1] * A[i, j2] + hb[j2] * A[i, j1]
            if abs(t[i2] * R[i1, j] - t[i1] * R[i2, j]) > ra + rb:
                return False
    return True


@njit(cache=True)
def obb_triangle(b, R, h, tri):
    """SAT: box (centre b, axes = columns of R, half extents h) vs triangle tri (3,3), touching included."""
    v = np.empty((3, 3))
    for k in range(3):  # triangle in the box frame
        dx, dy, dz = tri[k, 0] - b[0], tri[k, 1] - b[1], tri[k, 2] - b[2]
        for a in range(3):
            v[k, a] = R[0, a] * dx + R[1, a] * dy + R[2, a] * dz
    for a in range(3):  # box face normals
        if min(v[0, a], v[1, a], v[2, a]) > h[a] or max(v[0, a], v[1, a], v[2, a]) < -h[a]:
            return False
    e = np.empty((3, 3))
    for k in range(3):
        for a in range(3):
            e[k, a] = v[(k + 1) % 3, a] - v[k, a]
    nx = e[0, 1] * e[1, 2] - e[0, 2] * e[1, 1]  # triangle normal
    ny = e[0, 2] * e[1, 0] - e[0, 0] * e[1, 2]
    nz = e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0]
    rad = h[0] * abs(nx) + h[1] * abs(ny) + h[2] * abs(nz)
    if abs(nx * v[0, 0] + ny * v[0, 1] + nz * v[0, 2]) > rad * (1.0 + _SAT_EPS) + _SAT_EPS:
        return False
    for a in range(3):  # box axis u_a x edge k
        a1, a2 = (a + 1) % 3, (a + 2) % 3
        for k in range(3):
            # axis = u_a x e_k has components: [a] = 0, [a1] = -e[k, a2], [a2] = e[k, a1]
            l1 = -e[k, a2]
            l2 = e[k, a1]
            p0 = v[0, a1] * l1 + v[0, a2] * l2
            p1 = v[1, a1] * l1 + v[1, a2] * l2
            p2 = v[2, a1] * l1 + v[2, a2] * l2
            rad = (h[a1] * abs(l1) + h[a2] * abs(l2)) * (1.0 + _SAT_EPS) + _SAT_EPS
            if min(p0, p1, p2) > rad or max(p0, p1, p2) < -rad:
                return False
    return True
