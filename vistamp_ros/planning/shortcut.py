"""Path shortening: a greedy furthest-visible pass, random shortcuts, then a pass that drops redundant waypoints.

The greedy pass (``furthest_visible``) goes first because roadmap paths have many short edges (30-40 waypoints
for a 9 rad path): from the last kept waypoint it tries the waypoints from the far end backwards and keeps the
first straight segment ``edge_valid`` accepts. A segment through an obstacle usually fails within its first few
bisection states, so the long search costs little next to the valid segments, and only one valid (full-length)
check is paid per kept waypoint; checking every waypoint in order instead (``remove_redundant`` on the raw path)
re-checks ever longer valid segments, ~O(K) full checks.

A path is a joint-space polyline (K, dof) whose consecutive segments passed ``edge_valid``. Each random step picks
two points at uniformly random arc-length positions s_a < s_b (each on some segment, so possibly in a segment's
interior) and replaces the sub-path between them by the straight segment, provided that ``edge_valid`` accepts the
new segment. The two partial segments that now end/start at the cut points are not re-checked: each lies on an
accepted segment, whose checked states cover it at the same spacing, and its new end point a (or b) is an end of
the accepted new segment, so it passed too. Every segment of the output is therefore covered by checked states
at ``edge_valid``'s spacing, as an accepted segment is; the first and last waypoints never change. (Skipping the
two partial checks saves ~30 % of the shortening time on roadmap paths and changes no result.) The final pass walks
the path and skips waypoint i whenever the segment from the last kept waypoint to waypoint i + 1 is valid.

Lengths use the weighted Euclidean metric ``|| w * dq ||`` (w = 1 by default), as the roadmap does.
"""

from __future__ import annotations

import time

import numpy as np


def path_length(path: np.ndarray, weights=None) -> float:
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2:
        return 0.0
    d = np.diff(path, axis=0) * (1.0 if weights is None else np.asarray(weights))
    return float(np.sum(np.linalg.norm(d, axis=1)))


def _dedupe(path: np.ndarray) -> np.ndarray:
    """Drop waypoints exactly equal to their predecessor (a constant path keeps its two endpoints)."""
    if len(path) < 2:
        return path
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(path[1:] != path[:-1], axis=1)
    out = path[keep]
    return out if len(out) >= 2 else path[[0, -1]]


def _point_at(path: np.ndarray, cum: np.ndarray, s: float) -> tuple[int, np.ndarray]:
    """(segment index i, point) for arc length s: the point lies on segment path[i] -> path[i+1]."""
    i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(path) - 2))
    seg = cum[i + 1] - cum[i]
    t = 0.0 if seg <= 0 else (s - cum[i]) / seg
    return i, path[i] + np.clip(t, 0.0, 1.0) * (path[i + 1] - path[i])


def shortcut(path, edge_valid, rng: np.random.Generator, max_iters: int = 200, time_budget: float = 1.0,
             weights=None, min_gain: float = 1e-9, max_idle: int | None = None,
             min_relative_gain: float = 0.0) -> np.ndarray:
    """Shorten ``path`` (K, dof); returns a new (K', dof) path with the same first and last waypoints.

    ``edge_valid(q0, q1) -> bool`` checks a straight segment. A random shortcut is only checked when it would
    shorten the path by more than ``min_gain`` and by more than ``min_relative_gain`` times its current length
    (nearly collinear cuts gain little and are the most expensive to check: they are usually valid, so every
    state of them is checked). Stops after ``max_iters`` random attempts,
    ``max_idle`` attempts in a row that shortened nothing (as OMPL's ``maxEmptySteps``; None: never) or
    ``time_budget`` seconds (shared with the greedy pass before them), then runs the redundant-waypoint pass
    (which is not time-limited: at most K - 2 checks).
    """
    path = np.array(path, dtype=np.float64, copy=True)
    if path.ndim != 2:
        raise ValueError(f"path must be (K, dof), got shape {path.shape}")
    if len(path) <= 2:
        return path
    w = np.ones(path.shape[1]) if weights is None else np.asarray(weights, dtype=np.float64)
    first, last = path[0].copy(), path[-1].copy()
    path = _dedupe(path)
    deadline = time.perf_counter() + max(0.0, float(time_budget))
    path = furthest_visible(path, edge_valid, deadline)
    idle = 0
    for _ in range(int(max_iters)):
        if len(path) <= 2 or time.perf_counter() > deadline or (max_idle is not None and idle >= max_idle):
            break
        idle += 1
        seg = np.linalg.norm(np.diff(path, axis=0) * w, axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        total = cum[-1]
        if total <= 0:
            break
        s_a, s_b = np.sort(rng.random(2) * total)
        i, a = _point_at(path, cum, s_a)
        j, b = _point_at(path, cum, s_b)
        if j <= i:  # both on one segment: nothing to gain
            continue
        new_len = float(np.linalg.norm((b - a) * w))
        if (s_b - s_a) - new_len <= max(min_gain, min_relative_gain * total):
            continue
        if not edge_valid(a, b):
            continue
        path = _dedupe(np.concatenate([path[: i + 1], a[None], b[None], path[j + 1 :]]))
        idle = 0
    path = remove_redundant(path, edge_valid)
    path[0], path[-1] = first, last
    return path


def furthest_visible(path, edge_valid, deadline: float = np.inf) -> np.ndarray:
    """Greedy pass: from the last kept waypoint, keep the furthest later waypoint joined to it by a valid straight
    segment (trying from the end backwards; the next waypoint is joined by the path's own segment). Past the
    deadline the rest of the path is kept as it is."""
    path = _dedupe(np.asarray(path, dtype=np.float64))
    last = len(path) - 1
    kept, i = [0], 0
    while i < last:
        j = i + 1
        if time.perf_counter() <= deadline:
            for k in range(last, i + 1, -1):
                if edge_valid(path[i], path[k]):
                    j = k
                    break
        kept.append(j)
        i = j
    return path[kept]


def remove_redundant(path, edge_valid) -> np.ndarray:
    """Greedy pass: drop waypoint i when the segment (last kept, path[i+1]) is valid. Endpoints are kept."""
    path = _dedupe(np.asarray(path, dtype=np.float64))
    if len(path) <= 2:
        return path.copy()
    kept = [path[0]]
    for i in range(1, len(path) - 1):
        if edge_valid(kept[-1], path[i + 1]):
            continue
        kept.append(path[i])
    kept.append(path[-1])
    return np.array(kept)
