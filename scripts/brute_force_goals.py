"""Brute-force goal existence for the cell benchmark's trials: is there any state that sees the target?

Apex positions uniform in the beam apex's reach cylinder (World.reach), kept where the beam's distance shell
allows (r / sin(theta) <= |p - c| <= range - r), each lifted by `lift_positions` with 8 rolls and no early stop
(look-at poses, IK, collision checks, exact visible fraction >= alpha + margin). A trial with no goal among them is
called infeasible here: evidence, not a proof (a sampled reference). Also counts the goals whose apex lies behind
the arm's base (x below the mount's).

    .venv/bin/python scripts/brute_force_goals.py ur3e_fixed 20000 20 > docs/results/robot_models/ur3e_fixed_cell/brute_force.json
"""

from __future__ import annotations

import json
import sys

import numpy as np

from vistamp_ros.benchmark.problems import generate_cell_problems
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.world import World
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def main(argv) -> int:
    robot_name, n_pos, n_trials = argv[0], int(argv[1]), int(argv[2])
    scene_name = argv[3] if len(argv) > 3 else "ur5_cell"
    scene, robot = load_scene(scene_name), load_robot(robot_name)
    world = World(robot, scene)
    problems = generate_cell_problems(robot, scene, n_trials, 0)  # the benchmark's trials (seed 0)
    rows = []
    for t in problems.trials:
        target, reach = t.target, world.reach
        rng = np.random.default_rng(np.random.SeedSequence(4321, spawn_key=(t.index,)))
        rho, phi = reach.radial_max * np.sqrt(rng.uniform(0, 1, n_pos)), rng.uniform(-np.pi, np.pi, n_pos)
        P = np.stack([reach.anchor[0] + rho * np.cos(phi), reach.anchor[1] + rho * np.sin(phi),
                      rng.uniform(reach.z_min, reach.z_max, n_pos)], axis=1)
        dist = np.linalg.norm(P - target.center, axis=1)
        P = P[(dist >= target.radius / np.sin(world.fov.half_angle)) & (dist <= world.fov.range - target.radius)
              & reach.contains(P)]
        query = Query.make(world, np.zeros(robot.dof), target, 0.75, np.random.default_rng(t.index), np.inf)
        goals = lift_positions(query, P, LiftOptions(n_roll=8, stop_after_goals=0))
        apex = world.beams(goals)[0] if len(goals) else np.zeros((0, 3))
        rows.append(dict(trial=t.index, region=t.region, radius=round(float(target.radius), 4),
                         center=np.round(target.center, 4).tolist(), positions=int(len(P)), goals=int(len(goals)),
                         goals_apex_behind_base=int(np.sum(apex[:, 0] < robot.mount[0, 3]))))
    json.dump(dict(robot=robot_name, scene=scene_name, positions=n_pos, trials=rows,
                   feasible=sum(r["goals"] > 0 for r in rows)), sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
