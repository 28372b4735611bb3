"""The PRM baseline of the paper (after Marques et al., UV disinfection coverage, ICRA 2021).

A uniform roadmap, persistent across queries; a query connects the start, scans the stored node FOVs, and while no
connected goal exists grows the roadmap in batches, checking the FOV of every node as it is added. It has no goal
sampler: goals are only ever found among uniform samples. Of the roadmap extensions it declares the two a mobile
robot's roadmap needs whatever its goals (the stow slice and retraction); the others act on sampled goals only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, search_roadmap
from vistamp_ros.planning.roadmap_steps import Retraction, StowSlice


@dataclass(frozen=True)
class PRMOptions:
    roadmap: RoadmapOptions = field(default_factory=lambda: RoadmapOptions(
        check_batch_fovs=True, stow_slice=StowSlice(), retraction=Retraction()))


def plan_prm(query: Query, roadmap: Roadmap, options: PRMOptions = PRMOptions()) -> SearchOutcome:
    return search_roadmap(query, roadmap, options.roadmap, None)
