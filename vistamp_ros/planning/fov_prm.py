"""FOV-PRM (Algorithm 4 of the paper): a multi-query PRM whose goals come from the VI-tree.

Per query, after connecting the start and scanning the stored FOVs, each iteration grows the roadmap by a batch and
draws up to ``n_goal_positions`` beam-apex positions from the VI-tree query of the target (regions whose visibility
lists cover the target's volume, drawn in proportion to the covered fraction), lifts them to aimed flashlight poses,
solves IK and keeps the collision-free states that verifiably see the target. The roadmap (and the FOVs stored at its
nodes) persists across queries, so later queries are often answered by the scan alone.

Beyond the paper: the first goal sampling of a query also runs FOV-RRT's step at the start (its "is close" oracle
on the start's beam apex and glance points, then VisIK seeded by the start). The VI-tree's goals are spread over
the whole visibility region, so none of them need be near the start in C-space; VisIK's is the nearest it finds,
and the search's direct start-to-goal connection (``connect_start_to_goal``) usually joins it at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.fov_rrt import FOVRRTOptions, first_glance
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, search_roadmap
from vistamp_ros.planning.vi_tree import VITree, query, sample_goal_positions
from vistamp_ros.planning.vis_ik import vis_ik


@dataclass(frozen=True)
class FOVPRMOptions:
    roadmap: RoadmapOptions = field(default_factory=RoadmapOptions)
    n_goal_positions: int = 10  # VI-tree goal samples per iteration (authors' code: up to 10)
    lift: LiftOptions = field(default_factory=LiftOptions)
    # The start's VisIK goal (see the module docstring), with FOV-RRT's oracle and VisIK settings; None: off.
    start_goal: FOVRRTOptions | None = field(default_factory=FOVRRTOptions)


def start_goal(ctx: PlanningContext, start: np.ndarray, target: Sphere, alpha: float, rng: np.random.Generator,
               options: FOVRRTOptions) -> np.ndarray | None:
    """FOV-RRT's goal step at ``start``: VisIK from the first glance point with a line of sight, or None."""
    eye = first_glance(ctx, start, target, options)
    return None if eye is None else vis_ik(ctx, start, target, alpha, rng, options.vis_ik, eye=eye)


def vi_tree_goal_sampler(tree: VITree, options: FOVPRMOptions, start: np.ndarray | None = None):
    """The goal sampler of one query: VI-tree positions lifted by IK, plus (first call, with ``start``) the
    start's VisIK goal ahead of them."""
    cache: dict = {}

    def sample(ctx: PlanningContext, target: Sphere, alpha: float, rng: np.random.Generator,
               base_ok=None) -> np.ndarray:
        key = (tuple(target.center), target.radius)
        near = None
        if key not in cache:  # the VI-tree query depends only on the target: once per query
            cache.clear()
            cache[key] = query(tree, target)
            if start is not None and options.start_goal is not None:
                near = start_goal(ctx, start, target, alpha, rng, options.start_goal)
                nb = ctx.robot.n_base
                if near is not None and base_ok is not None and not base_ok(near[None, :nb])[0]:
                    near = None
        reach = ctx.reach()
        positions = sample_goal_positions(
            tree, target, options.n_goal_positions, rng, ctx.fov.range, scene=ctx.scene,
            z_range=(reach.z_min, reach.z_max), min_distance=target.radius / np.sin(ctx.fov.half_angle),
            result=cache[key])
        positions = positions[reach.contains(positions)] if len(positions) else positions
        goals = lift_positions(ctx, positions, target, alpha, rng, options.lift, base_ok)
        return goals if near is None else np.concatenate([near[None], goals.reshape(-1, len(near))])

    return sample


def plan_fov_prm(ctx: PlanningContext, roadmap: Roadmap, tree: VITree, start: np.ndarray, target: Sphere,
                 alpha: float, rng: np.random.Generator, deadline: float,
                 options: FOVPRMOptions = FOVPRMOptions(), node_ok=None) -> SearchOutcome:
    return search_roadmap(ctx, roadmap, start, target, alpha, rng, deadline, options.roadmap,
                          vi_tree_goal_sampler(tree, options, start), node_ok)
