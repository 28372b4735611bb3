"""Shortcutting keeps the endpoints, keeps every segment valid and does not lengthen the path."""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.shortcut import furthest_visible, path_length, remove_redundant, shortcut

DISCS = np.array([[0.0, 0.0, 1.0], [2.5, 1.5, 0.6]])  # (cx, cy, r) obstacles in the plane


def state_valid(q):
    return bool(np.all(np.linalg.norm(q[:2] - DISCS[:, :2], axis=1) > DISCS[:, 2]))


class EdgeChecker:
    """Exact segment-vs-disc test (closest point of the segment to each centre), counting calls."""

    def __init__(self):
        self.calls = 0

    def __call__(self, a, b):
        self.calls += 1
        a, b = np.asarray(a, float), np.asarray(b, float)
        d = b - a
        for cx, cy, r in DISCS:
            c = np.array([cx, cy])
            t = 0.0 if not d.any() else np.clip(np.dot(c - a, d) / np.dot(d, d), 0.0, 1.0)
            if np.linalg.norm(a + t * d - c) <= r:
                return False
        return True


def _detour(n=60):
    """A valid wiggly path from (-2, 0) to (2, 0) around the unit disc above it, with many waypoints."""
    ang = np.linspace(np.pi, 0.0, n)
    rad = 1.6 + 0.25 * np.sin(7 * ang)
    pts = np.stack([2.0 * np.cos(ang), rad * np.sin(ang)], axis=1)
    pts[0], pts[-1] = [-2.0, 0.0], [2.0, 0.0]
    return pts


def _all_valid(path, edge):
    return all(edge(a, b) for a, b in zip(path[:-1], path[1:]))


def test_shortcut_keeps_endpoints_validity_and_shortens():
    edge = EdgeChecker()
    path = _detour()
    assert _all_valid(path, edge)
    out = shortcut(path, edge, np.random.default_rng(0), max_iters=300, time_budget=10.0)
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert _all_valid(out, edge)
    assert all(state_valid(q) for q in out)
    assert path_length(out) < 0.9 * path_length(path)
    assert len(out) < len(path)
    # cannot beat the shortest path around the disc: two tangents + arc = 2 sqrt(3) + pi/3
    assert path_length(out) >= 2 * np.sqrt(3.0) + np.pi / 3 - 1e-9


def test_shortcut_is_deterministic_and_respects_weights():
    path = _detour()
    a = shortcut(path, EdgeChecker(), np.random.default_rng(5), max_iters=100)
    b = shortcut(path, EdgeChecker(), np.random.default_rng(5), max_iters=100)
    assert np.array_equal(a, b)
    w = np.array([1.0, 5.0])
    c = shortcut(path, EdgeChecker(), np.random.default_rng(5), max_iters=100, weights=w)
    assert path_length(c, w) <= path_length(path, w)


def test_free_space_collapses_to_a_segment_and_trivial_paths():
    edge = EdgeChecker()
    path = np.array([[-3.0, -3.0], [-2.0, -2.5], [-1.0, -2.8], [0.0, -2.5], [1.0, -3.0]])
    out = shortcut(path, edge, np.random.default_rng(1), max_iters=0)  # only the greedy passes
    assert np.array_equal(out, path[[0, -1]])
    two = np.array([[0.0, 2.0], [1.0, 2.0]])
    assert np.array_equal(shortcut(two, edge, np.random.default_rng(0)), two)
    dup = np.array([[0.0, 2.0], [0.0, 2.0], [1.0, 2.0], [1.0, 2.0]])
    assert np.array_equal(remove_redundant(dup, edge), two)


def test_invalid_shortcuts_are_never_taken():
    calls = []

    def never(a, b):  # only the original edges are allowed
        calls.append(1)
        return False

    path = _detour(20)
    out = shortcut(path, never, np.random.default_rng(2), max_iters=50)
    assert np.array_equal(out, path)
    assert len(calls) > 0


def test_max_idle_stops_after_attempts_that_gain_nothing():
    path = _detour(40)
    never = EdgeChecker()
    never_valid = lambda a, b: (never(a, b), False)[1]  # noqa: E731 - every shortcut is refused
    out = shortcut(path, never_valid, np.random.default_rng(0), max_iters=500, time_budget=10.0, max_idle=7)
    np.testing.assert_array_equal(out, path)
    # the furthest-visible pass tries every later waypoint from each one, (K-1)(K-2)/2 checks; then at most 7
    # idle random attempts (one check each: the new segment fails first) and K - 2 redundant-waypoint checks
    k = len(path)
    assert (k - 1) * (k - 2) // 2 <= never.calls <= (k - 1) * (k - 2) // 2 + 7 + k - 2
    # on a path that shortens, the idle stop ends the random phase long before max_iters
    edge = EdgeChecker()
    shortcut(path, edge, np.random.default_rng(0), max_iters=300, time_budget=10.0, max_idle=None)
    edge_idle = EdgeChecker()
    idle_run = shortcut(path, edge_idle, np.random.default_rng(0), max_iters=300, time_budget=10.0, max_idle=10)
    assert _all_valid(idle_run, EdgeChecker()) and path_length(idle_run) < 0.9 * path_length(path)
    assert edge_idle.calls < edge.calls


def test_furthest_visible_keeps_the_furthest_valid_waypoint():
    """Each kept waypoint is joined to the previous one by a valid segment, and no later waypoint is: checked
    against the definition on the detour around the disc."""
    edge = EdgeChecker()
    path = _detour(40)
    out = furthest_visible(path, edge)
    assert np.array_equal(out[0], path[0]) and np.array_equal(out[-1], path[-1])
    assert 2 < len(out) < 8  # the disc blocks the straight line; a few tangent-like hops go around it
    assert _all_valid(out, edge)
    idx = [int(np.flatnonzero(np.all(path == q, axis=1))[0]) for q in out]
    assert idx == sorted(idx)
    for i, j in zip(idx[:-1], idx[1:]):
        assert not any(edge(path[i], path[k]) for k in range(j + 1, len(path)))
    # past the deadline the path is kept as it is
    np.testing.assert_array_equal(furthest_visible(path, edge, deadline=0.0), path)


def _on_segment(p, u, v, tol=1e-9):
    d = v - u
    t = np.clip(np.dot(p - u, d) / max(np.dot(d, d), 1e-300), 0.0, 1.0)
    return np.linalg.norm(u + t * d - p) <= tol


def test_every_output_segment_lies_on_a_checked_segment():
    """The partial segments at the cut points are not re-checked: each output segment must lie on an input
    segment or on a segment ``edge_valid`` accepted, end points included."""
    accepted = []
    edge = EdgeChecker()

    def recording(a, b):
        ok = edge(a, b)
        if ok:
            accepted.append((np.array(a, float), np.array(b, float)))
        return ok

    path = _detour(50)
    checked = list(zip(path[:-1], path[1:]))
    out = shortcut(path, recording, np.random.default_rng(3), max_iters=200, time_budget=10.0)
    assert len(out) < len(path)
    for p, q in zip(out[:-1], out[1:]):
        assert any(_on_segment(p, u, v) and _on_segment(q, u, v) for u, v in checked + accepted)
    assert _all_valid(out, EdgeChecker())


def test_min_relative_gain_skips_checks_of_small_cuts():
    """Cuts gaining less than the share of the current length are not checked; the result stays valid."""
    path = _detour(60)
    edge = EdgeChecker()
    out = shortcut(path, edge, np.random.default_rng(1), max_iters=300, time_budget=10.0, min_relative_gain=0.02)
    assert _all_valid(out, EdgeChecker()) and path_length(out) < 0.9 * path_length(path)
    plain = EdgeChecker()
    shortcut(path, plain, np.random.default_rng(1), max_iters=300, time_budget=10.0)
    assert edge.calls < plain.calls
    # a share of 1 can never be gained: only the greedy and redundant-waypoint passes check anything
    none = EdgeChecker()
    skipped = shortcut(path, none, np.random.default_rng(1), max_iters=300, time_budget=10.0, min_relative_gain=1.0)
    zero = EdgeChecker()
    shortcut(path, zero, np.random.default_rng(1), max_iters=0, time_budget=10.0)
    assert none.calls == zero.calls
    assert _all_valid(skipped, EdgeChecker())
