"""FOV-PRM (Algorithm 4 of the paper): a multi-query PRM whose goals come from the VI-tree.

Per query, after connecting the start and scanning the stored FOVs, each iteration grows the roadmap by a batch and
draws up to ``n_goal_positions`` beam-apex positions from the VI-tree query of the target (regions whose visibility
lists cover the target's volume, drawn in proportion to the covered fraction), lifts them to aimed flashlight poses,
solves IK and keeps the collision-free states that verifiably see the target. The roadmap (and the FOVs stored at its
nodes) persists across queries, so later queries are often answered by the scan alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, search_roadmap
from vistamp_ros.planning.vi_tree import VITree, query, sample_goal_positions


@dataclass(frozen=True)
class FOVPRMOptions:
    roadmap: RoadmapOptions = field(default_factory=RoadmapOptions)
    n_goal_positions: int = 10  # VI-tree goal samples per iteration (authors' code: up to 10)
    lift: LiftOptions = field(default_factory=LiftOptions)


def vi_tree_goal_sampler(tree: VITree, options: FOVPRMOptions):
    cache: dict = {}

    def sample(ctx: PlanningContext, target: Sphere, alpha: float, rng: np.random.Generator,
               base_ok=None) -> np.ndarray:
        key = (tuple(target.center), target.radius)
        if key not in cache:  # the VI-tree query depends only on the target: once per query
            cache.clear()
            cache[key] = query(tree, target)
        reach = ctx.reach()
        positions = sample_goal_positions(
            tree, target, options.n_goal_positions, rng, ctx.fov.range, scene=ctx.scene,
            z_range=(reach.z_min, reach.z_max), min_distance=target.radius / np.sin(ctx.fov.half_angle),
            result=cache[key])
        positions = positions[reach.contains(positions)] if len(positions) else positions
        return lift_positions(ctx, positions, target, alpha, rng, options.lift, base_ok)

    return sample


def plan_fov_prm(ctx: PlanningContext, roadmap: Roadmap, tree: VITree, start: np.ndarray, target: Sphere,
                 alpha: float, rng: np.random.Generator, deadline: float,
                 options: FOVPRMOptions = FOVPRMOptions(), node_ok=None) -> SearchOutcome:
    return search_roadmap(ctx, roadmap, start, target, alpha, rng, deadline, options.roadmap,
                          vi_tree_goal_sampler(tree, options), node_ok)
