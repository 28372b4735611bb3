"""minimum_enclosing_sphere vs brute force over support subsets, degenerate inputs, and an optimality
certificate (centre in the convex hull of the boundary points, checked with scipy's linprog) for large sets."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
from scipy.optimize import linprog

from vistamp_ros.geometry.enclosing_sphere import circumscribed_ball, minimum_enclosing_sphere


def candidate_ball(sub: np.ndarray):
    """Smallest ball through all points of ``sub`` (1..4 points), or None if they are affinely dependent."""
    if len(sub) == 1:
        return sub[0], 0.0
    v = sub[1:] - sub[0]
    if np.linalg.matrix_rank(v, tol=1e-9 * max(1.0, np.abs(v).max())) < len(v):
        return None
    c, r2 = circumscribed_ball(sub)
    return c, np.sqrt(r2)


def brute_force_meb(pts: np.ndarray):
    scale = max(1.0, np.ptp(pts, axis=0).max())
    best = (None, np.inf)
    for k in (1, 2, 3, 4):
        for idx in combinations(range(len(pts)), k):
            ball = candidate_ball(pts[list(idx)])
            if ball is None:
                continue
            c, r = ball
            if r < best[1] and np.all(np.linalg.norm(pts - c, axis=1) <= r + 1e-9 * scale):
                best = (c, r)
    return best


def center_in_hull_of_support(pts, center, radius, rel=1e-9) -> bool:
    """Optimality (KKT) certificate: the centre is a convex combination of the points on the boundary."""
    d = np.linalg.norm(pts - center, axis=1)
    sup = pts[d >= radius * (1 - rel) - 1e-12]
    A_eq = np.vstack([sup.T, np.ones(len(sup))])
    b_eq = np.append(center, 1.0)
    res = linprog(np.zeros(len(sup)), A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    if res.status != 0:
        return False
    return np.allclose(sup.T @ res.x, center, atol=1e-8 * max(1.0, radius))


def check_against_brute(pts):
    s = minimum_enclosing_sphere(pts)
    c, r = brute_force_meb(pts)
    assert s.radius == pytest.approx(r, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(s.center, c, atol=1e-7 * max(1.0, r))
    assert np.all(np.linalg.norm(pts - s.center, axis=1) <= s.radius)


@pytest.mark.parametrize("seed", range(6))
def test_small_random_sets_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    for n in range(1, 13):
        pts = rng.normal(size=(n, 3)) * rng.uniform(0.01, 10.0) + rng.normal(size=3) * 5
        check_against_brute(pts)


def test_degenerate_configurations():
    rng = np.random.default_rng(3)
    # one point
    s = minimum_enclosing_sphere([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(s.center, [1, 2, 3])
    assert s.radius == 0.0
    # a single point given as (3,)
    assert minimum_enclosing_sphere(np.array([1.0, 2.0, 3.0])).radius == 0.0
    # one point repeated
    s = minimum_enclosing_sphere(np.tile([1.0, -2.0, 0.5], (50, 1)))
    assert s.radius == 0.0
    # two points
    s = minimum_enclosing_sphere([[0, 0, 0], [2, 0, 0]])
    np.testing.assert_allclose(s.center, [1, 0, 0])
    assert s.radius == pytest.approx(1.0)
    # collinear
    t = rng.uniform(-1, 3, 40)
    pts = np.outer(t, [1.0, 2.0, -0.5]) + [0.3, 0.1, 0.2]
    s = minimum_enclosing_sphere(pts)
    a, b = pts[np.argmin(t)], pts[np.argmax(t)]
    np.testing.assert_allclose(s.center, (a + b) / 2, atol=1e-12)
    assert s.radius == pytest.approx(np.linalg.norm(b - a) / 2, rel=1e-12)
    # coplanar (small sets: against brute force; the brute force skips coplanar 4-subsets correctly)
    for n in (3, 5, 9, 12):
        pts = np.column_stack([rng.normal(size=(n, 2)), np.full(n, 0.7)])
        check_against_brute(pts)
    # a tilted plane
    basis = np.linalg.qr(rng.normal(size=(3, 3)))[0][:, :2]
    check_against_brute(rng.normal(size=(10, 2)) @ basis.T + 1.0)
    # duplicates mixed in
    base = rng.normal(size=(5, 3))
    check_against_brute(base[rng.integers(0, 5, 12)])
    # cocircular and cospherical lattices
    grid = np.array([[x, y, z] for x in (0, 1, 2) for y in (0, 1, 2) for z in (0, 1, 2)], float)
    s = minimum_enclosing_sphere(grid)
    np.testing.assert_allclose(s.center, [1, 1, 1], atol=1e-12)
    assert s.radius == pytest.approx(np.sqrt(3.0), rel=1e-12)
    square = np.array([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]] * 3, float)
    s = minimum_enclosing_sphere(square)
    np.testing.assert_allclose(s.center, 0, atol=1e-12)
    assert s.radius == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("kind", ["gauss", "cube", "sphere_surface", "flat", "clusters"])
def test_large_sets_certificate(kind):
    rng = np.random.default_rng(42)
    n = 100_000
    if kind == "gauss":
        pts = rng.normal(size=(n, 3))
    elif kind == "cube":
        pts = rng.uniform(-1, 1, (n, 3)) * [1.0, 2.0, 0.5]
    elif kind == "sphere_surface":
        pts = rng.normal(size=(n, 3))
        pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    elif kind == "flat":
        pts = np.column_stack([rng.normal(size=(n, 2)), np.zeros(n)])
    else:
        pts = rng.normal(size=(20, 3))[rng.integers(0, 20, n)] + rng.normal(scale=1e-3, size=(n, 3))
    pts = pts + 100.0  # away from the origin: tests the internal re-centring
    s = minimum_enclosing_sphere(pts)
    d = np.linalg.norm(pts - s.center, axis=1)
    assert np.all(d <= s.radius)
    assert center_in_hull_of_support(pts, s.center, s.radius)
    sup = pts[d >= s.radius * (1 - 1e-9)]
    if len(sup) <= 12:  # random inputs: the support is small, recompute it by brute force
        _c, r = brute_force_meb(sup)
        assert s.radius == pytest.approx(r, rel=1e-9)
    if kind == "sphere_surface":
        np.testing.assert_allclose(s.center, 100.0, atol=1e-3)
        assert s.radius == pytest.approx(1.0, abs=1e-6)


def test_certificate_detects_a_non_optimal_ball():
    """The certificate used above is not vacuous: a shifted enclosing ball fails it."""
    pts = np.random.default_rng(0).normal(size=(500, 3))
    s = minimum_enclosing_sphere(pts)
    c = s.center + [0.05, 0, 0]
    r = np.linalg.norm(pts - c, axis=1).max()
    assert not center_in_hull_of_support(pts, c, r)


def test_deterministic_and_order_independent():
    pts = np.random.default_rng(8).normal(size=(2000, 3))
    a = minimum_enclosing_sphere(pts)
    b = minimum_enclosing_sphere(pts)
    np.testing.assert_array_equal(a.center, b.center)
    assert a.radius == b.radius
    c = minimum_enclosing_sphere(pts[::-1], rng=np.random.default_rng(123))
    assert c.radius == pytest.approx(a.radius, rel=1e-12)
    np.testing.assert_allclose(c.center, a.center, atol=1e-9)


@pytest.mark.parametrize("bad", [np.zeros((0, 3)), [[0, 0, np.nan]], [[0, 0, 0], [np.inf, 0, 0]],
                                 np.zeros((4, 2)), np.zeros((2, 3, 3))])
def test_invalid_input(bad):
    with pytest.raises(ValueError):
        minimum_enclosing_sphere(bad)
