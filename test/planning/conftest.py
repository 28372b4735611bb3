"""Small programmatic scenes and a shared (module-cached) VI-tree for the planning tests."""

from __future__ import annotations

import numpy as np
import pytest

from vistamp_ros.scene.model import Scene
from vistamp_ros.visibility.raycast import Occluder

# A wall at x in [1.9, 2.1] across a 4 x 4 x 2.5 m room, with a window y in [1.5, 2.5], z in [0.8, 1.6].
WALL_BOXES = np.array([
    [[1.9, 0.0, 0.0], [2.1, 1.5, 2.5]],
    [[1.9, 2.5, 0.0], [2.1, 4.0, 2.5]],
    [[1.9, 1.5, 0.0], [2.1, 2.5, 0.8]],
    [[1.9, 1.5, 1.6], [2.1, 2.5, 2.5]],
])


def wall_window_scene(extra_boxes=None, spheres=None) -> Scene:
    boxes = WALL_BOXES if extra_boxes is None else np.concatenate([WALL_BOXES, np.asarray(extra_boxes, float)])
    return Scene(name="wall_window", workspace_lo=np.zeros(3), workspace_hi=np.array([4.0, 4.0, 2.5]),
                 boxes=boxes, spheres=np.zeros((0, 4)) if spheres is None else np.asarray(spheres, float))


@pytest.fixture(scope="session")
def wall_scene() -> Scene:
    # a solid pillar (0.6 m thick) so that solid leaves appear, and a ball obstacle
    return wall_window_scene(extra_boxes=[[[0.4, 0.4, 0.0], [1.0, 1.0, 2.5]]], spheres=[[3.0, 3.0, 1.0, 0.3]])


@pytest.fixture(scope="session")
def wall_occluder(wall_scene) -> Occluder:
    return Occluder(wall_scene)


@pytest.fixture(scope="session")
def small_options():
    from vistamp_ros.planning.vi_tree import VITreeOptions

    # fewer samples and a coarser min_side than the paper's defaults, to keep the test tree small
    return VITreeOptions(n_samples=400, min_side=0.2, seed=3)


@pytest.fixture(scope="session")
def wall_tree(wall_scene, wall_occluder, small_options):
    from vistamp_ros.planning.vi_tree import build_vi_tree

    return build_vi_tree(wall_scene, wall_occluder, small_options, np.random.default_rng(11))
