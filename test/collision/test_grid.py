"""The grid broadphase gives exactly the answers of a brute force without broadphase."""

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from vistamp_ros.collision.grid import SceneGrid, obbs_hit_scene, spheres_hit_scene
from vistamp_ros.collision.primitives import obb_obb, obb_triangle, sphere_obb

EMPTY = (np.zeros((0, 2, 3)), np.zeros((0, 4)), np.zeros((0, 3, 3)))


def _random_scene(rng, n_boxes=40, n_spheres=15, n_tris=60, span=2.0):
    lo = rng.uniform(-span, span, (n_boxes, 3))
    boxes = np.stack([lo, lo + rng.uniform(0.005, 0.6, (n_boxes, 3))], axis=1)
    spheres = np.c_[rng.uniform(-span, span, (n_spheres, 3)), rng.uniform(0.0, 0.3, n_spheres)]
    tris = rng.uniform(-span, span, (n_tris, 1, 3)) + rng.uniform(-0.4, 0.4, (n_tris, 3, 3))
    return boxes, spheres, tris


def _brute_spheres(centers, radii, boxes, spheres, tris):
    """No broadphase: every ball vs every primitive, numpy / trimesh code independent of the kernels."""
    gap = np.maximum(0.0, np.maximum(boxes[None, :, 0] - centers[:, None], centers[:, None] - boxes[None, :, 1]))
    hit = (np.linalg.norm(gap, axis=2) <= radii[:, None]).any(axis=1)
    d = np.linalg.norm(centers[:, None] - spheres[None, :, :3], axis=2)
    hit |= (d <= radii[:, None] + spheres[None, :, 3]).any(axis=1)
    for t in tris:
        q = trimesh.triangles.closest_point(np.repeat(t[None], len(centers), 0), centers)
        hit |= np.linalg.norm(q - centers, axis=1) <= radii
    return hit


def _brute_obbs(c, R, h, boxes, spheres, tris):
    eye = np.eye(3)
    out = np.zeros(len(c), dtype=bool)
    for m in range(len(c)):
        out[m] = (any(obb_obb(c[m], R[m], h[m], 0.5 * (b[0] + b[1]), eye, 0.5 * (b[1] - b[0])) for b in boxes)
                  or any(sphere_obb(*s[:3], s[3], c[m], R[m], h[m]) for s in spheres)
                  or any(obb_triangle(c[m], R[m], h[m], t) for t in tris))
    return out


@pytest.mark.parametrize("cell", [0.05, 0.2, 1.0, 10.0])
def test_sphere_queries_match_brute_force(cell):
    rng = np.random.default_rng(3)
    scene = _random_scene(rng)
    # grid smaller than the scene: objects and queries outside it must still be found (clamped cells)
    grid = SceneGrid(*scene, [-1.5, -1.5, -1.5], [1.5, 1.5, 1.5], cell)
    c = rng.uniform(-2.5, 2.5, (4000, 3))
    r = rng.uniform(0.0, 0.6, 4000)
    ref = _brute_spheres(c, r, *scene)
    np.testing.assert_array_equal(spheres_hit_scene(c, r, *grid.args()), ref)
    assert 0.1 < ref.mean() < 0.9


@pytest.mark.parametrize("cell", [0.1, 0.7])
def test_obb_queries_match_brute_force(cell):
    rng = np.random.default_rng(4)
    scene = _random_scene(rng)
    grid = SceneGrid(*scene, [-1.5, -1.5, -1.5], [1.5, 1.5, 1.5], cell)
    n = 600
    c = rng.uniform(-2.5, 2.5, (n, 3))
    R = Rotation.random(n, random_state=rng).as_matrix()
    h = rng.uniform(0.01, 0.3, (n, 3))
    ref = _brute_obbs(c, R, h, *scene)
    np.testing.assert_array_equal(obbs_hit_scene(c, R, h, *grid.args()), ref)
    assert 0.1 < ref.mean() < 0.9


def test_empty_scene_and_single_kinds():
    rng = np.random.default_rng(5)
    empty = SceneGrid(*EMPTY, [0, 0, 0], [1, 1, 1], 0.1)
    assert not spheres_hit_scene(rng.uniform(0, 1, (10, 3)), np.full(10, 0.5), *empty.args()).any()
    scene = _random_scene(rng)
    for kind in range(3):
        parts = list(EMPTY)
        parts[kind] = scene[kind]
        grid = SceneGrid(*parts, [-2, -2, -2], [2, 2, 2], 0.25)
        c = rng.uniform(-2.5, 2.5, (1000, 3))
        r = rng.uniform(0.0, 0.3, 1000)
        np.testing.assert_array_equal(spheres_hit_scene(c, r, *grid.args()), _brute_spheres(c, r, *parts))


def test_bad_input_raises():
    with pytest.raises(ValueError, match="hi < lo"):
        SceneGrid(np.array([[[0, 0, 0], [-1, 1, 1]]], float), *EMPTY[1:], [0] * 3, [1] * 3, 0.1)
    with pytest.raises(ValueError, match="non-finite"):
        SceneGrid(EMPTY[0], np.array([[0, 0, np.nan, 1.0]]), EMPTY[2], [0] * 3, [1] * 3, 0.1)
    with pytest.raises(ValueError, match="cell_size"):
        SceneGrid(*EMPTY, [0] * 3, [1] * 3, 0.0)
    with pytest.raises(ValueError, match="empty grid"):
        SceneGrid(*EMPTY, [0] * 3, [1, 0, 1], 0.1)


def test_chessboard_clearance_matches_brute_force():
    rng = np.random.default_rng(6)
    boxes, spheres, tris = _random_scene(rng, n_boxes=6, n_spheres=3, n_tris=4)
    grid = SceneGrid(boxes, spheres, tris, [-2.5, -2.5, -2.5], [2.5, 2.5, 2.5], 0.3)
    dims = grid.dims
    occupied = np.argwhere((np.diff(grid.cell_start) > 0).reshape(dims))
    cells = np.argwhere(np.ones(dims, dtype=bool))
    ref = np.abs(cells[:, None, :] - occupied[None]).max(axis=2).min(axis=1)
    np.testing.assert_array_equal(grid.cell_clear, ref)
    assert ref.max() >= 3  # the scene leaves some empty space
