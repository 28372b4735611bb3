"""The RRTs' search tree: nearest neighbour in the weighted metric."""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.tree import SearchTree, steer


def test_tree_nearest_is_the_weighted_argmin():
    rng = np.random.default_rng(8)
    weights = rng.uniform(0.2, 2.0, 9)
    tree = SearchTree(rng.normal(size=9), weights)
    for _ in range(700):
        tree.add(rng.normal(size=9), 0)
    for q in rng.normal(size=(200, 9)):
        d = np.linalg.norm((tree.nodes - q) * weights, axis=1)
        assert np.isclose(d[tree.nearest(q)], d.min(), rtol=1e-12)
        i = tree.nearest(q)
        assert np.isclose(tree.distance_to(i, q), d[i], rtol=1e-12)


def test_path_to_walks_the_parents_and_steer_is_bounded():
    tree = SearchTree(np.zeros(2), np.ones(2))
    a = tree.add(np.array([1.0, 0.0]), 0)
    b = tree.add(np.array([1.0, 1.0]), a)
    np.testing.assert_array_equal(tree.path_to(b), [[0, 0], [1, 0], [1, 1]])
    q = steer(np.zeros(2), np.array([3.0, 4.0]), 5.0, 1.0)
    np.testing.assert_allclose(q, [0.6, 0.8])
    np.testing.assert_array_equal(steer(np.zeros(2), np.array([0.3, 0.4]), 0.5, 1.0), [0.3, 0.4])
