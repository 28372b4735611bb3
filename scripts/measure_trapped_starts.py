"""Starts wound where the stow pose is out of reach (shoulder lift near -2 pi, inside the limits, collision-free),
in the double room: for each of 6 seeds one such start, two targets, one session (aggregated roadmap).

    .venv/bin/python scripts/measure_trapped_starts.py fov_prm      # or fov_rrt; one line per query
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.robot import load_robot
from vistamp_ros.scene.loader import load_scene

TARGETS = (Sphere([3.6, 1.5, 0.8], 0.1), Sphere([1.0, 2.0, 1.0], 0.1))


def trapped_start(session, seed: int) -> np.ndarray:
    robot = session.robot
    start = np.array(next(iter(session.scene.start_states.values())).q, dtype=float)
    rng = np.random.default_rng(seed)
    while True:
        q = start.copy()
        q[robot.n_base:] = rng.uniform(robot.lower[robot.n_base:], robot.upper[robot.n_base:])
        q[4] = rng.uniform(-2 * np.pi, -5.6)
        if session.world.exact.state_valid(q):
            return q


def main(argv) -> int:
    planner = argv[0] if argv else "fov_prm"
    scene = load_scene("double_room")
    with tempfile.TemporaryDirectory() as cache:
        session = PlanningSession(load_robot("ur5_mobile"), scene, cache_dir=cache)
        session.prebuild(planner)
        solved = 0
        for seed in range(6):
            q = trapped_start(session, seed)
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
