"""OMPL's RRTConnect fed by our goal samplers (issue 22's "OMPL with our samplers"; ompl 2.0.1, Python bindings).

It isolates the search: the goals come from the same samplers as FOV-PRM's first goal step, drawn while the trees
grow, and everything else is `ompl_baseline.OMPLRRTConnect`'s (weighted joint space, the ``FastChecker`` states,
``Query.edge_valid`` motions, OMPL's path simplifier, the exact verification).

Goals. A ``GoalSampleableRegion`` whose ``sampleGoal`` makes one bounded attempt per call: the first call runs
FOV-RRT's goal step at the start (the line-of-sight oracle on the start's glance points, then VisIK seeded by the
start: `fov_prm.start_goal`); each later call lifts one VI-tree goal position (`vi_tree.sample_goal_positions`,
`lift.lift_positions` with one position; a mobile robot's bases only where it can drive from the start,
`base_reach.DrivableBases`, as for ``ompl_rrtconnect``). Goals are accepted at alpha + 0.02 like our planners'. A failed attempt
returns a state outside the bounds, which OMPL's ``PlannerInputStates`` discards; RRTConnect asks for a new goal
whenever fewer goals were sampled than half its goal tree's size, so sampling and growth interleave. (OMPL's
``GoalLazySamples`` cannot be used from these bindings: ``solve()`` holds the interpreter lock, so its sampling
thread never runs.)

``ompl_shell`` (`OMPLWithShellGoals`): the same search fed by FOV-RRT-Connect's goal samplers instead, without the
VI-tree: the start's goal step, then one `shell_goals.shell_goal_attempt` per call (distance-shell positions,
drivable bases). Beside ``fov_rrt_connect`` it isolates the search: the two planners differ only in how the trees
grow (ours also runs FOV-RRT's VisIK step at new start-tree nodes).

Range: OMPL's default (0.2 x the extent of the weighted space) unless given (``ompl_ours~R``, ``ompl_shell~R``).
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.benchmark.ompl_baseline import OMPLRRTConnect
from vistamp_ros.planning.algorithms.fov_prm import FOVPRMOptions, start_goal
from vistamp_ros.planning.algorithms.vi_tree import query as vi_query, sample_goal_positions
from vistamp_ros.planning.base_reach import DrivableBases
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.shell_goals import ShellGoals, shell_goal_attempt
from vistamp_ros.visibility.fov import aimed_distance_bounds

NAME = "ompl_ours"
SHELL_NAME = "ompl_shell"


class OurGoalSampler:
    """One bounded goal attempt per call (see the module docstring); counts its attempts and goals."""

    def __init__(self, query: Query, session, options: FOVPRMOptions = FOVPRMOptions()):
        self.query, self.session, self.options = query, session, options
        self.tree = session.vi_tree()
        self.tree_query = vi_query(self.tree, query.target)
        self.calls = self.goals = 0
        self.base_ok = DrivableBases(query) if query.robot.n_base else None  # as ompl_rrtconnect's goals

    def attempt(self) -> np.ndarray | None:
        query, world = self.query, self.query.world
        self.calls += 1
        if self.calls == 1 and self.options.start_goal is not None:
            goal = start_goal(query, self.options.start_goal)
            if goal is not None:
                self.goals += 1
                return goal
        target, reach = query.target, world.reach
        d_lo, d_hi = aimed_distance_bounds(target.radius, world.fov, query.goal.threshold)
        positions = sample_goal_positions(self.tree, target, 1, query.rng, world.fov.range, solids=world.solids,
                                          z_range=(reach.z_min, reach.z_max), min_distance=d_lo,
                                          max_distance=d_hi, result=self.tree_query)
        goals = lift_positions(query, positions, LiftOptions(goals_per_position=1, stop_after_goals=1), self.base_ok)
        if len(goals):
            self.goals += 1
            return goals[0]
        return None


class OMPLWithOurSamplers(OMPLRRTConnect):
    """`OMPLRRTConnect`, the goals drawn lazily from `OurGoalSampler`."""

    name = NAME

    def new_goal_sampler(self, query: Query):
        return OurGoalSampler(query, self.session)


class ShellGoalsAsOMPLSampler:
    """FOV-RRT-Connect's goals, one bounded attempt per call: the start's goal step first (as its
    ``goal_step(0)``), then `shell_goal_attempt` with its default options (drivable bases)."""

    def __init__(self, query: Query, options: FOVPRMOptions = FOVPRMOptions(), shell: ShellGoals = ShellGoals()):
        self.query, self.options, self.shell = query, options, shell
        self.base_ok = DrivableBases(query) if shell.drivable_bases and query.robot.n_base else None
        self.calls = self.goals = 0

    def attempt(self) -> np.ndarray | None:
        self.calls += 1
        if self.calls == 1:  # as goal_step(0): a VisIK goal becomes a root only when valid
            goal = start_goal(self.query, self.options.start_goal)
            goal = goal if goal is not None and self.query.valid(goal) else None
        else:
            goal = shell_goal_attempt(self.query, self.shell, self.base_ok)
        self.goals += goal is not None
        return goal


class OMPLWithShellGoals(OMPLRRTConnect):
    """`OMPLRRTConnect`, the goals drawn lazily from FOV-RRT-Connect's samplers (`ShellGoalsAsOMPLSampler`)."""

    name = SHELL_NAME

    def new_goal_sampler(self, query: Query):
        return ShellGoalsAsOMPLSampler(query)
