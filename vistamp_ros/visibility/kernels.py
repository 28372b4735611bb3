"""numba kernels: exact float64 segment-vs-primitive tests and BVH traversal with early exit.

A segment is ``x(t) = o + t d`` for ``t in [t0, t1]`` (the caller passes ``t0 = start_margin``,
``t1 = 1 - end_margin``, see ``raycast.py``). Primitives are closed sets; a primitive blocks the segment iff it contains some ``x(t)``.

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

Traversal: ordered depth-first over the BVH with an explicit stack; node boxes are tested with the slab test
against [t0, t1] (reciprocal direction; the padded node boxes absorb the extra rounding); the first primitive
hit ends the query.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

KIND_BOX, KIND_SPHERE, KIND_TRIANGLE = 0, 1, 2
STACK_SIZE = 128
BARY_TOL = 1e-12
PARALLEL_TOL = 1e-12
CHUNK = 256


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


@njit(cache=True, inline="always")
def _slab_axis_inv(o, inv, lo, hi, tmin, tmax):
    """Node-box variant of ``_slab_axis`` with a precomputed 1/d (inv = inf marks d == 0). Two roundings
    instead of one, which the padding of the node boxes absorbs."""
    if inv == np.inf:
        if o < lo or o > hi:
            return 1.0, 0.0
        return tmin, tmax
    ta = (lo - o) * inv
    tb = (hi - o) * inv
    if ta > tb:
        ta, tb = tb, ta
    if ta > tmin:
        tmin = ta
    if tb < tmax:
        tmax = tb
    return tmin, tmax


@njit(cache=True, inline="always")
def _node_entry(ox, oy, oz, ix, iy, iz, t0, t1, lo, hi, node):
    """Entry parameter of the segment into node box ``node``, or inf when it misses."""
    tmin, tmax = _slab_axis_inv(ox, ix, lo[node, 0], hi[node, 0], t0, t1)
    if tmin > tmax:
        return np.inf
    tmin, tmax = _slab_axis_inv(oy, iy, lo[node, 1], hi[node, 1], tmin, tmax)
    if tmin > tmax:
        return np.inf
    tmin, tmax = _slab_axis_inv(oz, iz, lo[node, 2], hi[node, 2], tmin, tmax)
    if tmin > tmax:
        return np.inf
    return tmin


@njit(cache=True, inline="always")
def _inv(d):
    return np.inf if d == 0.0 else 1.0 / d


@njit(cache=True, inline="always")
def segment_blocked(geom, ox, oy, oz, dx, dy, dz, t0, t1, stack):
    """Does any primitive of ``geom`` meet o + t d, t in [t0, t1]? ``stack``: int64 scratch (STACK_SIZE,).

    Ordered depth-first traversal: of two children the nearer (smaller entry t) is visited first, which finds
    a blocking primitive early when there is one.
    """
    node_lo, node_hi, node_left, node_start, node_count, kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn = geom
    if node_lo.shape[0] == 0:
        return False
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    if _node_entry(ox, oy, oz, ix, iy, iz, t0, t1, node_lo, node_hi, 0) == np.inf:
        return False
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        node = stack[top]
        child = node_left[node]
        if child >= 0:
            ta = _node_entry(ox, oy, oz, ix, iy, iz, t0, t1, node_lo, node_hi, child)
            tb = _node_entry(ox, oy, oz, ix, iy, iz, t0, t1, node_lo, node_hi, child + 1)
            if ta <= tb:
                if tb != np.inf:
                    stack[top] = child + 1
                    top += 1
                if ta != np.inf:
                    stack[top] = child
                    top += 1
            else:
                if ta != np.inf:
                    stack[top] = child
                    top += 1
                stack[top] = child + 1  # tb < ta, so tb is finite
                top += 1
            continue
        for p in range(node_start[node], node_start[node] + node_count[node]):
            k = kind[p]
            m = ref[p]
            if k == KIND_BOX:
                hit = seg_box(ox, oy, oz, dx, dy, dz, t0, t1, box_lo[m, 0], box_lo[m, 1], box_lo[m, 2],
                              box_hi[m, 0], box_hi[m, 1], box_hi[m, 2])
            elif k == KIND_SPHERE:
                hit = seg_sphere(ox, oy, oz, dx, dy, dz, t0, t1, sph[m, 0], sph[m, 1], sph[m, 2], sph[m, 3])
            else:
                hit = seg_triangle(ox, oy, oz, dx, dy, dz, t0, t1, tv0[m], te1[m], te2[m], tn[m])
            if hit:
                return True
    return False


@njit(cache=True, inline="always")
def _clear_one(geom, s, e, t0, t1, stack):
    dx, dy, dz = e[0] - s[0], e[1] - s[1], e[2] - s[2]
    if dx == 0.0 and dy == 0.0 and dz == 0.0:
        return True  # an empty open segment meets nothing
    return not segment_blocked(geom, s[0], s[1], s[2], dx, dy, dz, t0, t1, stack)


@njit(cache=True)
def segments_clear_serial(geom, starts, ends, t0, t1, out):
    stack = np.empty(STACK_SIZE, dtype=np.int64)
    for i in range(starts.shape[0]):
        out[i] = _clear_one(geom, starts[i], ends[i], t0, t1, stack)


@njit(cache=True, parallel=True)
def segments_clear_parallel(geom, starts, ends, t0, t1, out):
    n = starts.shape[0]
    n_chunks = (n + CHUNK - 1) // CHUNK
    for c in prange(n_chunks):
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        for i in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
            out[i] = _clear_one(geom, starts[i], ends[i], t0, t1, stack)


@njit(cache=True)
def _count_visible(geom, ax, ay, az, ux, uy, uz, cos_half, half_angle, rng, cx, cy, cz, r, unit, t0, t1,
                   need, stack):
    """Visible sample count of one cone; with ``need`` >= 0 stops as soon as the answer to
    ``count >= need`` is known (then the returned count is only a bound on the side of the decision)."""
    n = unit.shape[0]
    # Whole-ball rejection (exact geometry with a safety margin): beyond range, or outside the angular cone.
    wx, wy, wz = cx - ax, cy - ay, cz - az
    dist_c = np.sqrt(wx * wx + wy * wy + wz * wz)
    if dist_c - r > rng + 1e-9:
        return 0
    if dist_c > r:
        crx, cry, crz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        phi = np.arctan2(np.sqrt(crx * crx + cry * cry + crz * crz), ux * wx + uy * wy + uz * wz)
        if phi - np.arcsin(r / dist_c) > half_angle + 1e-9:
            return 0
    count = 0
    for j in range(n):
        if need >= 0:
            if count >= need:
                return count
            if count + (n - j) < need:
                return count
        px = cx + r * unit[j, 0]
        py = cy + r * unit[j, 1]
        pz = cz + r * unit[j, 2]
        dx, dy, dz = px - ax, py - ay, pz - az
        dist = np.sqrt(dx * dx + dy * dy + dz * dz)
        if not (dist > 0.0 and dist <= rng):
            continue
        if dx * ux + dy * uy + dz * uz < dist * cos_half:
            continue
        if not segment_blocked(geom, ax, ay, az, dx, dy, dz, t0, t1, stack):
            count += 1
    return count


@njit(cache=True)
def visible_counts_serial(geom, apexes, axes, half_angle, rng, center, r, unit, t0, t1, need, out):
    stack = np.empty(STACK_SIZE, dtype=np.int64)
    c = np.cos(half_angle)
    for i in range(apexes.shape[0]):
        out[i] = _count_visible(geom, apexes[i, 0], apexes[i, 1], apexes[i, 2], axes[i, 0], axes[i, 1], axes[i, 2],
                                c, half_angle, rng, center[0], center[1], center[2], r, unit, t0, t1, need, stack)


@njit(cache=True, parallel=True)
def visible_counts_parallel(geom, apexes, axes, half_angle, rng, center, r, unit, t0, t1, need, out):
    c = np.cos(half_angle)
    n = apexes.shape[0]
    n_chunks = (n + 15) // 16
    for ch in prange(n_chunks):
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        for i in range(ch * 16, min(n, (ch + 1) * 16)):
            out[i] = _count_visible(geom, apexes[i, 0], apexes[i, 1], apexes[i, 2], axes[i, 0], axes[i, 1],
                                    axes[i, 2], c, half_angle, rng, center[0], center[1], center[2], r, unit,
                                    t0, t1, need, stack)

