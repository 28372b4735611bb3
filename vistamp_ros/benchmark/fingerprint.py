"""A fixed sequence of queries (both robots, every planner, fixed seeds) and what each returned: status, a hash of
the path, roadmap sizes. Run it before and after a change that must not change plans, and compare the files.

``python -m vistamp_ros.benchmark.fingerprint --out FILE`` (``--setups cell,sim``, ``--planners``, ``--trials``).
Each planner gets a fresh session, its structures built before the first query, and plans the first ``--trials``
benchmark targets in order (seed = trial index + 1); a planner's sequence stops after its first TIMED_OUT, since
what a roadmap grows until a deadline depends on the machine's speed. It uses only ``PlanningSession``'s
``plan``/``vi_tree``/``vir_clusters``/``stats`` and reads the checkers through ``session.world`` or, on commits before
the World/Query split, ``session.ctx``/``session.exact``, so the same file runs against both (``PYTHONPATH`` set to
a checkout of the older commit).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time

import numpy as np

from vistamp_ros.geometry.primitives import FieldOfView
from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

# name -> (robot, scene, time limit s, beam aperture deg or None for the robot's); cell30: the cell's trials with
# the 30 deg beam, where the uniform baselines (PRM, RRT) solve queries too
SETUPS = {"cell": ("ur5_fixed", "ur5_cell", 20.0, None), "sim": ("ur5_mobile", "double_room", 15.0, None),
          "cell30": ("ur5_fixed", "ur5_cell", 20.0, 30.0)}
PLANNERS = ("fov_prm", "fov_rrt", "prm", "rrt", "vir")


def _fast(session):
    return session.world.fast if hasattr(session, "world") else session.ctx.fast  # before the split: ctx


def _exact(session):
    return session.world.exact if hasattr(session, "world") else session.exact  # before the split: exact


def fingerprint(setup: str, planners, n_trials: int) -> list[dict]:
    robot_name, scene_name, time_limit, aperture = SETUPS[setup]
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    rows = []
    for planner in planners:
        fov = None if aperture is None else FieldOfView.from_aperture_deg(aperture, robot.fov.range)
        session = PlanningSession(robot, scene, fov)
        if scene_name == "ur5_cell":
            trials = generate_cell_problems(robot, scene, n_trials, seed=0).trials
        else:
            trials = generate_sim_problems(robot, scene, n_trials, seed=0, fast=_fast(session),
                                           exact=_exact(session)).trials
        if planner == "fov_prm":  # built before the first query's clock
            session.vi_tree()
        if planner == "vir":
            session.vir_clusters()
        for trial in trials:
            t0 = time.perf_counter()
            result = session.plan(trial.start_for(planner), trial.target, planner, 0.75, time_limit,
                                  seed=trial.index + 1)
            path = np.ascontiguousarray(result.path, dtype=np.float64)
            rows.append({
                "setup": setup, "planner": planner, "trial": trial.index, "status": result.status.name,
                "path_sha": hashlib.sha256(path.tobytes()).hexdigest()[:16], "path_points": int(len(path)),
                "fraction": None if not np.isfinite(result.visible_fraction) else round(result.visible_fraction, 9),
                "roadmap": session.stats().get(planner), "seconds": round(time.perf_counter() - t0, 3),
            })
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
            if result.status.name == "TIMED_OUT":  # what follows depends on how far the roadmap grew in time
                break
    return rows


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--setups", default="cell,sim")
    p.add_argument("--planners", default=",".join(PLANNERS))
    p.add_argument("--trials", type=int, default=6)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    rows = []
    for setup in a.setups.split(","):
        rows += fingerprint(setup, a.planners.split(","), a.trials)
    with open(a.out, "w") as fh:
        json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
