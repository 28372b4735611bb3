"""The goal samplers of the OMPL peers (`ompl_rrtconnect.py`): one bounded attempt per ``sampleGoal`` call.

Each ``attempt()`` returns a valid goal state (accepted at alpha + the margin our planners use, ``Query.sees``'s
threshold) or None, and counts its calls and goals. A mobile robot's goals stand only on bases the base can drive
to from the start (`base_reach.DrivableBases`, as a navigation costmap gives): a goal behind a wall the base
cannot get around would never be joined.

* `RejectionGoalSampler` (``ompl_rrtconnect``, OMPL without the paper): what a competent OMPL user writes without
  VisIK or the VI-tree. ``apex_batch`` candidate apexes at distance [d_lo, range] from the target centre,
  ``d_lo = max(r + 0.05, 0.7 r / tan(theta))`` (closer than ~0.75 r / tan(theta) the beam cannot cover 75 % of the
  ball), beam axis towards the centre; mobile robot: uniform around the target in the arm's height band
  (``world.reach``); fixed robot: the apexes of random configurations (the reachable places). The first candidate
  whose aimed beam passes the goal test is solved by ``ik_flashlight`` (12 sampled bases, 4 rolls); one valid
  solution at random is the goal.
* `VITreeGoalSampler` (``ompl_ours``): FOV-PRM's first goal step. The first call is FOV-RRT's goal step at the
  start (the line-of-sight oracle on its glance points, then VisIK seeded by the start: `fov_prm.start_goal`);
  each later call lifts one VI-tree goal position (`vi_tree.sample_goal_positions`, `lift.lift_positions`).
* `ShellGoalSampler` (``ompl_shell``): FOV-RRT-Connect's goal samplers, without the VI-tree: the start's goal
  step, then one `shell_goals.shell_goal_attempt` per call (distance-shell positions).
"""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.algorithms.fov_prm import FOVPRMOptions, start_goal
from vistamp_ros.planning.algorithms.vi_tree import VITree, query as vi_query, sample_goal_positions
from vistamp_ros.planning.base_reach import DrivableBases
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.shell_goals import ShellGoals, shell_goal_attempt
from vistamp_ros.robot.ik import ik_flashlight
from vistamp_ros.visibility.fov import aimed_distance_bounds


def _drivable(query: Query):
    return DrivableBases(query) if query.robot.n_base else None


class RejectionGoalSampler:
    """OMPL without the paper (module docstring)."""

    def __init__(self, query: Query, apex_batch: int = 8):
        self.query, self.apex_batch = query, apex_batch
        world, target = query.world, query.target
        self.d_lo = min(world.fov.range, max(target.radius + 0.05, 0.7 * target.radius / np.tan(world.fov.half_angle)))
        self.base_ok = _drivable(query)
        self.calls = self.goals = 0

    def _apexes(self) -> np.ndarray:
        query, world = self.query, self.query.world
        c, rng, n = query.target.center, query.rng, self.apex_batch
        if world.robot.n_base:  # around the target; the IK samples the base
            u = rng.normal(size=(n, 3))
            p = c + rng.uniform(self.d_lo, world.fov.range, (n, 1)) * u / np.linalg.norm(u, axis=1, keepdims=True)
            return p[world.reach.contains(p)]
        apexes, _ = world.beams(world.sample(rng, n))  # fixed base: apexes of random configurations
        d = np.linalg.norm(apexes - c, axis=1)
        return apexes[(d >= self.d_lo) & (d <= world.fov.range)]

    def attempt(self) -> np.ndarray | None:
        query, robot = self.query, self.query.robot
        self.calls += 1
        apexes = self._apexes()
        if len(apexes) == 0:
            return None
        axes = query.target.center - apexes
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        seeing = query.seeing_beams(apexes, axes, 1)  # one cone per apex: any roll and base gives the same beam
        if len(seeing) == 0:
            return None
        k = int(seeing[0])
        query.counters.ik_calls += 1
        # the lift's IK budget (12 bases, 4 rolls, one 2 pi variant): every solution of an apex has the same cone,
        # and all variants (the default) cost ~10^4 state checks per call without adding a view
        sols = ik_flashlight(robot, apexes[k], axes[k], query.rng, n_base_samples=12, n_roll=4, variants="one",
                             base_filter=self.base_ok, arm_limits=query.arm_window)
        if len(sols):
            sols = sols[query.valid_many(sols)]
        if len(sols) == 0:
            return None
        self.goals += 1
        return sols[query.rng.integers(len(sols))]


class VITreeGoalSampler:
    """FOV-PRM's goal samplers, one position per call (module docstring)."""

    def __init__(self, query: Query, tree: VITree, options: FOVPRMOptions = FOVPRMOptions()):
        self.query, self.tree, self.options = query, tree, options
        self.tree_query = vi_query(tree, query.target)
        self.base_ok = _drivable(query)
        self.calls = self.goals = 0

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


class ShellGoalSampler:
    """FOV-RRT-Connect's goal samplers, one attempt per call: the start's goal step first (as its ``goal_step(0)``:
    a VisIK goal counts only when valid), then `shell_goal_attempt`."""

    def __init__(self, query: Query, options: FOVPRMOptions = FOVPRMOptions(), shell: ShellGoals = ShellGoals()):
        self.query, self.options, self.shell = query, options, shell
        self.base_ok = _drivable(query) if shell.drivable_bases else None
        self.calls = self.goals = 0

    def attempt(self) -> np.ndarray | None:
        self.calls += 1
        if self.calls == 1:
            goal = start_goal(self.query, self.options.start_goal)
            goal = goal if goal is not None and self.query.valid(goal) else None
        else:
            goal = shell_goal_attempt(self.query, self.shell, self.base_ok)
        self.goals += goal is not None
        return goal
