"""numba kernels of the VI-tree build (Alg. 2): one call classifies a whole level of nodes.

``classify_nodes`` does, for every node box of a level and with no Python in the loop, what the per-node
recursion of Alg. 2 does: draw the in-samples and out-samples, drop those inside obstacles, evaluate the outward
VI with early termination and decide leaf / solid leaf / split. Nodes of a level are independent, so they run
under ``prange``. Each node draws its samples from its own splitmix64 stream, seeded from the injected
``numpy.random.Generator``: the tree depends on the seed only, never on the thread count or the schedule.

Every obstacle that can matter to a node lies in its *reach box* ``[lo - R, hi + R] & workspace``, the convex box
that holds the node, all of its out-samples and every segment between them. Each node first gathers the
obstacles meeting that box; the tests below then loop over those only (same answers, fewer candidates).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from vistamp_ros.scene.solids import in_boxes_or_balls, in_single_obstacle, parity_inside
from vistamp_ros.visibility.kernels import clear_matrix_serial

SHADOW_S_MARGIN = 1e-6  # crossing parameter kept away from the segment ends (the occluder's end margins)
SHADOW_XY_MARGIN = 1e-9  # crossing region kept strictly inside the blocking box (rounding of the occluder)
SAMPLE_ROUNDS = 8  # rejection rounds for the out-samples (2 x needed candidates per round)

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_INV_2_53 = 1.0 / 9007199254740992.0


@njit(cache=True, inline="always")
def _uniform(state):
    """Next double in [0, 1) of the splitmix64 stream whose state is ``state[0]`` (Steele et al., 2014)."""
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * _INV_2_53


@njit(cache=True, inline="always")
def meets_span(x, alo, ahi, lo, hi):
    """Does the box [lo, hi] meet the AABB of the point x and the box [alo, ahi] (closed)?"""
    for a in range(3):
        if hi[a] < min(x[a], alo[a]) or lo[a] > max(x[a], ahi[a]):
            return False
    return True


@njit(cache=True)
def hull_free(x, alo, ahi, olo, ohi, n_slices):
    """For each point x_i: True if the convex hull of x_i and the box [alo, ahi] meets no obstacle AABB.

    The hull is the union over t in [0, 1] of the boxes (1 - t) x + t [alo, ahi], whose corners move linearly in t,
    so over a slice [t_k, t_k+1] it lies in the AABB of the two end boxes. A point whose K slice boxes overlap no
    obstacle AABB (closed test) is seen by every point of [alo, ahi]: no ray is needed.
    """
    n, m = x.shape[0], olo.shape[0]
    out = np.ones(n, dtype=np.bool_)
    slo = np.empty(3)
    shi = np.empty(3)
    near = np.empty(m, dtype=np.int64)
    for i in range(n):
        # only obstacles meeting the AABB of x and A (which holds every slice box) can meet a slice box
        n_near = 0
        for b in range(m):
            if meets_span(x[i], alo, ahi, olo[b], ohi[b]):
                near[n_near] = b
                n_near += 1
        for k in range(n_slices):
            t0 = k / n_slices
            t1 = (k + 1) / n_slices
            for a in range(3):
                l0 = (1.0 - t0) * x[i, a] + t0 * alo[a]
                l1 = (1.0 - t1) * x[i, a] + t1 * alo[a]
                h0 = (1.0 - t0) * x[i, a] + t0 * ahi[a]
                h1 = (1.0 - t1) * x[i, a] + t1 * ahi[a]
                slo[a] = min(l0, l1)
                shi[a] = max(h0, h1)
            for q in range(n_near):
                b = near[q]
                if (slo[0] <= ohi[b, 0] and olo[b, 0] <= shi[0] and slo[1] <= ohi[b, 1] and olo[b, 1] <= shi[1]
                        and slo[2] <= ohi[b, 2] and olo[b, 2] <= shi[2]):
                    out[i] = False
                    break
            if not out[i]:
                break
    return out


@njit(cache=True)
def shadow_blocked(x, alo, ahi, blo, bhi):
    """For each point x_i: True if one obstacle box blocks every segment from x_i to every point of [alo, ahi].

    Sufficient condition: for some box O, axis k and plane c in {O.lo_k, O.hi_k} lying strictly between x_k and
    the whole of A = [alo, ahi] along k, every segment x -> a crosses the plane at x + s (a - x), s = (c - x_k) /
    (a_k - x_k); along each other axis j the crossing coordinate x_j + s (a_j - x_j) is monotone in a_j and in a_k,
    so its range over A is spanned by A's corners. If that range lies inside O's extent on both other axes, every
    crossing point is in O, and the segment is blocked.
    """
    n, m = x.shape[0], blo.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for b in range(m):
            if not meets_span(x[i], alo, ahi, blo[b], bhi[b]):  # a blocking box meets every segment
                continue
            for k in range(3):
                for side in range(2):
                    c = blo[b, k] if side == 0 else bhi[b, k]
                    if x[i, k] < c and c < alo[k]:
                        pass
                    elif x[i, k] > c and c > ahi[k]:
                        pass
                    else:
                        continue
                    ok = True
                    for j in range(3):
                        if j == k:
                            continue
                        lo_j = np.inf
                        hi_j = -np.inf
                        for ck in range(2):
                            ak = alo[k] if ck == 0 else ahi[k]
                            sk = (c - x[i, k]) / (ak - x[i, k])
                            if sk < SHADOW_S_MARGIN or sk > 1.0 - SHADOW_S_MARGIN:
                                ok = False
                            for cj in range(2):
                                aj = alo[j] if cj == 0 else ahi[j]
                                p = x[i, j] + sk * (aj - x[i, j])
                                lo_j = min(lo_j, p)
                                hi_j = max(hi_j, p)
                        if not (ok and lo_j >= blo[b, j] + SHADOW_XY_MARGIN and hi_j <= bhi[b, j] - SHADOW_XY_MARGIN):
                            ok = False
                            break
                    if ok:
                        out[i] = True
                        break
                if out[i]:
                    break
            if out[i]:
                break
    return out


@njit(cache=True, inline="always")
def _rows_meeting(lo, hi, qlo, qhi):
    """Indices of the closed boxes [lo_b, hi_b] that meet the closed box [qlo, qhi]."""
    keep = np.empty(lo.shape[0], dtype=np.int64)
    n = 0
    for b in range(lo.shape[0]):
        if (lo[b, 0] <= qhi[0] and qlo[0] <= hi[b, 0] and lo[b, 1] <= qhi[1] and qlo[1] <= hi[b, 1]
                and lo[b, 2] <= qhi[2] and qlo[2] <= hi[b, 2]):
            keep[n] = b
            n += 1
    return keep[:n]


@njit(cache=True)
def _free_points(pts, blo, bhi, sph, mesh):
    """The rows of pts that lie in no obstacle (boxes, balls, closed meshes)."""
    inside = in_boxes_or_balls(pts, blo, bhi, sph)
    parity_inside(pts, mesh[0], mesh[1], mesh[2], mesh[3], mesh[4], mesh[5], inside)
    return pts[~inside]


@njit(cache=True)
def _sample_outside(lo, hi, rlo, rhi, R, need, state, blo, bhi, sph, mesh):
    """Up to ``need`` uniform free points of (box (+) B(R)) & workspace minus the (half-open) box: rejection from
    the reach box [rlo, rhi], ``SAMPLE_ROUNDS`` rounds of 2 x need candidates."""
    out = np.empty((need, 3))
    total = 0
    cand = np.empty((2 * need, 3))
    for _ in range(SAMPLE_ROUNDS):
        n = 0
        for i in range(2 * need):
            inside_box = True
            d2 = 0.0
            for a in range(3):
                p = rlo[a] + _uniform(state) * (rhi[a] - rlo[a])
                cand[n, a] = p
                inside_box = inside_box and lo[a] <= p < hi[a]
                d = max(lo[a] - p, p - hi[a], 0.0)
                d2 += d * d
            if not inside_box and d2 <= R * R:
                n += 1
        free = _free_points(cand[:n], blo, bhi, sph, mesh)
        take = min(len(free), need - total)
        out[total : total + take] = free[:take]
        total += take
        if total >= need:
            break
    return out[:total]


@njit(cache=True)
def _outward_vi(s_in, s_out, olo, ohi, blo, bhi, shortcuts, hull_slices, tau, first_rays, chunk_rays, geom, t0, t1,
                counters):
    """|seen by all| / |seen by any| of the out-samples, with early termination once the running ratio (an upper
    bound of the final one: "all" only shrinks, "any" only grows) is <= tau. Out-samples settled by the exact
    geometric tests (``hull_free``: seen by all; ``shadow_blocked``: seen by none) and those already seen by some
    but not all in-samples get no more rays. counters += (rays cast, rays saved by the geometric tests)."""
    n_in, n_out = s_in.shape[0], s_out.shape[0]
    all_seen = np.ones(n_out, dtype=np.bool_)
    any_seen = np.zeros(n_out, dtype=np.bool_)
    settled = np.zeros(n_out, dtype=np.bool_)
    if shortcuts:
        alo = np.empty(3)
        ahi = np.empty(3)
        for a in range(3):
            alo[a] = s_in[:, a].min()
            ahi[a] = s_in[:, a].max()
        free = hull_free(s_out, alo, ahi, olo, ohi, hull_slices)
        rest = np.flatnonzero(~free)
        hidden = np.zeros(n_out, dtype=np.bool_)
        hidden[rest] = shadow_blocked(s_out[rest], alo, ahi, blo, bhi)
        any_seen |= free  # seen by all
        all_seen &= ~hidden  # seen by none
        settled = free | hidden
        counters[1] += (free.sum() + hidden.sum()) * n_in
    start, rays = 0, first_rays
    while start < n_in:
        # settled points - seen by some but not all, or by the geometric tests - need no rays
        active = np.flatnonzero(~settled & (all_seen | ~any_seen))
        if len(active) == 0:
            break
        rows = max(2, min(rays, chunk_rays) // len(active))
        stop = min(n_in, start + rows)
        ends = s_out[active]
        vis = np.empty((stop - start, len(active)), dtype=np.bool_)
        clear_matrix_serial(geom, s_in[start:stop], ends, t0, t1, vis)
        counters[0] += vis.size
        for q in range(len(active)):
            j = active[q]
            col_all, col_any = True, False
            for r in range(stop - start):
                col_all = col_all and vis[r, q]
                col_any = col_any or vis[r, q]
            all_seen[j] = all_seen[j] and col_all
            any_seen[j] = any_seen[j] or col_any
        start = stop
        rays *= 2
        n_any = any_seen.sum()
        if n_any and (all_seen & any_seen).sum() / n_any <= tau:
            break
    n_any = any_seen.sum()
    return 1.0 if n_any == 0 else (all_seen & any_seen).sum() / n_any


@njit(cache=True)
def _classify(lo, hi, depth, seed, ws_lo, ws_hi, prm, shortcuts, obst, mesh, geom, t0, t1, counters, rep):
    """One node of Alg. 2 -> (is_leaf, is_solid, score); writes its representative point into ``rep``."""
    n_inside, n_outside, max_depth, hull_slices, first_rays, chunk_rays = (
        int(prm[0]), int(prm[1]), int(prm[2]), int(prm[3]), int(prm[4]), int(prm[5]))
    min_side, tau, R = prm[6], prm[7], prm[8]
    all_blo, all_bhi, all_sph, all_olo, all_ohi = obst
    for a in range(3):
        rep[a] = 0.5 * (lo[a] + hi[a])
    if in_single_obstacle(lo, hi, all_blo, all_bhi, all_sph):
        return True, True, np.nan
    rlo = np.maximum(lo - R, ws_lo)
    rhi = np.minimum(hi + R, ws_hi)
    ib = _rows_meeting(all_blo, all_bhi, rlo, rhi)
    blo, bhi = all_blo[ib], all_bhi[ib]
    sph = all_sph[_rows_meeting(all_sph[:, :3] - all_sph[:, 3:], all_sph[:, :3] + all_sph[:, 3:], rlo, rhi)]
    io = _rows_meeting(all_olo, all_ohi, rlo, rhi)
    olo, ohi = all_olo[io], all_ohi[io]
    state = np.array([seed], dtype=np.uint64)

    small = (hi - lo).max() < min_side or depth >= max_depth
    n_in = min(n_inside, 64) if small else n_inside
    s_in = np.empty((n_in, 3))
    for i in range(n_in):
        for a in range(3):
            s_in[i, a] = lo[a] + _uniform(state) * (hi[a] - lo[a])
    s_in = _free_points(s_in, blo, bhi, sph, mesh)
    if len(s_in) == 0:
        return True, True, np.nan
    if len(_free_points(rep.reshape(1, 3), blo, bhi, sph, mesh)) == 0:  # centre in an obstacle: nearest free sample
        best, best_d = 0, np.inf
        for i in range(len(s_in)):
            d = ((s_in[i] - rep) ** 2).sum()
            if d < best_d:
                best, best_d = i, d
        rep[:] = s_in[best]
    if small:
        return True, False, np.nan
    s_out = _sample_outside(lo, hi, rlo, rhi, R, n_outside, state, blo, bhi, sph, mesh)
    if len(s_out) == 0:
        # no free point outside the box within beam range: the root (whose outside is empty) must split; any
        # other box then sees nothing outside, i.e. all its points see the same (empty) set: VI := 1, a leaf
        root = True
        for a in range(3):
            root = root and lo[a] <= ws_lo[a] and hi[a] >= ws_hi[a]
        return (False, False, np.nan) if root else (True, False, 1.0)
    score = _outward_vi(s_in, s_out, olo, ohi, blo, bhi, shortcuts, hull_slices, tau, first_rays, chunk_rays, geom,
                        t0, t1, counters)
    return score > tau, False, score


@njit(cache=True, parallel=True)
def classify_nodes(lo, hi, depth, seeds, ws_lo, ws_hi, prm, shortcuts, obst, mesh, geom, t0, t1):
    """Alg. 2's decision for k independent node boxes [lo_i, hi_i]: (is_leaf, is_solid, score, representative
    point (k, 3), counters (k, 2) = rays cast / saved). ``prm`` = (n_inside, n_outside, max_depth, hull_slices,
    first_chunk_rays, rays_per_chunk, min_side, tau, beam_range); ``obst`` = (box lo, box hi, balls, obstacle AABB
    lo, hi); ``mesh`` = the closed meshes (v0, e1, e2, bounds lo, hi, triangle offsets). Nodes are dealt to the
    threads alternately (node 2i to the first half of the range) so neighbouring, similar boxes are spread out."""
    k = lo.shape[0]
    leaf = np.zeros(k, dtype=np.bool_)
    solid = np.zeros(k, dtype=np.bool_)
    score = np.full(k, np.nan)
    rep = np.empty((k, 3))
    counters = np.zeros((k, 2), dtype=np.int64)
    half = (k + 1) // 2
    for q in prange(k):
        i = 2 * q if q < half else 2 * (q - half) + 1
        leaf[i], solid[i], score[i] = _classify(lo[i], hi[i], depth[i], seeds[i], ws_lo, ws_hi, prm, shortcuts, obst,
                                                mesh, geom, t0, t1, counters[i], rep[i])
    return leaf, solid, score, rep, counters


@njit(cache=True)
def box_ball_fractions_grid(lo, hi, c, r, n, out):
    """out[b] = vol([lo_b, hi_b] & B(c, r)) / vol(B(c, r)) by the column quadrature of ``vi_tree.BallQuadrature``
    (an n x n midpoint grid of vertical columns, each clipped exactly along z; half-open in x and y). A box only
    visits the grid rows its x-range selects."""
    g = np.empty(n)
    for i in range(n):
        g[i] = (i + 0.5) / n * 2.0 - 1.0
    total = 0.0
    for i in range(n):
        for j in range(n):
            s = g[i] * g[i] + g[j] * g[j]
            if s < 1.0:
                total += 2.0 * r * np.sqrt(1.0 - s)
    for b in range(lo.shape[0]):
        acc = 0.0
        for i in range(n):
            x = c[0] + r * g[i]
            if not (lo[b, 0] <= x < hi[b, 0]):
                continue
            for j in range(n):
                y = c[1] + r * g[j]
                s = g[i] * g[i] + g[j] * g[j]
                if s >= 1.0 or not (lo[b, 1] <= y < hi[b, 1]):
                    continue
                h = np.sqrt(1.0 - s)
                length = min(c[2] + r * h, hi[b, 2]) - max(c[2] - r * h, lo[b, 2])
                if length > 0.0:
                    acc += length
        out[b] = acc / total


@njit(cache=True)
def query_nodes(boxes, children, is_leaf, is_solid, leaf_lo, leaf_hi, packed, c, r, n_grid):
    """Algorithm 3 compiled (``vi_tree.query_arrays``): (n,) accumulated fraction per node. The same traversal
    order (a stack, children pushed left then right), the same base boxes and the same visibility lists as the
    Python functions, so the same sums in the same order."""
    n, m = boxes.shape[0], packed.shape[0]
    stack = np.empty(n, dtype=np.int64)
    base = np.empty(n, dtype=np.int64)
    stack[0], top, n_base = 0, 1, 0
    r2 = r * r
    while top > 0:
        top -= 1
        v = stack[top]
        far = 0.0
        for a in range(3):
            d = max(abs(boxes[v, 0, a] - c[a]), abs(boxes[v, 1, a] - c[a]))
            far += d * d
        if is_leaf[v] or far <= r2:
            base[n_base] = v
            n_base += 1
            continue
        for k in range(2):
            ch = children[v, k]
            d2 = 0.0
            for a in range(3):
                d = max(max(boxes[ch, 0, a] - c[a], c[a] - boxes[ch, 1, a]), 0.0)
                d2 += d * d
            if d2 <= r2:
                stack[top] = ch
                top += 1
    base = base[:n_base]
    frac = np.empty(n_base)
    box_ball_fractions_grid(np.ascontiguousarray(boxes[base, 0]), np.ascontiguousarray(boxes[base, 1]), c, r,
                            n_grid, frac)
    acc = np.zeros(n)
    row_and = np.empty(packed.shape[1], dtype=np.uint8)
    csum = np.empty(m + 1, dtype=np.int64)
    for q in range(n_base):
        v = base[q]
        if not frac[q] > 0.0 or is_solid[v]:
            continue
        row_and[:] = 0xFF  # leaves seen by every leaf under v, then the nodes all of whose leaves are among them
        for row in range(leaf_lo[v], leaf_hi[v]):
            for byte in range(packed.shape[1]):
                row_and[byte] &= packed[row, byte]
        csum[0] = 0
        for leaf in range(m):
            csum[leaf + 1] = csum[leaf] + ((row_and[leaf >> 3] >> (7 - (leaf & 7))) & 1)
        for u in range(n):
            if csum[leaf_hi[u]] - csum[leaf_lo[u]] == leaf_hi[u] - leaf_lo[u]:
                acc[u] += frac[q]
    return acc
