"""The planners, in one place: name -> search function, options, whether it keeps a roadmap, what it prebuilds.

The session, the request parser (through the node), the benchmark and the docs read this table; nothing else
lists planner names. ``search(query, structures, options)`` runs one search: ``structures`` is the session (its
``roadmap(name)``, ``vi_tree()`` and ``vir_clusters()``), ``options`` the planner's field of ``SessionOptions``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from vistamp_ros.planning.algorithms.fov_prm import plan_fov_prm
from vistamp_ros.planning.algorithms.fov_rrt import plan_fov_rrt
from vistamp_ros.planning.algorithms.fov_rrt_connect import plan_fov_rrt_connect
from vistamp_ros.planning.baselines.ompl_goals import RejectionGoalSampler, ShellGoalSampler, VITreeGoalSampler
from vistamp_ros.planning.baselines.ompl_rrtconnect import plan_ompl_rrtconnect
from vistamp_ros.planning.baselines.prm import plan_prm
from vistamp_ros.planning.baselines.rrt import plan_rrt
from vistamp_ros.planning.baselines.vir import plan_vir


@dataclass(frozen=True)
class PlannerSpec:
    name: str
    search: Callable  # (query, structures, options) -> SearchOutcome
    options_field: str  # the SessionOptions attribute holding this planner's options
    roadmap: bool  # keeps an aggregated roadmap across queries (saved with the caches)
    prebuild: tuple[str, ...]  # structures built before the first query: "vi_tree", "vir_clusters"
    # "paper" (the paper's algorithms), "extension" (ours, beyond the paper), "baseline" (the paper's baselines) or
    # "peer" (OMPL's RRTConnect with one goal sampler each: issue 22's reference planners)
    family: str
    summary: str


PLANNERS: dict[str, PlannerSpec] = {spec.name: spec for spec in (
    PlannerSpec("fov_prm", lambda q, s, o: plan_fov_prm(q, s.roadmap("fov_prm"), s.vi_tree(), o), "fov_prm",
                True, ("vi_tree",), "paper", "FOV-PRM (Alg. 4): aggregated roadmap, goals from the VI-tree"),
    PlannerSpec("fov_rrt", lambda q, s, o: plan_fov_rrt(q, o), "fov_rrt", False, (), "paper",
                "FOV-RRT (Alg. 5): RRT with the line-of-sight oracle and VisIK"),
    PlannerSpec("fov_rrt_connect", lambda q, s, o: plan_fov_rrt_connect(q, o), "fov_rrt_connect", False, (),
                "extension", "FOV-RRT-Connect (ours): FOV-RRT's VisIK goals grown as RRT-Connect goal trees"),
    PlannerSpec("prm", lambda q, s, o: plan_prm(q, s.roadmap("prm"), o), "prm", True, (), "baseline",
                "PRM: aggregated roadmap, the FOV of every new node checked"),
    PlannerSpec("rrt", lambda q, s, o: plan_rrt(q, o), "rrt", False, (), "baseline",
                "RRT: the FOV of every new node checked"),
    PlannerSpec("vir", lambda q, s, o: plan_vir(q, s.roadmap("vir"), s.vir_clusters(), o), "vir", True,
                ("vir_clusters",), "baseline", "VIR: aggregated roadmap, goals from visibility clusters"),
    PlannerSpec("ompl_rrtconnect", lambda q, s, o: plan_ompl_rrtconnect(q, RejectionGoalSampler(q), o),
                "ompl_rrtconnect", False, (), "peer",
                "OMPL RRTConnect without the paper: aimed random beams, IK, drawn while the trees grow"),
    PlannerSpec("ompl_ours", lambda q, s, o: plan_ompl_rrtconnect(q, VITreeGoalSampler(q, s.vi_tree()), o),
                "ompl_ours", False, ("vi_tree",), "peer",
                "OMPL RRTConnect with our goal samplers: the start's VisIK goal, then VI-tree positions"),
    PlannerSpec("ompl_shell", lambda q, s, o: plan_ompl_rrtconnect(q, ShellGoalSampler(q), o), "ompl_shell",
                False, (), "peer",
                "OMPL RRTConnect with FOV-RRT-Connect's goal samplers: the start's VisIK goal, then the shell"),
)}

DEFAULT_PLANNER = "fov_prm"


def planner_names() -> tuple[str, ...]:
    return tuple(PLANNERS)


def roadmap_planners() -> tuple[str, ...]:
    return tuple(name for name, spec in PLANNERS.items() if spec.roadmap)


def is_roadmap_planner(name: str) -> bool:
    """True for a registered planner that keeps a roadmap (the benchmark's ``name@deg`` and ``name/variant``
    included)."""
    spec = PLANNERS.get(name.split("@")[0].split("/")[0])
    return bool(spec and spec.roadmap)
