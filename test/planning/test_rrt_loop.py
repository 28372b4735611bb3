"""The RRT skeleton (rrt_loop.py): edges checked, the hook decides the goal, greedy extension, the deadline."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.planning.rrt_loop import grow_until_goal

from .conftest import make_query


START = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


def test_tree_edges_are_checked_and_the_hook_ends_the_search(cell_world):
    query = make_query(cell_world, start=START, deadline=time.perf_counter() + 30)
    rng = np.random.default_rng(1)

    def on_new_node(tree, i):
        return i if tree.size >= 40 else None

    tree, goal, timed_out = grow_until_goal(query, lambda n: cell_world.sample(rng, n), 0.5, on_new_node)
    assert goal == tree.size - 1 and not timed_out and tree.size == 40
    path = tree.path_to(goal)
    np.testing.assert_array_equal(path[0], START)
    assert all(query.edge_valid(a, b) for a, b in zip(path[:-1], path[1:]))
    assert np.all(np.linalg.norm((path[1:] - path[:-1]) * cell_world.robot.joint_weights, axis=1) <= 0.5 + 1e-9)


def test_greedy_takes_several_steps_per_sample(cell_world):
    counts = {}
    for greedy in (False, True):
        rng = np.random.default_rng(2)
        draws = []

        def sample(n):
            draws.append(n)
            return cell_world.sample(rng, n)

        query = make_query(cell_world, start=START, deadline=time.perf_counter() + 30)
        tree, _, _ = grow_until_goal(query, sample, 0.2, lambda t, i: i if t.size >= 200 else None, greedy=greedy)
        counts[greedy] = len(draws)
    assert counts[True] < counts[False]  # fewer sample batches for the same tree size


def test_search_stops_at_the_deadline_and_at_the_node_cap(cell_world):
    late = make_query(cell_world, start=START, deadline=time.perf_counter() - 1.0)
    rng = np.random.default_rng(3)
    tree, goal, timed_out = grow_until_goal(late, lambda n: cell_world.sample(rng, n), 0.5, lambda t, i: None)
    assert goal is None and timed_out and tree.size == 1
    capped = make_query(cell_world, start=START, deadline=time.perf_counter() + 30)
    tree, goal, timed_out = grow_until_goal(capped, lambda n: cell_world.sample(rng, n), 0.5, lambda t, i: None,
                                            max_nodes=25)
    assert goal is None and not timed_out and 25 <= tree.size
