"""Exact minimum enclosing sphere (smallest ball containing a point set) in 3-D.

Algorithm: Welzl's randomised algorithm in Gaertner's *move-to-front* form.

``mtf(end, S)`` returns the smallest ball that contains the first ``end`` points of the (re-ordered) list
and has every point of the support set ``S`` on its boundary. It scans the prefix; whenever a point ``p``
lies outside the current ball, the ball is recomputed as ``mtf(i, S + {p})`` (Welzl's lemma: if ``p`` is not
in the smallest ball of the rest, it is on the boundary of the smallest ball of all) and ``p`` is moved to the
front of the list, so that "important" points are met early by later scans. The recursion depth is bounded
by the support size (at most 4 in 3-D), never by the number of points, so 100k points are no problem. The
scans for the first outside point are vectorised with numpy, in chunks of growing size.

Support-set balls: for an affinely independent support ``s_0..s_{k-1}`` (k <= 4) the smallest ball through
all of them has its centre in their affine hull, ``c = s_0 + sum_j lambda_j v_j`` with ``v_j = s_j - s_0``; the
conditions ``|c - s_j| = |c - s_0|`` give the Gram system ``(V V^T) lambda = |v_j|^2 / 2``, solved in float64.
A point that is (numerically) in the affine hull of the current support is never pushed (the system would be
singular; in exact arithmetic Welzl's invariant means such a point cannot be needed), which makes the method
robust to duplicates and to collinear / coplanar inputs.

Tolerances: a point counts as outside when it exceeds the radius by more than ``1e-12 * scale`` (scale = the
extent of the input), and after the run the reported radius is the true maximum distance from the centre to
every input point, so the returned ball always contains every point (up to the rounding of one distance).
A final check re-runs the algorithm with the worst point moved to the front if some point were outside by
more than the tolerance (Gaertner's pivoting; it never triggers on ordinary inputs).
"""

from __future__ import annotations

import numpy as np

from .primitives import Sphere

_REL_TOL = 1e-12  # outside test, relative to the input extent
_AFFINE_TOL = 1e-10  # minimal distance to the support's affine hull, relative to the input extent
_FIRST_CHUNK = 256


def minimum_enclosing_sphere(points, rng: np.random.Generator | int | None = None) -> Sphere:
    """The smallest ball containing every row of ``points`` (N, 3).

    ``rng``: a numpy Generator or an integer seed for the random initial order (the result does not depend
    on it beyond rounding); ``None`` uses a fixed seed, so the function is deterministic.
    Raises ``ValueError`` for empty input, a wrong shape, or non-finite coordinates.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.size == 3:
        pts = pts.reshape(1, 3)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {np.shape(points)}")
    if pts.shape[0] == 0:
        raise ValueError("minimum_enclosing_sphere needs at least one point")
    if not np.all(np.isfinite(pts)):
        bad = int(np.argmax(~np.all(np.isfinite(pts), axis=1)))
        raise ValueError(f"points must be finite; row {bad} is {pts[bad]}")

    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(0 if rng is None else rng)

    # Work in coordinates centred on the bounding box: better conditioning of the Gram solves.
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    origin = 0.5 * (lo + hi)
    scale = float(np.max(hi - lo))
    if scale == 0.0:  # all points identical
        return Sphere(center=pts[0], radius=0.0)
    local = pts - origin
    work = local[rng.permutation(len(local))].copy()
    solver = _Welzl(work, scale)

    center = None
    for _ in range(8):  # pivoting rounds; one is the rule
        center, _r2 = solver.mtf(len(work), [])
        d = np.sqrt(np.sum((local - center) ** 2, axis=1))
        worst = int(np.argmax(d))
        radius = float(d[worst])
        if radius <= np.sqrt(max(_r2, 0.0)) + 4 * _REL_TOL * scale:
            break
        # Move the worst point to the front and try again.
        idx = int(np.flatnonzero(np.all(work == local[worst], axis=1))[0])
        p = work[idx].copy()
        work[1 : idx + 1] = work[0:idx].copy()
        work[0] = p
    world_center = center + origin
    d = np.sqrt(np.sum((pts - world_center) ** 2, axis=1))  # in the caller's coordinates: containment holds
    return Sphere(center=world_center, radius=float(d.max()))


def circumscribed_ball(support: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and squared radius of the smallest ball with all ``support`` points (k, 3), k <= 4, on its
    boundary. The points must be affinely independent; raises ``np.linalg.LinAlgError`` otherwise."""
    s = np.asarray(support, dtype=np.float64)
    if len(s) == 0:
        return np.zeros(3), -1.0
    if len(s) == 1:
        return s[0].copy(), 0.0
    v = s[1:] - s[0]
    gram = v @ v.T
    lam = np.linalg.solve(gram, 0.5 * np.diag(gram))
    center = s[0] + lam @ v
    r2 = float(np.max(np.sum((s - center) ** 2, axis=1)))
    return center, r2


class _Welzl:
    """Move-to-front Welzl on an (N, 3) array that is re-ordered in place."""

    def __init__(self, pts: np.ndarray, scale: float):
        self.pts = pts
        self.tol = _REL_TOL * scale
        self.aff_tol = _AFFINE_TOL * scale

    def mtf(self, end: int, support: list) -> tuple[np.ndarray, float]:
        center, r2 = circumscribed_ball(np.array(support).reshape(-1, 3))
        if len(support) == 4:
            return center, r2
        i = 0
        while i < end:
            j = self._first_outside(i, end, center, r2)
            if j < 0:
                break
            p = self.pts[j].copy()
            if self._independent(support, p):
                center, r2 = self.mtf(j, support + [p])
                self.pts[1 : j + 1] = self.pts[0:j].copy()  # move p to the front
                self.pts[0] = p
            i = j + 1
        return center, r2

    def _first_outside(self, start: int, end: int, center: np.ndarray, r2: float) -> int:
        """Index of the first point in [start, end) outside the ball by more than the tolerance, or -1."""
        if r2 < 0.0:
            return start if start < end else -1
        limit = (np.sqrt(r2) + self.tol) ** 2
        chunk = _FIRST_CHUNK
        i = start
        while i < end:
            k = min(end, i + chunk)
            d2 = np.sum((self.pts[i:k] - center) ** 2, axis=1)
            out = np.flatnonzero(d2 > limit)
            if len(out):
                return i + int(out[0])
            i = k
            chunk *= 2
        return -1

    def _independent(self, support: list, p: np.ndarray) -> bool:
        """Is ``p`` farther than the tolerance from the affine hull of ``support``?"""
        if not support:
            return True
        s0 = support[0]
        w = p - s0
        if len(support) == 1:
            return float(np.linalg.norm(w)) > self.aff_tol
        v = np.array(support[1:]) - s0
        q, _ = np.linalg.qr(v.T)  # orthonormal basis of the support directions (3, k-1)
        resid = w - q @ (q.T @ w)
        return float(np.linalg.norm(resid)) > self.aff_tol
