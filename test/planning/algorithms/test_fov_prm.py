"""FOV-PRM (fov_prm.py): the VI-tree goal sampler (start goal first, goals that see), and the planner on the UR5
cell_world against the goal test and the exact checker."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.fov_prm import FOVPRMOptions, plan_fov_prm, start_goal, vi_tree_goal_sampler
from vistamp_ros.planning.algorithms.fov_rrt import FOVRRTOptions
from vistamp_ros.planning.algorithms.vi_tree import VITreeOptions, build_vi_tree
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.status import Status

from ..conftest import assert_checked_path, make_query, valid_states

ALPHA = 0.75


@pytest.fixture(scope="module")
def tree(cell_world):
    return build_vi_tree(cell_world.scene, cell_world.occluder, VITreeOptions())


def test_sampler_puts_the_start_goal_first(cell_world, tree):
    rng = np.random.default_rng(13)
    checked = 0
    for start in valid_states(cell_world, rng, 40):
        apex, axis = cell_world.beams(start[None])
        target = Sphere(apex[0] + 0.8 * axis[0], 0.06)  # in front of the beam: the start has a line of sight
        want = start_goal(make_query(cell_world, start=start, target=target, seed=5), FOVRRTOptions())
        if want is None:
            continue
        query = make_query(cell_world, start=start, target=target, seed=5)
        got = vi_tree_goal_sampler(tree, FOVPRMOptions())(query, None)
        np.testing.assert_array_equal(got[0], want)
        assert query.valid(got[0]) and query.sees(got[0])
        again = vi_tree_goal_sampler(tree, FOVPRMOptions(start_goal=None))(
            make_query(cell_world, start=start, target=target, seed=5), None)
        assert len(got) >= 1 and not any(np.array_equal(q, want) for q in again)
        checked += 1
        if checked >= 4:
            break
    assert checked >= 2


def test_sampled_goals_see_the_target_and_are_free(cell_world, tree):
    rng = np.random.default_rng(14)
    n = 0
    for _ in range(12):
        target = Sphere(np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.4, 0.8), rng.uniform(0.2, 0.9)]), 0.06)
        start = valid_states(cell_world, rng, 1)[0]
        query = make_query(cell_world, start=start, target=target, seed=int(rng.integers(100)))
        sample = vi_tree_goal_sampler(tree, FOVPRMOptions(start_goal=None))
        for _ in range(3):
            for q in sample(query, None):
                assert query.valid(q) and query.sees(q)
                n += 1
    assert n >= 5


def test_a_call_without_vi_tree_goals_makes_a_shell_attempt(cell_world, tree):
    """``shell_goals``: where the VI-tree's positions lift to no goal (here none are drawn), the call still returns
    distance-shell goals that see the target; with ``shell_goals=None`` it returns none."""
    rng = np.random.default_rng(15)
    with_shell = FOVPRMOptions(start_goal=None, n_goal_positions=0)
    without = FOVPRMOptions(start_goal=None, n_goal_positions=0, shell_goals=None)
    found = 0
    for k in range(8):
        target = Sphere(np.array([rng.uniform(-0.5, 0.5), rng.uniform(0.4, 0.8), rng.uniform(0.2, 0.9)]), 0.06)
        start = valid_states(cell_world, rng, 1)[0]
        assert len(vi_tree_goal_sampler(tree, without)(make_query(cell_world, start=start, target=target), None)) == 0
        query = make_query(cell_world, start=start, target=target, seed=k)
        sample = vi_tree_goal_sampler(tree, with_shell)
        for _ in range(4):
            goals = sample(query, None)
            assert len(goals) <= 1
            for q in goals:
                assert query.valid(q) and query.sees(q)
                found += 1
    assert found >= 3


def test_fov_prm_plans_a_checked_path_to_a_seeing_state(cell_world, tree):
    start = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    solved = 0
    for k, center in enumerate(([0.3, 0.6, 0.8], [-0.3, 0.7, 0.5], [0.0, 0.55, 0.3])):
        query = make_query(cell_world, start=start, target=Sphere(np.array(center), 0.05), seed=k,
                           deadline=time.perf_counter() + 20)
        roadmap = Roadmap(cell_world.robot.dof, cell_world.robot.joint_weights)
        outcome = plan_fov_prm(query, roadmap, tree)
        if outcome.status != Status.SUCCESS:
            continue
        solved += 1
        path = outcome.path
        assert_checked_path(query, path, start)
        assert roadmap.n_nodes >= len(path)  # the roadmap keeps what the query added
    assert solved >= 2
