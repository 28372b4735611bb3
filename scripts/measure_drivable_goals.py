"""Does a benchmark target have any goal the mobile robot can drive to? Brute force, for trials every planner missed.

For each trial: ``n`` apex positions uniform in the target's distance shell (`shell_goals.shell_positions`: in reach,
outside obstacles), the aimed beam tested by the goal test at the planners' threshold (alpha + 0.02), every
position that passes lifted with 8 rolls and 12 sampled bases, all collision-free seeing states kept; then those
whose base lies where the base can drive from the trial's start (`base_reach.DrivableBases`) counted. No drivable
goal among them is evidence that the target is infeasible from that start, not a proof.

    .venv/bin/python scripts/measure_drivable_goals.py docs/results/sim_seed5151/problems_sim.json 200000 13 29 33
"""

from __future__ import annotations

import sys
import time

import numpy as np

from vistamp_ros.benchmark.problems import ProblemSet
from vistamp_ros.planning.base_reach import DrivableBases
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.planning.shell_goals import shell_positions
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def main(argv) -> int:
    path, n, indices = argv[0], int(argv[1]), [int(x) for x in argv[2:]]
    problems = ProblemSet.load(path)
    session = PlanningSession(load_robot(problems.meta["robot"]), load_scene(problems.meta["scene"]))
    world = session.world
    by_index = {t.index: t for t in problems.trials}
    for i in indices:
        trial = by_index[i]
        for label, start in (("fixed start", trial.start_rrt), ("random start", trial.start_prm)):
            query = Query.make(world, np.asarray(start, dtype=float), trial.target, 0.75,
                               np.random.default_rng(i), time.perf_counter() + 3600)
            p = shell_positions(query, n)
            axes = trial.target.center - p
            axes /= np.linalg.norm(axes, axis=1, keepdims=True)
            seeing = p[query.seeing_beams(p, axes, len(p))]
            goals = lift_positions(query, seeing, LiftOptions(n_roll=8, goals_per_position=1000,
                                                              stop_after_goals=0))
            drivable = DrivableBases(query)(goals[:, :3]) if len(goals) else np.zeros(0, bool)
            print(f"trial {i} ({trial.group}, {trial.region}, r {trial.radius:.3f}), {label}: {len(p)} shell "
                  f"positions, {len(seeing)} see the target, {len(goals)} goal states, {int(drivable.sum())} with a "
                  f"drivable base")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
