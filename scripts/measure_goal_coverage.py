"""Which feasible beam-apex placements can each goal sampler produce? (issue 21 item 1)

Reference: brute-force goals of the cell benchmark's trials (seed 0): 20,000 apex positions uniform in the apex
reach cylinder, kept in the beam's distance shell, each lifted with 8 rolls, every goal kept. A trial without any
goal is called infeasible here: evidence, not a proof. For each goal apex p:

* VI-tree sampler (FOV-PRM, `vi_tree.sample_goal_positions`): can produce p iff p lies in the box of a VI-tree node
  the target's query returns (fraction > 0) and in the apex reach's z band (the sampler's ``z_range``);
* VisIK (FOV-RRT): positions on the segment from the target through a seed's apex at distances
  [r / sin theta, range - r], kept where the apex reach allows: p is producible from any seed whose apex lies on
  the ray from the target through p, so every reference goal is (by construction of the reference); only the
  share of the segment's positions that are goals differs (reported: goals / positions).

    .venv/bin/python scripts/measure_goal_coverage.py ur5_fixed 20000 20 > docs/results/goal_coverage/ur5_fixed.json
    .venv/bin/python scripts/measure_goal_coverage.py ur3e_fixed 20000 20 ur5_cell 2 docs/results/goal_coverage/ur3e_trial2.png

With a trial index and a PNG path after the scene: also draw that trial's goal apexes (side and top view) with the
arm's mount, the target and the beam's minimum-distance circle.
"""

from __future__ import annotations

import json
import sys
import tempfile

import numpy as np

from vistamp_ros.benchmark.problems import generate_cell_problems
from vistamp_ros.planning.algorithms.vi_tree import query as vi_query
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


def reference_positions(world, target, n_pos, rng):
    reach = world.reach
    rho, phi = reach.radial_max * np.sqrt(rng.uniform(0, 1, n_pos)), rng.uniform(-np.pi, np.pi, n_pos)
    P = np.stack([reach.anchor[0] + rho * np.cos(phi), reach.anchor[1] + rho * np.sin(phi),
                  rng.uniform(reach.z_min, reach.z_max, n_pos)], axis=1)
    dist = np.linalg.norm(P - target.center, axis=1)
    keep = (dist >= target.radius / np.sin(world.fov.half_angle)) & (dist <= world.fov.range - target.radius)
    return P[keep & reach.contains(P)]


def plot(path, robot, world, target, positions, apex, title) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    d_min = target.radius / np.sin(world.fov.half_angle)
    behind = apex[:, 0] < robot.mount[0, 3]
    for ax, (i, j, name) in zip(axes, [(0, 2, "side view (x-z)"), (0, 1, "top view (x-y)")]):
        ax.scatter(positions[:, i], positions[:, j], s=1, c="0.85", label="reference positions (reach, distance shell)")
        ax.scatter(apex[~behind, i], apex[~behind, j], s=4, c="tab:blue", label="goal apexes in front of the base")
        ax.scatter(apex[behind, i], apex[behind, j], s=4, c="tab:red", label="goal apexes behind the base")
        ax.add_patch(plt.Circle((target.center[i], target.center[j]), target.radius, color="tab:orange"))
        ax.add_patch(plt.Circle((target.center[i], target.center[j]), d_min, fill=False, ls="--", color="tab:orange"))
        ax.plot(robot.mount[i, 3], robot.mount[j, 3], "k^", ms=10, label="arm mount (base_link)")
        ax.set_aspect("equal")
        ax.set_title(name)
        ax.set_xlabel("xyz"[i] + " [m]"), ax.set_ylabel("xyz"[j] + " [m]")
    axes[0].legend(loc="lower left", fontsize=7)
    fig.suptitle(f"{title}: dashed = r / sin(theta), the beam's minimum apex distance")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv) -> int:
    robot_name, n_pos, n_trials = argv[0], int(argv[1]), int(argv[2])
    scene = load_scene(argv[3] if len(argv) > 3 else "ur5_cell")
    robot = load_robot(robot_name)
    with tempfile.TemporaryDirectory() as cache:
        session = PlanningSession(robot, scene, cache_dir=cache)
        tree, world = session.vi_tree(), session.world
        rows = []
        for t in generate_cell_problems(robot, scene, n_trials, 0).trials:
            target = t.target
            rng = np.random.default_rng(np.random.SeedSequence(4321, spawn_key=(t.index,)))
            P = reference_positions(world, target, n_pos, rng)
            query = Query.make(world, np.zeros(robot.dof), target, 0.75, np.random.default_rng(t.index), np.inf)
            goals = lift_positions(query, P, LiftOptions(n_roll=8, stop_after_goals=0))
            apex = world.beams(goals)[0] if len(goals) else np.zeros((0, 3))
            res = vi_query(tree, target)
            boxes = tree.boxes[np.fromiter(res.keys(), np.int64, len(res))] if res else np.zeros((0, 2, 3))
            inside = np.zeros(len(apex), dtype=bool)
            for lo, hi in boxes:
                inside |= np.all((apex >= lo) & (apex <= hi), axis=1)
            band = (apex[:, 2] >= world.reach.z_min) & (apex[:, 2] <= world.reach.z_max)
            covered = int(np.sum(inside & band))
            rows.append(dict(trial=t.index, region=t.region, positions=int(len(P)), goals=int(len(goals)),
                             vi_tree_covered=covered, behind_base=int(np.sum(apex[:, 0] < robot.mount[0, 3]))))
            if len(argv) > 5 and t.index == int(argv[4]):
                plot(argv[5], robot, world, target, P, apex, f"{robot_name}, {scene.name} trial {t.index}")
    total = sum(r["goals"] for r in rows)
    print(json.dumps(dict(robot=robot_name, scene=scene.name, positions=n_pos, trials=rows, goals=total,
                          vi_tree_covered=sum(r["vi_tree_covered"] for r in rows),
                          feasible=sum(r["goals"] > 0 for r in rows),
                          feasible_with_a_covered_goal=sum(r["vi_tree_covered"] > 0 for r in rows)), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
