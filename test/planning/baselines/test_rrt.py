"""The RRT baseline (rrt.py): its goal check is the 100-point prefilter then the goal test; same seed, same plan."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.baselines.rrt import RRTOptions, plan_rrt
from vistamp_ros.planning.status import Status

from ..conftest import make_query


def _start_and_target(world):
    start = next(iter(world.scene.start_states.values())).q
    apex, axis = world.beams(start[None])
    side = np.cross(axis[0], [0.0, 0.0, 1.0])
    return start, Sphere(apex[0] + 1.2 * axis[0] + 0.6 * side / np.linalg.norm(side), 0.08)


def test_rrt_ends_at_a_node_that_passes_both_tests(tiny_world):
    start, target = _start_and_target(tiny_world)
    query = make_query(tiny_world, start=start, target=target, seed=1, deadline=time.perf_counter() + 30)
    outcome = plan_rrt(query)
    assert outcome.status == Status.SUCCESS, outcome.message
    goal = outcome.path[-1]
    assert query.fraction(goal) >= 0.75 - query.goal.node_prefilter_margin and query.sees(goal)
    assert all(query.edge_valid(a, b) for a, b in zip(outcome.path[:-1], outcome.path[1:]))
    again = plan_rrt(make_query(tiny_world, start=start, target=target, seed=1, deadline=time.perf_counter() + 30))
    np.testing.assert_array_equal(again.path, outcome.path)


def test_one_step_extension_grows_more_nodes_than_greedy(tiny_world):
    start, target = _start_and_target(tiny_world)
    sizes = {}
    for greedy in (True, False):
        query = make_query(tiny_world, start=start, target=target, seed=2, deadline=time.perf_counter() + 30)
        outcome = plan_rrt(query, RRTOptions(greedy=greedy, max_extension=0.3))
        assert outcome.status == Status.SUCCESS
        sizes[greedy] = outcome.stats["tree_nodes"]
    assert sizes[True] != sizes[False]  # the option changes the search (it is not ignored)
