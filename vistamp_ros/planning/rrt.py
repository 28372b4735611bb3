"""The RRT baseline of the paper (Sec. V-A): a plain RRT that checks the FOV of every new node.

A node is a goal when the alpha-relaxed test passes at it (100 target points, then the exact predicate).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.rrt_loop import grow_until_goal
from vistamp_ros.planning.tree import SearchTree


@dataclass(frozen=True)
class RRTOptions:
    max_extension: float = 1.5  # same extension as FOV-RRT: the baseline gets the same tuning


def plan_rrt(ctx: PlanningContext, start: np.ndarray, target: Sphere, alpha: float,
             rng: np.random.Generator, deadline: float, options: RRTOptions = RRTOptions()) -> SearchOutcome:
    def on_new_node(tree: SearchTree, i: int) -> int | None:
        c = tree.node(i)
        if ctx.fraction(c, target) >= alpha - 0.1 and ctx.sees(c, target, alpha):
            return i
        return None

    t0 = time.perf_counter()
    tree, goal, _ = grow_until_goal(ctx, start, rng, deadline, options.max_extension, on_new_node)
    stats = {"tree_nodes": tree.size, "time_search": time.perf_counter() - t0}
    if goal is None:
        return SearchOutcome.timed_out(f"RRT found no state that sees the target in time ({tree.size} nodes)",
                                       **stats)
    return SearchOutcome.found(tree.path_to(goal), **stats)
