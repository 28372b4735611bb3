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
    "fov_rrt/paper": Ablation("fov_rrt", _fov_rrt(glance=None, greedy=False, start_arm_share=0.0),
                              "Alg. 5 alone: no glance points, one bounded step per sample, uniform sampling"),
    "fov_rrt/no_glance": Ablation("fov_rrt", _fov_rrt(glance=None), "without glance points"),
    "fov_rrt/no_greedy": Ablation("fov_rrt", _fov_rrt(greedy=False), "one bounded step per sample"),
    "fov_rrt_connect/no_shell": Ablation("fov_rrt_connect", _fov_rrt_connect(shell_goals=None),
                                         "goals from the start tree's VisIK only (no distance-shell goals)"),
    "fov_rrt_connect/stow": Ablation("fov_rrt_connect", _fov_rrt_connect(stow=StowFolding()),
                                     "with the arm folded (stow chains, stow-pose samples; off by default)"),
    "fov_rrt_connect/step_1.5": Ablation("fov_rrt_connect", _fov_rrt_connect(max_extension=None),
                                         "FOV-RRT's extension 1.5 for both trees (instead of 0.75)"),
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
