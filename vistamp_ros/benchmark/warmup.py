"""One-off warm-up after an install: compile the numba kernels and fill the robot-model caches.

Every kernel is ``@njit(cache=True)``: numba compiles it on its first call and keeps the machine code next to the
sources (``__pycache__``), valid until the source file changes. On a cold checkout the first plan therefore
compiles ~70 kernels, a minute or more on 2 cores (a first cell benchmark run measured a 98 s VI-tree "build"),
inside the first query's clock. The robot-model caches (sphere covers, pair tables, clearance tables under
``$VISTAMP_CACHE_DIR`` or ``~/.cache/vistamp_ros``) are filled once per robot model, also on first use.

``warm_up`` runs the code paths a query uses on both robots -- the cell's FOV-PRM (VI-tree build, roadmap,
shortcut, exact verification), FOV-RRT in the cell and in the double room -- in throwaway sessions, so that
``scripts/setup.sh`` pays these costs at install time rather than the first operator request or benchmark trial.
"""

from __future__ import annotations

import sys
import time

from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems
from vistamp_ros.planning.session import PlanningSession
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

# (robot, scene, planners): the default scenes of both experiments
PLANS = (("ur5_fixed", "ur5_cell", ("fov_prm", "fov_rrt")), ("ur5_mobile", "double_room", ("fov_rrt",)))


def warm_up(plans=PLANS, time_limit: float = 600.0, log=print) -> dict:
    """Plan one benchmark trial per (robot, scene, planner); returns {"robot/scene/planner": status name}.

    The structures are prebuilt and the limit is generous: a query that timed out while compiling would leave
    the kernels of its later phases (shortcut, verification) to be compiled by the first real query (on a cold
    CI machine both cell queries timed out at 60 s); a query that succeeds stops at once."""
    out = {}
    for robot_name, scene_name, planners in plans:
        t0 = time.perf_counter()
        robot, scene = load_robot(robot_name), load_scene(scene_name)
        session = PlanningSession(robot, scene)  # checkers: sphere covers, pair and clearance tables
        if scene_name == "ur5_cell":
            trial = generate_cell_problems(robot, scene, 1, seed=0).trials[0]
        else:
            trial = generate_sim_problems(robot, scene, 1, seed=0, fast=session.world.fast,
                                          exact=session.world.exact).trials[0]
        done = []
        for planner in planners:
            session.prebuild(planner)
            result = session.plan(trial.start_for(planner), trial.target, planner, 0.75, time_limit, seed=0)
            out[f"{robot_name}/{scene_name}/{planner}"] = result.status.name
            done.append(f"{planner} {result.status.name}")
        log(f"warm-up {robot_name} in {scene_name}: {', '.join(done)} ({time.perf_counter() - t0:.1f} s)")
    return out


def main() -> int:
    """Exit 1 if a planner crashed (a broken install), else 0: a failed plan still compiled what it ran."""
    return int(any(status == "INTERNAL_ERROR" for status in warm_up().values()))


if __name__ == "__main__":
    sys.exit(main())
