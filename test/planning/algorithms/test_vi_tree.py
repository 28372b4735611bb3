"""VI-tree invariants (Algorithms 1-3), box-ball volumes, goal sampling and the cache."""

from __future__ import annotations

import os

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.vi_tree import (
    BallQuadrature,
    VITreeOptions,
    build_vi_tree,
    load_vi_tree,
    query,
    sample_goal_positions,
    save_vi_tree,
    vi_tree_key,
)
from vistamp_ros.planning.algorithms.vi_tree_reference import (box_ball_fractions, leaf_visibility, locate,
                                                               query_alg3, query_python, visibility_list,
                                                               visibility_lists_alg1)
from vistamp_ros.planning.cache_io import CorruptCacheError, StaleCacheError
from vistamp_ros.scene.solids import SolidTester
from vistamp_ros.scene.model import Scene
from vistamp_ros.visibility.raycast import Occluder

from ..conftest import wall_window_scene


def _vol(boxes):
    return np.prod(boxes[..., 1, :] - boxes[..., 0, :], axis=-1)


# ---------------------------------------------------------------------------------------------------- structure


def test_leaves_partition_the_workspace(wall_tree, wall_scene):
    leaves = wall_tree.boxes[wall_tree.leaf_nodes]
    ws = np.stack([wall_scene.workspace_lo, wall_scene.workspace_hi])
    assert np.isclose(_vol(leaves).sum(), _vol(ws), rtol=1e-12)
    # no two leaves overlap with positive volume
    lo = np.maximum(leaves[:, None, 0], leaves[None, :, 0])
    hi = np.minimum(leaves[:, None, 1], leaves[None, :, 1])
    overlap = np.prod(np.clip(hi - lo, 0, None), axis=-1)
    np.fill_diagonal(overlap, 0.0)
    assert overlap.max() < 1e-12
    # every random point lies in exactly one leaf, and locate() finds it
    pts = np.random.default_rng(0).uniform(ws[0], ws[1], size=(3000, 3))
    inside = np.all((pts[:, None] >= leaves[None, :, 0]) & (pts[:, None] < leaves[None, :, 1]), axis=2)
    assert np.all(inside.sum(axis=1) == 1)
    assert np.array_equal(wall_tree.leaf_nodes[np.argmax(inside, axis=1)], locate(wall_tree, pts))


def test_tree_structure_is_consistent(wall_tree):
    t = wall_tree
    internal = np.flatnonzero(~t.is_leaf)
    assert len(internal) == t.n_leaves - 1  # a full binary tree
    for v in internal:
        left, right = t.children[v]
        ax = t.split_axis[v]
        lo, hi = t.boxes[v]
        assert t.parent[left] == v and t.parent[right] == v and left > v and right > v
        assert ax == np.argmax(hi - lo)  # longest axis ...
        assert t.boxes[left, 1, ax] == t.boxes[right, 0, ax] == 0.5 * (lo[ax] + hi[ax])  # ... at the midpoint
        assert np.allclose(_vol(t.boxes[left]) + _vol(t.boxes[right]), _vol(t.boxes[v]))
    # leaf criterion: VI score above tau, or too small to split, or solid
    for v in t.leaf_nodes:
        side = np.max(t.boxes[v, 1] - t.boxes[v, 0])
        assert t.is_solid[v] or side < t.options.min_side or t.score[v] > t.options.tau
    # internal nodes were split because their score was <= tau (or their outside region was empty: the root)
    scores = t.score[internal]
    assert np.all(np.isnan(scores) | (scores <= t.options.tau))


def test_solid_leaves_lie_in_obstacles_and_see_nothing(wall_tree, wall_scene):
    solid = wall_tree.leaf_nodes[wall_tree.is_solid[wall_tree.leaf_nodes]]
    assert len(solid) > 0  # the 0.6 m pillar produces solid leaves
    tester = SolidTester(wall_scene)
    rng = np.random.default_rng(1)
    for v in solid:
        lo, hi = wall_tree.boxes[v]
        assert tester.contains(rng.uniform(lo, hi, size=(50, 3))).mean() > 0.95
        assert len(visibility_list(wall_tree, v)) == 0
    vis = leaf_visibility(wall_tree)
    assert not vis[wall_tree.node_leaf[solid]].any()


def test_leaf_visibility_is_symmetric_and_matches_rays(wall_tree, wall_occluder, wall_scene):
    vis = leaf_visibility(wall_tree)
    assert np.array_equal(vis, vis.T)
    assert not np.any(np.diag(vis))
    assert vis.sum() > 0
    pts = wall_tree.leaf_points
    i, j = np.nonzero(np.triu(vis, 1))
    assert np.all(wall_occluder.segments_clear(pts[i], pts[j]))
    # pairs not marked visible (and not pruned by range) are blocked
    boxes = wall_tree.boxes[wall_tree.leaf_nodes]
    hd = 0.5 * np.linalg.norm(boxes[:, 1] - boxes[:, 0], axis=1)
    live = ~wall_tree.is_solid[wall_tree.leaf_nodes]
    a, b = np.nonzero(np.triu(~vis, 1) & live[:, None] & live[None, :])
    near = np.linalg.norm(pts[a] - pts[b], axis=1) <= wall_tree.options.beam_range + hd[a] + hd[b]
    assert near.sum() > 0
    assert not np.any(wall_occluder.segments_clear(pts[a[near]], pts[b[near]]))
    # representative points are free and inside their leaves
    tester = SolidTester(wall_scene)
    assert not tester.contains(pts[live]).any()
    assert np.all((pts >= boxes[:, 0]) & (pts <= boxes[:, 1]))


def test_a_window_is_seen_through_and_the_wall_is_not(wall_tree):
    vis = leaf_visibility(wall_tree)
    leaf = wall_tree.node_leaf[locate(wall_tree, np.array([[1.0, 2.0, 1.2], [3.0, 2.0, 1.2],
                                                           [1.0, 0.2, 0.3], [3.0, 0.2, 0.3]]))]
    assert vis[leaf[0], leaf[1]]  # straight through the window
    assert not vis[leaf[2], leaf[3]]  # through the wall


@pytest.fixture(scope="module")
def alg1_lists(wall_tree):
    return visibility_lists_alg1(wall_tree)


def test_visibility_lists_equal_algorithm_1(wall_tree, alg1_lists):
    ref = alg1_lists
    lists = [set(visibility_list(wall_tree, v).tolist()) for v in range(wall_tree.n_nodes)]
    assert lists == ref
    assert any(lists[v] for v in np.flatnonzero(~wall_tree.is_leaf))  # internal nodes do get entries
    for v in np.flatnonzero(~wall_tree.is_leaf):
        left, right = wall_tree.children[v]
        assert lists[v] == lists[left] & lists[right]
    for a, la in enumerate(lists):  # symmetric, never self or ancestor
        assert a not in la
        for b in la:
            assert a in lists[b]


# ---------------------------------------------------------------------------------------------------- volumes


def test_box_ball_fractions_exact_cases():
    s = Sphere([0.3, -0.2, 1.0], 0.5)
    c = s.center
    big = np.array([c - 1, c + 1])
    half = np.array([[c[0], c[1] - 1, c[2] - 1], c + 1])
    octant = np.array([c, c + 1])
    far = np.array([c + 2, c + 3])
    f = box_ball_fractions(np.stack([big, half, octant, far]), s)
    assert f[0] == pytest.approx(1.0, abs=1e-12)
    assert f[1] == pytest.approx(0.5, abs=1e-12)
    assert f[2] == pytest.approx(0.125, abs=1e-12)
    assert f[3] == 0.0


def test_compiled_fractions_equal_the_column_sum():
    uv, h = BallQuadrature(64).columns()
    rng = np.random.default_rng(4)
    for _ in range(30):
        s = Sphere(rng.uniform(-1, 1, 3), float(rng.uniform(0.1, 1.0)))
        lo = rng.uniform(-1.5, 1.0, (5, 3))
        boxes = np.stack([lo, lo + rng.uniform(0.05, 1.5, (5, 3))], axis=1)
        xy, zlo, zhi = s.center[:2] + s.radius * uv, s.center[2] - s.radius * h, s.center[2] + s.radius * h
        for box, got in zip(boxes, box_ball_fractions(boxes, s, n_grid=64)):
            rect = np.all((xy >= box[0, :2]) & (xy < box[1, :2]), axis=1)
            want = np.clip(np.minimum(zhi, box[1, 2]) - np.maximum(zlo, box[0, 2]), 0, None)[rect].sum()
            assert got == pytest.approx(want / np.sum(2 * s.radius * h), abs=1e-13)


def test_box_ball_fractions_against_analytic_cap_and_monte_carlo():
    s = Sphere([0.0, 0.0, 0.0], 1.0)
    for h in (0.1, 0.5, 1.3):  # cap of height h: pi h^2 (3r - h) / 3
        box = np.array([[[-2, -2, 1 - h], [2, 2, 2]]])
        exact = np.pi * h * h * (3 - h) / 3 / s.volume()
        assert box_ball_fractions(box, s)[0] == pytest.approx(exact, abs=2e-4)
    rng = np.random.default_rng(5)
    mc = rng.normal(size=(400_000, 3))
    mc *= (rng.random(len(mc)) ** (1 / 3) / np.linalg.norm(mc, axis=1))[:, None]
    for _ in range(5):
        lo = rng.uniform(-1.2, 0.6, 3)
        box = np.array([lo, lo + rng.uniform(0.2, 1.5, 3)])
        est = np.mean(np.all((mc >= box[0]) & (mc < box[1]), axis=1))
        assert box_ball_fractions(box[None], s)[0] == pytest.approx(est, abs=5e-3)


def test_fractions_of_a_partition_sum_to_one(wall_tree):
    s = Sphere([1.95, 2.0, 1.2], 0.45)  # straddles the window: many leaves
    leaves = wall_tree.boxes[wall_tree.leaf_nodes]
    f = box_ball_fractions(leaves, s)
    assert (f > 0).sum() >= 4
    assert f.sum() == pytest.approx(1.0, abs=1e-9)


# ---------------------------------------------------------------------------------------------------- query


def test_query_target_inside_one_leaf(wall_tree):
    t = wall_tree
    sizes = np.min(t.boxes[t.leaf_nodes, 1] - t.boxes[t.leaf_nodes, 0], axis=1)
    live = ~t.is_solid[t.leaf_nodes]
    leaf = t.leaf_nodes[np.flatnonzero(live)[np.argmax(sizes[live])]]
    lo, hi = t.boxes[leaf]
    s = Sphere(0.5 * (lo + hi), 0.4 * np.min(hi - lo))
    res = query(t, s)
    expected = visibility_list(t, leaf)
    assert len(expected) > 0
    assert sorted(res) == expected.tolist()
    assert np.allclose(list(res.values()), 1.0, atol=1e-12)


def test_query_target_spanning_leaves(wall_tree):
    t = wall_tree
    s = Sphere([1.0, 2.0, 1.2], 0.45)
    leaves = t.boxes[t.leaf_nodes]
    frac = box_ball_fractions(leaves, s)
    touched = np.flatnonzero(frac > 0)
    assert len(touched) >= 2
    assert frac[touched].sum() == pytest.approx(1.0, abs=1e-9)
    expected: dict[int, float] = {}
    for li in touched:
        for u in visibility_list(t, t.leaf_nodes[li]):
            expected[int(u)] = expected.get(int(u), 0.0) + frac[li]
    res = query(t, s)
    assert res.keys() == expected.keys()
    assert np.allclose([res[k] for k in expected], list(expected.values()), atol=1e-9)
    assert max(res.values()) <= 1.0 + 1e-9
    # a leaf that sees every touched leaf sees the whole ball
    vis = leaf_visibility(t)
    full = np.flatnonzero(np.all(vis[:, touched], axis=1))
    for li in full:
        assert res[int(t.leaf_nodes[li])] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("center, radius", [([1.0, 2.0, 1.2], 0.45), ([3.0, 1.0, 1.0], 1.1), ([2.0, 2.0, 1.2], 0.3),
                                            ([0.2, 3.8, 2.3], 0.6)])
def test_query_equals_literal_algorithm_3(wall_tree, alg1_lists, center, radius):
    s = Sphere(center, radius)
    ref = query_alg3(wall_tree, alg1_lists, s)
    res = query(wall_tree, s)
    assert res.keys() == ref.keys() and len(res) > 0
    assert np.allclose([res[k] for k in ref], list(ref.values()), atol=1e-12)


def test_compiled_query_equals_the_python_one(wall_tree):
    rng = np.random.default_rng(12)
    for _ in range(60):
        s = Sphere(rng.uniform([0, 0, 0], [4, 4, 2.5]), float(rng.uniform(0.05, 1.2)))
        assert query(wall_tree, s) == query_python(wall_tree, s)


def test_large_target_uses_internal_nodes_inside_the_ball(wall_tree):
    s = Sphere([3.0, 1.0, 1.0], 1.1)
    internal_inside = [v for v in np.flatnonzero(~wall_tree.is_leaf)
                       if np.all(np.linalg.norm(_corners(wall_tree.boxes[v]) - s.center, axis=1) <= s.radius)]
    assert internal_inside  # the base case "box inside the ball" of Alg. 3 is exercised


def _corners(box):
    return np.array([[box[i, 0], box[j, 1], box[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def test_query_outside_everything_is_empty(wall_tree):
    assert query(wall_tree, Sphere([10.0, 10.0, 10.0], 0.2)) == {}


# ---------------------------------------------------------------------------------------------------- goals


def test_sample_goal_positions(wall_tree, wall_occluder, wall_scene):
    s = Sphere([1.0, 2.0, 1.2], 0.15)
    res = query(wall_tree, s)
    rng = np.random.default_rng(7)
    solids = SolidTester(wall_scene)
    pts = sample_goal_positions(wall_tree, s, 400, rng, fov_range=3.0, solids=solids, z_range=(0.3, 2.0),
                                min_distance=0.6)
    assert pts.shape == (400, 3)
    d = np.linalg.norm(pts - s.center, axis=1)
    assert np.all((d >= 0.6) & (d <= 3.0 - s.radius))
    assert np.all((pts[:, 2] >= 0.3) & (pts[:, 2] <= 2.0))
    assert not solids.contains(pts).any()
    # every point lies in a leaf that sees the target's leaves (query contains all leaves of any listed node)
    assert all(int(v) in res for v in locate(wall_tree, pts))
    # and most of them actually see the target centre
    assert wall_occluder.segments_clear(pts, np.broadcast_to(s.center, pts.shape)).mean() > 0.8
    # the other side of the wall only through the window
    behind = pts[pts[:, 0] > 2.1]
    assert len(behind) > 0
    assert np.all(wall_occluder.segments_clear(behind, np.broadcast_to(s.center, behind.shape)).mean() > 0.6)


def test_sample_goal_positions_edge_cases(wall_tree, wall_scene):
    rng = np.random.default_rng(0)
    solids = SolidTester(wall_scene)
    s = Sphere([1.0, 2.0, 1.2], 0.15)
    assert sample_goal_positions(wall_tree, s, 10, rng, fov_range=0.2, solids=solids).shape == (0, 3)  # range < radius
    far = Sphere([9, 9, 9], 0.1)
    assert sample_goal_positions(wall_tree, far, 10, rng, fov_range=3.0, solids=solids).shape == (0, 3)
    a = sample_goal_positions(wall_tree, s, 20, np.random.default_rng(3), 3.0, solids=solids)
    b = sample_goal_positions(wall_tree, s, 20, np.random.default_rng(3), 3.0, solids=solids)
    assert np.array_equal(a, b)


# ---------------------------------------------------------------------------------------------------- build


def test_build_is_deterministic_and_keyed(wall_scene, wall_occluder):
    opt = VITreeOptions(n_samples=120, min_side=0.6, seed=1)
    a = build_vi_tree(wall_scene, wall_occluder, opt)
    b = build_vi_tree(wall_scene, wall_occluder, opt)
    assert np.array_equal(a.boxes, b.boxes) and np.array_equal(a.leaf_vis_packed, b.leaf_vis_packed)
    assert a.key == vi_tree_key(wall_scene, opt)
    assert vi_tree_key(wall_scene, VITreeOptions(n_samples=120, min_side=0.6, seed=2)) != a.key
    assert vi_tree_key(wall_window_scene(), opt) != a.key


def test_empty_scene_is_one_split_then_leaves():
    scene = Scene(name="empty", workspace_lo=np.zeros(3), workspace_hi=np.array([2.0, 1.0, 1.0]))

    tree = build_vi_tree(scene, Occluder(scene), VITreeOptions(n_samples=100))
    # the root has no outside region and must split; with nothing occluding, both halves are leaves (VI = 1)
    assert tree.n_nodes == 3 and tree.n_leaves == 2
    assert leaf_visibility(tree).tolist() == [[False, True], [True, False]]


def test_options_validation():
    with pytest.raises(ValueError):
        VITreeOptions(inside_fraction=1.0)
    with pytest.raises(ValueError):
        VITreeOptions(tau=1.5)
    with pytest.raises(ValueError):
        VITreeOptions(min_side=0.0)


# ---------------------------------------------------------------------------------------------------- cache


def test_save_load_round_trip(wall_tree, wall_scene, tmp_path):
    path = tmp_path / "sub" / "tree.npz"
    save_vi_tree(wall_tree, path)
    assert sorted(os.listdir(path.parent)) == ["tree.npz"]  # no temp files left behind
    loaded = load_vi_tree(path, vi_tree_key(wall_scene, wall_tree.options))
    for name in ("boxes", "children", "is_leaf", "is_solid", "leaf_nodes", "leaf_points", "leaf_vis_packed"):
        assert np.array_equal(getattr(loaded, name), getattr(wall_tree, name), equal_nan=True)
    assert loaded.options == wall_tree.options and loaded.key == wall_tree.key
    s = Sphere([1.0, 2.0, 1.2], 0.3)
    assert query(loaded, s) == query(wall_tree, s)
    save_vi_tree(wall_tree, path)  # overwriting in place works
    assert load_vi_tree(path, wall_tree.key).n_nodes == wall_tree.n_nodes


def test_stale_and_corrupt_caches_raise(wall_tree, tmp_path):
    path = tmp_path / "tree.npz"
    save_vi_tree(wall_tree, path)
    with pytest.raises(StaleCacheError):
        load_vi_tree(path, "0" * 24)
    data = path.read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(CorruptCacheError):
        load_vi_tree(truncated, wall_tree.key)
    flipped = bytearray(data)
    flipped[len(data) // 3] ^= 0xFF
    bad = tmp_path / "flipped.npz"
    bad.write_bytes(bytes(flipped))
    with pytest.raises(CorruptCacheError):
        load_vi_tree(bad, wall_tree.key)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(CorruptCacheError):
        load_vi_tree(junk, wall_tree.key)
    with pytest.raises(CorruptCacheError):
        load_vi_tree(tmp_path / "missing.npz", wall_tree.key)


def test_several_rays_per_leaf_pair_stay_symmetric(wall_scene, wall_occluder):
    opt = VITreeOptions(n_samples=120, min_side=0.6, pair_rays=3, seed=4)
    tree = build_vi_tree(wall_scene, wall_occluder, opt)
    vis = leaf_visibility(tree)
    assert np.array_equal(vis, vis.T) and vis.any() and not vis.all()
    single = build_vi_tree(wall_scene, wall_occluder, VITreeOptions(n_samples=120, min_side=0.6, seed=4))
    assert np.array_equal(single.boxes, tree.boxes)  # the extra rays do not change the partition


def test_hull_shortcut_does_not_change_the_tree(wall_scene, wall_occluder):
    base = dict(n_samples=160, min_side=0.5, seed=6)
    fast = build_vi_tree(wall_scene, wall_occluder, VITreeOptions(**base))
    slow = build_vi_tree(wall_scene, wall_occluder, VITreeOptions(**base, geometric_shortcuts=False))
    assert fast.stats["rays_saved_by_geometry"] > 0 and slow.stats["rays_saved_by_geometry"] == 0
    assert fast.stats["rays"] < slow.stats["rays"]
    assert np.array_equal(fast.boxes, slow.boxes)
    assert np.array_equal(fast.leaf_vis_packed, slow.leaf_vis_packed)
    leaves = fast.leaf_nodes  # identical leaf scores (split nodes store early-termination upper bounds)
    assert np.array_equal(fast.score[leaves], slow.score[leaves], equal_nan=True)
