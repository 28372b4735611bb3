"""The RRT skeleton shared by RRT and FOV-RRT: sample, nearest, steer, check the edge, add, then ask a goal hook.

Algorithm 5 of the paper differs from the RRT baseline only in what happens after a node is added, so the loop is
written once and each planner passes its ``on_new_node`` hook: it returns a goal node index or None.

With ``greedy`` the extension is RRT-Connect's CONNECT (Kuffner & LaValle 2000): keep stepping towards the sample
until it is reached or a step collides, every step becoming a node (and being offered to the hook). It keeps the
Voronoi bias of the sampling and explores long free stretches (corridors, doorways) in far fewer iterations.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from vistamp_ros.planning.query import Query
from vistamp_ros.planning.tree import SearchTree, steer

SAMPLE_BATCH = 64


def grow_until_goal(query: Query, sample: Callable[[int], np.ndarray], max_extension: float,
                    on_new_node: Callable[[SearchTree, int], int | None], greedy: bool = True,
                    max_nodes: int = 200_000) -> tuple[SearchTree, int | None, bool]:
    """Grow a tree from ``query.start`` until ``on_new_node`` reports a goal, the query's deadline passes or the
    tree is full. ``sample(n)`` draws n states (the planner's sampling distribution).

    Returns (tree, goal index or None, timed_out).
    """
    start = query.start
    tree = SearchTree(start, query.robot.joint_weights)
    goal = on_new_node(tree, 0)
    samples, used = np.zeros((0, len(start))), 0
    while goal is None:
        if query.expired():
            return tree, None, True
        if tree.size >= max_nodes:
            return tree, None, False
        if used == len(samples):  # drawn in batches: one generator call per SAMPLE_BATCH iterations
            samples, used = sample(SAMPLE_BATCH), 0
        q_rand = samples[used]
        used += 1
        near = tree.nearest(q_rand)
        while goal is None:
            q_near = tree.node(near)
            dist = tree.distance_to(near, q_rand)
            q_new = steer(q_near, q_rand, dist, max_extension)
            if not query.valid(q_new) or not query.edge_valid(q_near, q_new):
                break
            near = tree.add(q_new, near)
            goal = on_new_node(tree, near)
            if not greedy or dist <= max_extension or query.expired():
                break
    return tree, goal, False
