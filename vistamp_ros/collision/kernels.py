"""Numba kernels of the fast collision tier (robot vs scene, self pairs, workspace), built on ``primitives.py``
(exact sphere / box / triangle overlap tests) and ``grid.py`` (the static uniform-grid broadphase).

A robot is given as primitives fixed to its collision links, in link frames:

* balls ``sph (S, 4)`` = (x, y, z, r), sorted by link, link l owning ``sph[link_start[l]:link_start[l+1]]``;
* oriented boxes ``rbox_c (B, 3)`` centre, ``rbox_h (B, 3)`` half extents (axes = the link's axes), sorted by link
  (``box_start``) -- used for links that *are* boxes (the mobile base), whose ball cover would overshoot;
* per link a bounding ball (``link_bc (L, 3)`` local centre, ``link_br (L,)``) for the self-pair prefilter and
  the link-level skip of step 2;
* ``floor (S,)`` / ``rbox_floor (B,)``: whether the primitive must stay above ``ws_lo[2]``.

Per state (link poses (L, 4, 4) -> world primitives), the state is valid iff

1. every primitive lies inside [ws_lo, ws_hi] (a box via its world AABB, centre +- |R| h, which is exact for
   containment in an axis-aligned box), the lower z bound only where ``floor`` is set;
2. no primitive touches a scene obstacle (grid query, first hit exits); a link whose bounding ball lies inside
   the workspace (floor bound included) and touches no obstacle skips its balls' tests of steps 1 and 2 (on the
   cell's path states 5 %, on random states 20 %, in free space 50 % more states/s);
3. for each pair (a, b) in ``pairs`` not certified free by its table (``pair_tables.py``; ``tab_off[p] < 0`` =
   no table) and whose bounding balls meet, no primitive of a touches one of b.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from vistamp_ros.collision.grid import SceneGrid, obb_hits_grid, obbs_hit_scene, sphere_hits_grid, spheres_hit_scene
from vistamp_ros.collision.primitives import (
    closest_point_triangle,
    obb_obb,
    obb_triangle,
    sphere_aabb,
    sphere_obb,
    sphere_sphere,
    sphere_triangle,
)
from vistamp_ros.robot.kinematics import _chain_frames

TWO_PI = 2.0 * np.pi

__all__ = ["SceneGrid", "spheres_hit_scene", "obbs_hit_scene", "closest_point_triangle", "sphere_aabb",
           "sphere_sphere", "sphere_triangle", "sphere_obb", "obb_obb", "obb_triangle",
           "check_segments", "check_segments_parallel", "check_edge"]


@njit(cache=True, inline="always")
def _xf(P, lk, x, y, z, k):
    """Coordinate k of the point (x, y, z) of link lk mapped by its pose P[lk] (P: (L, 4, 4))."""
    return P[lk, k, 0] * x + P[lk, k, 1] * y + P[lk, k, 2] * z + P[lk, k, 3]


@njit(cache=True, inline="always")
def _table_free(q, off, k, n, qi, data):
    """Certified-free lookup (pair_tables.py): cell of (q_j mod 2 pi) on an n^k grid."""
    idx = 0
    for i in range(k):
        x = q[qi[i]]
        x -= TWO_PI * np.floor(x / TWO_PI)
        c = min(max(int(x * (n / TWO_PI)), 0), n - 1)
        idx = idx * n + c
    return data[off + idx] == 0


@njit(cache=True)
def _state_valid(P, q, wc, wb, wR, sph, floor, link_start, rbox_c, rbox_h, rbox_floor, box_start, link_bc, link_br,
                 pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo, ws_hi, box_lo, box_hi, box_c, box_h, osph, tris,
                 origin, inv, dims, cell_start, cell_items, cell_clear):
    """One state q with link poses P (L,4,4); wc (S,3), wb (B,3), wR (B,3,3) are scratch for world primitives."""
    n_links = link_start.shape[0] - 1
    for lk in range(n_links):
        for bq in range(box_start[lk], box_start[lk + 1]):
            for a in range(3):
                wb[bq, a] = _xf(P, lk, rbox_c[bq, 0], rbox_c[bq, 1], rbox_c[bq, 2], a)
                for c in range(3):
                    wR[bq, a, c] = P[lk, a, c]
            for a in range(3):
                e = (abs(wR[bq, a, 0]) * rbox_h[bq, 0] + abs(wR[bq, a, 1]) * rbox_h[bq, 1]
                     + abs(wR[bq, a, 2]) * rbox_h[bq, 2])
                if wb[bq, a] + e > ws_hi[a] or ((a < 2 or rbox_floor[bq]) and wb[bq, a] - e < ws_lo[a]):
                    return False
            if obb_hits_grid(wb[bq], wR[bq], rbox_h[bq], box_lo, box_hi, box_c, box_h, osph, tris, origin, inv, dims,
                             cell_start, cell_items, cell_clear):
                return False
        s0, s1 = link_start[lk], link_start[lk + 1]
        if s1 == s0:
            continue
        # The link's bounding ball inside the workspace (floor bound included) and touching no obstacle: so is
        # every ball of the link, whose own tests are skipped (their world centres are still needed by the pairs).
        bx = _xf(P, lk, link_bc[lk, 0], link_bc[lk, 1], link_bc[lk, 2], 0)
        by = _xf(P, lk, link_bc[lk, 0], link_bc[lk, 1], link_bc[lk, 2], 1)
        bz = _xf(P, lk, link_bc[lk, 0], link_bc[lk, 1], link_bc[lk, 2], 2)
        br = link_br[lk]
        clear = (bx - br >= ws_lo[0] and bx + br <= ws_hi[0] and by - br >= ws_lo[1] and by + br <= ws_hi[1]
                 and bz - br >= ws_lo[2] and bz + br <= ws_hi[2]
                 and not sphere_hits_grid(bx, by, bz, br, box_lo, box_hi, box_c, box_h, osph, tris, origin, inv, dims,
                                          cell_start, cell_items, cell_clear))
        for s in range(s0, s1):
            r = sph[s, 3]
            cx = _xf(P, lk, sph[s, 0], sph[s, 1], sph[s, 2], 0)
            cy = _xf(P, lk, sph[s, 0], sph[s, 1], sph[s, 2], 1)
            cz = _xf(P, lk, sph[s, 0], sph[s, 1], sph[s, 2], 2)
            wc[s, 0] = cx
            wc[s, 1] = cy
            wc[s, 2] = cz
            if clear:
                continue
            if cx - r < ws_lo[0] or cx + r > ws_hi[0] or cy - r < ws_lo[1] or cy + r > ws_hi[1]:
                return False
            if cz + r > ws_hi[2] or (floor[s] and cz - r < ws_lo[2]):
                return False
            if sphere_hits_grid(cx, cy, cz, r, box_lo, box_hi, box_c, box_h, osph, tris, origin, inv, dims,
                                cell_start, cell_items, cell_clear):
                return False
    for p in range(pairs.shape[0]):
        a = pairs[p, 0]
        b = pairs[p, 1]
        if tab_off[p] >= 0 and _table_free(q, tab_off[p], tab_k[p], tab_n[p], tab_q[p], tab_data):
            continue
        if not sphere_sphere(_xf(P, a, link_bc[a, 0], link_bc[a, 1], link_bc[a, 2], 0),
                             _xf(P, a, link_bc[a, 0], link_bc[a, 1], link_bc[a, 2], 1),
                             _xf(P, a, link_bc[a, 0], link_bc[a, 1], link_bc[a, 2], 2), link_br[a],
                             _xf(P, b, link_bc[b, 0], link_bc[b, 1], link_bc[b, 2], 0),
                             _xf(P, b, link_bc[b, 0], link_bc[b, 1], link_bc[b, 2], 1),
                             _xf(P, b, link_bc[b, 0], link_bc[b, 1], link_bc[b, 2], 2), link_br[b]):
            continue
        for s in range(link_start[a], link_start[a + 1]):
            for t in range(link_start[b], link_start[b + 1]):
                if sphere_sphere(wc[s, 0], wc[s, 1], wc[s, 2], sph[s, 3], wc[t, 0], wc[t, 1], wc[t, 2], sph[t, 3]):
                    return False
            for bq in range(box_start[b], box_start[b + 1]):
                if sphere_obb(wc[s, 0], wc[s, 1], wc[s, 2], sph[s, 3], wb[bq], wR[bq], rbox_h[bq]):
                    return False
        for bq in range(box_start[a], box_start[a + 1]):
            for t in range(link_start[b], link_start[b + 1]):
                if sphere_obb(wc[t, 0], wc[t, 1], wc[t, 2], sph[t, 3], wb[bq], wR[bq], rbox_h[bq]):
                    return False
            for u in range(box_start[b], box_start[b + 1]):
                if obb_obb(wb[bq], wR[bq], rbox_h[bq], wb[u], wR[u], rbox_h[u]):
                    return False
    return True


@njit(cache=True)
def check_segments(Q, poses, seg_start, sph, floor, link_start, rbox_c, rbox_h, rbox_floor, box_start, link_bc,
                   link_br, pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo, ws_hi, box_lo, box_hi, box_c, box_h,
                   osph, tris, origin, inv, dims, cell_start, cell_items, cell_clear, out):
    """Segment e = states ``seg_start[e]:seg_start[e+1]`` of ``Q (N, dof)`` / ``poses (N, L, 4, 4)``, checked in
    stored order; ``out[e]`` = all of them valid (stops at the first invalid one).  Returns the number of states
    checked.  ``states_valid`` passes one state per segment, ``edge_valid`` / ``edges_valid`` one edge per segment."""
    checked = 0
    wc = np.empty((sph.shape[0], 3))
    wb = np.empty((rbox_c.shape[0], 3))
    wR = np.empty((rbox_c.shape[0], 3, 3))
    for e in range(seg_start.shape[0] - 1):
        ok = True
        for n in range(seg_start[e], seg_start[e + 1]):
            checked += 1
            if not _state_valid(poses[n], Q[n], wc, wb, wR, sph, floor, link_start, rbox_c, rbox_h, rbox_floor,
                                box_start, link_bc, link_br, pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo,
                                ws_hi, box_lo, box_hi, box_c, box_h, osph, tris, origin, inv, dims, cell_start,
                                cell_items, cell_clear):
                ok = False
                break
        out[e] = ok
    return checked


@njit(cache=True, parallel=True)
def check_segments_parallel(Q, poses, seg_start, sph, floor, link_start, rbox_c, rbox_h, rbox_floor, box_start,
                            link_bc, link_br, pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo, ws_hi, box_lo,
                            box_hi, box_c, box_h, osph, tris, origin, inv, dims, cell_start, cell_items, cell_clear, out):
    """``check_segments`` on chunks of segments spread over all cores (a separate function, not a second
    compilation of the same one: numba's on-disk cache does not tell parallel and serial builds apart)."""
    n_seg = seg_start.shape[0] - 1
    n_chunks = min(n_seg, 64)
    counts = np.zeros(n_chunks, dtype=np.int64)
    for c in prange(n_chunks):
        lo = c * n_seg // n_chunks
        hi = (c + 1) * n_seg // n_chunks
        counts[c] = check_segments(Q, poses, seg_start[lo:hi + 1], sph, floor, link_start, rbox_c, rbox_h, rbox_floor,
                                   box_start, link_bc, link_br, pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo,
                                   ws_hi, box_lo, box_hi, box_c, box_h, osph, tris, origin, inv, dims, cell_start,
                                   cell_items, cell_clear, out[lo:hi])
    return counts.sum()


@njit(cache=True)
def check_edge(q0, q1, n, jtype, qidx, origin, axis, link_frame, sph, floor, link_start, rbox_c, rbox_h, rbox_floor,
               box_start, link_bc, link_br, pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo, ws_hi, box_lo, box_hi,
               box_c, box_h, osph, tris, origin_g, inv, dims, cell_start, cell_items, cell_clear):
    """The straight edge q0 -> q1 at states t = i / n, fused: each state is interpolated, put through FK
    (``robot.kinematics._chain_frames``) and checked only when reached, in ``common.bisection_order`` (end state,
    start, then midpoints coarse to fine), so a colliding edge usually exits after a few states and FK is never
    computed for states that are not checked.  n = 0 checks q1 alone.  Returns the number of states checked, negated
    if one was invalid."""
    n_links = link_frame.shape[0]
    F = np.empty((jtype.shape[0] + 1, 3, 4))
    P = np.zeros((n_links, 4, 4))
    for k in range(n_links):
        P[k, 3, 3] = 1.0
    wc = np.empty((sph.shape[0], 3))
    wb = np.empty((rbox_c.shape[0], 3))
    wR = np.empty((rbox_c.shape[0], 3, 3))
    q = np.empty_like(q0)
    qa = np.empty(2 * n + 2, dtype=np.int64)  # breadth-first queue of grid intervals (< 2n are ever pushed)
    qb = np.empty(2 * n + 2, dtype=np.int64)
    qa[0], qb[0] = 0, n
    head, tail = 0, 1
    checked = 0
    k_next = 0  # 0: the end state n, 1: the start 0, then midpoints from the queue
    while True:
        if k_next == 0:
            i = n
            k_next = 1
        elif k_next == 1:
            if n == 0:  # n = 0: the single state q1 (``FastChecker.state_valid``)
                return checked
            i = 0
            k_next = 2
        else:
            i = -1
            while head < tail:
                a, b = qa[head], qb[head]
                head += 1
                if b - a >= 2:
                    i = (a + b) // 2
                    qa[tail], qb[tail] = a, i
                    qa[tail + 1], qb[tail + 1] = i, b
                    tail += 2
                    break
            if i < 0:
                return checked
        if i == n:
            for d in range(q0.shape[0]):
                q[d] = q1[d]
        else:
            t = i / n
            for d in range(q0.shape[0]):
                q[d] = q0[d] + t * (q1[d] - q0[d])
        _chain_frames(q, jtype, qidx, origin, axis, F)
        for k in range(n_links):
            f = link_frame[k]
            for r in range(3):
                for c in range(4):
                    P[k, r, c] = F[f, r, c]
        checked += 1
        if not _state_valid(P, q, wc, wb, wR, sph, floor, link_start, rbox_c, rbox_h, rbox_floor, box_start, link_bc,
                            link_br, pairs, tab_off, tab_k, tab_n, tab_q, tab_data, ws_lo, ws_hi, box_lo, box_hi,
                            box_c, box_h, osph, tris, origin_g, inv, dims, cell_start, cell_items, cell_clear):
            return -checked
