"""FOV-PRM (Algorithm 4 of the paper): a multi-query PRM whose goals come from the VI-tree.

The loop of Algorithm 4 is ``roadmap_search.search_roadmap`` (shared with the PRM and VIR baselines, which differ
in their goal samplers): connect the start, scan the FOVs stored at the roadmap's nodes, and while the start is
not connected to a goal, grow the roadmap by a batch and insert goals from the sampler below; then the shortest
path. This module is the sampler: each call draws up to ``n_goal_positions`` beam-apex positions from the VI-tree
query of the target (``T.sample_goal_positions``: regions whose visibility lists cover the target's volume, drawn
in proportion to the covered fraction), lifts them to aimed flashlight poses (``points_to_poses``), solves IK and
keeps the collision-free states that verifiably see the target. The roadmap (and the FOVs stored at its nodes)
persists across queries, so later queries are often answered by the scan alone.

Extensions beyond the paper, each declared in ``FOVPRMOptions``:

* ``start_goal``: the first goal sampling of a query also runs FOV-RRT's step at the start (its "is close" oracle
  on the start's beam apex and glance points, then VisIK seeded by the start), its goal put ahead of the VI-tree's.
  The VI-tree's goals are spread over the whole visibility region, so none of them need be near the start in
  C-space; VisIK's is the nearest it finds, and ``direct_connect`` usually joins it at once. None: off.
* ``shell_goals``: a call whose VI-tree positions lift to no goal also makes bounded attempts (until one
  succeeds, at most ``shell_attempts``) of FOV-RRT-Connect's distance-shell sampler
  (``shell_goals.shell_goal_attempt``: apex positions uniform in the shell, aimed at the centre, lifted by IK).
  The VI-tree's leaves (min_side 0.2 m) carry visibility estimated from samples, so the regions it returns can
  hold no goal for a target at all (double room, seed 6464, trial 44: 0 goal states in 12 s, while the shell
  samplers found goals from the same start); the shell's support is every apex placement within reach. None: off.
* the roadmap extensions of ``roadmap_steps`` (stow slice, retraction, reachable bases, direct connection).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.planning.algorithms.fov_rrt import FOVRRTOptions, first_glance
from vistamp_ros.planning.algorithms.vi_tree import VITree, query as vi_query, sample_goal_positions
from vistamp_ros.planning.algorithms.vis_ik import vis_ik
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_search import RoadmapOptions, search_roadmap
from vistamp_ros.planning.roadmap_steps import DirectConnect, ReachableBases, Retraction, StowSlice
from vistamp_ros.planning.shell_goals import ShellGoals, shell_goal_attempt
from vistamp_ros.visibility.fov import aimed_distance_bounds


@dataclass(frozen=True)
class FOVPRMOptions:
    roadmap: RoadmapOptions = field(default_factory=lambda: RoadmapOptions(
        stow_slice=StowSlice(), retraction=Retraction(), reachable_bases=ReachableBases(),
        direct_connect=DirectConnect()))
    n_goal_positions: int = 10  # VI-tree goal samples per iteration (authors' code: up to 10)
    lift: LiftOptions = field(default_factory=LiftOptions)
    # The start's VisIK goal (see the module docstring), with FOV-RRT's oracle and VisIK settings; None: off.
    start_goal: FOVRRTOptions | None = field(default_factory=FOVRRTOptions)
    # Distance-shell attempts when the VI-tree's positions give no goal (see the module docstring); None: off.
    # Up to ``shell_attempts`` per call, until one gives a goal: an attempt costs ~1 ms, an iteration ~0.1 s, and
    # that target took FOV-RRT-Connect ~150 attempts to its first goal (seed 6464, trial 44).
    shell_goals: ShellGoals | None = field(default_factory=ShellGoals)
    shell_attempts: int = 32


def plan_fov_prm(query: Query, roadmap: Roadmap, tree: VITree,
                 options: FOVPRMOptions = FOVPRMOptions()) -> SearchOutcome:
    return search_roadmap(query, roadmap, options.roadmap, vi_tree_goal_sampler(tree, options))


def start_goal(query: Query, options: FOVRRTOptions) -> np.ndarray | None:
    """FOV-RRT's goal step at the query's start: VisIK from the first glance point with a line of sight, or None."""
    eye = first_glance(query, query.start, options)
    return None if eye is None else vis_ik(query, query.start, options.vis_ik, eye=eye)


def vi_tree_goal_sampler(tree: VITree, options: FOVPRMOptions):
    """The goal sampler of one query: VI-tree positions lifted by IK, plus (first call, with ``start_goal``) the
    start's VisIK goal ahead of them, and (with ``shell_goals``) a shell goal when the VI-tree's gave none."""
    tree_query: dict = {}  # the VI-tree query depends only on the target: once per query

    def sample(query: Query, base_ok=None) -> np.ndarray:
        world, target = query.world, query.target
        near = None
        if not tree_query:
            tree_query["result"] = vi_query(tree, target)
            if options.start_goal is not None:
                near = start_goal(query, options.start_goal)
                nb = world.robot.n_base
                if near is not None and base_ok is not None and not base_ok(near[None, :nb])[0]:
                    near = None
        reach = world.reach
        d_lo, d_hi = aimed_distance_bounds(target.radius, world.fov, query.goal.threshold)
        positions = sample_goal_positions(
            tree, target, options.n_goal_positions, query.rng, world.fov.range, solids=world.solids,
            z_range=(reach.z_min, reach.z_max), min_distance=d_lo, max_distance=d_hi, result=tree_query["result"])
        positions = positions[reach.contains(positions)] if len(positions) else positions
        goals = lift_positions(query, positions, options.lift, base_ok).reshape(-1, world.robot.dof)
        if len(goals) == 0 and options.shell_goals is not None:
            for _ in range(options.shell_attempts):
                shell = shell_goal_attempt(query, options.shell_goals, base_ok)
                if shell is not None or query.expired():
                    goals = goals if shell is None else shell[None]
                    break
        return goals if near is None else np.concatenate([near[None], goals])

    return sample
