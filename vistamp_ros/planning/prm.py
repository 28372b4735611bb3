"""The PRM baseline of the paper (after Marques et al., UV disinfection coverage, ICRA 2021).

A uniform roadmap, persistent across queries; a query connects the start, scans the stored node FOVs, and while no
connected goal exists grows the roadmap in batches, checking the FOV of every node as it is added. It has no goal
sampler: goals are only ever found among uniform samples.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.context import PlanningContext
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, search_roadmap


@dataclass(frozen=True)
class PRMOptions:
    roadmap: RoadmapOptions = field(default_factory=lambda: RoadmapOptions(check_batch_fovs=True))


def plan_prm(ctx: PlanningContext, roadmap: Roadmap, start: np.ndarray, target: Sphere, alpha: float,
             rng: np.random.Generator, deadline: float, options: PRMOptions = PRMOptions(), node_ok=None) -> SearchOutcome:
    return search_roadmap(ctx, roadmap, start, target, alpha, rng, deadline, options.roadmap, None, node_ok)
