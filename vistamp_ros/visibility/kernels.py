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
def _primitive_hit(kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn, p, ox, oy, oz, dx, dy, dz, t0, t1):
    """Does primitive p (leaf order) meet o + t d, t in [t0, t1]? (``segment_tests`` predicates; the arrays are
    ``geom[5:]``, passed one by one: unpacking the tuple here cost the BVH walk 15 %.)"""
    k = kind[p]
    m = ref[p]
    if k == KIND_BOX:
        return seg_box(ox, oy, oz, dx, dy, dz, t0, t1, box_lo[m, 0], box_lo[m, 1], box_lo[m, 2],
                       box_hi[m, 0], box_hi[m, 1], box_hi[m, 2])
    if k == KIND_SPHERE:
        return seg_sphere(ox, oy, oz, dx, dy, dz, t0, t1, sph[m, 0], sph[m, 1], sph[m, 2], sph[m, 3])
    return seg_triangle(ox, oy, oz, dx, dy, dz, t0, t1, tv0[m], te1[m], te2[m], tn[m])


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
            if _primitive_hit(kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn, p, ox, oy, oz, dx, dy, dz, t0, t1):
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


@njit(cache=True)
def first_point_seeing(geom, points, ends, max_range, need, t0, t1):
    """Index of the first of ``points`` (K, 3) from which at least ``need`` of ``ends`` (P, 3) are within
    ``max_range`` and have a clear segment (the ``segments_clear`` test), -1 if none. A point stops as soon as its
    answer is known: ``need`` reached, or too few ends left to reach it."""
    stack = np.empty(STACK_SIZE, dtype=np.int64)
    n = ends.shape[0]
    for k in range(points.shape[0]):
        ox, oy, oz = points[k, 0], points[k, 1], points[k, 2]
        count = 0
        for j in range(n):
            if count >= need or count + (n - j) < need:
                break
            dx, dy, dz = ends[j, 0] - ox, ends[j, 1] - oy, ends[j, 2] - oz
            if np.sqrt(dx * dx + dy * dy + dz * dz) > max_range:
                continue
            if not segment_blocked(geom, ox, oy, oz, dx, dy, dz, t0, t1, stack):
                count += 1
        if count >= need:
            return k
    return -1


@njit(cache=True, parallel=True)
def segments_clear_parallel(geom, starts, ends, t0, t1, out):
    n = starts.shape[0]
    n_chunks = (n + CHUNK - 1) // CHUNK
    for c in prange(n_chunks):
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        for i in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
            out[i] = _clear_one(geom, starts[i], ends[i], t0, t1, stack)


SHADOW_PIECES = 4
SHADOW_MAX_CANDIDATES = 24  # more primitives near a shadow than this: walk the BVH per ray
SHADOW_SLACK = 1e-9  # m, added to every inflation: covers the rounding of the inflated slab tests


@njit(cache=True, inline="always")
def _padded_box_hit(ox, oy, oz, ix, iy, iz, lox, loy, loz, hix, hiy, hiz, pad):
    """Does o + t d, t in [0, 1], meet the box [lo - pad, hi + pad]? (1/d given, inf where d == 0.)"""
    tmin, tmax = _slab_axis_inv(ox, ix, lox - pad, hix + pad, 0.0, 1.0)
    if tmin > tmax:
        return False
    tmin, tmax = _slab_axis_inv(oy, iy, loy - pad, hiy + pad, tmin, tmax)
    if tmin > tmax:
        return False
    tmin, tmax = _slab_axis_inv(oz, iz, loz - pad, hiz + pad, tmin, tmax)
    return tmin <= tmax


@njit(cache=True)
def _capsule_candidates(geom, ox, oy, oz, dx, dy, dz, pad, stack, cand, n_cand):
    """Append to ``cand[:n_cand]`` (without repeats) every primitive that might come within ``pad`` of the segment
    o + t d, t in [0, 1]; returns the new count, or -1 once more than ``len(cand)`` are needed. Conservative: a
    ball of radius pad around a point of the segment meets a set only if the segment meets the set's axis-aligned
    box inflated by pad, so node boxes and primitive boxes (a box itself, a sphere's or a triangle's bounding box)
    are tested inflated."""
    node_lo, node_hi, node_left, node_start, node_count, kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn = geom
    if node_lo.shape[0] == 0:
        return n_cand
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        node = stack[top]
        if not _padded_box_hit(ox, oy, oz, ix, iy, iz, node_lo[node, 0], node_lo[node, 1], node_lo[node, 2],
                               node_hi[node, 0], node_hi[node, 1], node_hi[node, 2], pad):
            continue
        child = node_left[node]
        if child >= 0:
            stack[top] = child
            stack[top + 1] = child + 1
            top += 2
            continue
        for p in range(node_start[node], node_start[node] + node_count[node]):
            k = kind[p]
            m = ref[p]
            if k == KIND_BOX:
                lx, ly, lz = box_lo[m, 0], box_lo[m, 1], box_lo[m, 2]
                hx, hy, hz = box_hi[m, 0], box_hi[m, 1], box_hi[m, 2]
            elif k == KIND_SPHERE:
                lx, ly, lz = sph[m, 0] - sph[m, 3], sph[m, 1] - sph[m, 3], sph[m, 2] - sph[m, 3]
                hx, hy, hz = sph[m, 0] + sph[m, 3], sph[m, 1] + sph[m, 3], sph[m, 2] + sph[m, 3]
            else:
                ax, bx, cx = tv0[m, 0], tv0[m, 0] + te1[m, 0], tv0[m, 0] + te2[m, 0]
                ay, by, cy = tv0[m, 1], tv0[m, 1] + te1[m, 1], tv0[m, 1] + te2[m, 1]
                az, bz, cz = tv0[m, 2], tv0[m, 2] + te1[m, 2], tv0[m, 2] + te2[m, 2]
                lx, ly, lz = min(ax, bx, cx), min(ay, by, cy), min(az, bz, cz)
                hx, hy, hz = max(ax, bx, cx), max(ay, by, cy), max(az, bz, cz)
            if not _padded_box_hit(ox, oy, oz, ix, iy, iz, lx, ly, lz, hx, hy, hz, pad):
                continue
            seen = False
            for j in range(n_cand):
                if cand[j] == p:
                    seen = True
                    break
            if seen:
                continue
            if n_cand == cand.shape[0]:
                return -1
            cand[n_cand] = p
            n_cand += 1
    return n_cand


@njit(cache=True)
def shadow_candidates(geom, ax, ay, az, cx, cy, cz, r_out, stack, cand):
    """The primitives that might meet a segment from the apex a to a point of the ball B(c, r_out), into
    ``cand``; returns their count, or -1 when there are more than ``len(cand)``.

    Such a segment a + t (p - a), t in [0, 1], |p - c| <= r_out, stays within t r_out of the axis point
    a + t (c - a). Cut the axis into SHADOW_PIECES pieces [t_k, t_k+1]: the part of this shadow over piece k lies in
    the capsule around the piece with radius t_k+1 r_out (``_capsule_candidates``), thin near the apex where the
    walls around a window or door come closest. Any primitive that blocks such a segment is in the list."""
    wx, wy, wz = (cx - ax) / SHADOW_PIECES, (cy - ay) / SHADOW_PIECES, (cz - az) / SHADOW_PIECES
    n_cand = 0
    for k in range(SHADOW_PIECES):
        pad = r_out * (k + 1) / SHADOW_PIECES + SHADOW_SLACK
        n_cand = _capsule_candidates(geom, ax + k * wx, ay + k * wy, az + k * wz, wx, wy, wz, pad, stack, cand,
                                     n_cand)
        if n_cand < 0:
            return -1
    return n_cand


@njit(cache=True, inline="always")
def _clear_column(geom, starts, ex, ey, ez, c, r_out, t0, t1, stack, cand, out, j):
    """out[:, j]: the segments starts[i] -> e clear? Candidates listed once for the shadow of e into B(c, r_out)."""
    kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn = geom[5:]
    n_cand = shadow_candidates(geom, ex, ey, ez, c[0], c[1], c[2], r_out, stack, cand)
    for i in range(starts.shape[0]):
        ox, oy, oz = starts[i, 0], starts[i, 1], starts[i, 2]
        dx, dy, dz = ex - ox, ey - oy, ez - oz
        if n_cand < 0:
            out[i, j] = not segment_blocked(geom, ox, oy, oz, dx, dy, dz, t0, t1, stack)
            continue
        clear = True
        for k in range(n_cand):
            if _primitive_hit(kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn, cand[k], ox, oy, oz, dx, dy, dz, t0,
                              t1):
                clear = False
                break
        out[i, j] = clear


@njit(cache=True)
def _bounding_ball(points):
    c = np.empty(3)
    for a in range(3):
        c[a] = 0.5 * (points[:, a].min() + points[:, a].max())
    r = 0.0
    for i in range(points.shape[0]):
        q = (points[i, 0] - c[0]) ** 2 + (points[i, 1] - c[1]) ** 2 + (points[i, 2] - c[2]) ** 2
        if q > r:
            r = q
    return c, np.sqrt(r) * (1.0 + 1e-12)


@njit(cache=True)
def clear_matrix_serial(geom, starts, ends, t0, t1, out):
    """out[i, j] = ``segments_clear`` of starts[i] -> ends[j], for every pair. All segments into one end point lie
    in the shadow of that point into the starts' bounding ball, so its candidate primitives are listed once
    (``shadow_candidates``) and each of its segments is tested against them only (the same predicates as the
    BVH walk, so the same answers); the BVH when there are too many."""
    stack = np.empty(STACK_SIZE, dtype=np.int64)
    cand = np.empty(SHADOW_MAX_CANDIDATES, dtype=np.int64)
    c, r_out = _bounding_ball(starts)
    for j in range(ends.shape[0]):
        _clear_column(geom, starts, ends[j, 0], ends[j, 1], ends[j, 2], c, r_out, t0, t1, stack, cand, out, j)


@njit(cache=True, parallel=True)
def clear_matrix_parallel(geom, starts, ends, t0, t1, out):
    c, r_out = _bounding_ball(starts)
    n = ends.shape[0]
    n_chunks = (n + 15) // 16
    for ch in prange(n_chunks):
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        cand = np.empty(SHADOW_MAX_CANDIDATES, dtype=np.int64)
        for j in range(ch * 16, min(n, (ch + 1) * 16)):
            _clear_column(geom, starts, ends[j, 0], ends[j, 1], ends[j, 2], c, r_out, t0, t1, stack, cand, out, j)


@njit(cache=True, parallel=True)
def clear_pairs_packed(geom, points, pad, reach, t0, t1, packed):
    """Upper triangle of the symmetric "segment clear" relation between points, bit-packed: for i < j with
    |p_i - p_j| <= reach + pad_i + pad_j and points[i] -> points[j] clear, bit j of row i is set (row i's byte
    j >> 3, mask 0x80 >> (j & 7), as ``np.packbits``). Returns (pairs tested, bits set). Rows are dealt to the
    threads from both ends (0, n-1, 1, n-2, ...) so the triangle's work is balanced; a thread writes its rows only."""
    n = points.shape[0]
    counts = np.zeros(n, dtype=np.int64)
    tested = np.zeros(n, dtype=np.int64)
    for k in prange(n):
        i = k // 2 if k % 2 == 0 else n - 1 - k // 2
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        ox, oy, oz = points[i, 0], points[i, 1], points[i, 2]
        for j in range(i + 1, n):
            dx, dy, dz = points[j, 0] - ox, points[j, 1] - oy, points[j, 2] - oz
            if np.sqrt(dx * dx + dy * dy + dz * dz) > reach + pad[i] + pad[j]:
                continue
            tested[i] += 1
            if not segment_blocked(geom, ox, oy, oz, dx, dy, dz, t0, t1, stack):
                packed[i, j >> 3] |= np.uint8(0x80 >> (j & 7))
                counts[i] += 1
    return tested.sum(), counts.sum()


@njit(cache=True)
def _count_visible(geom, ax, ay, az, ux, uy, uz, cos_half, half_angle, rng, cx, cy, cz, r, r_out, unit, t0, t1,
                   need, stack, cand):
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
    # The few primitives near the shadow of the ball are the only ones any ray can meet: test each ray against
    # them instead of walking the BVH (the same predicates, so the same answer); too many: the BVH. (Written out
    # here and in _clear_column: one shared inline helper for the two made this kernel 2x slower, measured.)
    n_cand = shadow_candidates(geom, ax, ay, az, cx, cy, cz, r_out, stack, cand)
    kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn = geom[5:]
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
        if n_cand < 0:
            blocked = segment_blocked(geom, ax, ay, az, dx, dy, dz, t0, t1, stack)
        else:
            blocked = False
            for k in range(n_cand):
                if _primitive_hit(kind, ref, box_lo, box_hi, sph, tv0, te1, te2, tn, cand[k], ax, ay, az, dx, dy, dz,
                                  t0, t1):
                    blocked = True
                    break
        if not blocked:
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
    cand = np.empty(SHADOW_MAX_CANDIDATES, dtype=np.int64)
    c = np.cos(half_angle)
    r_out = _sample_radius(r, unit)
    for i in range(apexes.shape[0]):
        out[i] = _count_visible(geom, apexes[i, 0], apexes[i, 1], apexes[i, 2], axes[i, 0], axes[i, 1], axes[i, 2],
                                c, half_angle, rng, center[0], center[1], center[2], r, r_out, unit, t0, t1, need,
                                stack, cand)


@njit(cache=True, parallel=True)
def visible_counts_parallel(geom, apexes, axes, half_angle, rng, center, r, unit, t0, t1, need, out):
    c = np.cos(half_angle)
    r_out = _sample_radius(r, unit)
    n = apexes.shape[0]
    n_chunks = (n + 15) // 16
    for ch in prange(n_chunks):
        stack = np.empty(STACK_SIZE, dtype=np.int64)
        cand = np.empty(SHADOW_MAX_CANDIDATES, dtype=np.int64)
        for i in range(ch * 16, min(n, (ch + 1) * 16)):
            out[i] = _count_visible(geom, apexes[i, 0], apexes[i, 1], apexes[i, 2], axes[i, 0], axes[i, 1],
                                    axes[i, 2], c, half_angle, rng, center[0], center[1], center[2], r, r_out,
                                    unit, t0, t1, need, stack, cand)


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
