"""points_to_poses + IK of Algorithm 4: turn candidate beam-apex positions into goal states.

Each position p is lifted to flashlight poses looking at the target centre (roll sampled), IK gives all joint
solutions (with sampled base placements for the mobile robot), and the collision-free ones that verifiably see the
target become goals. Every solution of p places the same cone (apex p, axis towards the centre; the beam is
symmetric about its axis), so the visibility test runs on that cone first, once per position, and positions that
fail it skip the IK; the goals are still tested on their own FK beams. FOV-PRM feeds it VI-tree samples, VIR its cluster samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.query import Query
from vistamp_ros.robot.ik import ik_flashlight


@dataclass(frozen=True)
class LiftOptions:
    n_roll: int = 4
    n_base_samples: int = 12
    goals_per_position: int = 2
    # Stop lifting once this many goals are found (0: lift every position): the search connects them before the
    # next batch, and most of a lift's cost is in the positions after the first that works.
    stop_after_goals: int = 2


def lift_positions(query: Query, positions: np.ndarray, options: LiftOptions = LiftOptions(),
                   base_ok=None) -> np.ndarray:
    """Goal states lifted from ``positions`` (stops at the query's deadline); ``base_ok`` (mobile robot) masks the
    base placements IK may use."""
    world, target = query.world, query.target
    goals = []
    for p in positions:
        if query.expired():
            break
        direction = target.center - p
        norm = np.linalg.norm(direction)
        if norm < 1e-9 or not query.beam_sees(p, direction / norm):
            continue
        query.counters.ik_calls += 1
        sols = ik_flashlight(world.robot, p, direction / norm, query.rng, n_base_samples=options.n_base_samples,
                             n_roll=options.n_roll, variants="one", base_filter=base_ok,
                             arm_limits=query.arm_window)
        if len(sols) == 0:
            continue
        sols = sols[query.rng.permutation(len(sols))]
        free = sols[query.valid_many(sols)]
        goals.extend(free[query.seeing(free, options.goals_per_position)])
        if options.stop_after_goals and len(goals) >= options.stop_after_goals:
            break
    return np.asarray(goals).reshape(-1, world.robot.dof)
