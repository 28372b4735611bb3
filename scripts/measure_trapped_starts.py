"""Starts wound where the stow pose is out of reach (shoulder lift near -2 pi, inside the limits, collision-free),
in the double room: for each of 6 seeds one such start, two targets, one session (aggregated roadmap).

    .venv/bin/python scripts/measure_trapped_starts.py fov_prm      # or fov_rrt; one line per query
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

from vistamp_ros.benchmark.problems import shoulder_wound_start
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.robot import load_robot
from vistamp_ros.scene.loader import load_scene

TARGETS = (Sphere([3.6, 1.5, 0.8], 0.1), Sphere([1.0, 2.0, 1.0], 0.1))


def main(argv) -> int:
    planner = argv[0] if argv else "fov_prm"
    scene = load_scene("double_room")
    with tempfile.TemporaryDirectory() as cache:
        session = PlanningSession(load_robot("ur5_mobile"), scene, cache_dir=cache)
        session.prebuild(planner)
        solved = 0
        for seed in range(6):
            start = np.array(next(iter(scene.start_states.values())).q, dtype=float)
            q = shoulder_wound_start(session.robot, start, session.world.exact, np.random.default_rng(seed))
            for target in TARGETS:
                t = time.perf_counter()
                result = session.plan(q, target, planner, 0.75, time_limit=20.0, seed=seed)
                solved += result.status.name == "SUCCESS"
                print(f"seed {seed} target {target.center.tolist()}: {result.status.name} in "
                      f"{time.perf_counter() - t:.2f} s; {result.message}", flush=True)
        print(f"{planner}: {solved} of {2 * 6} solved")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
