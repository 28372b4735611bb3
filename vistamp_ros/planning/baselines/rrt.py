"""The RRT baseline of the paper (Sec. V-A): a plain RRT that checks the FOV of every new node.

A node is a goal when the paper's 100-point test reaches alpha - ``GoalTest.node_prefilter_margin`` at it and the
goal test (``Query.sees``) accepts it. It shares the RRT skeleton (``rrt_loop``) with FOV-RRT and declares its own
tuning, the same as FOV-RRT's: greedy (CONNECT) extension and the start-arm share of the samples.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from vistamp_ros.planning.algorithms.fov_rrt import start_arm_sampler
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.rrt_loop import grow_until_goal
from vistamp_ros.planning.tree import SearchTree


@dataclass(frozen=True)
class RRTOptions:
    max_extension: float = 1.5  # same extension as FOV-RRT: the baseline gets the same tuning
    greedy: bool = True  # RRT-Connect's CONNECT extension, as FOV-RRT
    start_arm_share: float = 0.25  # as FOV-RRT


def plan_rrt(query: Query, options: RRTOptions = RRTOptions()) -> SearchOutcome:
    slack = query.goal.node_prefilter_margin

    def on_new_node(tree: SearchTree, i: int) -> int | None:
        c = tree.node(i)
        if query.fraction(c) >= query.alpha - slack and query.sees(c):
            return i
        return None

    t0 = time.perf_counter()
    tree, goal, _ = grow_until_goal(query, start_arm_sampler(query, options.start_arm_share), options.max_extension,
                                    on_new_node, options.greedy)
    stats = {"tree_nodes": tree.size, "time_search": time.perf_counter() - t0}
    if goal is None:
        return SearchOutcome.timed_out(f"RRT found no state that sees the target in time ({tree.size} nodes)",
                                       **stats)
    return SearchOutcome.found(tree.path_to(goal), **stats)
