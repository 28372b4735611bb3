"""Exact primitive tests vs independent references (numpy brute force, trimesh, coal)."""

import coal
import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from vistamp_ros.collision.primitives import (
    closest_point_triangle,
    obb_obb,
    obb_triangle,
    sphere_aabb,
    sphere_obb,
    sphere_sphere,
    sphere_triangle,
)


def test_closest_point_triangle_matches_trimesh():
    rng = np.random.default_rng(1)
    tris = rng.normal(size=(3000, 3, 3))
    pts = rng.normal(size=(3000, 3)) * 2.0
    ours = np.array([closest_point_triangle(*p, t) for p, t in zip(pts, tris)])
    ref = trimesh.triangles.closest_point(tris, pts)
    np.testing.assert_allclose(np.linalg.norm(ours - pts, axis=1), np.linalg.norm(ref - pts, axis=1), atol=1e-9)


def test_closest_point_degenerate_triangle_is_finite():
    collinear = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    np.testing.assert_allclose(closest_point_triangle(1.5, 1.0, 0.0, collinear), [1.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(closest_point_triangle(0.0, 0.0, 2.0, np.zeros((3, 3))), [0, 0, 0])


def test_sphere_aabb_sphere_and_triangle_vs_brute_force():
    rng = np.random.default_rng(2)
    lo = rng.uniform(-2, 2, (2000, 3))
    hi = lo + rng.uniform(0.005, 0.6, (2000, 3))
    c = 0.5 * (lo + hi) + rng.uniform(-0.8, 0.8, (2000, 3))
    r = rng.uniform(0.0, 0.6, 2000)
    got = np.array([sphere_aabb(*c[i], r[i], *lo[i], *hi[i]) for i in range(2000)])
    ref = np.linalg.norm(np.clip(c, lo, hi) - c, axis=1) <= r
    np.testing.assert_array_equal(got, ref)
    assert 0.1 < got.mean() < 0.9
    assert sphere_aabb(0.0, 0.0, 0.0, 0.0, -1, -1, -1, 1, 1, 1)  # solid: a centre inside always collides

    c2 = c + rng.uniform(-1, 1, c.shape)
    got = np.array([sphere_sphere(*c[i], r[i], *c2[i], r[i]) for i in range(2000)])
    np.testing.assert_array_equal(got, np.linalg.norm(c - c2, axis=1) <= 2 * r)

    tris = rng.uniform(-2, 2, (2000, 1, 3)) + rng.uniform(-0.4, 0.4, (2000, 3, 3))
    c = tris.mean(axis=1) + rng.uniform(-0.8, 0.8, (2000, 3))
    got = np.array([sphere_triangle(*c[i], r[i], tris[i]) for i in range(2000)])
    dt = np.linalg.norm(trimesh.triangles.closest_point(tris, c) - c, axis=1)
    safe = np.abs(dt - r) > 1e-9  # grazing cases within rounding are not compared
    np.testing.assert_array_equal(got[safe], (dt <= r)[safe])
    assert 0.1 < got.mean() < 0.9
    flat = np.array([[-1.0, -1, 0], [1, -1, 0], [0, 1, 0]])
    assert sphere_triangle(0, 0, 0.1, 0.1, flat) and not sphere_triangle(0, 0, 0.1, 0.0999, flat)


def _random_boxes(rng, n):
    R = Rotation.random(n, random_state=rng).as_matrix()
    return rng.uniform(-0.5, 0.5, (n, 3)), R, rng.uniform(0.01, 0.4, (n, 3))


def _coal_box(h):
    return coal.Box(*(2 * h))


def _coal_triangle(tri):
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(1, 3)
    bvh.addVertices(np.ascontiguousarray(tri))
    bvh.addTriangles(np.array([[0, 1, 2]]))
    bvh.endModel()
    return bvh


def _coal_dist(g1, R1, t1, g2, R2, t2):
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    return coal.distance(g1, coal.Transform3s(R1, t1), g2, coal.Transform3s(R2, t2), req, res)


def test_sphere_obb_vs_coal():
    rng = np.random.default_rng(3)
    b, R, h = _random_boxes(rng, 1500)
    c = b + rng.uniform(-0.5, 0.5, (1500, 3))
    r = rng.uniform(0.001, 0.3, 1500)
    got = np.array([sphere_obb(*c[i], r[i], b[i], R[i], h[i]) for i in range(1500)])
    dist = np.array([_coal_dist(coal.Sphere(r[i]), np.eye(3), c[i], _coal_box(h[i]), R[i], b[i]) for i in range(1500)])
    safe = np.abs(dist) > 1e-6
    np.testing.assert_array_equal(got[safe], (dist <= 0)[safe])
    assert 0.1 < got.mean() < 0.9


def test_obb_obb_vs_coal():
    rng = np.random.default_rng(4)
    ca, Ra, ha = _random_boxes(rng, 3000)
    cb, Rb, hb = _random_boxes(rng, 3000)
    got = np.array([obb_obb(ca[i], Ra[i], ha[i], cb[i], Rb[i], hb[i]) for i in range(3000)])
    dist = np.array([_coal_dist(_coal_box(ha[i]), Ra[i], ca[i], _coal_box(hb[i]), Rb[i], cb[i]) for i in range(3000)])
    safe = np.abs(dist) > 1e-6
    np.testing.assert_array_equal(got[safe], (dist <= 0)[safe])
    assert 0.2 < got.mean() < 0.8
    # parallel boxes touching face to face count as overlapping
    assert obb_obb(np.zeros(3), np.eye(3), np.ones(3), np.array([2.0, 0, 0]), np.eye(3), np.ones(3))
    assert not obb_obb(np.zeros(3), np.eye(3), np.ones(3), np.array([2.001, 0, 0]), np.eye(3), np.ones(3))


def test_obb_triangle_vs_coal():
    rng = np.random.default_rng(5)
    b, R, h = _random_boxes(rng, 3000)
    tris = b[:, None, :] + rng.uniform(-0.4, 0.4, (3000, 1, 3)) + rng.uniform(-0.4, 0.4, (3000, 3, 3))
    got = np.array([obb_triangle(b[i], R[i], h[i], tris[i]) for i in range(3000)])
    dist = np.array([_coal_dist(_coal_box(h[i]), R[i], b[i], _coal_triangle(tris[i]), np.eye(3), np.zeros(3))
                     for i in range(3000)])
    safe = np.abs(dist) > 1e-6
    np.testing.assert_array_equal(got[safe], (dist <= 0)[safe])
    assert 0.2 < got.mean() < 0.8
    # a triangle fully inside the box overlaps it (no surface contact needed)
    assert obb_triangle(np.zeros(3), np.eye(3), np.ones(3), np.array([[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]))
