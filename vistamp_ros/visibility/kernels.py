"""numba kernels: BVH traversal with early exit, batched segment queries and batched visibility counts.

A segment is ``x(t) = o + t d`` for ``t in [t0, t1]``; the caller passes ``t0 = start_margin`` and
``t1 = 1 - end_margin`` (see ``raycast.py``). The per-primitive predicates are in ``segment_tests.py``.

Traversal: ordered depth-first over the BVH with an explicit stack; node boxes are tested with the slab test
against [t0, t1] (reciprocal direction; the padded node boxes absorb the extra rounding); of two children the
nearer is visited first, and the first primitive hit ends the query.

``geom`` is the tuple built by ``Occluder``: (node_lo, node_hi, node_left, node_start, node_count, kind, ref,
box_lo, box_hi, spheres, tri_v0, tri_e1, tri_e2, tri_n), primitives in leaf order.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .segment_tests import seg_box, seg_sphere, seg_triangle

KIND_BOX, KIND_SPHERE, KIND_TRIANGLE = 0, 1, 2
STACK_SIZE = 128
CHUNK = 256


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
def _count_visible(geom, ax, ay, az, ux, uy, uz, cos_half, half_angle, rng, cx, cy, cz, r, r_out, unit, t0, t1,
                   need, stack):
    """Visible sample count of one cone; with ``need`` >= 0 stops as soon as the answer to
    ``count >= need`` is known (then the returned count is only a bound on the side of the decision)."""
    n = unit.shape[0]
    # Whole-ball rejection (exact geometry with a safety margin): every sample lies in the ball of radius
    # r_out around the centre; none is lit when that ball is beyond range or outside the angular cone.
    wx, wy, wz = cx - ax, cy - ay, cz - az
    dist_c = np.sqrt(wx * wx + wy * wy + wz * wz)
    if dist_c - r_out > rng + 1e-9:
        return 0
    if dist_c > r_out:
        crx, cry, crz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        phi = np.arctan2(np.sqrt(crx * crx + cry * cry + crz * crz), ux * wx + uy * wy + uz * wz)
        if phi - np.arcsin(r_out / dist_c) > half_angle + 1e-9:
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
def _sample_radius(r, unit):
    """Radius of the ball around the centre holding every sample point (r times the largest |unit[j]|)."""
    m = 0.0
    for j in range(unit.shape[0]):
        q = unit[j, 0] * unit[j, 0] + unit[j, 1] * unit[j, 1] + unit[j, 2] * unit[j, 2]
        if q > m:
            m = q
    return r * np.sqrt(m) * (1.0 + 1e-12)


@njit(cache=True)
def visible_counts_serial(geom, apexes, axes, half_angle, rng, center, r, unit, t0, t1, need, out):
    stack = np.empty(STACK_SIZE, dtype=np.int64)
    c = np.cos(half_angle)
    r_out = _sample_radius(r, unit)
    for i in range(apexes.shape[0]):
        out[i] = _count_visible(geom, apexes[i, 0], apexes[i, 1], apexes[i, 2], axes[i, 0], axes[i, 1], axes[i, 2],
                                c, half_angle, rng, center[0], center[1], center[2], r, r_out, unit, t0, t1, need,
                                stack)


@njit(cache=True, parallel=True)
def visible_counts_parallel(geom, apexes, axes, half_angle, rng, center, r, unit, t0, t1, need, out):
    c = np.cos(half_angle)
    r_out = _sample_radius(r, unit)
    n = apexes.shape[0]
    n_chunks = (n + 15) // 16
    for ch in prange(n_chunks):
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        for i in range(ch * 16, min(n, (ch + 1) * 16)):
            out[i] = _count_visible(geom, apexes[i, 0], apexes[i, 1], apexes[i, 2], axes[i, 0], axes[i, 1],
                                    axes[i, 2], c, half_angle, rng, center[0], center[1], center[2], r, r_out,
                                    unit, t0, t1, need, stack)


@njit(cache=True)
def cone_point_counts(points, apexes, axes, cos_half, rng, out):
    """out[i] = how many of ``points (P, 3)`` lie in beam i (apex, unit axis, within range); no occlusion.

    A beam that cannot reach the points' bounding ball (centroid c, radius R) counts 0 without visiting them: the
    ball is out of range (|c - a| - R > range) or wholly outside the cone, i.e. the angle between the axis and
    c - a exceeds half + asin(R / |c - a|) (compared as cosines, with a 1e-9 margin so that rounding never rejects
    a ball the cone touches). Most stored beams of a roadmap point elsewhere, so this is one test per beam."""
    n_p = points.shape[0]
    cx, cy, cz = 0.0, 0.0, 0.0
    for j in range(n_p):
        cx += points[j, 0]
        cy += points[j, 1]
        cz += points[j, 2]
    if n_p > 0:
        cx, cy, cz = cx / n_p, cy / n_p, cz / n_p
    big = 0.0
    for j in range(n_p):
        q = (points[j, 0] - cx) ** 2 + (points[j, 1] - cy) ** 2 + (points[j, 2] - cz) ** 2
        if q > big:
            big = q
    ball = np.sqrt(big) * (1.0 + 1e-12) + 1e-12
    sin_half = np.sqrt(max(0.0, 1.0 - cos_half * cos_half))
    for i in range(apexes.shape[0]):
        ax, ay, az = apexes[i, 0], apexes[i, 1], apexes[i, 2]
        ux, uy, uz = axes[i, 0], axes[i, 1], axes[i, 2]
        ex, ey, ez = cx - ax, cy - ay, cz - az
        d = np.sqrt(ex * ex + ey * ey + ez * ez)
        if d - ball > rng:
            out[i] = 0
            continue
        if d > ball:
            sin_b = ball / d
            cos_b = np.sqrt(1.0 - sin_b * sin_b)
            cos_sum = cos_half * cos_b - sin_half * sin_b  # cos(half + beta); half, beta <= pi/2 keep it monotone
            if cos_half >= 0.0 and (ex * ux + ey * uy + ez * uz) < (cos_sum - 1e-9) * d:
                out[i] = 0
                continue
        count = 0
        for j in range(n_p):
            dx, dy, dz = points[j, 0] - ax, points[j, 1] - ay, points[j, 2] - az
            dist = np.sqrt(dx * dx + dy * dy + dz * dz)
            if dist <= rng and dx * ux + dy * uy + dz * uz >= cos_half * dist:
                count += 1
        out[i] = count
