"""The VIR baseline (Zhi et al. 2019) adapted to the manipulator as in the paper (Sec. V-A).

The workspace clustering (``vir_clusters``) replaces the VI-tree: a query votes among the target's 7 nearest
workspace samples for its clusters, and goal positions are drawn from the clusters linked to them, then lifted to
states by the same look-at + IK step as FOV-PRM. The roadmap search is FOV-PRM's, with the same extensions
(declared here, not inherited).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vistamp_ros.planning.baselines.vir_clusters import VIRClusters, VIROptions, sample_goal_positions
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, search_roadmap
from vistamp_ros.planning.roadmap_steps import DirectConnect, ReachableBases, Retraction, StowSlice
from vistamp_ros.visibility.fov import aimed_distance_bounds


@dataclass(frozen=True)
class VIRPlannerOptions:
    roadmap: RoadmapOptions = field(default_factory=lambda: RoadmapOptions(
        stow_slice=StowSlice(), retraction=Retraction(), reachable_bases=ReachableBases(),
        direct_connect=DirectConnect()))
    clusters: VIROptions = field(default_factory=VIROptions)
    n_goal_positions: int = 10  # same goal budget per iteration as FOV-PRM
    lift: LiftOptions = field(default_factory=LiftOptions)


def plan_vir(query: Query, roadmap: Roadmap, clusters: VIRClusters,
             options: VIRPlannerOptions = VIRPlannerOptions()) -> SearchOutcome:
    def goal_sampler(query: Query, base_ok=None):
        # the same distance filter as FOV-PRM's VI-tree positions (shared engineering, not the paper's VIR)
        distances = aimed_distance_bounds(query.target.radius, query.world.fov, query.goal.threshold)
        positions = sample_goal_positions(clusters, query.target, options.n_goal_positions, query.rng,
                                          options.clusters, query.world.fov.range, distances)
        if len(positions):
            positions = positions[query.world.reach.contains(positions)]
        return lift_positions(query, positions, options.lift, base_ok)

    return search_roadmap(query, roadmap, options.roadmap, goal_sampler)
