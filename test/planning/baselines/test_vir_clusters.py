"""VIR's workspace clustering (vir_clusters.py): clusters from the injected seed, goal positions in range."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.baselines.vir_clusters import VIROptions, build_vir_clusters, sample_goal_positions

SMALL = VIROptions(n_samples=1500, n_reference=200)


@pytest.fixture(scope="module")
def clusters(tiny_world):
    return build_vir_clusters(tiny_world.scene, tiny_world.occluder, SMALL, np.random.default_rng(SMALL.seed))


def test_clusters_depend_on_the_seed_only(tiny_world, clusters):
    again = build_vir_clusters(tiny_world.scene, tiny_world.occluder, SMALL, np.random.default_rng(SMALL.seed))
    np.testing.assert_array_equal(again.labels, clusters.labels)
    np.testing.assert_array_equal(again.links, clusters.links)
    assert np.array_equal(clusters.links, clusters.links.T)
    other = build_vir_clusters(tiny_world.scene, tiny_world.occluder, SMALL, np.random.default_rng(SMALL.seed + 1))
    assert not np.array_equal(other.points, clusters.points)  # the seed is used, not ignored


def test_goal_positions_are_in_range_of_the_target(tiny_world, clusters):
    target = Sphere(np.array([1.0, 0.0, 1.0]), 0.1)
    pts = sample_goal_positions(clusters, target, 30, np.random.default_rng(1), SMALL, tiny_world.fov.range)
    assert len(pts) > 0
    assert np.all(np.linalg.norm(pts - target.center, axis=1) <= tiny_world.fov.range)
