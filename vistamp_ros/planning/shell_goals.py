"""Goal states from beam-apex positions drawn in the target's distance shell, without the VI-tree.

A beam aimed at the ball's centre can light the share a goal needs only from apex distances in
[d_lo, d_hi] (`visibility.fov.aimed_distance_bounds`; for alpha < 1 wider than [r / sin(theta), h - r], where
the whole ball fits): the *distance shell*. Positions are drawn uniformly in the shell's volume
(direction uniform on the sphere, |p - c|^3 uniform between the bounds), kept where the apex can be (the world's
apex reach: height band, and for a fixed arm the radius about its mount) and outside obstacles. The positions whose
beam aimed at c sees the target (one vectorised goal test, ``Query.seeing_beams``) are lifted to states by
`lift.lift_positions` (IK with sampled rolls and bases, collision, the state's own beam).

This is the brute-force reference of `scripts/measure_goal_coverage.py` made into a sampler: every apex placement
the arm can reach is drawn with positive density, over the shoulder and behind the base included. It is cheaper
per goal than it looks where the target is open (most of the shell sees it) and dearer in containers (only the
cone above the opening does); ``GoalAttempts`` bounds each attempt so a planner can interleave it with growth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.query import Query
from vistamp_ros.visibility.fov import aimed_distance_bounds


@dataclass(frozen=True)
class ShellGoals:
    # Positions drawn per attempt (one vectorised reach/solid/visibility filter) and lifted at most (the IK calls).
    positions_per_attempt: int = 64
    lifts_per_attempt: int = 2
    lift: LiftOptions = LiftOptions(goals_per_position=1, stop_after_goals=1)
    # Mobile robot: only bases the base can drive to from the start (`base_reach.DrivableBases`); a goal behind a
    # wall would take a goal-tree slot and never be joined (double room, seed 4242: 64 such goals in trial 62).
    drivable_bases: bool = True


def shell_positions(query: Query, n: int) -> np.ndarray:
    """``n`` apex positions uniform in the target's distance shell, filtered by reach and obstacles (k <= n rows)."""
    world, target, rng = query.world, query.target, query.rng
    d_min, d_max = aimed_distance_bounds(target.radius, world.fov, query.goal.threshold)
    if d_max < d_min or n <= 0:
        return np.zeros((0, 3))
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    d = np.cbrt(d_min ** 3 + rng.random(n) * (d_max ** 3 - d_min ** 3))
    p = target.center + d[:, None] * u
    p = p[world.reach.contains(p)]
    return p[~world.solids.contains(p)] if len(p) else p


def shell_goal_attempt(query: Query, options: ShellGoals = ShellGoals(), base_ok=None) -> np.ndarray | None:
    """One bounded attempt: a goal state lifted from a shell position whose aimed beam sees the target, or None;
    ``base_ok`` (mobile robot, e.g. `base_reach.DrivableBases`) masks the base placements IK may use."""
    p = shell_positions(query, options.positions_per_attempt)
    if len(p) == 0:
        return None
    axes = query.target.center - p
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    seeing = query.seeing_beams(p, axes, options.lifts_per_attempt)
    goals = lift_positions(query, p[seeing], options.lift, base_ok)
    return goals[0] if len(goals) else None
