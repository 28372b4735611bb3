"""Small programmatic scenes and a shared (module-cached) VI-tree for the planning tests."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.query import Query
from vistamp_ros.scene.model import Scene
from vistamp_ros.visibility.raycast import Occluder


def valid_states(world, rng: np.random.Generator, n: int) -> np.ndarray:
    """n states the fast tier calls collision-free, uniform in the world's sampling box."""
    out = []
    while len(out) < n:
        Q = world.sample(rng, 64)
        out.extend(Q[world.fast.states_valid(Q)])
    return np.asarray(out[:n])


def assert_checked_path(query, path: np.ndarray, start: np.ndarray) -> None:
    """The path leaves from ``start``, every edge passes the query's edge check, and its end sees the target."""
    np.testing.assert_array_equal(path[0], start)
    assert query.sees(path[-1])
    assert all(query.edge_valid(a, b) for a, b in zip(path[:-1], path[1:]))


@pytest.fixture(scope="session")
def cell_world():
    from vistamp_ros.planning.world import World
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    return World(load_robot("ur5_fixed"), load_scene("ur5_cell"))


@pytest.fixture(scope="session")
def mobile_world():
    from vistamp_ros.planning.world import World
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    return World(load_robot("ur5_mobile"), load_scene("double_room"))


@pytest.fixture(scope="session")
def tiny_world():
    from vistamp_ros.planning.world import World
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    scene = load_scene("tiny")
    return World(load_robot(scene.default_robot), scene)


def make_query(world, start=None, target: Sphere | None = None, alpha: float = 0.75, seed: int = 0,
               deadline: float = math.inf, **fields) -> Query:
    """A query in ``world`` for tests: the start defaults to the zero state, the target to a small ball at the
    origin (for steps that never look at it), no deadline."""
    start = np.zeros(world.robot.dof) if start is None else start
    target = Sphere(np.zeros(3), 0.1) if target is None else target
    query = Query.make(world, start, target, alpha, np.random.default_rng(seed), deadline)
    for name, value in fields.items():
        setattr(query, name, value)
    return query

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
    from vistamp_ros.planning.algorithms.vi_tree import VITreeOptions

    # fewer samples and a coarser min_side than the paper's defaults, to keep the test tree small
    return VITreeOptions(n_samples=400, min_side=0.2, seed=3)


@pytest.fixture(scope="session")
def wall_tree(wall_scene, wall_occluder, small_options):
    from vistamp_ros.planning.algorithms.vi_tree import build_vi_tree

    return build_vi_tree(wall_scene, wall_occluder, small_options, np.random.default_rng(11))
