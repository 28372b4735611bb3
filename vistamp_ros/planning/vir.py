"""The VIR baseline (Zhi et al. 2019) adapted to the manipulator as in the paper (Sec. V-A).

The workspace clustering (``vir_clusters``) replaces the VI-tree: a query votes among the target's 7 nearest
workspace samples for its clusters, and goal positions are drawn from the clusters linked to them, then lifted to
states by the same look-at + IK step as FOV-PRM. The roadmap search is the shared one.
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
from vistamp_ros.planning.vir_clusters import VIRClusters, VIROptions, sample_goal_positions


@dataclass(frozen=True)
class VIRPlannerOptions:
    roadmap: RoadmapOptions = field(default_factory=RoadmapOptions)
    clusters: VIROptions = field(default_factory=VIROptions)
    n_goal_positions: int = 10  # same goal budget per iteration as FOV-PRM
    lift: LiftOptions = field(default_factory=LiftOptions)


def plan_vir(ctx: PlanningContext, roadmap: Roadmap, clusters: VIRClusters, start: np.ndarray, target: Sphere,
             alpha: float, rng: np.random.Generator, deadline: float,
             options: VIRPlannerOptions = VIRPlannerOptions(), node_ok=None) -> SearchOutcome:
    def goal_sampler(ctx: PlanningContext, target: Sphere, alpha: float, rng: np.random.Generator,
                     base_ok=None) -> np.ndarray:
        positions = sample_goal_positions(clusters, target, options.n_goal_positions, rng, options.clusters,
                                          ctx.fov.range)
        if len(positions):
            positions = positions[ctx.reach().contains(positions)]
        return lift_positions(ctx, positions, target, alpha, rng, options.lift, base_ok)

    return search_roadmap(ctx, roadmap, start, target, alpha, rng, deadline, options.roadmap, goal_sampler, node_ok)
