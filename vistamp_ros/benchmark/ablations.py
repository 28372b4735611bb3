"""Benchmark variants of the registered planners: each extension switched off (the paper's algorithm) or alone.

A variant is named ``planner/variant`` (e.g. ``fov_prm/paper``) and runs the registered planner with its options
changed, nothing else: the same session, checker, caps and verification. ``planner/cold`` (a roadmap planner)
starts every trial from an empty roadmap instead of the aggregated one (issue 22's "cold"; the paper's protocol,
aggregated, is "warm"). What each variant changes is in its summary, printed by the reports.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

from vistamp_ros.planning.algorithms.fov_rrt_connect import StowFolding

COLD = "cold"


@dataclass(frozen=True)
class Ablation:
    planner: str
    change: Callable  # SessionOptions -> SessionOptions
    summary: str


def _fov_prm(**kw):
    return lambda o: replace(o, fov_prm=replace(o.fov_prm, **kw))


def _fov_prm_roadmap(**kw):
    return lambda o: replace(o, fov_prm=replace(o.fov_prm, roadmap=replace(o.fov_prm.roadmap, **kw)))


def _fov_rrt(**kw):
    return lambda o: replace(o, fov_rrt=replace(o.fov_rrt, **kw))


def _fov_rrt_connect(**kw):
    return lambda o: replace(o, fov_rrt_connect=replace(o.fov_rrt_connect, **kw))


def _paper_fov_prm(o):
    """Algorithm 4 alone: no start-goal step, none of the roadmap extensions (the VI-tree's min_side stays 0.2 m:
    ``fov_prm/min_side_0.1`` is the paper's, a ~530 s build in the double room)."""
    o = _fov_prm(start_goal=None, shell_goals=None)(o)
    return _fov_prm_roadmap(stow_slice=None, retraction=None, reachable_bases=None, direct_connect=None)(o)


_FOV_PRM_TOP = ("start_goal", "shell_goals")  # FOVPRMOptions fields; the others are RoadmapOptions fields


def _fov_prm_alone(field_name: str):
    """Algorithm 4 (``fov_prm/paper``) with one extension back at its default."""
    def change(o):
        default, paper = o.fov_prm, _paper_fov_prm(o)
        if field_name in _FOV_PRM_TOP:
            return replace(paper, fov_prm=replace(paper.fov_prm, **{field_name: getattr(default, field_name)}))
        roadmap = replace(paper.fov_prm.roadmap, **{field_name: getattr(default.roadmap, field_name)})
        return replace(paper, fov_prm=replace(paper.fov_prm, roadmap=roadmap))
    return change


_FOV_RRT_PAPER = {"glance": None, "greedy": False, "start_arm_share": 0.0}


def _fov_rrt_alone(field_name: str):
    """Algorithm 5 (``fov_rrt/paper``) with one extension back at its default."""
    paper = {k: v for k, v in _FOV_RRT_PAPER.items() if k != field_name}
    return _fov_rrt(**paper)


ABLATIONS: dict[str, Ablation] = {
    "fov_prm/paper": Ablation("fov_prm", _paper_fov_prm,
                              "Alg. 4 alone: no start-goal step, no shell goals, no stow slice / retraction / "
                              "reachable bases / direct RRT-Connect (VI-tree min_side still 0.2 m)"),
    "fov_prm/min_side_0.1": Ablation("fov_prm", lambda o: replace(o, vi_tree=replace(o.vi_tree, min_side=0.1)),
                                     "VI-tree min_side 0.1 m (paper, authors' code) instead of 0.2 m"),
    "fov_prm/no_start_goal": Ablation("fov_prm", _fov_prm(start_goal=None), "without the start's VisIK goal"),
    "fov_prm/no_shell": Ablation("fov_prm", _fov_prm(shell_goals=None),
                                 "without the distance-shell goals where the VI-tree's positions give none"),
    "fov_prm/no_direct": Ablation("fov_prm", _fov_prm_roadmap(direct_connect=None),
                                  "without the direct arm RRT-Connect to goals (and StartEscape)"),
    "fov_prm/no_roadmap_ext": Ablation("fov_prm", _fov_prm_roadmap(stow_slice=None, retraction=None,
                                                                   reachable_bases=None, direct_connect=None),
                                       "without the roadmap extensions (stow slice, retraction, reachable "
                                       "bases, direct RRT-Connect); start-goal step kept"),
    "fov_rrt/paper": Ablation("fov_rrt", _fov_rrt(**_FOV_RRT_PAPER),
                              "Alg. 5 alone: no glance points, one bounded step per sample, uniform sampling"),
    "fov_rrt/no_glance": Ablation("fov_rrt", _fov_rrt(glance=None), "without glance points"),
    "fov_rrt/no_greedy": Ablation("fov_rrt", _fov_rrt(greedy=False), "one bounded step per sample"),
    "fov_rrt_connect/no_shell": Ablation("fov_rrt_connect", _fov_rrt_connect(shell_goals=None),
                                         "goals from the start tree's VisIK only (no distance-shell goals)"),
    "fov_rrt_connect/stow": Ablation("fov_rrt_connect", _fov_rrt_connect(stow=StowFolding()),
                                     "with the arm folded (stow chains, stow-pose samples; off by default)"),
    "fov_rrt_connect/step_1.5": Ablation("fov_rrt_connect", _fov_rrt_connect(max_extension=None),
                                         "FOV-RRT's extension 1.5 for both trees (instead of 0.75)"),
    # each extension alone: the paper's algorithm with that one back at its default
    "fov_prm/only_start_goal": Ablation("fov_prm", _fov_prm_alone("start_goal"), "Alg. 4 + the start's VisIK goal"),
    "fov_prm/only_shell": Ablation("fov_prm", _fov_prm_alone("shell_goals"), "Alg. 4 + distance-shell goals"),
    "fov_prm/only_stow_slice": Ablation("fov_prm", _fov_prm_alone("stow_slice"), "Alg. 4 + stow-slice samples"),
    "fov_prm/only_retraction": Ablation("fov_prm", _fov_prm_alone("retraction"),
                                        "Alg. 4 + retraction to the stow slice"),
    "fov_prm/only_reachable_bases": Ablation("fov_prm", _fov_prm_alone("reachable_bases"),
                                             "Alg. 4 + goals only at bases the start can drive to"),
    "fov_prm/only_direct": Ablation("fov_prm", _fov_prm_alone("direct_connect"),
                                    "Alg. 4 + the direct arm RRT-Connect to goals (and StartEscape)"),
    "fov_rrt/only_glance": Ablation("fov_rrt", _fov_rrt_alone("glance"), "Alg. 5 + glance points"),
    "fov_rrt/only_greedy": Ablation("fov_rrt", _fov_rrt_alone("greedy"), "Alg. 5 + the greedy (CONNECT) extension"),
    "fov_rrt/only_start_arm": Ablation("fov_rrt", _fov_rrt_alone("start_arm_share"),
                                       "Alg. 5 + a quarter of mobile samples keeping the start's arm joints"),
}


def split_variant(name: str) -> tuple[str, str | None]:
    """``"fov_prm/paper@30"`` -> ("fov_prm", "paper"); no "/": (name without "@...", None)."""
    base = name.split("@")[0]
    planner, _, variant = base.partition("/")
    return planner, (variant or None)


def session_options(name: str):
    """The ``SessionOptions`` a benchmark planner name runs with (variants applied); raises on an unknown one."""
    from vistamp_ros.planning.session import SessionOptions

    planner, variant = split_variant(name)
    options = SessionOptions()
    if variant is None or variant == COLD:
        return options
    ablation = ABLATIONS.get(f"{planner}/{variant}")
    if ablation is None:
        known = ", ".join([*ABLATIONS, "<roadmap planner>/cold"])
        raise ValueError(f"unknown benchmark variant '{planner}/{variant}' (known: {known})")
    return ablation.change(options)


def is_cold(name: str) -> bool:
    return split_variant(name)[1] == COLD
